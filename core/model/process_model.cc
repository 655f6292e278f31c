#include "core/model/process_model.h"

#include <map>

namespace tandem::model {

std::string_view ToString(WorkerKind kind) {
  switch (kind) {
    case WorkerKind::kHuman:
      return "human";
    case WorkerKind::kRobot:
      return "robot";
    case WorkerKind::kUnspecified:
      break;
  }
  return "unspecified";
}

std::string_view ToString(Controllability controllability) {
  switch (controllability) {
    case Controllability::kControllable:
      return "controllable";
    case Controllability::kPartiallyControllable:
      return "partially controllable";
    case Controllability::kUncontrollable:
      return "uncontrollable";
    case Controllability::kUnspecified:
      break;
  }
  return "unspecified";
}

Controllability EffectiveControllability(const Worker& worker) {
  if (worker.controllability != Controllability::kUnspecified) return worker.controllability;
  return worker.kind == WorkerKind::kHuman ? Controllability::kUncontrollable
                                           : Controllability::kPartiallyControllable;
}

std::vector<Precedence> TaskPrecedences(const ProcessModel& model) {
  std::map<std::string, std::vector<std::string>> members;
  for (const Target& target : model.targets) members[target.id] = target.task_ids;
  auto tasks_of = [&](const std::string& id) {
    auto target = members.find(id);
    return target != members.end() ? target->second : std::vector<std::string>{id};
  };
  std::vector<Precedence> out;
  for (const Precedence& precedence : model.precedences) {
    for (const std::string& before : tasks_of(precedence.before)) {
      for (const std::string& after : tasks_of(precedence.after)) out.push_back({before, after, precedence.min_gap_s});
    }
  }
  return out;
}

}  // namespace tandem::model
