#pragma once
// SceneChangeHub: fans committed scene changes out to every WatchScene stream. Publishers never block on a
// slow watcher: each subscription has a bounded queue and is marked overflowed when it fills up.
// A subscriber either waits in Next (a thread of its own) or is told by its `on_ready` callback that
// something arrived and takes it with Poll (the callback API's WatchScene, no thread per stream).

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <optional>

#include "tandem/v1/scene.pb.h"

namespace tandem::server {

class SceneChangeHub {
 public:
  // One watcher's queue of changes.
  class Subscription {
   public:
    enum class Wait { kChange, kTimeout, kClosed, kOverflowed };
    // Waits up to `timeout` for the next change; on kChange `change` holds it.
    Wait Next(std::chrono::milliseconds timeout, v1::WatchSceneResponse& change);
    // Next without waiting: kTimeout when nothing is queued.
    Wait Poll(v1::WatchSceneResponse& change) { return Next(std::chrono::milliseconds(0), change); }

   private:
    friend class SceneChangeHub;
    std::mutex mutex_;
    std::condition_variable ready_;
    std::deque<v1::WatchSceneResponse> queue_;
    bool closed_ = false;
    bool overflowed_ = false;
    std::function<void()> on_ready_;
  };

  explicit SceneChangeHub(std::size_t max_queued_per_watcher = 10000) : max_queued_(max_queued_per_watcher) {}

  // `on_ready`, when given, is called after each change is queued and when the hub closes (with the hub's
  // lock held: it must not block nor call the hub). After Unsubscribe returns it is never called again.
  std::shared_ptr<Subscription> Subscribe(std::function<void()> on_ready = nullptr);
  void Unsubscribe(const std::shared_ptr<Subscription>& subscription);
  void Publish(const v1::WatchSceneResponse& change);
  // Ends every subscription (server shutdown); later subscriptions start closed.
  void Close();
  std::size_t max_queued() const { return max_queued_; }

 private:
  const std::size_t max_queued_;
  std::mutex mutex_;
  std::list<std::shared_ptr<Subscription>> subscriptions_;
  bool closed_ = false;
};

}  // namespace tandem::server
