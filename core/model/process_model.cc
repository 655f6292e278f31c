#include "core/model/process_model.h"

#include <algorithm>

#include "core/common/enum_names.h"

#include <map>

namespace tandem::model {

constexpr std::array<std::string_view, 3> kWorkerKindNames = {"unspecified", "human", "robot"};
constexpr std::array<std::string_view, 4> kControllabilityNames = {"unspecified", "controllable", "partially controllable",
                                                                   "uncontrollable"};

std::string_view ToString(WorkerKind kind) { return EnumName(kind, kWorkerKindNames); }

std::string_view ToString(Controllability controllability) { return EnumName(controllability, kControllabilityNames); }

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

std::vector<Release> ReleasesAfterDoneTasks(const std::vector<Precedence>& task_precedences,
                                            const std::map<std::string, double>& ended_at,
                                            const std::function<bool(const std::string&)>& still_to_start,
                                            double now_s) {
  std::map<std::string, double> releases;
  for (const Precedence& precedence : task_precedences) {
    const auto before = ended_at.find(precedence.before);
    if (before == ended_at.end() || !still_to_start(precedence.after)) continue;
    const double left = before->second + precedence.min_gap_s - now_s;
    if (left > 0.0) releases[precedence.after] = std::max(releases[precedence.after], left);
  }
  std::vector<Release> out;
  for (const auto& [task, earliest_start_s] : releases) out.push_back({task, earliest_start_s});
  return out;
}

}  // namespace tandem::model
