#include "client/cell/synergy_estimate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "client/cell/action_playback.h"
#include "client/cell/grpc_call.h"
#include "core/common/str_cat.h"
#include "core/robot/joint_vector.h"
#include "core/process/mosaic_model.h"
#include "proto/convert/scene_convert.h"
#include "tandem/v1/planner.grpc.pb.h"
#include "tandem/v1/scene.grpc.pb.h"

namespace tandem::cell {
double MonitoredDuration(SeparationMonitor& monitor, const RobotTaskAction& robot, const HumanTaskMotion* human,
                         const model::HumanState& home, const SynergyEstimateOptions& options, double limit_s) {
  const HumanSnapshot idle = IdleHuman(home, options.human);
  std::vector<double> q = robot.start;
  double progress = 0.0;
  for (double t = 0.0; t < limit_s; t += options.step_s) {
    if (progress + 1e-9 >= robot.playback.duration_s()) return t;
    const double human_t = t + options.step_s;
    const HumanSnapshot now =
        human && human_t < human->duration_s() ? human->AtClearOf(human_t, monitor.checker(), q) : idle;
    MonitoredStep step = monitor.Step(robot.playback, progress, q, now.capsules, options.step_s);
    progress = step.progress_s;
    q = std::move(step.q);
  }
  return std::numeric_limits<double>::infinity();
}

std::vector<model::SynergyEntry> EstimateSynergy(SeparationMonitor& monitor, const std::vector<RobotTaskAction>& robot,
                                                 const std::vector<HumanTaskMotionOf>& human, const model::HumanState& home,
                                                 const SynergyEstimateOptions& options) {
  std::vector<model::SynergyEntry> entries;
  for (const RobotTaskAction& action : robot) {
    const double limit = 10.0 * action.playback.duration_s() + 60.0;
    const double alone = MonitoredDuration(monitor, action, nullptr, home, options, limit);
    for (const HumanTaskMotionOf& task : human) {
      if (task.task_id == action.task_id) continue;  // one task is never done by both
      const double together = MonitoredDuration(monitor, action, &task.motion, home, options, limit);
      const double extra = std::isfinite(together) ? together - alone : limit;
      if (extra >= options.min_extra_s) entries.push_back({action.task_id, task.task_id, extra});
    }
  }
  return entries;
}

absl::StatusOr<v1::ProcessModel> EstimateSynergyOverApi(const std::shared_ptr<grpc::Channel>& channel,
                                                        const robot::RobotModel& robot, v1::ProcessModel model,
                                                        const SynergyEstimateOptions& options) {
  auto scenes = v1::SceneService::NewStub(channel);
  auto planner = v1::PlannerService::NewStub(channel);
  v1::GetSceneResponse stored;
  {
    grpc::ClientContext context;
    SetCallDeadline(context);
    if (auto s = scenes->GetScene(&context, v1::GetSceneRequest{}, &stored); !s.ok()) return FromGrpc(s, "GetScene");
  }
  auto scene = convert::FromProto(stored.scene());
  if (!scene.ok()) return scene.status();
  auto monitor = SeparationMonitor::Create(robot, *scene, options.monitor);
  if (!monitor.ok()) return monitor.status();
  auto joints = robot::JointVector(robot, scene->robot, "stored robot configuration");
  if (!joints.ok()) return joints.status();
  const std::vector<double> start = *std::move(joints);
  std::map<std::string, std::string> kinds;  // worker id -> "robot" / "human"
  for (const v1::Worker& worker : model.workers()) {
    kinds[worker.id()] = worker.kind() == v1::WORKER_KIND_ROBOT ? "robot" : worker.kind() == v1::WORKER_KIND_HUMAN ? "human" : "";
  }
  std::vector<RobotTaskAction> robot_actions;
  std::vector<HumanTaskMotionOf> human_motions;
  for (const v1::Task& task : model.tasks()) {
    const std::optional<std::string> label = process::SlotOfMosaicTask(task.id());
    const auto slot = label ? std::find_if(scene->slots.begin(), scene->slots.end(),
                                           [&](const model::Slot& s) { return s.label == *label; })
                            : scene->slots.end();
    if (slot == scene->slots.end()) {
      return absl::InvalidArgumentError(StrCat("model.tasks: ", task.id(), " is no pick-and-place into a slot of the stored scene"));
    }
    for (const v1::TaskDuration& duration : task.durations()) {
      if (kinds[duration.worker_id()] == "robot") {
        v1::PlanActionRequest request;
        for (const auto& [key, value] : slot->required_tags) (*request.mutable_object()->mutable_tags())[key] = value;
        request.set_slot_label(*label);
        request.set_strategy(v1::ACTION_STRATEGY_MULTI_GOAL);
        request.set_seed(1);
        v1::PlanActionResponse planned;
        grpc::ClientContext context;
        SetCallDeadline(context);
        if (auto s = planner->PlanAction(&context, request, &planned); !s.ok()) {
          return FromGrpc(s, StrCat("PlanAction of ", task.id()));
        }
        auto playback = PlaybackOf(planned.movements(), robot, start);
        if (!playback.ok()) return playback.status();
        robot_actions.push_back({task.id(), *std::move(playback), start});
      } else if (kinds[duration.worker_id()] == "human") {
        // The cube the cell's human would take: of the free ones of the slot's colour.
        std::vector<const model::Object*> free;
        for (const model::Object& object : scene->objects) {
          if (object.state == model::ObjectState::kFree && model::HasAllTags(object.tags, slot->required_tags)) {
            free.push_back(&object);
          }
        }
        const model::Object* cube = CubeTheHumanTakes(free, scene->human);
        if (!cube) return absl::FailedPreconditionError(StrCat("no free cube for ", task.id(), " in the stored scene"));
        const auto& c = cube->pose.position;
        const auto& p = slot->pose.position;
        human_motions.push_back({task.id(), HumanTaskMotion(scene->human, {c.x, c.y, c.z}, {p.x, p.y, p.z},
                                                            duration.nominal_s(), options.human)});
      }
    }
  }
  const std::vector<model::SynergyEntry> entries = EstimateSynergy(*monitor, robot_actions, human_motions, scene->human, options);
  model.clear_synergy();
  for (const model::SynergyEntry& entry : entries) {
    v1::SynergyEntry* out = model.add_synergy();
    out->set_robot_task_id(entry.robot_task_id);
    out->set_human_task_id(entry.human_task_id);
    out->set_extra_s(entry.extra_s);
  }
  return model;
}

}  // namespace tandem::cell
