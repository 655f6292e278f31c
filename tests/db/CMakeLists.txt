tandem_test(scene_store_test SOURCES scene_store_test.cc LIBS tandem_db SQLiteCpp)
tandem_test(execution_store_test SOURCES execution_store_test.cc LIBS tandem_db SQLiteCpp)
