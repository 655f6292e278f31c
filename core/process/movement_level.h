#pragma once
// The MOVEMENT_LEVEL baseline (Pellegrinelli et al. 2017): the process planner reasons on movements, not
// tasks. Every pick-and-place of slot x can be done with every free cube c of x's colour, and each such
// (cube, slot) movement is a value of its own, with the duration of that very movement; a cube serves
// one movement only (a state variable of capacity 1 per cube). The planner must choose the cube as well
// as the worker and the order, so the alternatives grow with cubes x slots: the blow-up the paper's
// task-level model avoids by leaving the cube to the action planner. Synergy is left out of this model
// (its overlap costs would grow with cubes squared per slot pair).

#include <map>
#include <string>

#include "absl/status/statusor.h"
#include "core/model/process_model.h"
#include "core/model/scene.h"
#include "core/process/mosaic_model.h"
#include "core/process/process_planner.h"

namespace tandem::process {

struct MovementLevelResult {
  ProcessPlanningResult planning;
  // The task-level model with each task's duration set to the movement the plan chose (for the checker).
  model::ProcessModel realized_model;
  // task id -> cube id the plan moves there.
  std::map<std::string, std::string> cube_of_task;
  int alternatives = 0;  // (worker, cube) choices over all slots
};

absl::StatusOr<MovementLevelResult> PlanMovementLevel(const model::Scene& scene, const MosaicModelOptions& mosaic,
                                                      const ProcessPlanningOptions& options,
                                                      const Termination& termination);

}  // namespace tandem::process
