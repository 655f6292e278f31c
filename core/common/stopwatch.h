#pragma once
// Wall time on the steady clock, for the times planners report about themselves (never for a decision:
// a seeded planner decides by its caps, see termination.h).

#include <chrono>

namespace tandem {

// Seconds from `since` to now.
inline double SecondsSince(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace tandem
