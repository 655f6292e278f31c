#include "client/cell/simulated_cell.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <string_view>
#include <thread>

#include "client/cell/action_playback.h"
#include "client/cell/grpc_call.h"
#include "client/worker_stream.h"
#include "core/cell/trajectory_playback.h"
#include "core/common/fnv1a.h"
#include "core/common/str_cat.h"
#include "core/execution/planned_pick.h"
#include "core/process/mosaic_model.h"
#include "core/robot/joint_vector.h"
#include "proto/convert/scene_convert.h"
#include "tandem/v1/execution.grpc.pb.h"
#include "tandem/v1/scene.grpc.pb.h"

namespace tandem::cell {
using client::WorkerStream;
namespace {

// A cube this far from where its action was planned is not where the gripper closes.
constexpr double kShortestHumanTask_s = 1.0;

Eigen::Vector3d ToEigen(const model::Vector3& v) { return {v.x, v.y, v.z}; }

// How far (rad, or m for the track) a dispatched trajectory may start from where the robot stands.
constexpr double kStartTolerance = 1e-3;

v1::ConnectWorkerRequest Report(v1::TaskEventKind kind, const std::string& task_id, const std::string& message = {}) {
  v1::ConnectWorkerRequest request;
  request.set_event(kind);
  request.set_task_id(task_id);
  request.set_message(message);
  return request;
}

class Cell {
 public:
  Cell(const std::shared_ptr<grpc::Channel>& channel, const robot::RobotModel& robot, const CellOptions& options)
      : robot_(robot),
        options_(options),
        executions_(v1::ExecutionService::NewStub(channel)),
        scene_(v1::SceneService::NewStub(channel)) {}

  absl::StatusOr<CellReport> Run();

 private:
  struct RobotTask {
    std::string task_id;
    std::string object_id;
    TrajectoryPlayback playback;
    double progress_s = 0.0;  // into the trajectory
    double held_s = 0.0;
    std::optional<model::Vector3> object_position;  // where the cube was when the action was dispatched
    bool grasp_checked = false;
    double start_at_s = 0.0;  // not before its start window opens (its action planned)
    bool started = false;
  };
  struct HumanTask {
    std::string task_id;
    std::string object_id;
    double start_at_s = 0.0;  // not before its start window opens
    bool started = false;
    HumanTaskMotion motion;
    double elapsed_s = 0.0;
  };

  absl::Status Load();
  absl::StatusOr<model::Scene> ReadScene();
  absl::StatusOr<v1::Execution> ReadExecution();
  // Sends every queued report (a heartbeat when `heartbeat` and none is queued) and handles what comes back.
  absl::Status Flush(bool heartbeat);
  absl::Status Handle(const std::string& worker, const v1::ConnectWorkerResponse& message);
  absl::Status TakeRobotTask(const v1::ConnectWorkerResponse& dispatch);
  absl::Status TakeHumanTask(const v1::ConnectWorkerResponse& dispatch);
  absl::Status ApplyPerturbations();
  absl::Status StepRobot();
  // The robot begins its dispatched task once its start window opens: reports it STARTED.
  void StartRobotTaskWhenDue();
  // The robot's configuration as the API gives one: where it stands.
  v1::RobotConfiguration Stands() const;
  absl::Status StepHuman();
  // The human begins its task: reports it and takes its cube (GRASPED in the scene), so that no robot
  // action is planned for the cube in its hand.
  absl::Status StartHumanTask();
  absl::Status PublishHuman();
  // On the real clock, where the robot stands while it moves (SetRobotConfiguration, every publish period),
  // as a real driver publishes its joint states: a console shows the robot where it is. The virtual clock
  // keeps its runs to the reports alone.
  absl::Status PublishRobot();
  // The time a report carries: the step's on the virtual clock, the clock's own on the real one.
  double ReportTime() const {
    if (!options_.real_time) return now_s_;
    return origin_s_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_origin_).count();
  }
  bool Stopped() const { return robot_link_->stopped() && (!human_link_ || human_link_->stopped()); }
  // The links of the workers this cell plays, robot first.
  // `link`, or the stream that replaces it when CellOptions::reconnect_every says so.
  WorkerStream* MaybeReconnect(WorkerStream& link);
  std::vector<WorkerStream*> Links() const {
    if (!human_link_) return {robot_link_.get()};
    return {robot_link_.get(), human_link_.get()};
  }

  const robot::RobotModel& robot_;
  CellOptions options_;
  std::unique_ptr<v1::ExecutionService::Stub> executions_;
  std::unique_ptr<v1::SceneService::Stub> scene_;
  // One uniform draw in [0, 1) for `what` ("duration", "refusal") of the `attempt`-th dispatch of `task` to
  // the human: keyed by the seed, the task, the worker and the attempt rather than taken from one stream,
  // so that two runs of one seed (two strategies of an experiment) give a task the same noise whatever
  // order they dispatch it in.
  double Draw(std::string_view what, const std::string& task, int attempt) const;
  std::map<std::string, int> refusals_of_task_;
  std::map<std::string, int> dispatches_of_task_;  // to the human, counted from 1
  std::unique_ptr<WorkerStream> robot_link_;
  std::unique_ptr<WorkerStream> human_link_;
  std::map<std::string, std::deque<v1::ConnectWorkerRequest>> reports_;  // per worker, to send
  std::map<std::string, int> exchanges_;                                   // per worker, for reconnect_every
  std::vector<std::unique_ptr<WorkerStream>> abandoned_links_;             // replaced, left open
  std::optional<SeparationMonitor> monitor_;
  model::HumanState home_;
  std::vector<double> q_;
  std::optional<RobotTask> robot_task_;
  std::optional<HumanTask> human_task_;
  HumanSnapshot human_;
  std::optional<model::HumanState> published_;
  double published_at_s_ = -std::numeric_limits<double>::infinity();
  std::vector<double> robot_published_;
  double robot_published_at_s_ = -std::numeric_limits<double>::infinity();
  std::set<size_t> applied_;
  std::set<std::string> delayed_;  // late starts already taken
  double now_s_ = 0.0;     // simulated time, on the step grid
  double origin_s_ = 0.0;  // the execution's time when this cell joined
  std::chrono::steady_clock::time_point clock_origin_;
  CellReport report_;
};

absl::StatusOr<model::Scene> Cell::ReadScene() {
  grpc::ClientContext context;
  SetCallDeadline(context);
  v1::GetSceneRequest request;
  v1::GetSceneResponse response;
  if (auto s = scene_->GetScene(&context, request, &response); !s.ok()) return FromGrpc(s, "GetScene");
  return convert::FromProto(response.scene());
}

absl::StatusOr<v1::Execution> Cell::ReadExecution() {
  grpc::ClientContext context;
  SetCallDeadline(context);
  v1::GetExecutionRequest request;
  request.set_execution_id(options_.execution_id);
  v1::GetExecutionResponse response;
  if (auto s = executions_->GetExecution(&context, request, &response); !s.ok()) return FromGrpc(s, "GetExecution");
  return response.execution();
}

absl::Status Cell::Load() {
  // Taken before the execution's time is read: on the real clock this cell's clock then runs a call's
  // latency ahead of the server's, never behind, so no report precedes what the server saw first.
  clock_origin_ = std::chrono::steady_clock::now();
  auto execution = ReadExecution();
  if (!execution.ok()) return execution.status();
  if (execution->state() != v1::EXECUTION_STATE_RUNNING) {
    return absl::FailedPreconditionError(StrCat("execution ", options_.execution_id, " has ended (",
                                                v1::ExecutionState_Name(execution->state()), ")"));
  }
  const v1::ClockMode wanted = options_.real_time ? v1::CLOCK_MODE_REAL : v1::CLOCK_MODE_VIRTUAL;
  if (execution->clock() != wanted) {
    return absl::FailedPreconditionError(StrCat("execution ", options_.execution_id, " runs on ",
                                                v1::ClockMode_Name(execution->clock()), "; the cell was asked for ",
                                                v1::ClockMode_Name(wanted), options_.real_time ? "" : " (--real-time)"));
  }
  now_s_ = origin_s_ = execution->now_s();
  auto scene = ReadScene();
  if (!scene.ok()) return scene.status();
  for (const ScenePerturbation& perturbation : options_.perturbations) {
    const bool known = std::any_of(scene->objects.begin(), scene->objects.end(),
                                   [&](const model::Object& o) { return o.id == perturbation.object_id; });
    if (!known) return absl::InvalidArgumentError(StrCat("perturbation: no object \"", perturbation.object_id, "\" in the scene"));
  }
  home_ = scene->human;
  human_ = IdleHuman(home_, options_.human);
  auto start = robot::JointVector(robot_, scene->robot, "stored robot configuration");
  if (!start.ok()) return start.status();
  q_ = *std::move(start);
  auto monitor = SeparationMonitor::Create(robot_, *scene, scene->separation_monitoring);
  if (!monitor.ok()) return monitor.status();
  monitor_.emplace(*std::move(monitor));
  robot_link_ = std::make_unique<WorkerStream>(*executions_, options_.execution_id, options_.robot_worker);
  if (!options_.robot_only) {
    human_link_ = std::make_unique<WorkerStream>(*executions_, options_.execution_id, options_.human_worker);
  }
  return absl::OkStatus();
}

absl::Status Cell::Flush(bool heartbeat) {
  // A fixed order (robot, then human) keeps a virtual-clock run the same for the same seed.
  for (int round = 0; round < 16; ++round) {
    bool sent = false;
    for (WorkerStream* link : Links()) {
      std::deque<v1::ConnectWorkerRequest>& queue = reports_[link->worker_id()];
      if (queue.empty() && heartbeat && round == 0) queue.push_back(v1::ConnectWorkerRequest{});
      while (!queue.empty() && !link->stopped()) {
        link = MaybeReconnect(*link);
        v1::ConnectWorkerRequest request = std::move(queue.front());
        queue.pop_front();
        // A report may carry the earliest time it can have (a start not before its dispatch, which on the
        // real clock the server may have stamped a little ahead of this cell's clock).
        request.set_time_s(std::max(ReportTime(), request.time_s()));
        auto received = link->Exchange(std::move(request));
        if (!received.ok()) return received.status();
        sent = true;
        for (const v1::ConnectWorkerResponse& message : *received) {
          if (auto s = Handle(link->worker_id(), message); !s.ok()) return s;
        }
      }
      queue.clear();
    }
    if (!sent) return absl::OkStatus();
  }
  return absl::OkStatus();
}

WorkerStream* Cell::MaybeReconnect(WorkerStream& link) {
  if (options_.reconnect_every <= 0 || ++exchanges_[link.worker_id()] % options_.reconnect_every != 0) return &link;
  std::unique_ptr<WorkerStream>& held = link.worker_id() == options_.robot_worker ? robot_link_ : human_link_;
  auto replacement = std::make_unique<WorkerStream>(*executions_, options_.execution_id, link.worker_id());
  // Every other one is left open and silent until the run ends: the server must not wait for it.
  if (report_.reconnects % 2 == 1) abandoned_links_.push_back(std::move(held));
  held = std::move(replacement);
  ++report_.reconnects;
  return held.get();
}

absl::Status Cell::Handle(const std::string& worker, const v1::ConnectWorkerResponse& message) {
  if (message.stop()) {
    report_.stop_reason = message.stop_reason();
    return absl::OkStatus();
  }
  if (!message.withdrawn_task_id().empty()) {
    // Stopped, unreported: the robot retraces its path to where the task began, where its new dispatch
    // starts; the human puts down what they held.
    const std::string& task = message.withdrawn_task_id();
    auto& queue = reports_[worker];
    std::erase_if(queue, [&](const v1::ConnectWorkerRequest& r) { return r.task_id() == task; });
    if (worker == options_.robot_worker && robot_task_ && robot_task_->task_id == task) {
      q_ = robot_task_->playback.PositionAt(0.0);
      robot_task_.reset();
      ++report_.withdrawn_tasks;
    }
    if (worker == options_.human_worker && human_task_ && human_task_->task_id == task) human_task_.reset();
    return absl::OkStatus();
  }
  if (message.task_id().empty()) return absl::OkStatus();
  return worker == options_.robot_worker ? TakeRobotTask(message) : TakeHumanTask(message);
}

absl::Status Cell::TakeRobotTask(const v1::ConnectWorkerResponse& dispatch) {
  auto& queue = reports_[options_.robot_worker];
  // Sent again after a reconnect: the task is already the robot's.
  if (robot_task_ && robot_task_->task_id == dispatch.task_id()) return absl::OkStatus();
  if (robot_task_) {
    queue.push_back(Report(v1::TASK_EVENT_KIND_REFUSED, dispatch.task_id(), StrCat("busy with ", robot_task_->task_id)));
    return absl::OkStatus();
  }
  auto playback = PlaybackOf(dispatch.movements(), robot_, q_);
  if (!playback.ok()) {
    queue.push_back(Report(v1::TASK_EVENT_KIND_REFUSED, dispatch.task_id(), StrCat("unplayable action: ", playback.status().message())));
    return absl::OkStatus();
  }
  // A trajectory that starts elsewhere would jump the robot there: refused, with where it stands.
  const std::vector<double> begins = playback->PositionAt(0.0);
  double off = 0.0;
  for (size_t j = 0; j < begins.size() && j < q_.size(); ++j) off = std::max(off, std::abs(begins[j] - q_[j]));
  if (off > kStartTolerance) {
    v1::ConnectWorkerRequest refused = Report(v1::TASK_EVENT_KIND_REFUSED, dispatch.task_id(),
                                              StrCat("its trajectory starts ", off, " from where the robot stands"));
    *refused.mutable_robot_configuration() = Stands();
    queue.push_back(std::move(refused));
    ++report_.misplaced_trajectories;
    return absl::OkStatus();
  }
  RobotTask task{dispatch.task_id(), dispatch.object_id(), std::move(*playback), 0.0, 0.0, std::nullopt, false,
                 std::max(now_s_, dispatch.start_window().lower_s()), false};
  if (!dispatch.object_id().empty()) {
    grpc::ClientContext context;
    SetCallDeadline(context);
    v1::GetObjectRequest request;
    request.set_id(dispatch.object_id());
    v1::GetObjectResponse response;
    if (scene_->GetObject(&context, request, &response).ok()) {
      task.object_position = convert::FromProto(response.object().pose()).position;
    }
  }
  robot_task_ = std::move(task);
  ++report_.robot_tasks;
  StartRobotTaskWhenDue();
  return absl::OkStatus();
}

void Cell::StartRobotTaskWhenDue() {
  if (robot_task_->started || now_s_ + 1e-9 < robot_task_->start_at_s) return;
  robot_task_->started = true;
  reports_[options_.robot_worker].push_back(Report(v1::TASK_EVENT_KIND_STARTED, robot_task_->task_id));
  reports_[options_.robot_worker].back().set_time_s(robot_task_->start_at_s);
}

double Cell::Draw(std::string_view what, const std::string& task, int attempt) const {
  // The key's text: the same numbers on every platform.
  Fnv1a key;
  for (const std::string_view part : {what, std::string_view(task), std::string_view(options_.human_worker)}) {
    key.Add(part).AddByte(0xff);  // a separator: ("ab", "c") is not ("a", "bc")
  }
  const std::uint64_t hash = key.value();
  std::seed_seq sequence{static_cast<std::uint32_t>(options_.seed), static_cast<std::uint32_t>(options_.seed >> 32),
                         static_cast<std::uint32_t>(hash), static_cast<std::uint32_t>(hash >> 32),
                         static_cast<std::uint32_t>(attempt)};
  std::mt19937_64 random(sequence);
  return std::uniform_real_distribution<double>(0.0, 1.0)(random);
}

absl::Status Cell::TakeHumanTask(const v1::ConnectWorkerResponse& dispatch) {
  auto& queue = reports_[options_.human_worker];
  if (human_task_ && human_task_->task_id == dispatch.task_id()) return absl::OkStatus();  // sent again
  if (human_task_) {
    queue.push_back(Report(v1::TASK_EVENT_KIND_REFUSED, dispatch.task_id(), StrCat("busy with ", human_task_->task_id)));
    return absl::OkStatus();
  }
  int& refused_before = refusals_of_task_[dispatch.task_id()];
  const int attempt = ++dispatches_of_task_[dispatch.task_id()];
  const bool may_refuse = options_.max_refusals_per_task < 0 || refused_before < options_.max_refusals_per_task;
  if (Draw("refusal", dispatch.task_id(), attempt) < options_.refusal_probability && may_refuse) {
    ++refused_before;
    ++report_.refusals;
    queue.push_back(Report(v1::TASK_EVENT_KIND_REFUSED, dispatch.task_id(), "the simulated human refused the task"));
    return absl::OkStatus();
  }
  auto scene = ReadScene();
  if (!scene.ok()) return scene.status();
  const std::optional<std::string> label = process::SlotOfMosaicTask(dispatch.task_id());
  const auto slot = label ? std::find_if(scene->slots.begin(), scene->slots.end(),
                                         [&](const model::Slot& s) { return s.label == *label; })
                          : scene->slots.end();
  // Of the cubes offered, in the order offered, those still free.
  std::vector<const model::Object*> offered;
  for (const std::string& choice : dispatch.object_choices()) {
    for (const model::Object& object : scene->objects) {
      if (object.id == choice && object.state == model::ObjectState::kFree) offered.push_back(&object);
    }
  }
  const model::Object* cube = CubeTheHumanTakes(offered, home_);
  if (slot == scene->slots.end() || !cube) {
    queue.push_back(Report(v1::TASK_EVENT_KIND_REFUSED, dispatch.task_id(),
                           slot == scene->slots.end() ? "no slot to place into" : "no free cube offered"));
    return absl::OkStatus();
  }
  // Nominal duration and bound from the plan being executed.
  auto execution = ReadExecution();
  if (!execution.ok()) return execution.status();
  double nominal = 0.0, delta = 0.0;
  for (const v1::Timeline& timeline : execution->plan().timelines()) {
    if (timeline.worker_id() != options_.human_worker) continue;
    for (const v1::Token& token : timeline.tokens()) {
      if (token.value() != dispatch.task_id()) continue;
      nominal = 0.5 * (token.duration().lower_s() + token.duration().upper_s());
      delta = 0.5 * (token.duration().upper_s() - token.duration().lower_s());
    }
  }
  delta = options_.human_delta_s.value_or(delta);
  const double lowest = std::max(kShortestHumanTask_s, nominal - delta), longest = std::max(lowest, nominal + delta);
  // On whole steps, so the task ends when drawn (a step later would be past a bound drawn at its edge).
  const double step = options_.step_s;
  double duration = std::round((lowest + Draw("duration", dispatch.task_id(), attempt) * (longest - lowest)) / step) * step;
  if (duration > longest) duration -= step;
  if (duration < lowest) duration += step;
  double delay = 0.0;
  for (const LateStart& late : options_.late_starts) {
    if (late.task_id == dispatch.task_id() && delayed_.insert(late.task_id).second) delay = late.delay_s;
  }
  human_task_ = HumanTask{dispatch.task_id(), cube->id, std::max(now_s_, dispatch.start_window().lower_s()) + delay, false,
                          HumanTaskMotion(home_, ToEigen(cube->pose.position), ToEigen(slot->pose.position), duration,
                                          options_.human),
                          0.0};
  ++report_.human_tasks;
  return delay <= 0.0 ? StartHumanTask() : absl::OkStatus();
}

absl::Status Cell::StartHumanTask() {
  human_task_->started = true;
  reports_[options_.human_worker].push_back(Report(v1::TASK_EVENT_KIND_STARTED, human_task_->task_id));
  reports_[options_.human_worker].back().set_time_s(human_task_->start_at_s);
  grpc::ClientContext context;
  SetCallDeadline(context);
  v1::UpdateObjectRequest request;
  request.mutable_object()->set_id(human_task_->object_id);
  request.mutable_object()->set_state(v1::OBJECT_STATE_GRASPED);
  request.mutable_update_mask()->add_paths("state");
  v1::UpdateObjectResponse response;
  if (auto s = scene_->UpdateObject(&context, request, &response); !s.ok()) return FromGrpc(s, "UpdateObject");
  return absl::OkStatus();
}

absl::Status Cell::ApplyPerturbations() {
  for (size_t i = 0; i < options_.perturbations.size(); ++i) {
    const ScenePerturbation& perturbation = options_.perturbations[i];
    if (perturbation.at_s > now_s_ + 1e-9 || applied_.count(i)) continue;
    applied_.insert(i);
    grpc::ClientContext context;
    SetCallDeadline(context);
    if (perturbation.kind == ScenePerturbation::Kind::kRemoveCube) {
      v1::DeleteObjectRequest request;
      request.set_id(perturbation.object_id);
      v1::DeleteObjectResponse response;
      if (auto s = scene_->DeleteObject(&context, request, &response); !s.ok()) return FromGrpc(s, "DeleteObject");
      continue;
    }
    v1::UpdateObjectRequest request;
    request.mutable_object()->set_id(perturbation.object_id);
    request.mutable_object()->set_state(v1::OBJECT_STATE_FREE);
    v1::Pose* pose = request.mutable_object()->mutable_pose();
    pose->mutable_position()->set_x(perturbation.position.x);
    pose->mutable_position()->set_y(perturbation.position.y);
    pose->mutable_position()->set_z(perturbation.position.z);
    pose->mutable_orientation()->set_w(1.0);
    for (const char* path : {"pose", "state", "slot_label"}) request.mutable_update_mask()->add_paths(path);
    v1::UpdateObjectResponse response;
    if (auto s = scene_->UpdateObject(&context, request, &response); !s.ok()) return FromGrpc(s, "UpdateObject");
  }
  return absl::OkStatus();
}

absl::Status Cell::StepHuman() {
  if (human_task_ && !human_task_->started && now_s_ + 1e-9 >= human_task_->start_at_s) {
    if (auto s = StartHumanTask(); !s.ok()) return s;
  }
  if (!human_task_ || !human_task_->started) {
    human_ = IdleHuman(home_, options_.human);
    return absl::OkStatus();
  }
  human_task_->elapsed_s += options_.step_s;
  // A person's arm stops short of the robot where it stands (as the planners' mannequin does).
  human_ = human_task_->motion.AtClearOf(human_task_->elapsed_s, monitor_->checker(), q_);
  if (human_task_->elapsed_s + 1e-9 >= human_task_->motion.duration_s()) {
    v1::ConnectWorkerRequest finished = Report(v1::TASK_EVENT_KIND_FINISHED, human_task_->task_id);
    finished.set_object_id(human_task_->object_id);
    reports_[options_.human_worker].push_back(std::move(finished));
    human_task_.reset();
  }
  return absl::OkStatus();
}

v1::RobotConfiguration Cell::Stands() const {
  v1::RobotConfiguration stands;
  for (size_t j = 0; j < robot_.joints().size() && j < q_.size(); ++j) {
    stands.add_joint_names(robot_.joints()[j].name);
    stands.add_positions(q_[j]);
  }
  return stands;
}

absl::Status Cell::StepRobot() {
  if (robot_task_) StartRobotTaskWhenDue();
  if (!robot_task_ || !robot_task_->started) {  // standing still
    report_.min_distance_m = std::min(report_.min_distance_m, monitor_->Distance(q_, human_.capsules));
    return absl::OkStatus();
  }
  RobotTask& task = *robot_task_;
  const double dt = options_.step_s;
  MonitoredStep step = monitor_->Step(task.playback, task.progress_s, q_, human_.capsules, dt);
  report_.min_distance_m = std::min(report_.min_distance_m, step.distance_m);
  if (step.scale == 0.0) {
    task.held_s += dt;
    report_.robot_held_s += dt;
  } else {
    if (step.scale < 1.0) report_.robot_slowed_s += dt;
    task.progress_s = step.progress_s;
    q_ = std::move(step.q);
    report_.min_distance_moving_m = std::min(report_.min_distance_moving_m, step.distance_m);
  }
  if (!task.grasp_checked && task.object_position && task.playback.MovementAt(task.progress_s) == "close_gripper") {
    task.grasp_checked = true;
    grpc::ClientContext context;
    SetCallDeadline(context);
    v1::GetObjectRequest request;
    request.set_id(task.object_id);
    v1::GetObjectResponse response;
    const grpc::Status found = scene_->GetObject(&context, request, &response);
    if (found.error_code() != grpc::StatusCode::OK && found.error_code() != grpc::StatusCode::NOT_FOUND) {
      return FromGrpc(found, "GetObject");
    }
    if (!found.ok() || model::Distance(convert::FromProto(response.object().pose()).position, *task.object_position) > execution::kGraspTolerance_m) {
      ++report_.grasp_failures;
      v1::ConnectWorkerRequest failed =
          Report(v1::TASK_EVENT_KIND_FAILED, task.task_id,
                 StrCat("cube ", task.object_id, found.ok() ? " is not where the action was planned to grasp it" : " is gone"));
      *failed.mutable_robot_configuration() = Stands();
      reports_[options_.robot_worker].push_back(std::move(failed));
      robot_task_.reset();
      return absl::OkStatus();
    }
  }
  if (task.progress_s + 1e-9 >= task.playback.duration_s()) {
    v1::ConnectWorkerRequest finished = Report(v1::TASK_EVENT_KIND_FINISHED, task.task_id);
    finished.set_object_id(task.object_id);
    finished.set_safety_hold_s(task.held_s);
    reports_[options_.robot_worker].push_back(std::move(finished));
    robot_task_.reset();
  }
  return absl::OkStatus();
}

absl::Status Cell::PublishHuman() {
  if (published_ && *published_ == human_.base) return absl::OkStatus();
  if (published_ && now_s_ - published_at_s_ + 1e-9 < options_.publish_period_s) return absl::OkStatus();
  grpc::ClientContext context;
  SetCallDeadline(context);
  v1::SetHumanStateRequest request;
  *request.mutable_human() = convert::ToProto(human_.base);
  v1::SetHumanStateResponse response;
  if (auto s = scene_->SetHumanState(&context, request, &response); !s.ok()) return FromGrpc(s, "SetHumanState");
  published_ = human_.base;
  published_at_s_ = now_s_;
  return absl::OkStatus();
}

absl::Status Cell::PublishRobot() {
  if (!options_.real_time || q_ == robot_published_) return absl::OkStatus();
  if (now_s_ - robot_published_at_s_ + 1e-9 < options_.publish_period_s) return absl::OkStatus();
  grpc::ClientContext context;
  SetCallDeadline(context);
  v1::SetRobotConfigurationRequest request;
  *request.mutable_configuration() = Stands();
  v1::SetRobotConfigurationResponse response;
  if (auto s = scene_->SetRobotConfiguration(&context, request, &response); !s.ok()) {
    return FromGrpc(s, "SetRobotConfiguration");
  }
  robot_published_ = q_;
  robot_published_at_s_ = now_s_;
  return absl::OkStatus();
}

absl::StatusOr<CellReport> Cell::Run() {
  const auto wall_start = std::chrono::steady_clock::now();
  report_.min_distance_m = report_.min_distance_moving_m = std::numeric_limits<double>::infinity();
  if (auto s = Load(); !s.ok()) return s;
  const double start_s = origin_s_;
  if (auto s = Flush(/*heartbeat=*/true); !s.ok()) return s;
  while (!Stopped()) {
    if (now_s_ - start_s > options_.max_time_s) {
      return absl::DeadlineExceededError(StrCat("execution ", options_.execution_id, " did not end within ",
                                                options_.max_time_s, " s of execution time"));
    }
    if (auto s = ApplyPerturbations(); !s.ok()) return s;
    now_s_ += options_.step_s;
    if (!options_.robot_only) {
      if (auto s = StepHuman(); !s.ok()) return s;
    }
    if (auto s = StepRobot(); !s.ok()) return s;
    if (auto s = PublishRobot(); !s.ok()) return s;
    if (!options_.robot_only) {
      if (auto s = PublishHuman(); !s.ok()) return s;
    }
    if (options_.real_time) {
      std::this_thread::sleep_until(clock_origin_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                       std::chrono::duration<double>(now_s_ - start_s)));
    }
    if (auto s = Flush(/*heartbeat=*/true); !s.ok()) return s;
  }
  if (!options_.robot_only) {
    // Back home when it is over, so the stored scene does not keep a human mid-step.
    human_ = IdleHuman(home_, options_.human);
    published_at_s_ = -std::numeric_limits<double>::infinity();
    if (auto s = PublishHuman(); !s.ok()) return s;
  }
  auto execution = ReadExecution();
  if (!execution.ok()) return execution.status();
  report_.execution = *execution;
  report_.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return report_;
}

}  // namespace

absl::Status ValidateCellOptions(const CellOptions& options) {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (options.execution_id.empty()) return absl::InvalidArgumentError("execution: an execution id is needed");
  if (options.robot_worker.empty() || options.human_worker.empty() || options.robot_worker == options.human_worker) {
    return absl::InvalidArgumentError(StrCat("workers: \"", options.robot_worker, "\" and \"", options.human_worker,
                                             "\" must be two different ids"));
  }
  if (!positive(options.step_s) || options.step_s > 1.0) {
    return absl::InvalidArgumentError(StrCat("step_s: ", options.step_s, " is not in (0, 1] s"));
  }
  if (options.human_delta_s && !(std::isfinite(*options.human_delta_s) && *options.human_delta_s >= 0.0)) {
    return absl::InvalidArgumentError(StrCat("human_delta_s: ", *options.human_delta_s, " is not a duration >= 0"));
  }
  if (!(options.refusal_probability >= 0.0 && options.refusal_probability <= 1.0)) {
    return absl::InvalidArgumentError(StrCat("refusal_probability: ", options.refusal_probability, " is not in [0, 1]"));
  }
  if (!positive(options.publish_period_s) || options.publish_period_s > 0.1 + 1e-12) {
    return absl::InvalidArgumentError(
        StrCat("publish_period_s: ", options.publish_period_s, " is not in (0, 0.1] s (10 Hz at least)"));
  }
  if (!positive(options.max_time_s)) return absl::InvalidArgumentError(StrCat("max_time_s: ", options.max_time_s, " is not > 0"));
  if (options.reconnect_every < 0) {
    return absl::InvalidArgumentError(StrCat("reconnect_every: ", options.reconnect_every, " is not >= 0"));
  }
  if (options.robot_only && !options.real_time) {
    return absl::InvalidArgumentError("robot_only: a person does the human's tasks, so the cell runs on the real clock");
  }
  if (options.robot_only && (options.refusal_probability > 0.0 || !options.late_starts.empty() || options.human_delta_s)) {
    return absl::InvalidArgumentError(
        "robot_only: the simulated human's refusals, late starts and durations do not apply; a person is the human");
  }
  for (const ScenePerturbation& p : options.perturbations) {
    if (!std::isfinite(p.at_s) || p.at_s < 0.0) {
      return absl::InvalidArgumentError(StrCat("perturbation of ", p.object_id, ": time ", p.at_s, " is not >= 0"));
    }
    const model::Vector3& v = p.position;
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z) || std::abs(v.x) > 10 || std::abs(v.y) > 10 ||
        std::abs(v.z) > 10) {
      return absl::InvalidArgumentError(StrCat("perturbation of ", p.object_id, ": position is not within 10 m of the cell origin"));
    }
  }
  for (const LateStart& late : options.late_starts) {
    if (!std::isfinite(late.delay_s) || late.delay_s < 0.0 || late.delay_s > 3600.0) {
      return absl::InvalidArgumentError(StrCat("late start of ", late.task_id, ": ", late.delay_s, " s is not in [0, 3600]"));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<CellReport> RunSimulatedCell(const std::shared_ptr<grpc::Channel>& channel,
                                            const robot::RobotModel& robot, const CellOptions& options) {
  if (auto s = ValidateCellOptions(options); !s.ok()) return s;
  Cell cell(channel, robot, options);
  return cell.Run();
}

}  // namespace tandem::cell
