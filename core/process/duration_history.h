#pragma once
// Durations learned from execution (beyond the paper): what finished tasks took, per worker and task,
// refining the model's estimate (geometric or planned) where executions observed it. The estimate is the
// prior and the samples update it: a few odd samples (a hesitant first run) move it part way only, many
// samples make it theirs.

#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/model/process_model.h"

namespace tandem::process {

// Observed durations, seconds, keyed by (worker id, task id).
using DurationHistory = std::map<std::pair<std::string, std::string>, std::vector<double>>;

struct DurationHistoryOptions {
  // How many samples the model's estimate is worth; finite and >= 0. The default, 3, lets one sample move
  // a nominal a quarter of the way and leaves the estimate under a tenth of the weight from 27 samples on
  // (the store keeps the latest 50 per task). 0: the samples replace the estimate.
  double prior_weight = 3.0;
};

// Each of the model's task durations (the prior: nominal p, delta d) that the history observed with n
// samples s_i (mean m, spread S = max |s_i - m|) becomes, with w = prior_weight:
//   nominal = (w p + n m) / (w + n);
//   delta   = max(max |s_i - nominal|, w / (w + n) (|p - nominal| + d) + n / (w + n) S),
// i.e. the bound holds every sample, and the prior's bound about the new nominal and the samples' spread
// weigh in as the nominal's parts do: with no sample it is the prior's, with many the samples' own. A
// duration the history did not observe is scaled by its worker's calibration (the estimate is off for
// unobserved tasks as it was for the observed ones); a worker without observations keeps its estimates.
// Then every duration of a worker with observations holds the worker's reach, r = the largest
// |s_i - nominal| / nominal over all its observed tasks: delta = max(delta, r nominal). What moves a
// worker's durations (the robot slowed or held beside the person, the person's own pace) belongs to the
// cell more than to a task, and a bound from a task's few samples alone is passed by its next sample about
// once in n + 1 executions, a whole plan's tasks together once or more a run. Last, clamped to
// 0 <= delta <= nominal (a sample beyond twice the nominal stays outside). Samples whose mean is not a
// positive finite number are ignored. INVALID_ARGUMENT, the model untouched, for invalid options.
absl::Status ApplyDurationHistory(const DurationHistory& history, model::ProcessModel& model,
                                  const DurationHistoryOptions& options = {});

// Per worker with observations, the factor ApplyDurationHistory scales its unobserved durations by: the
// median c over its n observed tasks of (observed mean / estimated nominal), shrunk towards 1 as the mean
// of n such ratios and prior_weight ratios of 1 (the estimate's) would be: (w + n c) / (w + n). Each
// observed task is one observation of how far off the worker's estimates are, so one odd task does not
// rescale the whole worker. INVALID_ARGUMENT for invalid options.
absl::StatusOr<std::map<std::string, double>> WorkerCalibration(const DurationHistory& history,
                                                                const model::ProcessModel& model,
                                                                const DurationHistoryOptions& options = {});

// The range of a human's pace, and its step (HumanPace).
inline constexpr double kMinHumanPace = 0.25;
inline constexpr double kMaxHumanPace = 4.0;
inline constexpr double kHumanPaceStep = 0.05;

// How much longer than `model`'s nominal durations the model's humans take, as executions measured it: the
// median c over the human tasks observed of (observed mean / nominal), shrunk towards 1 as a mean of the
// n samples behind them and prior_weight samples of 1 would be, (w + n c) / (w + n) (each sample is one
// observation of the person's pace); 1 when none was observed. Rounded to kHumanPaceStep and clamped to
// [kMinHumanPace, kMaxHumanPace]. The duration estimate plays its mannequin at this pace, so that a cell
// whose person works slower than the reach estimate has the robot slowed beside them for as long as they
// stay; the step keeps an estimate standing until the pace has moved by one. INVALID_ARGUMENT for invalid
// options.
absl::StatusOr<double> HumanPace(const DurationHistory& history, const model::ProcessModel& model,
                                 const DurationHistoryOptions& options = {});

}  // namespace tandem::process
