#pragma once
// WatchScene on gRPC's callback API: each stream is a reactor fed by its SceneChangeHub subscription's
// callback, so a thousand watchers cost a thousand queues, not a thousand threads. At most `max_watchers`
// streams at once; the next one gets RESOURCE_EXHAUSTED naming the cap.

#include <grpcpp/support/server_callback.h>

#include <atomic>
#include <memory>
#include <mutex>

#include "server/scene_change_hub.h"
#include "server/serial_writes.h"
#include "tandem/v1/scene.pb.h"

namespace tandem::server {

// How many streams are open, against the cap.
class WatcherCount {
 public:
  explicit WatcherCount(int max_watchers) : max_(max_watchers) {}
  // False (and nothing counted) when `max_watchers` are open already.
  bool TryAdd();
  void Remove() { open_.fetch_sub(1); }
  int open() const { return open_.load(); }
  int max() const { return max_; }

 private:
  const int max_;
  std::atomic<int> open_{0};
};

// A WatchScene stream: headers at once (the caller knows it is subscribed), then every change in order;
// ends UNAVAILABLE at shutdown, ABORTED when the caller fell too far behind, CANCELLED when it left.
// Deletes itself when gRPC is done with it.
class SceneWatchReactor final : public grpc::ServerWriteReactor<v1::WatchSceneResponse> {
 public:
  // Counted in `watchers` (already added by the caller) until done.
  SceneWatchReactor(SceneChangeHub& changes, WatcherCount& watchers);

  void OnWriteDone(bool ok) override;
  void OnCancel() override;
  void OnDone() override;

 private:
  // Starts the next write, or finishes, when no write is in flight. Called with mutex_ held.
  void WriteNextLocked();

  SceneChangeHub& changes_;
  WatcherCount& watchers_;
  std::mutex mutex_;
  std::shared_ptr<SceneChangeHub::Subscription> subscription_;
  SerialWrites<v1::WatchSceneResponse, SceneWatchReactor> writes_{*this};
};

}  // namespace tandem::server
