#pragma once
// The simulated cell: the robot's driver and the human of one execution, over the same gRPC API a real
// robot driver, HMI or MES uses (ExecutionService.ConnectWorker, SceneService), with no back door.
//
// - The robot plays each dispatched action's trajectories back in time, its speed scaled by the scene's
//   speed-and-separation monitoring from its minimum distance to the human's mannequin (FCL); it reports
//   STARTED / FINISHED with the time it was held. Before closing the gripper it looks at the cube (the
//   scene): one moved or removed since the action was planned fails the task, as a grasp would.
// - The human steps, reaches, carries and returns through each task in a duration drawn in
//   [nominal - delta, nominal + delta], its arm stopping short of the robot where it stands; it refuses a
//   task with a given probability, picks the nearest of the cubes offered, and publishes where it stands
//   (SetHumanState) every publish period while it moves.
// - Time: the execution's virtual clock, stepped in lockstep with the server (the same seed gives the
//   same run), or the real clock.

#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "absl/status/statusor.h"
#include "core/cell/human_motion.h"
#include "core/cell/separation_monitor.h"
#include "core/robot/robot_model.h"
#include "tandem/v1/execution.pb.h"

namespace tandem::cell {

// A change made to the scene at a time of the execution, for tests and demos.
struct ScenePerturbation {
  enum class Kind { kMoveCube, kRemoveCube };
  Kind kind = Kind::kMoveCube;
  std::string object_id;
  double at_s = 0.0;
  model::Vector3 position;  // kMoveCube: the cube's new centre, cell frame
};

// The human starts `task_id` this many seconds after it is dispatched.
struct LateStart {
  std::string task_id;
  double delay_s = 0.0;
};

struct CellOptions {
  std::string execution_id;
  std::string robot_worker = "robot";
  std::string human_worker = "human";
  bool real_time = false;
  // The robot alone: the human's tasks are someone else's (a person at the worker screen), and the robot's
  // monitor keeps to the human where the scene says it stands. Needs the real clock.
  bool robot_only = false;
  double step_s = 0.05;  // simulation step, seconds of execution time
  std::uint64_t seed = 1;
  // Half-width of the human's drawn durations; unset: the plan's own bound (half its duration interval).
  std::optional<double> human_delta_s;
  double refusal_probability = 0.0;
  // The most times the simulated human refuses one task (then they take it); negative: no limit. The
  // executive gives a task no other worker may do back a few times only, so a run meant to succeed keeps
  // this below that.
  int max_refusals_per_task = -1;
  HumanMotionOptions human;
  // How often the cell publishes where the human stands (and, on the real clock, the robot) while they
  // move, seconds.
  double publish_period_s = 0.1;
  std::vector<ScenePerturbation> perturbations;
  std::vector<LateStart> late_starts;
  double max_time_s = 7200.0;  // execution time after which the cell gives up
  // Each worker's stream is replaced after every this many of its exchanges (0: never), alternately closed
  // and left open and silent (as a worker whose connection died without a FIN): the server must give the
  // worker's id to the new stream and send its outstanding dispatches again.
  int reconnect_every = 0;
};

// INVALID_ARGUMENT naming the option for a bad value.
absl::Status ValidateCellOptions(const CellOptions& options);

// What the cell saw, beside the execution's own metrics.
struct CellReport {
  v1::Execution execution;  // as it ended
  std::string stop_reason;
  int robot_tasks = 0;
  int human_tasks = 0;
  int refusals = 0;
  int grasp_failures = 0;
  int withdrawn_tasks = 0;  // robot tasks the server withdrew (their cube moved) and the robot retraced
  int reconnects = 0;       // streams replaced (CellOptions::reconnect_every)
  int misplaced_trajectories = 0;  // dispatches refused: their trajectory did not start where the robot stood
  double robot_held_s = 0.0;     // speed 0 while it had a task
  double robot_slowed_s = 0.0;   // 0 < speed < 1
  // The least robot-human distance over the steps in which the robot moved (+infinity if none).
  double min_distance_moving_m = 0.0;
  double min_distance_m = 0.0;   // over every step
  double wall_time_s = 0.0;
};

// Runs the execution's robot and human until the execution ends. `robot` is the cell's robot model (the
// server's URDF). FAILED_PRECONDITION for an execution that has ended or whose clock is not the one asked
// for; the stream's status when the server drops it.
absl::StatusOr<CellReport> RunSimulatedCell(const std::shared_ptr<grpc::Channel>& channel,
                                            const robot::RobotModel& robot, const CellOptions& options);

}  // namespace tandem::cell
