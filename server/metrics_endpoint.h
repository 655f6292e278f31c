#pragma once
// A small HTTP/1.1 endpoint for Prometheus: `GET /metrics` answers Metrics::Exposition(), anything else 404
// (405 for a method other than GET or HEAD). One connection at a time, each with a 2 s read timeout and a
// request of at most 8 KB, on its own thread; the gRPC port stays free of it. It serves no secrets (counts
// and times only) and needs no credentials: bind it to loopback or to the pod's network.

#include <atomic>
#include <memory>
#include <string>
#include <thread>

#include "absl/status/statusor.h"
#include "server/metrics.h"

namespace tandem::server {

class MetricsEndpoint {
 public:
  // Listens on `address` (host:port, [v6]:port; port 0 picks a free one) and serves `metrics` until
  // destroyed. INVALID_ARGUMENT for an address that does not parse, UNAVAILABLE when it cannot bind.
  static absl::StatusOr<std::unique_ptr<MetricsEndpoint>> Start(const std::string& address, const Metrics& metrics);
  ~MetricsEndpoint();

  int port() const { return port_; }

 private:
  MetricsEndpoint(int listen_fd, int stop_fd, int port, const Metrics& metrics);
  void Serve();
  void Answer(int connection) const;

  const int listen_fd_;
  const int stop_fd_;  // an eventfd written at destruction, so that the serving thread's poll returns
  const int port_;
  const Metrics& metrics_;
  std::thread thread_;
};

}  // namespace tandem::server
