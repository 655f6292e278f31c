#include "core/execution/clock.h"

#include <cmath>

#include "core/common/str_cat.h"

namespace tandem::execution {

absl::Status VirtualClock::AdvanceTo(double time_s) {
  if (!std::isfinite(time_s) || time_s < now_s_) {
    return absl::InvalidArgumentError(StrCat("virtual clock: cannot move from ", now_s_, " s to ", time_s, " s"));
  }
  if (time_s > kMaxExecutionTime_s) {
    return absl::InvalidArgumentError(StrCat("time_s: ", time_s, " is past the longest execution, ", kMaxExecutionTime_s, " s"));
  }
  now_s_ = time_s;
  return absl::OkStatus();
}

}  // namespace tandem::execution
