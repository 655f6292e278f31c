#pragma once
// A cancellation that comes at a given poll and stays, counting every poll. A test tells by the count, not
// by a clock, where a planner saw it and whether it polled on (worked on) after that: a seeded, capped
// planner polls the same number of times on any machine, however loaded. The count is atomic: a planner
// may poll from several threads.

#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>

namespace tandem::testing {

class CancelAtPoll {
 public:
  // Never cancels: counts the polls of a whole run.
  CancelAtPoll() = default;
  explicit CancelAtPoll(std::int64_t at) : at_(at) {}
  CancelAtPoll(const CancelAtPoll&) = delete;
  CancelAtPoll& operator=(const CancelAtPoll&) = delete;

  // For Termination::cancelled; refers to this object, which must outlive the planner's run.
  std::function<bool()> Callback() {
    return [this] { return ++polls_ >= at_; };
  }

  std::int64_t at() const { return at_; }
  std::int64_t polls() const { return polls_; }

 private:
  std::int64_t at_ = std::numeric_limits<std::int64_t>::max();
  std::atomic<std::int64_t> polls_ = 0;
};

}  // namespace tandem::testing
