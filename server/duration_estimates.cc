#include "server/duration_estimates.h"

#include <google/protobuf/util/json_util.h>

#include <chrono>

#include <spdlog/spdlog.h>
#include "proto/convert/process_convert.h"

namespace tandem::server {

v1::DurationEstimate ToProto(const cell::DurationEstimate& estimate) {
  v1::DurationEstimate out;
  for (const cell::RobotTaskEstimate& task : estimate.robot_tasks) {
    v1::RobotTaskEstimate* t = out.add_robot_tasks();
    t->set_task_id(task.task_id);
    for (double sample : task.samples_s) t->add_samples_s(sample);
    for (double sample : task.at_work_samples_s) t->add_at_work_samples_s(sample);
    t->set_nominal_s(task.nominal_s);
    t->set_delta_s(task.delta_s);
    t->set_worst_interference_s(task.worst_interference_s);
    t->set_expected_interference_s(task.expected_interference_s);
    t->set_blocking_human_tasks(task.blocking_human_tasks);
  }
  for (const model::SynergyEntry& entry : estimate.synergy) {
    v1::SynergyEntry* e = out.add_synergy();
    e->set_robot_task_id(entry.robot_task_id);
    e->set_human_task_id(entry.human_task_id);
    e->set_extra_s(entry.extra_s);
    e->set_blocking(entry.blocking);
  }
  for (const std::string& task : estimate.unplannable_tasks) out.add_unplannable_task_ids(task);
  out.set_actions_planned(estimate.actions_planned);
  out.set_computation_s(estimate.computation_s);
  return out;
}

cell::DurationEstimate FromProto(const v1::DurationEstimate& estimate) {
  cell::DurationEstimate out;
  for (const v1::RobotTaskEstimate& task : estimate.robot_tasks()) {
    out.robot_tasks.push_back({task.task_id(), {task.samples_s().begin(), task.samples_s().end()},
                               {task.at_work_samples_s().begin(), task.at_work_samples_s().end()}, task.nominal_s(),
                               task.delta_s(), task.worst_interference_s(), task.expected_interference_s(),
                               task.blocking_human_tasks()});
  }
  for (const v1::SynergyEntry& entry : estimate.synergy()) {
    out.synergy.push_back({entry.robot_task_id(), entry.human_task_id(), entry.extra_s(), entry.blocking()});
  }
  out.unplannable_tasks = {estimate.unplannable_task_ids().begin(), estimate.unplannable_task_ids().end()};
  out.actions_planned = estimate.actions_planned();
  out.computation_s = estimate.computation_s();
  return out;
}

absl::StatusOr<DurationEstimates::Found> DurationEstimates::For(const model::Scene& scene,
                                                                const model::ProcessModel& model, double human_pace,
                                                                const Termination& termination,
                                                                const cell::EstimateProgress& progress,
                                                                bool recompute) {
  cell::DurationEstimateOptions options = options_;
  options.human_pace = human_pace;
  if (auto s = cell::ValidateDurationEstimateOptions(options); !s.ok()) return s;
  const std::string digest = cell::EstimateDigest(scene, robot_, options);
  const auto kept = [&]() -> std::optional<v1::DurationEstimate> {
    std::lock_guard lock(mutex_);
    for (auto it = kept_.begin(); it != kept_.end(); ++it) {
      if (it->first != digest) continue;
      kept_.splice(kept_.begin(), kept_, it);
      return it->second;
    }
    return std::nullopt;
  };
  const auto keep = [&](const v1::DurationEstimate& estimate) {
    std::lock_guard lock(mutex_);
    kept_.remove_if([&](const auto& entry) { return entry.first == digest; });
    kept_.emplace_front(digest, estimate);
    if (kept_.size() > kKeptInMemory) kept_.pop_back();
  };
  if (!recompute) {
    if (auto found = kept()) return Found{*std::move(found), true};
  }
  // Polled, so that a caller waiting for another's estimate keeps to its own deadline and cancellation.
  std::unique_lock computing(computing_, std::defer_lock);
  while (!computing.try_lock_for(std::chrono::milliseconds(50))) {
    if (termination.Cancelled() && !termination.CancelledByDeadline()) {
      return absl::CancelledError("cancelled while another duration estimate was computed");
    }
    if (termination.Expired() || termination.Cancelled()) {
      return absl::DeadlineExceededError("the deadline came while another duration estimate was computed");
    }
  }
  if (!recompute) {
    if (auto found = kept()) return Found{*std::move(found), true};  // computed while this call waited
    auto stored = store_.GetDurationEstimate(digest);
    if (!stored.ok()) return stored.status();
    v1::DurationEstimate estimate;
    if (*stored && google::protobuf::util::JsonStringToMessage(**stored, &estimate).ok() &&
        estimate.scene_digest() == digest) {
      keep(estimate);
      return Found{std::move(estimate), true};
    }
  }
  auto world = worlds_.World(scene, termination);
  if (!world.ok()) return world.status();
  auto computed = cell::EstimateRobotDurations(scene, *world, robot_, *ik_, model, options, termination, progress);
  if (!computed.ok()) return computed.status();
  v1::DurationEstimate estimate = ToProto(*computed);
  estimate.set_scene_version(scene.version);
  estimate.set_scene_digest(digest);
  estimate.set_human_pace(human_pace);
  keep(estimate);
  std::string json;
  if (!google::protobuf::util::MessageToJsonString(estimate, &json).ok()) {
    spdlog::warn("duration estimate {}: cannot serialize it; kept in memory only", digest);
  } else if (absl::Status stored = store_.PutDurationEstimate(digest, json); !stored.ok()) {
    spdlog::warn("duration estimate {}: {}; kept in memory only", digest, std::string(stored.message()));
  }
  return Found{std::move(estimate), false};
}

}  // namespace tandem::server
