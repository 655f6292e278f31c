#pragma once
// Which cube a worker may say it used for a mosaic task: a report is checked against the scene before the
// executive takes it, so that a slot never holds a cube it does not accept (a blue slot given the orange
// cube the robot needs), a cube that does not exist, one already placed in another slot, or one another
// task in flight holds (the robot's cube, named by the human).

#include <map>
#include <set>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/execution/executive.h"
#include "core/model/scene.h"

namespace tandem::execution {

// OK when `object_id` may fill `slot` for task `task_id`: the object exists, has every tag the slot
// requires, is not placed in another slot, the slot holds no other object, and no other task in `held`
// (object id -> the task in flight that takes it) holds it. INVALID_ARGUMENT for a cube that does not
// exist or that the slot does not accept, FAILED_PRECONDITION for one that is elsewhere or taken; the
// message names the object, the slot and why.
absl::Status CheckUsedObject(const model::Scene& scene, const model::Slot& slot, const std::string& task_id,
                             const std::string& object_id, const std::map<std::string, std::string>& held);

// The cube a finished mosaic task put in `slot` when its worker named none: the first of `offered` (the
// cubes its dispatch offered, in order) still free, else the first free cube (by id) the slot accepts;
// empty when there is none.
std::string CubeThatFilled(const model::Scene& scene, const model::Slot& slot, const std::vector<std::string>& offered);

// The done mosaic tasks among `tasks` whose slot `scene` shows empty again (its cube taken out): each is to
// be done again. A slot in `recording` (its task's cube taken but not stored yet) is not empty for this;
// a slot the scene no longer has reopens nothing.
std::vector<std::string> TasksWhoseSlotEmptied(const std::vector<TaskProgress>& tasks, const model::Scene& scene,
                                               const std::set<std::string>& recording);

}  // namespace tandem::execution
