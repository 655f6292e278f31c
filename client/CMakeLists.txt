# The `tandem` CLI: a thin gRPC caller of the API (depends on proto only, never on core or db).
add_executable(tandem
  cli.cc
  exec_commands.cc
  gantt.cc
  hmi_command.cc
  main.cc
  plan_commands.cc
  robot_commands.cc
  scene_commands.cc
  table.cc)
target_include_directories(tandem PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(tandem PRIVATE tandem_proto CLI11::CLI11 gRPC::grpc++)
tandem_warnings(tandem)
install(TARGETS tandem RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
