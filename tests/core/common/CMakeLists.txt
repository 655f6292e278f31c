tandem_test(common_test SOURCES str_cat_test.cc fnv1a_test.cc LIBS tandem_common)
