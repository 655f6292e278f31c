# The `tandem` CLI: a thin gRPC caller of the API (depends on proto only, never on core or db), and the
# simulated cell (cell/).
add_library(tandem_client_common
  cli.cc
  execution_report.cc
  gantt.cc
  strategy_names.cc
  table.cc
  worker_stream.cc)
tandem_own_headers(tandem_client_common)
target_link_libraries(tandem_client_common PUBLIC tandem_proto gRPC::grpc++ absl::status absl::statusor absl::strings)
tandem_warnings(tandem_client_common)

add_executable(tandem
  admin_commands.cc
  exec_commands.cc
  hmi_command.cc
  main.cc
  plan_commands.cc
  robot_commands.cc
  scene_commands.cc)
target_link_libraries(tandem PRIVATE tandem_client_common CLI11::CLI11)
tandem_warnings(tandem)
install(TARGETS tandem RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_subdirectory(cell)
add_subdirectory(web)
