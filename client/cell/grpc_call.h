#pragma once
// What the cell's unary calls share: a deadline, and the call's status as an absl::Status naming the call.

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <string_view>

#include "absl/status/status.h"
#include "core/common/str_cat.h"

namespace tandem::cell {

// A unary call gets this long: a server that stopped answering stops the cell with DEADLINE_EXCEEDED
// instead of hanging it (a PlanAction of the synergy estimate included).
inline void SetCallDeadline(grpc::ClientContext& context, double seconds = 60.0) {
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::duration_cast<std::chrono::system_clock::duration>(std::chrono::duration<double>(seconds)));
}

inline absl::Status FromGrpc(const grpc::Status& status, std::string_view what) {
  return absl::Status(static_cast<absl::StatusCode>(status.error_code()), StrCat(what, ": ", status.error_message()));
}

}  // namespace tandem::cell
