#pragma once
// A gRPC call's deadline and cancellation as core's Termination, so a planner stops with the call.

#include <grpcpp/server_context.h>

#include <chrono>

#include "core/common/termination.h"

namespace tandem::server {

inline Termination TerminationOf(grpc::ServerContext& context) {
  Termination termination;
  const auto deadline = context.deadline();
  if (deadline != std::chrono::system_clock::time_point::max()) {
    // The call's deadline is on the system clock; the planners' on the steady one.
    termination.deadline = Termination::Clock::now() + std::chrono::duration_cast<Termination::Clock::duration>(
                                                           deadline - std::chrono::system_clock::now());
  }
  termination.cancelled = [&context] { return context.IsCancelled(); };
  return termination;
}

}  // namespace tandem::server
