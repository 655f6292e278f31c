#include "core/process/duration_history.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace tandem::process {
namespace {

std::optional<double> MeanOf(const std::vector<double>& samples) {
  if (samples.empty()) return std::nullopt;
  const double mean = std::accumulate(samples.begin(), samples.end(), 0.0) / static_cast<double>(samples.size());
  if (!(mean > 0.0) || !std::isfinite(mean)) return std::nullopt;  // nothing a plan can use
  return mean;
}

}  // namespace

std::map<std::string, double> WorkerCalibration(const DurationHistory& history, const model::ProcessModel& model) {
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
    std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2), values.end());
    calibration[worker] = values[values.size() / 2];
  }
  return calibration;
}

void ApplyDurationHistory(const DurationHistory& history, model::ProcessModel& model) {
  const std::map<std::string, double> calibration = WorkerCalibration(history, model);
  for (model::Task& task : model.tasks) {
    for (model::TaskDuration& duration : task.durations) {
      const auto observed = history.find({duration.worker_id, task.id});
      const std::optional<double> mean = observed == history.end() ? std::nullopt : MeanOf(observed->second);
      if (!mean) {
        if (const auto factor = calibration.find(duration.worker_id); factor != calibration.end()) {
          duration.nominal_s *= factor->second;
          duration.delta_s *= factor->second;
        }
        continue;
      }
      const std::vector<double>& samples = observed->second;
      double delta = 0.0;
      if (samples.size() >= 2) {
        for (double sample : samples) delta = std::max(delta, std::abs(sample - *mean));
      } else {
        delta = duration.nominal_s > 0.0 ? duration.delta_s / duration.nominal_s * *mean : 0.0;
      }
      duration.nominal_s = *mean;
      duration.delta_s = std::min(delta, *mean);
    }
  }
}

}  // namespace tandem::process
