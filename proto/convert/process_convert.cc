#include "proto/convert/process_convert.h"

#include "core/common/str_cat.h"

namespace tandem::convert {
namespace {

absl::StatusOr<model::WorkerKind> KindFromProto(v1::WorkerKind kind, const std::string& field) {
  switch (kind) {
    case v1::WORKER_KIND_UNSPECIFIED:
      return model::WorkerKind::kUnspecified;
    case v1::WORKER_KIND_HUMAN:
      return model::WorkerKind::kHuman;
    case v1::WORKER_KIND_ROBOT:
      return model::WorkerKind::kRobot;
    default:
      return absl::InvalidArgumentError(StrCat(field, ": unknown enum value ", static_cast<int>(kind)));
  }
}

absl::StatusOr<model::Controllability> ControllabilityFromProto(v1::Controllability c, const std::string& field) {
  switch (c) {
    case v1::CONTROLLABILITY_UNSPECIFIED:
      return model::Controllability::kUnspecified;
    case v1::CONTROLLABILITY_CONTROLLABLE:
      return model::Controllability::kControllable;
    case v1::CONTROLLABILITY_PARTIALLY_CONTROLLABLE:
      return model::Controllability::kPartiallyControllable;
    case v1::CONTROLLABILITY_UNCONTROLLABLE:
      return model::Controllability::kUncontrollable;
    default:
      return absl::InvalidArgumentError(StrCat(field, ": unknown enum value ", static_cast<int>(c)));
  }
}

v1::Controllability ToProto(model::Controllability c) {
  switch (c) {
    case model::Controllability::kControllable:
      return v1::CONTROLLABILITY_CONTROLLABLE;
    case model::Controllability::kPartiallyControllable:
      return v1::CONTROLLABILITY_PARTIALLY_CONTROLLABLE;
    case model::Controllability::kUncontrollable:
      return v1::CONTROLLABILITY_UNCONTROLLABLE;
    case model::Controllability::kUnspecified:
      break;
  }
  return v1::CONTROLLABILITY_UNSPECIFIED;
}

v1::WorkerKind ToProto(model::WorkerKind kind) {
  switch (kind) {
    case model::WorkerKind::kHuman:
      return v1::WORKER_KIND_HUMAN;
    case model::WorkerKind::kRobot:
      return v1::WORKER_KIND_ROBOT;
    case model::WorkerKind::kUnspecified:
      break;
  }
  return v1::WORKER_KIND_UNSPECIFIED;
}

}  // namespace

v1::TimeInterval ToProto(const model::TimeInterval& interval) {
  v1::TimeInterval out;
  out.set_lower_s(interval.lower_s);
  out.set_upper_s(interval.upper_s);
  return out;
}

absl::StatusOr<model::ProcessModel> FromProto(const v1::ProcessModel& process) {
  model::ProcessModel out;
  out.name = process.name();
  for (int w = 0; w < process.workers_size(); ++w) {
    const auto& worker = process.workers(w);
    const std::string field = StrCat("workers[", w, "]");
    auto kind = KindFromProto(worker.kind(), field + ".kind");
    if (!kind.ok()) return kind.status();
    auto controllability = ControllabilityFromProto(worker.controllability(), field + ".controllability");
    if (!controllability.ok()) return controllability.status();
    out.workers.push_back({worker.id(), *kind, *controllability});
  }
  for (const auto& target : process.targets()) {
    out.targets.push_back({target.id(), {target.task_ids().begin(), target.task_ids().end()}});
  }
  for (const auto& task : process.tasks()) {
    model::Task t{task.id(), {}};
    for (const auto& d : task.durations()) t.durations.push_back({d.worker_id(), d.nominal_s(), d.delta_s()});
    out.tasks.push_back(std::move(t));
  }
  for (const auto& p : process.precedences()) out.precedences.push_back({p.before(), p.after(), p.min_gap_s()});
  for (const auto& s : process.synergy()) {
    out.synergy.push_back({s.robot_task_id(), s.human_task_id(), s.extra_s(), s.blocking()});
  }
  out.max_process_time_s = process.max_process_time_s();
  return out;
}

v1::ProcessModel ToProto(const model::ProcessModel& process) {
  v1::ProcessModel out;
  out.set_name(process.name);
  for (const auto& worker : process.workers) {
    auto* w = out.add_workers();
    w->set_id(worker.id);
    w->set_kind(ToProto(worker.kind));
    w->set_controllability(ToProto(worker.controllability));
  }
  for (const auto& target : process.targets) {
    auto* t = out.add_targets();
    t->set_id(target.id);
    for (const auto& task : target.task_ids) t->add_task_ids(task);
  }
  for (const auto& task : process.tasks) {
    auto* t = out.add_tasks();
    t->set_id(task.id);
    for (const auto& d : task.durations) {
      auto* duration = t->add_durations();
      duration->set_worker_id(d.worker_id);
      duration->set_nominal_s(d.nominal_s);
      duration->set_delta_s(d.delta_s);
    }
  }
  for (const auto& p : process.precedences) {
    auto* precedence = out.add_precedences();
    precedence->set_before(p.before);
    precedence->set_after(p.after);
    precedence->set_min_gap_s(p.min_gap_s);
  }
  for (const auto& s : process.synergy) {
    auto* entry = out.add_synergy();
    entry->set_robot_task_id(s.robot_task_id);
    entry->set_human_task_id(s.human_task_id);
    entry->set_extra_s(s.extra_s);
    entry->set_blocking(s.blocking);
  }
  out.set_max_process_time_s(process.max_process_time_s);
  return out;
}

v1::ProcessPlan ToProto(const model::ProcessPlan& plan) {
  v1::ProcessPlan out;
  for (const auto& timeline : plan.timelines) {
    auto* t = out.add_timelines();
    t->set_state_variable(timeline.state_variable);
    t->set_worker_id(timeline.worker_id);
    for (const auto& token : timeline.tokens) {
      auto* k = t->add_tokens();
      k->set_value(token.value);
      *k->mutable_start() = ToProto(token.start);
      *k->mutable_end() = ToProto(token.end);
      *k->mutable_duration() = ToProto(token.duration);
      k->set_controllability(ToProto(token.controllability));
      k->set_expected_start_s(token.expected_start_s);
      k->set_expected_end_s(token.expected_end_s);
    }
  }
  out.mutable_objectives()->set_makespan_s(plan.makespan_s);
  out.mutable_objectives()->set_synergy_s(plan.synergy_s);
  return out;
}

absl::StatusOr<model::ProcessPlan> FromProto(const v1::ProcessPlan& plan) {
  model::ProcessPlan out;
  for (int t = 0; t < plan.timelines_size(); ++t) {
    const v1::Timeline& timeline = plan.timelines(t);
    model::PlannedTimeline converted{timeline.state_variable(), timeline.worker_id(), {}};
    for (int k = 0; k < timeline.tokens_size(); ++k) {
      const v1::Token& token = timeline.tokens(k);
      const std::string field = StrCat("plan.timelines[", t, "].tokens[", k, "]");
      auto controllability = ControllabilityFromProto(token.controllability(), field + ".controllability");
      if (!controllability.ok()) return controllability.status();
      converted.tokens.push_back({token.value(),
                                  {token.start().lower_s(), token.start().upper_s()},
                                  {token.end().lower_s(), token.end().upper_s()},
                                  {token.duration().lower_s(), token.duration().upper_s()},
                                  *controllability,
                                  token.expected_start_s(),
                                  token.expected_end_s()});
    }
    out.timelines.push_back(std::move(converted));
  }
  out.makespan_s = plan.objectives().makespan_s();
  out.synergy_s = plan.objectives().synergy_s();
  return out;
}

}  // namespace tandem::convert
