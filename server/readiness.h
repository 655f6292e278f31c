#pragma once
// Readiness, distinct from liveness, on the standard gRPC health service:
// - "liveness": SERVING while the server runs (its probe restarts a server that stopped answering);
// - "" (the overall status, what `tandem health` and the image's HEALTHCHECK ask) and each service's own
//   name: SERVING while the scene database can be written, NOT_SERVING while it cannot (read-only, full,
//   locked by another process, I/O errors), SERVING again once it can. An orchestrator takes a NOT_SERVING
//   server out of its Service instead of restarting it: restarting would not fix its storage.
// A thread probes the store every `interval` (SceneStore::CheckWritable) and logs each change of state.

#include <grpcpp/health_check_service_interface.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "db/scene_store.h"

namespace tandem::server {

inline constexpr const char* kLivenessService = "liveness";

class ReadinessMonitor {
 public:
  // Probes `store` at once, then every `interval`, setting `health`'s statuses; `services` are the
  // services' own names. `health` and `store` must outlive the monitor.
  ReadinessMonitor(db::SceneStore& store, grpc::HealthCheckServiceInterface& health, std::vector<std::string> services,
                   std::chrono::milliseconds interval);
  ~ReadinessMonitor();  // stops the thread

  // What the last probe found.
  bool writable();
  ReadinessMonitor(const ReadinessMonitor&) = delete;
  ReadinessMonitor& operator=(const ReadinessMonitor&) = delete;

 private:
  void Probe();
  void Run();

  db::SceneStore& store_;
  grpc::HealthCheckServiceInterface& health_;
  const std::vector<std::string> services_;
  const std::chrono::milliseconds interval_;
  std::mutex mutex_;
  std::condition_variable stop_requested_;
  bool stopping_ = false;
  bool ready_ = false;
  bool probed_ = false;
  std::thread thread_;
};

}  // namespace tandem::server
