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
  if (finished_ || write_in_flight_ || !subscription_) return;
  switch (subscription_->Poll(writing_)) {
    case SceneChangeHub::Subscription::Wait::kChange:
      write_in_flight_ = true;
      StartWrite(&writing_);
      return;
    case SceneChangeHub::Subscription::Wait::kTimeout:
      return;
    case SceneChangeHub::Subscription::Wait::kClosed:
      FinishLocked({grpc::StatusCode::UNAVAILABLE, "server is shutting down; watch again after it restarts"});
      return;
    case SceneChangeHub::Subscription::Wait::kOverflowed:
      FinishLocked({grpc::StatusCode::ABORTED, StrCat("watcher fell more than ", changes_.max_queued(),
                                                      " changes behind; read the scene again and restart the watch")});
      return;
  }
}

void SceneWatchReactor::FinishLocked(grpc::Status status) {
  if (finished_) return;
  // gRPC takes one operation of a kind at a time: a finish waits for the write in flight.
  if (write_in_flight_) {
    if (!finish_after_write_) finish_after_write_ = std::move(status);
    return;
  }
  finished_ = true;
  Finish(std::move(status));
}

void SceneWatchReactor::OnWriteDone(bool ok) {
  std::lock_guard lock(mutex_);
  write_in_flight_ = false;
  if (!ok) {
    FinishLocked(grpc::Status::CANCELLED);  // the stream broke: the caller is gone
  } else if (finish_after_write_) {
    FinishLocked(*std::move(finish_after_write_));
  } else {
    WriteNextLocked();
  }
}

void SceneWatchReactor::OnCancel() {
  std::lock_guard lock(mutex_);
  FinishLocked(grpc::Status::CANCELLED);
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
