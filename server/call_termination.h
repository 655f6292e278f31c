#pragma once
// A gRPC call's deadline and cancellation as core's Termination, so a planner stops with the call.

#include <grpcpp/server_context.h>

#include <chrono>

#include "absl/status/status.h"
#include "core/common/str_cat.h"
#include "core/common/termination.h"
#include "server/grpc_status.h"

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

// A planner's status as its caller should read it. DEADLINE_EXCEEDED stays that only when the call's own
// deadline has passed; when the request's budget, the server's --max-plan-seconds or the wait for a
// planning turn ran out first, it is RESOURCE_EXHAUSTED ("the planning budget ran out": ask for more), so
// that a caller can tell the two apart.
// gRPC cancels a call at its deadline a moment before the deadline (its own timer): a call cancelled, or
// within that moment of its deadline, ran out of its own time.
inline grpc::Status PlanningStatus(const absl::Status& status, const grpc::ServerContext& context) {
  const bool own_deadline =
      context.IsCancelled() ||
      std::chrono::system_clock::now() + std::chrono::duration_cast<std::chrono::system_clock::duration>(
                                             Termination::kDeadlineSlack) >= context.deadline();
  if (status.code() != absl::StatusCode::kDeadlineExceeded || own_deadline) return ToGrpcStatus(status);
  return {grpc::StatusCode::RESOURCE_EXHAUSTED, StrCat("the planning budget ran out before the call's deadline: ", status.message())};
}

}  // namespace tandem::server
