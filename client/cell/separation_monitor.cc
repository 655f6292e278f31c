#include "client/cell/separation_monitor.h"

#include <algorithm>
#include <cmath>

#include "core/common/str_cat.h"

namespace tandem::cell {

absl::Status ValidateSeparationMonitorOptions(const SeparationMonitorOptions& options) {
  if (!std::isfinite(options.protective_distance_m) || options.protective_distance_m < 0.0) {
    return absl::InvalidArgumentError(
        StrCat("protective_distance_m: ", options.protective_distance_m, " is not a distance >= 0"));
  }
  if (!std::isfinite(options.slowdown_distance_m) || options.slowdown_distance_m <= options.protective_distance_m) {
    return absl::InvalidArgumentError(StrCat("slowdown_distance_m: ", options.slowdown_distance_m,
                                             " must exceed the protective distance ", options.protective_distance_m));
  }
  return absl::OkStatus();
}

double SpeedScale(const SeparationMonitorOptions& options, double distance_m) {
  if (distance_m <= options.protective_distance_m) return 0.0;
  if (distance_m >= options.slowdown_distance_m) return 1.0;
  return std::clamp((distance_m - options.protective_distance_m) /
                        (options.slowdown_distance_m - options.protective_distance_m),
                    0.0, 1.0);
}

}  // namespace tandem::cell
