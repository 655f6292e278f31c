#pragma once
// Durations learned from execution (beyond the paper): what finished tasks took, per worker and task,
// replacing the geometric estimate of a model where executions observed it.

#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/model/process_model.h"

namespace tandem::process {

// Observed durations, seconds, keyed by (worker id, task id).
using DurationHistory = std::map<std::pair<std::string, std::string>, std::vector<double>>;

// Each of the model's task durations that the history observed becomes: nominal = the samples' mean;
// delta = their largest deviation from it with two samples or more, the estimate's relative spread
// (delta / nominal) times the mean with one. Always 0 <= delta <= nominal. A duration the history did not
// observe is scaled by its worker's calibration (the estimate is off for unobserved tasks as it was for
// the observed ones); a worker without observations keeps its estimates.
void ApplyDurationHistory(const DurationHistory& history, model::ProcessModel& model);

// Per worker with observations: the median over its observed tasks of (observed mean / estimated nominal).
std::map<std::string, double> WorkerCalibration(const DurationHistory& history, const model::ProcessModel& model);

}  // namespace tandem::process
