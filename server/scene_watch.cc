#include "server/scene_watch.h"

#include "core/common/str_cat.h"

namespace tandem::server {

bool WatcherCount::TryAdd() {
  int open = open_.load();
  while (open < max_) {
    if (open_.compare_exchange_weak(open, open + 1)) return true;
  }
  return false;
}

SceneWatchReactor::SceneWatchReactor(SceneChangeHub& changes, WatcherCount& watchers)
    : changes_(changes), watchers_(watchers) {
  StartSendInitialMetadata();
  // Subscribed without mutex_ held (the hub calls back under its own lock, which then takes mutex_); a
  // callback before subscription_ is set does nothing, and the Poll below takes what it announced.
  auto subscription = changes_.Subscribe([this] {
    std::lock_guard callback_lock(mutex_);
    WriteNextLocked();
  });
  std::lock_guard lock(mutex_);
  subscription_ = std::move(subscription);
  WriteNextLocked();
}

void SceneWatchReactor::WriteNextLocked() {
  if (!writes_.ready() || !subscription_) return;
  v1::WatchSceneResponse change;
  switch (subscription_->Poll(change)) {
    case SceneChangeHub::Subscription::Wait::kChange:
      writes_.Write(std::move(change));
      return;
    case SceneChangeHub::Subscription::Wait::kTimeout:
      return;
    case SceneChangeHub::Subscription::Wait::kClosed:
      writes_.Finish({grpc::StatusCode::UNAVAILABLE, "server is shutting down; watch again after it restarts"});
      return;
    case SceneChangeHub::Subscription::Wait::kOverflowed:
      writes_.Finish(
          {grpc::StatusCode::ABORTED, StrCat("watcher fell more than ", changes_.max_queued(),
                                             " changes behind; read the scene again and restart the watch")});
      return;
  }
}

void SceneWatchReactor::OnWriteDone(bool ok) {
  std::lock_guard lock(mutex_);
  if (writes_.WriteDone(ok)) WriteNextLocked();
}

void SceneWatchReactor::OnCancel() {
  std::lock_guard lock(mutex_);
  writes_.Finish(grpc::Status::CANCELLED);
}

void SceneWatchReactor::OnDone() {
  // After Unsubscribe the hub never calls back, so nothing touches this reactor once it is deleted.
  std::shared_ptr<SceneChangeHub::Subscription> subscription;
  {
    std::lock_guard lock(mutex_);
    subscription = subscription_;
  }
  if (subscription) changes_.Unsubscribe(subscription);
  watchers_.Remove();
  delete this;
}

}  // namespace tandem::server
