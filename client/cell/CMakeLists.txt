# tandem-cell: the simulated cell (robot driver + human) as a gRPC caller of the service. It uses core for
# the mannequin, collision distance and the safety model (core/cell), never server/ or db/.
add_library(tandem_cell_lib
  action_playback.cc
  simulated_cell.cc)
tandem_own_headers(tandem_cell_lib)
target_link_libraries(tandem_cell_lib PUBLIC tandem_client_common tandem_proto tandem_convert tandem_execution_convert tandem_cell tandem_execution tandem_action tandem_collision tandem_process
                      tandem_robot tandem_model gRPC::grpc++)
tandem_warnings(tandem_cell_lib)

add_executable(tandem-cell main.cc)
target_link_libraries(tandem-cell PRIVATE tandem_cell_lib tandem_client_common CLI11::CLI11)
# Beside `tandem` in build/client/, one level below build/share/tandem as bin/ is below share/tandem.
set_target_properties(tandem-cell PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/client)
file(RELATIVE_PATH TANDEM_CELL_DATA_DIR_FROM_BINARY ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_DATADIR}/tandem)
target_compile_definitions(tandem-cell PRIVATE TANDEM_DATA_DIR_FROM_BINARY="${TANDEM_CELL_DATA_DIR_FROM_BINARY}")
tandem_warnings(tandem-cell)
install(TARGETS tandem-cell RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
