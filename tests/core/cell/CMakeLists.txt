tandem_test(cell_test SOURCES cell_test.cc LIBS tandem_cell)
tandem_test(duration_estimate_test SOURCES duration_estimate_test.cc LIBS tandem_cell tandem_convert)
