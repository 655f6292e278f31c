#pragma once
// When a planner stops: the one type every planner of core takes (the timeline search, the movement
// planner, goal generation, the action planner). A deadline, a cancellation polled while it works, and a
// cap on its work in the planner's own unit (nodes expanded by a search, iterations of a sampling planner):
// with the cap and no deadline, a seeded run repeats exactly, whatever the machine's load.

#include <chrono>
#include <cstdint>
#include <functional>
#include <limits>

namespace tandem {

struct Termination {
  using Clock = std::chrono::steady_clock;

  Clock::time_point deadline = Clock::time_point::max();
  // Polled every few units of work (e.g. a gRPC call's IsCancelled); true stops the planner. Empty: never.
  std::function<bool()> cancelled;
  // Nodes expanded (timeline search) or iterations (sampling planner, per movement) at most.
  std::int64_t max_iterations = std::numeric_limits<std::int64_t>::max();

  // No deadline before `seconds` from now (a time budget); nothing else limits it.
  static Termination After(double seconds) {
    Termination termination;
    termination.deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
    return termination;
  }
  // This termination with a deadline no later than `seconds` from now, e.g. a movement's budget inside a
  // call's deadline; the cancellation and the cap are kept.
  Termination Within(double seconds) const {
    Termination bounded = *this;
    const Clock::time_point budget =
        Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
    if (budget < bounded.deadline) bounded.deadline = budget;
    return bounded;
  }

  bool Expired() const { return Clock::now() >= deadline; }
  bool Cancelled() const { return cancelled && cancelled(); }
  bool ReachedCap(std::int64_t iterations) const { return iterations >= max_iterations; }

  // A transport cancels a call at its deadline a moment before this clock reaches it (gRPC's own timer):
  // a cancellation this close to the deadline is the deadline's.
  static constexpr std::chrono::milliseconds kDeadlineSlack{20};
  bool CancelledByDeadline() const { return deadline != Clock::time_point::max() && Clock::now() + kDeadlineSlack >= deadline; }
};

}  // namespace tandem
