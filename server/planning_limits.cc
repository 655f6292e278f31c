#include "server/planning_limits.h"

#include <chrono>

#include "core/common/str_cat.h"

namespace tandem::server {

PlanningLimits::Turn::~Turn() {
  if (limits_ != nullptr) limits_->Release();
}

absl::StatusOr<PlanningLimits::Turn> PlanningLimits::Acquire(const Termination& termination) {
  std::unique_lock lock(mutex_);
  if (running_ < options_.max_concurrent) {
    ++running_;
    return Turn(this);
  }
  if (waiting_ >= options_.max_waiting) {
    ++refused_;
    return absl::ResourceExhaustedError(StrCat("too many planning calls: ", running_, " running (--max-concurrent-plans ",
                                               options_.max_concurrent, ") and ", waiting_,
                                               " waiting; retry later"));
  }
  ++waiting_;
  const Termination waited = termination.Within(options_.max_wait_s);
  // Woken by a release, or every 50 ms to notice a cancellation.
  while (running_ >= options_.max_concurrent) {
    if (termination.Cancelled()) {
      --waiting_;
      return absl::CancelledError("cancelled while waiting for a planning turn");
    }
    if (waited.Expired()) {
      --waiting_;
      if (termination.Expired()) return absl::DeadlineExceededError("the time ran out while waiting for a planning turn");
      ++refused_;
      return absl::ResourceExhaustedError(StrCat("no planning turn within ", options_.max_wait_s, " s: ", running_,
                                                 " calls running (--max-concurrent-plans ", options_.max_concurrent,
                                                 "); retry later"));
    }
    freed_.wait_for(lock, std::chrono::milliseconds(50));
  }
  --waiting_;
  ++running_;
  return Turn(this);
}

int PlanningLimits::running() {
  std::lock_guard lock(mutex_);
  return running_;
}

int PlanningLimits::waiting() {
  std::lock_guard lock(mutex_);
  return waiting_;
}

std::uint64_t PlanningLimits::refused() {
  std::lock_guard lock(mutex_);
  return refused_;
}

void PlanningLimits::Release() {
  {
    std::lock_guard lock(mutex_);
    --running_;
  }
  freed_.notify_one();
}

}  // namespace tandem::server
