# The reliability suite: the real server under hostile requests, kill -9 during writes and concurrent
# clients (a few minutes at most).
tandem_test(reliability_test SOURCES reliability_test.cc LIBS tandem_test_harness)
