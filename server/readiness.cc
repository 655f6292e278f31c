#include "server/readiness.h"

#include <spdlog/spdlog.h>

namespace tandem::server {

ReadinessMonitor::ReadinessMonitor(db::SceneStore& store, grpc::HealthCheckServiceInterface& health,
                                   std::vector<std::string> services, std::chrono::milliseconds interval)
    : store_(store), health_(health), services_(std::move(services)), interval_(interval) {
  health_.SetServingStatus(kLivenessService, true);
  Probe();
  thread_ = std::thread([this] { Run(); });
}

bool ReadinessMonitor::writable() {
  std::lock_guard lock(mutex_);
  return ready_;
}

ReadinessMonitor::~ReadinessMonitor() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  stop_requested_.notify_all();
  thread_.join();
}

void ReadinessMonitor::Probe() {
  const absl::Status writable = store_.CheckWritable();
  const bool ready = writable.ok();
  if (probed_ && ready == ready_) return;
  if (ready) {
    spdlog::info("scene database writable: ready (health SERVING)");
  } else {
    spdlog::error("scene database cannot be written, not ready (health NOT_SERVING): {}", writable.ToString());
  }
  health_.SetServingStatus("", ready);  // the overall status
  for (const std::string& service : services_) health_.SetServingStatus(service, ready);
  std::lock_guard lock(mutex_);  // writable() reads it from other threads; only Probe writes it
  ready_ = ready;
  probed_ = true;
}

void ReadinessMonitor::Run() {
  std::unique_lock lock(mutex_);
  while (!stop_requested_.wait_for(lock, interval_, [this] { return stopping_; })) {
    lock.unlock();
    Probe();
    lock.lock();
  }
}

}  // namespace tandem::server
