# The reliability suite: the real server under hostile requests, kill -9 during writes and concurrent
# clients (a few minutes at most).
set(TANDEM_TEST_LABELS grpc_transport)  # they call the real server over gRPC
tandem_test(reliability_test SOURCES reliability_test.cc LIBS tandem_test_harness)
