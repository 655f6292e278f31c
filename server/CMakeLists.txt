# gRPC services (proto <-> core), call logs and metrics, and the tandem-server executable.
add_library(tandem_server_lib
  access_control.cc
  access_service.cc
  call_log.cc
  duration_estimates.cc
  execution_records.cc
  execution_service.cc
  execution_streams.cc
  joint_vector.cc
  metrics.cc
  metrics_endpoint.cc
  method_roles.cc
  planner_service.cc
  planning_limits.cc
  readiness.cc
  request_logging.cc
  robot_service.cc
  scene_change_hub.cc
  scene_service.cc
  scene_watch.cc
  transport_security.cc
  world_cache.cc)
tandem_own_headers(tandem_server_lib)
target_link_libraries(tandem_server_lib PUBLIC tandem_proto tandem_convert tandem_execution_convert tandem_db tandem_cell tandem_execution tandem_process tandem_action tandem_collision tandem_robot tandem_model spdlog::spdlog
                      gRPC::grpc++ OpenSSL::Crypto)
target_link_libraries(tandem_server_lib PRIVATE PkgConfig::HTTPLIB)
tandem_warnings(tandem_server_lib)

add_executable(tandem-server main.cc)
target_link_libraries(tandem-server PRIVATE tandem_server_lib gRPC::grpc++_reflection CLI11::CLI11)
# The shipped data (robot URDF, scenes) relative to the server's executable: installed, bin/ -> share/tandem;
# in the build tree (top-level CMakeLists.txt) share/tandem beside server/ links to the source's data/.
file(RELATIVE_PATH TANDEM_DATA_DIR_FROM_BINARY ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_DATADIR}/tandem)
target_compile_definitions(tandem-server PRIVATE TANDEM_DATA_DIR_FROM_BINARY="${TANDEM_DATA_DIR_FROM_BINARY}")
tandem_warnings(tandem-server)
install(TARGETS tandem-server RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
