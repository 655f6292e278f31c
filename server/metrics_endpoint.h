#pragma once
// The HTTP side of the metrics, for Prometheus: `GET /metrics` (or HEAD) answers Metrics::Exposition(),
// another path 404, another method 405. Served by cpp-httplib on its own pool of kMetricsThreads threads,
// each connection one request with a 2 s read, write and idle timeout and a request of at most 8 KB, so that
// idle or slow clients hold a thread each, one that sends nothing for at most 2 s and a
// scrape still gets one. The gRPC port stays free of it. It serves no secrets (counts and times only) and
// needs no credentials: bind it to loopback or to the pod's network.

#include <memory>
#include <string>
#include <thread>

#include "absl/status/statusor.h"
#include "server/metrics.h"

namespace httplib {
class Server;
}

namespace tandem::server {

// Connections served at once; more wait for a thread.
inline constexpr int kMetricsThreads = 32;

class MetricsEndpoint {
 public:
  // Listens on `address` (host:port, [v6]:port; port 0 picks a free one) and serves `metrics` until
  // destroyed. INVALID_ARGUMENT for an address that does not parse, UNAVAILABLE when it cannot bind.
  static absl::StatusOr<std::unique_ptr<MetricsEndpoint>> Start(const std::string& address, const Metrics& metrics);
  ~MetricsEndpoint();

  int port() const { return port_; }

 private:
  MetricsEndpoint(std::unique_ptr<httplib::Server> server, int port);

  std::unique_ptr<httplib::Server> server_;
  const int port_;
  std::thread thread_;
};

}  // namespace tandem::server
