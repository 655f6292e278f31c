#include "server/scene_change_hub.h"

namespace tandem::server {

SceneChangeHub::Subscription::Wait SceneChangeHub::Subscription::Next(std::chrono::milliseconds timeout,
                                                                      v1::WatchSceneResponse& change) {
  std::unique_lock lock(mutex_);
  ready_.wait_for(lock, timeout, [&] { return !queue_.empty() || closed_ || overflowed_; });
  if (overflowed_) return Wait::kOverflowed;
  if (!queue_.empty()) {
    change = std::move(queue_.front());
    queue_.pop_front();
    return Wait::kChange;
  }
  return closed_ ? Wait::kClosed : Wait::kTimeout;
}

std::shared_ptr<SceneChangeHub::Subscription> SceneChangeHub::Subscribe(std::function<void()> on_ready) {
  auto subscription = std::make_shared<Subscription>();
  subscription->on_ready_ = std::move(on_ready);
  std::lock_guard lock(mutex_);
  subscription->closed_ = closed_;
  subscriptions_.push_back(subscription);
  return subscription;
}

void SceneChangeHub::Unsubscribe(const std::shared_ptr<Subscription>& subscription) {
  std::lock_guard lock(mutex_);
  subscriptions_.remove(subscription);
}

void SceneChangeHub::Publish(const v1::WatchSceneResponse& change) {
  std::lock_guard lock(mutex_);
  for (const auto& subscription : subscriptions_) {
    {
      std::lock_guard queue_lock(subscription->mutex_);
      if (subscription->queue_.size() >= max_queued_) {
        subscription->overflowed_ = true;
      } else {
        subscription->queue_.push_back(change);
      }
    }
    subscription->ready_.notify_one();
    if (subscription->on_ready_) subscription->on_ready_();
  }
}

void SceneChangeHub::Close() {
  std::lock_guard lock(mutex_);
  closed_ = true;
  for (const auto& subscription : subscriptions_) {
    {
      std::lock_guard queue_lock(subscription->mutex_);
      subscription->closed_ = true;
    }
    subscription->ready_.notify_one();
    if (subscription->on_ready_) subscription->on_ready_();
  }
}

}  // namespace tandem::server
