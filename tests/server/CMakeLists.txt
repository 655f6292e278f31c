# Unit tests of the service's own modules (no server process): metrics, call records.
tandem_test(metrics_test SOURCES metrics_test.cc LIBS tandem_server_lib)
tandem_test(call_log_test SOURCES call_log_test.cc LIBS tandem_server_lib)
tandem_test(services_concurrency_test SOURCES services_concurrency_test.cc LIBS tandem_server_lib)
tandem_test(world_cache_test SOURCES world_cache_test.cc LIBS tandem_server_lib)
tandem_test(latest_update_test SOURCES latest_update_test.cc LIBS tandem_server_lib)
tandem_test(method_roles_test SOURCES method_roles_test.cc LIBS tandem_server_lib)
tandem_test(strategy_convert_test SOURCES strategy_convert_test.cc LIBS tandem_server_lib)
