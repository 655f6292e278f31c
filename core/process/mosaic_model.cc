#include "core/process/mosaic_model.h"

#include <cctype>
#include <cmath>
#include <limits>

#include "core/common/quote.h"
#include "core/common/str_cat.h"

namespace tandem::process {

using model::Distance;

namespace {

// The row of a slot label: its digits ("J5" -> "5").
std::string RowOf(const std::string& label) {
  size_t digits = 0;
  while (digits < label.size() && !std::isdigit(static_cast<unsigned char>(label[digits]))) ++digits;
  return label.substr(digits);
}

std::string ColourOf(const model::Tags& tags) {
  auto it = tags.find("color");
  return it == tags.end() ? std::string() : it->second;
}

}  // namespace

PickPlaceDuration HumanReachDuration(const model::HumanState& human, double hand_speed_m_s, double grasp_release_s) {
  // The shoulder: 1.4 m above the feet, 0.3 m ahead of them towards the table (the pose's x axis).
  const auto& q = human.pose.orientation;
  const double forward_x = 1 - 2 * (q.y * q.y + q.z * q.z);
  const double forward_y = 2 * (q.x * q.y + q.w * q.z);
  const model::Vector3 shoulder{human.pose.position.x + 0.3 * forward_x, human.pose.position.y + 0.3 * forward_y,
                                human.pose.position.z + 1.4};
  return [shoulder, hand_speed_m_s, grasp_release_s](const model::Object& cube, const model::Slot& slot) {
    const double path = Distance(shoulder, cube.pose.position) + Distance(cube.pose.position, slot.pose.position) +
                        Distance(slot.pose.position, shoulder);
    return grasp_release_s + path / hand_speed_m_s;
  };
}

namespace {
constexpr std::string_view kMosaicTaskPrefix = "PickPlace_";
}  // namespace

std::string MosaicTaskId(std::string_view slot_label) { return StrCat(kMosaicTaskPrefix, slot_label); }

std::optional<std::string> SlotOfMosaicTask(std::string_view task_id) {
  if (task_id.substr(0, kMosaicTaskPrefix.size()) != kMosaicTaskPrefix || task_id.size() == kMosaicTaskPrefix.size()) {
    return std::nullopt;
  }
  return std::string(task_id.substr(kMosaicTaskPrefix.size()));
}

absl::StatusOr<model::ProcessModel> BuildMosaicModel(const model::Scene& scene, const MosaicModelOptions& options) {
  if (scene.slots.empty()) return absl::FailedPreconditionError("the stored scene has no slots: import a mosaic scene first");
  model::ProcessModel process;
  process.name = scene.name.empty() ? "mosaic" : scene.name;
  process.workers = {{"robot", model::WorkerKind::kRobot, model::Controllability::kUnspecified},
                     {"human", model::WorkerKind::kHuman, model::Controllability::kUnspecified}};
  std::map<std::string, model::Target> rows;
  struct Placed {
    std::string task;
    model::Vector3 slot;
    double robot_nominal = 0.0;
    bool robot = false;
    bool human = false;
  };
  std::vector<Placed> placed;
  for (const model::Slot& slot : scene.slots) {
    if (!slot.filled_by.empty()) continue;  // already done
    const std::string colour = ColourOf(slot.required_tags);
    auto allowed = options.allocation.find(colour);
    if (allowed == options.allocation.end()) {
      return absl::FailedPreconditionError(StrCat("slot ", Quoted(slot.label), " requires color \"", colour,
                                                  "\", which the allocation gives to no worker"));
    }
    // The nearest free cube of the slot's colour stands for the task's geometry; the action planner picks
    // the actual cube at dispatch.
    const model::Object* nearest = nullptr;
    double nearest_distance = std::numeric_limits<double>::infinity();
    for (const model::Object& object : scene.objects) {
      if (object.state != model::ObjectState::kFree || !model::HasAllTags(object.tags, slot.required_tags)) continue;
      const double d = Distance(object.pose.position, slot.pose.position);
      if (d < nearest_distance) {
        nearest_distance = d;
        nearest = &object;
      }
    }
    if (!nearest) {
      return absl::FailedPreconditionError(StrCat("no free cube with color ", Quoted(colour), " for slot ", Quoted(slot.label)));
    }
    model::Task task;
    task.id = MosaicTaskId(slot.label);
    Placed record{task.id, slot.pose.position};
    if (allowed->second.count(model::WorkerKind::kRobot)) {
      // An infinite estimate: the robot cannot reach the cube or the slot.
      const double nominal = options.robot_duration(*nearest, slot);
      if (std::isfinite(nominal)) {
        task.durations.push_back({"robot", nominal, nominal * options.robot_uncertainty});
        record.robot = true;
        record.robot_nominal = nominal;
      }
    }
    if (allowed->second.count(model::WorkerKind::kHuman)) {
      const double nominal = options.human_duration(*nearest, slot);
      task.durations.push_back({"human", nominal, nominal * options.human_uncertainty});
      record.human = true;
    }
    if (task.durations.empty()) {
      return absl::FailedPreconditionError(StrCat("slot ", Quoted(slot.label), " (color \"", colour,
                                                  "\"): no allowed worker can reach it or a cube for it"));
    }
    const std::string row = StrCat("DoRow_", RowOf(slot.label));
    rows[row].id = row;
    rows[row].task_ids.push_back(task.id);
    process.tasks.push_back(std::move(task));
    placed.push_back(record);
  }
  for (auto& [id, target] : rows) process.targets.push_back(std::move(target));
  for (const Placed& robot_task : placed) {
    if (!robot_task.robot) continue;
    for (const Placed& human_task : placed) {
      if (!human_task.human || human_task.task == robot_task.task) continue;
      const double d = Distance(robot_task.slot, human_task.slot);
      if (d >= options.synergy_radius_m) continue;
      process.synergy.push_back({robot_task.task, human_task.task,
                                 options.synergy_slowdown * robot_task.robot_nominal * (1.0 - d / options.synergy_radius_m)});
    }
  }
  return process;
}

absl::StatusOr<model::ProcessModel> MosaicProcessModel(const model::Scene& scene, const MosaicModelOptions& options,
                                                       const DurationHistory* history) {
  auto model = BuildMosaicModel(scene, options);
  if (!model.ok()) return model;
  if (model->tasks.empty()) {
    return absl::FailedPreconditionError(StrCat("every slot of the stored mosaic (", scene.slots.size(),
                                                ") is filled: nothing to do; import the scene again to start over"));
  }
  if (history != nullptr) {
    if (auto status = ApplyDurationHistory(*history, *model); !status.ok()) return status;
  }
  return model;
}

}  // namespace tandem::process
