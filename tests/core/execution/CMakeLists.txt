tandem_test(executive_test SOURCES executive_test.cc LIBS tandem_execution)
