#include "core/process/duration_history.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>
#include <string>

#include "absl/strings/str_cat.h"

namespace tandem::process {
namespace {

absl::Status CheckOptions(const DurationHistoryOptions& options) {
  if (!(options.prior_weight >= 0.0) || !std::isfinite(options.prior_weight)) {
    return absl::InvalidArgumentError(
        absl::StrCat("prior_weight: ", options.prior_weight, " must be finite and >= 0 (samples the estimate is worth)"));
  }
  return absl::OkStatus();
}

std::optional<double> MeanOf(const std::vector<double>& samples) {
  if (samples.empty()) return std::nullopt;
  const double mean = std::accumulate(samples.begin(), samples.end(), 0.0) / static_cast<double>(samples.size());
  if (!(mean > 0.0) || !std::isfinite(mean)) return std::nullopt;  // nothing a plan can use
  return mean;
}

// The prior `duration` updated by `samples` (their mean `mean`), as ApplyDurationHistory states, but for
// the worker's reach, applied once every task is refined. Returns the samples' reach relative to the new
// nominal.
double Refine(const std::vector<double>& samples, double mean, double prior_weight, model::TaskDuration& duration) {
  const double n = static_cast<double>(samples.size());
  const double prior_share = prior_weight / (prior_weight + n);
  const double nominal = (prior_weight * duration.nominal_s + n * mean) / (prior_weight + n);
  double reach = 0.0;   // of the samples from the new nominal
  double spread = 0.0;  // of the samples about their mean
  for (double sample : samples) {
    reach = std::max(reach, std::abs(sample - nominal));
    spread = std::max(spread, std::abs(sample - mean));
  }
  const double blended =
      prior_share * (std::abs(duration.nominal_s - nominal) + duration.delta_s) + (1.0 - prior_share) * spread;
  duration.nominal_s = nominal;
  duration.delta_s = std::max(0.0, std::min(std::max(reach, blended), nominal));
  return reach / nominal;
}

// The median of `ratios` (observed over nominal, not empty), shrunk towards 1 as the estimate, worth
// `prior_weight` samples, stands against the `samples` behind them.
double ShrunkMedian(std::vector<double> ratios, double samples, double prior_weight) {
  const auto middle = ratios.begin() + static_cast<std::ptrdiff_t>(ratios.size() / 2);
  std::nth_element(ratios.begin(), middle, ratios.end());
  return (prior_weight + samples * *middle) / (prior_weight + samples);
}

}  // namespace

absl::StatusOr<std::map<std::string, double>> WorkerCalibration(const DurationHistory& history,
                                                                const model::ProcessModel& model,
                                                                const DurationHistoryOptions& options) {
  if (auto status = CheckOptions(options); !status.ok()) return status;
  std::map<std::string, std::vector<double>> ratios;
  for (const model::Task& task : model.tasks) {
    for (const model::TaskDuration& duration : task.durations) {
      const auto observed = history.find({duration.worker_id, task.id});
      if (observed == history.end() || !(duration.nominal_s > 0.0)) continue;
      if (const auto mean = MeanOf(observed->second)) ratios[duration.worker_id].push_back(*mean / duration.nominal_s);
    }
  }
  std::map<std::string, double> calibration;
  for (auto& [worker, values] : ratios) {
    const double n = static_cast<double>(values.size());
    calibration[worker] = ShrunkMedian(std::move(values), n, options.prior_weight);
  }
  return calibration;
}

absl::StatusOr<double> HumanPace(const DurationHistory& history, const model::ProcessModel& model,
                                 const DurationHistoryOptions& options) {
  if (auto status = CheckOptions(options); !status.ok()) return status;
  std::set<std::string> humans;
  for (const model::Worker& worker : model.workers) {
    if (worker.kind == model::WorkerKind::kHuman) humans.insert(worker.id);
  }
  std::vector<double> ratios;
  double samples = 0.0;
  for (const model::Task& task : model.tasks) {
    for (const model::TaskDuration& duration : task.durations) {
      const auto observed = history.find({duration.worker_id, task.id});
      if (!humans.count(duration.worker_id) || observed == history.end() || !(duration.nominal_s > 0.0)) continue;
      const std::optional<double> mean = MeanOf(observed->second);
      if (!mean) continue;
      ratios.push_back(*mean / duration.nominal_s);
      samples += static_cast<double>(observed->second.size());
    }
  }
  if (ratios.empty()) return 1.0;
  const double pace = ShrunkMedian(std::move(ratios), samples, options.prior_weight);
  return std::clamp(std::round(pace / kHumanPaceStep) * kHumanPaceStep, kMinHumanPace, kMaxHumanPace);
}

absl::Status ApplyDurationHistory(const DurationHistory& history, model::ProcessModel& model,
                                  const DurationHistoryOptions& options) {
  const auto calibration = WorkerCalibration(history, model, options);  // of the estimates, before any update
  if (!calibration.ok()) return calibration.status();
  std::map<std::string, double> worker_reach;  // the largest relative reach of a worker's samples
  for (model::Task& task : model.tasks) {
    for (model::TaskDuration& duration : task.durations) {
      const auto observed = history.find({duration.worker_id, task.id});
      const std::optional<double> mean = observed == history.end() ? std::nullopt : MeanOf(observed->second);
      if (mean) {
        double& reach = worker_reach[duration.worker_id];
        reach = std::max(reach, Refine(observed->second, *mean, options.prior_weight, duration));
      } else if (const auto factor = calibration->find(duration.worker_id); factor != calibration->end()) {
        duration.nominal_s *= factor->second;
        duration.delta_s *= factor->second;
      }
    }
  }
  for (model::Task& task : model.tasks) {
    for (model::TaskDuration& duration : task.durations) {
      if (auto reach = worker_reach.find(duration.worker_id); reach != worker_reach.end()) {
        duration.delta_s = std::min(std::max(duration.delta_s, reach->second * duration.nominal_s), duration.nominal_s);
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace tandem::process
