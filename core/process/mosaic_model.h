#pragma once
// Builds the paper's process model of a mosaic from the stored scene: one target DoRow_<n> per row of
// slots, one task PickPlace_<label> per slot, allocated by the colour the slot requires (orange: robot
// only, white: human only, blue: either), durations from the cell geometry and synergy from shared areas.

#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "core/model/process_model.h"
#include "core/model/scene.h"
#include "core/process/duration_history.h"

namespace tandem::process {

// How long a worker takes to move `cube` into `slot`, nominal seconds.
using PickPlaceDuration = std::function<double(const model::Object& cube, const model::Slot& slot)>;

struct MosaicModelOptions {
  // colour -> which worker kinds may move cubes of that colour (the paper's allocation by default).
  std::map<std::string, std::set<model::WorkerKind>> allocation = {
      {"orange", {model::WorkerKind::kRobot}},
      {"white", {model::WorkerKind::kHuman}},
      {"blue", {model::WorkerKind::kRobot, model::WorkerKind::kHuman}}};
  // Robot: the geometric estimate of the caller (e.g. joint distance at joint speed plus gripper times).
  PickPlaceDuration robot_duration;
  // Human: reach based, see HumanReachDuration.
  PickPlaceDuration human_duration;
  double robot_uncertainty = 0.10;  // delta as a fraction of the nominal duration
  double human_uncertainty = 0.25;
  // Robot and human tasks whose slots lie closer than this (m) slow each other (speed and separation
  // monitoring): extra = synergy_slowdown * robot nominal * (1 - distance / synergy_radius).
  double synergy_radius_m = 0.15;
  double synergy_slowdown = 0.5;
};

// A human's pick-and-place from the cell geometry: a fixed grasp/release time plus the hand's path from
// the shoulder to the cube, to the slot and back at a comfortable hand speed.
PickPlaceDuration HumanReachDuration(const model::HumanState& human, double hand_speed_m_s = 0.6,
                                     double grasp_release_s = 2.0);

// The task that fills slot `slot_label` ("PickPlace_B2"), and the slot a mosaic task fills (nullopt for a
// task of another model).
std::string MosaicTaskId(std::string_view slot_label);
std::optional<std::string> SlotOfMosaicTask(std::string_view task_id);

// FAILED_PRECONDITION when the scene has no slots, a slot's colour has no allocation, or no free cube of
// a slot's colour exists (naming the slot).
absl::StatusOr<model::ProcessModel> BuildMosaicModel(const model::Scene& scene, const MosaicModelOptions& options);

// The process model of the mosaic as PlanProcess and an execution plan it: BuildMosaicModel, its estimates
// refined by the durations executions observed where `history` is given (ApplyDurationHistory).
// FAILED_PRECONDITION when every slot is filled already: nothing to plan.
absl::StatusOr<model::ProcessModel> MosaicProcessModel(const model::Scene& scene, const MosaicModelOptions& options,
                                                       const DurationHistory* history);

}  // namespace tandem::process
