#pragma once
// The executive's notion of time: seconds since the execution started. A real clock for a cell, and a
// virtual one that its caller advances (the simulated cell, tests), so that a whole process can be
// executed in far less time than it takes.

#include "absl/status/status.h"

#include <chrono>

namespace tandem::execution {

// The latest time an execution may reach, seconds: about 11.6 days, far beyond any cell's process. A
// worker's report of a later time is refused, not taken as a jump of the virtual clock.
inline constexpr double kMaxExecutionTime_s = 1e6;

class Clock {
 public:
  virtual ~Clock() = default;
  // Seconds since the clock started; never decreases.
  virtual double NowS() const = 0;
};

// Real time (std::chrono::steady_clock) from construction.
class SteadyClock final : public Clock {
 public:
  // Starts at `start_s` (an execution resumed where its time had reached).
  explicit SteadyClock(double start_s = 0.0) : start_(std::chrono::steady_clock::now()), start_s_(start_s) {}
  double NowS() const override {
    return start_s_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
  double start_s_;
};

// Time that moves only when told to. Not thread-safe: its owner advances it between executive calls.
class VirtualClock final : public Clock {
 public:
  double NowS() const override { return now_s_; }
  // INVALID_ARGUMENT, and no change, if `time_s` is not finite, earlier than now or past
  // kMaxExecutionTime_s.
  absl::Status AdvanceTo(double time_s);

 private:
  double now_s_ = 0.0;
};

}  // namespace tandem::execution
