# Unit tests of the simulated cell's parts (client/cell), without a server.
tandem_test(cell_test SOURCES cell_test.cc LIBS tandem_cell_lib)
