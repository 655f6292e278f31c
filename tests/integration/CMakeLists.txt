# Integration tests: the real tandem-server binary on a loopback port with a real database file, called
# through the generated C++ client and through the tandem CLI.
add_library(tandem_test_harness STATIC server_process.cc loopback_http.cc)
tandem_own_headers(tandem_test_harness)
target_include_directories(tandem_test_harness PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(tandem_test_harness PUBLIC tandem_proto gRPC::grpc++)
target_compile_definitions(tandem_test_harness PUBLIC
  TANDEM_SERVER_BIN="$<TARGET_FILE:tandem-server>"
  TANDEM_CLI_BIN="$<TARGET_FILE:tandem>"
  TANDEM_CELL_BIN="$<TARGET_FILE:tandem-cell>"
  TANDEM_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
add_dependencies(tandem_test_harness tandem-server tandem tandem-cell)
tandem_warnings(tandem_test_harness)

set(TANDEM_TEST_LABELS grpc_transport)  # they call the real server over gRPC
tandem_test(scene_service_test SOURCES scene_service_test.cc LIBS tandem_test_harness)
tandem_test(restart_test SOURCES restart_test.cc LIBS tandem_test_harness tandem_server_lib)
tandem_test(cli_test SOURCES cli_test.cc LIBS tandem_test_harness)
tandem_test(planner_service_test SOURCES planner_service_test.cc LIBS tandem_test_harness tandem_server_lib)
tandem_test(robot_service_test SOURCES robot_service_test.cc LIBS tandem_test_harness)
tandem_test(plan_action_test SOURCES plan_action_test.cc LIBS tandem_test_harness)
tandem_test(execution_service_test SOURCES execution_service_test.cc LIBS tandem_test_harness SQLiteCpp)
tandem_test(simulated_cell_test SOURCES simulated_cell_test.cc LIBS tandem_test_harness tandem_cell_lib)
tandem_test(concurrency_test SOURCES concurrency_test.cc LIBS tandem_test_harness)
tandem_test(readiness_test SOURCES readiness_test.cc LIBS tandem_test_harness SQLiteCpp)
tandem_test(access_test SOURCES access_test.cc LIBS tandem_test_harness tandem_server_lib)
tandem_test(observability_test SOURCES observability_test.cc LIBS tandem_test_harness)
tandem_test(web_bridge_test SOURCES web_bridge_test.cc LIBS tandem_test_harness tandem_server_lib PkgConfig::HTTPLIB)
target_compile_definitions(web_bridge_test PRIVATE TANDEM_WEB_BIN="$<TARGET_FILE:tandem-web>")
add_dependencies(web_bridge_test tandem-web)
