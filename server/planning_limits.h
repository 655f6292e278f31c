#pragma once
// Bounds on the planners' work across calls (PlanProcess, PlanAction, StartExecution's planning): at most `max_concurrent` plan at
// once; up to `max_waiting` more wait for a turn, for at most `max_wait_s` (or their own deadline); any
// further call gets RESOURCE_EXHAUSTED at once, naming the cap. And no call plans longer than
// `max_plan_seconds`, whatever its budget and even without a deadline of its own.

#include <condition_variable>
#include <cstdint>
#include <mutex>

#include "absl/status/statusor.h"
#include "core/common/termination.h"

namespace tandem::server {

struct PlanningLimitsOptions {
  int max_concurrent = 2;   // --max-concurrent-plans
  int max_waiting = 4;      // calls queued behind them
  double max_wait_s = 10.0;  // how long a queued call waits for a turn
  double max_plan_seconds = 300.0;  // --max-plan-seconds
};

class PlanningLimits {
 public:
  explicit PlanningLimits(PlanningLimitsOptions options) : options_(options) {}

  // A running call's turn; releases it when destroyed.
  class Turn {
   public:
    explicit Turn(PlanningLimits* limits) : limits_(limits) {}
    Turn(Turn&& other) noexcept : limits_(other.limits_) { other.limits_ = nullptr; }
    Turn& operator=(Turn&&) = delete;
    Turn(const Turn&) = delete;
    ~Turn();

   private:
    PlanningLimits* limits_;
  };

  // A turn to plan: at once when fewer than max_concurrent plan, after waiting in the queue otherwise.
  // RESOURCE_EXHAUSTED when the queue is full or the wait ends without a turn; CANCELLED /
  // DEADLINE_EXCEEDED when `termination` ends first.
  absl::StatusOr<Turn> Acquire(const Termination& termination);

  // `termination` with its deadline no later than max_plan_seconds from now.
  Termination Bounded(const Termination& termination) const { return termination.Within(options_.max_plan_seconds); }

  const PlanningLimitsOptions& options() const { return options_; }

  // Calls planning now, calls waiting for a turn, and calls refused a turn so far (for the metrics).
  int running();
  int waiting();
  std::uint64_t refused();

 private:
  void Release();

  const PlanningLimitsOptions options_;
  std::mutex mutex_;
  std::condition_variable freed_;
  int running_ = 0;
  int waiting_ = 0;
  std::uint64_t refused_ = 0;
};

}  // namespace tandem::server
