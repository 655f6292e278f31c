#pragma once
// The paper's synergy s_ij measured by simulation: robot task i and human task j run together in the cell
// (both starting at once), and s_ij is the extra time speed-and-separation monitoring costs the robot's
// action over the same action beside the human standing idle. It replaces the process model's geometric
// estimate (slots within a radius slow each other).

#include <memory>
#include <string>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "absl/status/statusor.h"
#include "client/cell/human_motion.h"
#include "client/cell/separation_monitor.h"
#include "client/cell/trajectory_playback.h"
#include "core/model/process_model.h"
#include "core/robot/robot_model.h"
#include "tandem/v1/process.pb.h"

namespace tandem::cell {

struct SynergyEstimateOptions {
  SeparationMonitorOptions monitor;
  HumanMotionOptions human;
  double step_s = 0.05;
  // Extra time below this is no synergy entry (the simulation's resolution is one step).
  double min_extra_s = 0.1;
};

struct RobotTaskAction {
  std::string task_id;
  TrajectoryPlayback playback;
  std::vector<double> start;  // the robot's configuration at its start
};

struct HumanTaskMotionOf {
  std::string task_id;
  HumanTaskMotion motion;
};

// How long the robot's action takes beside `human` (nullptr: the human standing idle at `home`), seconds;
// the playback scaled by `monitor` step by step. Gives up (returns +infinity) after `limit_s`.
double MonitoredDuration(SeparationMonitor& monitor, const RobotTaskAction& robot, const HumanTaskMotion* human,
                         const model::HumanState& home, const SynergyEstimateOptions& options, double limit_s);

// Every pair's s_ij (entries of at least min_extra_s).
std::vector<model::SynergyEntry> EstimateSynergy(SeparationMonitor& monitor, const std::vector<RobotTaskAction>& robot,
                                                 const std::vector<HumanTaskMotionOf>& human, const model::HumanState& home,
                                                 const SynergyEstimateOptions& options);

// Over the service's API: each robot task's action planned (PlanAction, multi-goal, from the stored
// configuration), each human task's motion from the stored scene (the nearest free cube of the slot's
// colour, the model's nominal duration); returns `model` with its synergy replaced by the measured one.
absl::StatusOr<v1::ProcessModel> EstimateSynergyOverApi(const std::shared_ptr<grpc::Channel>& channel,
                                                        const robot::RobotModel& robot, v1::ProcessModel model,
                                                        const SynergyEstimateOptions& options);

}  // namespace tandem::cell
