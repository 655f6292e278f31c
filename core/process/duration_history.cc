#include "core/process/duration_history.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace tandem::process {

void ApplyDurationHistory(const DurationHistory& history, model::ProcessModel& model) {
  for (model::Task& task : model.tasks) {
    for (model::TaskDuration& duration : task.durations) {
      auto observed = history.find({duration.worker_id, task.id});
      if (observed == history.end() || observed->second.empty()) continue;
      const std::vector<double>& samples = observed->second;
      const double mean = std::accumulate(samples.begin(), samples.end(), 0.0) / static_cast<double>(samples.size());
      if (!(mean > 0.0) || !std::isfinite(mean)) continue;  // nothing a plan can use
      double delta = 0.0;
      if (samples.size() >= 2) {
        for (double sample : samples) delta = std::max(delta, std::abs(sample - mean));
      } else {
        delta = duration.nominal_s > 0.0 ? duration.delta_s / duration.nominal_s * mean : 0.0;
      }
      duration.nominal_s = mean;
      duration.delta_s = std::min(delta, mean);
    }
  }
}

}  // namespace tandem::process
