#include "core/execution/resumption.h"

#include <algorithm>

#include "core/common/quote.h"
#include "core/common/str_cat.h"

namespace tandem::execution {

absl::StatusOr<model::ProcessModel> ResumedModel(const model::ProcessModel& model,
                                                 const std::map<std::string, double>& done, double now_s) {
  for (const auto& entry : done) {
    const std::string& task = entry.first;
    const bool known = std::any_of(model.tasks.begin(), model.tasks.end(), [&](const model::Task& t) { return t.id == task; });
    if (!known) return absl::NotFoundError(StrCat("done task ", Quoted(task), " is not a task of the execution's model"));
  }
  model::ProcessModel resumed;
  resumed.name = model.name;
  resumed.workers = model.workers;
  resumed.max_process_time_s = model.max_process_time_s;
  for (const model::Task& task : model.tasks) {
    if (!done.count(task.id)) resumed.tasks.push_back(task);
  }
  if (resumed.tasks.empty()) return absl::FailedPreconditionError("every task of the execution is done: nothing to resume");
  for (const model::Target& target : model.targets) {
    model::Target left{target.id, {}};
    for (const std::string& task : target.task_ids) {
      if (!done.count(task)) left.task_ids.push_back(task);
    }
    if (!left.task_ids.empty()) resumed.targets.push_back(std::move(left));
  }
  auto kept = [&](const std::string& id) {
    return std::any_of(resumed.tasks.begin(), resumed.tasks.end(), [&](const model::Task& t) { return t.id == id; }) ||
           std::any_of(resumed.targets.begin(), resumed.targets.end(), [&](const model::Target& t) { return t.id == id; });
  };
  for (const model::Precedence& precedence : model.precedences) {
    if (kept(precedence.before) && kept(precedence.after)) resumed.precedences.push_back(precedence);
  }
  resumed.releases = model::ReleasesAfterDoneTasks(
      model::TaskPrecedences(model), done, [&](const std::string& task) { return !done.count(task); }, now_s);
  for (const model::SynergyEntry& entry : model.synergy) {
    if (!done.count(entry.robot_task_id) && !done.count(entry.human_task_id)) resumed.synergy.push_back(entry);
  }
  return resumed;
}

}  // namespace tandem::execution
