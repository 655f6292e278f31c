#pragma once
// ExecutionService: runs the executive (core/execution) for the cell, one execution at a time. Workers
// connect on one bidirectional stream each: dispatches go down (a robot task with its planned movements, a
// human task with its windows), reports come up. Robot actions are planned online on the stored scene,
// and the scene follows the work: a finished pick-and-place records its cube in its slot (and the robot's
// final configuration), published to WatchScene; a cube taken out of a filled slot reopens its task.
//
// Clocks: REAL runs on wall time, a ticker steps the executive; VIRTUAL moves only with the workers' reports
// (events and heartbeats, a report with no event), so a simulated cell runs a mosaic in seconds.
//
// Executions and their histories are stored (db::ExecutionStore) at every change, before a worker's report
// is answered: a server that stops while one runs reports it INTERRUPTED after its restart, with its
// history up to the last report it took.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/execution/executive.h"
#include "core/execution/scene_action_planner.h"
#include "core/robot/inverse_kinematics.h"
#include "db/execution_store.h"
#include "db/scene_store.h"
#include "server/access_control.h"
#include "server/planner_service.h"
#include "server/planning_limits.h"
#include "server/scene_change_hub.h"
#include "server/scene_service.h"
#include "server/world_cache.h"
#include "tandem/v1/execution.grpc.pb.h"

namespace tandem::server {

struct ExecutionServiceOptions {
  // A worker whose stream dropped mid-task has this long (wall time) to reconnect before its task fails.
  double worker_timeout_s = 10.0;
  // A dispatched task not started this long after its dispatch (execution time) is taken back and
  // re-allocated (--dispatch-timeout); 0: never.
  double dispatch_timeout_s = 60.0;
  // How often a real-time execution is stepped and worker timeouts are checked, seconds.
  double tick_s = 0.05;
  // Per movement of a robot action planned at dispatch.
  double action_budget_s = 1.0;
  // The mosaic's plan at the start of an execution.
  double planning_budget_s = 1.0;
  // The clearance every robot action keeps (--safety-margin).
  collision::SafetyMargin safety = action::ActionPlanningOptions{}.safety;
  // Streams open at once: WatchExecution (--max-execution-watchers), and
  // ConnectWorker (a worker id has one stream; these are streams not yet or no longer a worker's, too).
  int max_execution_watchers = 256;
  int max_worker_streams = 64;
  // Ended executions kept in memory (for their watchers and fast reads): at most this many, none older
  // than this (wall time since it ended); past either they are read from the store.
  int kept_ended_executions = 4;
  double kept_ended_s = 600.0;
};

// Runs tasks one after another on a thread of its own: the workers' reports, whose handling may plan a
// robot action (up to the action budget), off gRPC's callback threads.
class SerialExecutor {
 public:
  SerialExecutor();
  // Runs what is queued, then ends its thread.
  ~SerialExecutor();
  SerialExecutor(const SerialExecutor&) = delete;
  SerialExecutor& operator=(const SerialExecutor&) = delete;
  void Post(std::function<void()> task);

 private:
  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<std::function<void()>> tasks_;
  bool stopping_ = false;
  std::thread thread_;
};

// ConnectWorker and WatchExecution on gRPC's callback API: a stream is a reactor that the session wakes
// when it has something to write (Session::Changed), not a thread.
class ExecutionService final
    : public v1::ExecutionService::WithCallbackMethod_ConnectWorker<
          v1::ExecutionService::WithCallbackMethod_WatchExecution<v1::ExecutionService::Service>> {
 public:
  // Marks the executions stored as running interrupted (this server did not run them).
  ExecutionService(db::SceneStore& store, db::ExecutionStore& executions, SceneService& scene,
                   SceneChangeHub& changes, MosaicDurations durations,
                   const robot::RobotModel& robot, std::shared_ptr<const robot::InverseKinematics> ik,
                   WorldCache& worlds, PlanningLimits& limits, const AccessControl& access,
                   ExecutionServiceOptions options = {});
  ~ExecutionService() override;

  grpc::Status StartExecution(grpc::ServerContext* context, const v1::StartExecutionRequest* request,
                              v1::StartExecutionResponse* response) override;
  grpc::ServerBidiReactor<v1::ConnectWorkerRequest, v1::ConnectWorkerResponse>* ConnectWorker(
      grpc::CallbackServerContext* context) override;
  grpc::ServerWriteReactor<v1::WatchExecutionResponse>* WatchExecution(grpc::CallbackServerContext* context,
                                                                       const v1::WatchExecutionRequest* request) override;
  grpc::Status GetExecution(grpc::ServerContext* context, const v1::GetExecutionRequest* request,
                            v1::GetExecutionResponse* response) override;
  grpc::Status ListExecutions(grpc::ServerContext* context, const v1::ListExecutionsRequest* request,
                              v1::ListExecutionsResponse* response) override;
  grpc::Status CancelExecution(grpc::ServerContext* context, const v1::CancelExecutionRequest* request,
                               v1::CancelExecutionResponse* response) override;
  grpc::Status ResumeExecution(grpc::ServerContext* context, const v1::ResumeExecutionRequest* request,
                               v1::ResumeExecutionResponse* response) override;

  // Ends every stream (server shutdown): workers and watchers are told to stop.
  void Close();

  // Executions running now (for the metrics).
  int running_executions();
  // Executions held in memory, running or ended (for the metrics and tests of eviction).
  int sessions_in_memory();

 private:
  struct Session;
  class WorkerReactor;
  class WatchReactor;
  // What an interrupted execution resumes from (ResumeExecution): its id, its stored history, its done tasks
  // (id -> when each ended) and the execution time it had reached.
  struct Resumption {
    std::string id;
    std::vector<v1::ExecutionEvent> history;
    std::map<std::string, double> done;
    double now_s = 0.0;
  };

  // What a start request asks for, once validated.
  struct StartSettings {
    process::ProcessPlanningOptions process;
    action::ActionStrategy action = action::ActionStrategy::kMultiGoal;
    v1::ClockMode clock_mode = v1::CLOCK_MODE_REAL;
    std::uint64_t seed = 1;
    execution::PlanningLatency latency;
    bool movement_level = false;  // the movement-level baseline (a mosaic at MOSAIC_LEVEL_MOVEMENT)
  };
  // The plan an execution starts with, and the scene a movement-level plan's offline actions are planned in.
  struct StartPlan {
    model::ProcessPlan plan;
    std::optional<model::Scene> offline_scene;
  };

  // StartExecution's work after its access check, and ResumeExecution's with `resumed`: validates the
  // request, claims the cell, plans, starts the executive and stores the execution; `started` is its first
  // snapshot.
  grpc::Status Begin(grpc::ServerContext* context, const v1::StartExecutionRequest& request,
                     const Resumption* resumed, v1::Execution* started);
  // Begin's steps, in order.
  static absl::StatusOr<StartSettings> ValidateStart(const v1::StartExecutionRequest& request);
  // FAILED_PRECONDITION while another execution runs or starts; UnclaimCell gives the claim back.
  absl::Status ClaimCell();
  void UnclaimCell();
  // Sets the session's model and the plan it starts with: the movement level's from its own planner, a
  // mosaic's (rebuilt from the scene) or a resumed model's rest planned here, a given model's as given.
  grpc::Status PlanStart(const grpc::ServerContext& context, const v1::StartExecutionRequest& request,
                         const StartSettings& settings, const Resumption* resumed, const Termination& termination,
                         Session& session, StartPlan& start);
  static absl::Status StartClock(Session& session, v1::ClockMode clock_mode, double start_s);
  // The session's action planner, with PRECOMPUTED's offline paths or the movement level's offline actions
  // (which re-time its plan) planned first.
  grpc::Status PrepareRobotActions(const grpc::ServerContext& context, const StartSettings& settings,
                                   const Termination& termination, Session& session, StartPlan& start);
  execution::ExecutiveOptions ExecutiveOptionsFor(const StartSettings& settings, const Resumption* resumed,
                                                  Session& session);
  // Gives the started session its id (a resumed one keeps its own), stores it, takes its first step and
  // adds it to the service's sessions.
  grpc::Status Register(const v1::StartExecutionRequest& request, const Resumption* resumed,
                        const std::shared_ptr<Session>& session, v1::Execution* started);

  std::shared_ptr<Session> Find(const std::string& id);
  // Steps the session's executive and hands out what changed: dispatches to the workers' outboxes, a
  // snapshot to the watchers, a stop to everyone once it has ended. Holds session.mutex. UNAVAILABLE when
  // the change could not be stored (Persist).
  absl::Status StepAndPublish(Session& session, const std::string& cause);
  // Whether a finished mosaic task may have used the cube its report names (execution::CheckUsedObject
  // against the stored scene and the cubes the tasks in flight take).
  absl::Status CheckUsedObject(const Session& session, const execution::TaskProgress& done);
  // Takes a finished task's scene effect (its cube in its slot, the robot's configuration), checked
  // against the stored scene, to be stored with its event (Persist); returns the object recorded, empty if
  // none; an error when the cube cannot be recorded in its slot.
  absl::StatusOr<std::string> RecordInScene(Session& session, const execution::TaskProgress& done);
  // Handles one message of a worker's stream (a report or a heartbeat): OK once it is taken and stored.
  // Holds session.mutex.
  grpc::Status HandleReport(Session& session, const std::string& worker_id, const v1::ConnectWorkerRequest& request);
  // A robot's FAILED or REFUSED report says where it stands: recorded as the robot's configuration (its
  // next action starts there) once the report is known to be taken. INVALID_ARGUMENT for another report
  // or a configuration the robot cannot have.
  absl::Status RecordWhereTheRobotStands(Session& session, const std::string& worker_id,
                                         const execution::WorkerEvent& event, const v1::RobotConfiguration& stands);
  // A robot's STARTED report for a dispatched action, about to be taken: its cube is recorded GRASPED (by
  // that task) first, so that a server that stops meanwhile finds it held, not free where it was. Any
  // other report: nothing. Holds session.mutex.
  absl::Status RecordGrasp(Session& session, const execution::WorkerEvent& event);
  // A robot action is its task's while the task is dispatched or running: once it is done, or taken back
  // (refused, failed, withdrawn; it may go to a human next), the action is forgotten, so that nothing
  // (the cubes in flight, a withdrawal, the robot's configuration at the end) reads it for a later dispatch.
  // Holds session.mutex.
  void ForgetEndedActions(Session& session);
  // The cubes of robot actions that stopped short (failed, refused, withdrawn, taken back) are FREE again,
  // where the scene has them; a finished task's is placed by its effect. An ended execution's actions
  // under way keep theirs GRASPED: nobody knows where the robot left them. Holds session.mutex.
  void ReleaseStoppedGrasps(Session& session);
  // Queues the answer to a worker's message, before any stop. Holds session.mutex.
  void Answer(Session& session, const std::string& worker_id, v1::ConnectWorkerResponse answer);
  // A worker (re)connected: its outbox becomes the dispatches it has not started, in dispatch order; or,
  // once the execution has ended, its stop alone. Holds session.mutex.
  void Resend(Session& session, const std::string& worker_id);
  // What tells a worker that `session` has ended, and how.
  static v1::ConnectWorkerResponse StopMessage(const Session& session);
  v1::Execution Snapshot(const Session& session, bool details) const;
  // The cubes the robot actions in flight take: object id -> its task.
  static std::map<std::string, std::string> CubesInFlight(const Session& session);
  // The cubes a human's mosaic task is offered (execution::OfferedObjects): free, accepted by its slot,
  // none that the robot's dispatched or running actions are about to take.
  std::vector<std::string> ObjectChoices(const Session& session, const std::string& task_id);
  // Stores the session's state and the history entries not stored yet, with the finished tasks' scene
  // effects in the same transaction; UNAVAILABLE when the store cannot
  // (what is not stored is tried again at the next change). Holds session.mutex.
  absl::Status Persist(Session& session);
  // An execution of an earlier server run, as stored (with its history); NOT_FOUND if there is none.
  absl::StatusOr<v1::Execution> Stored(const std::string& id, bool details);
  absl::StatusOr<v1::Execution> FromStored(const db::StoredExecution& stored, bool details);
  void Tick();
  // Follows the scene's changes: a done mosaic task whose slot is empty again is reopened.
  void FollowScene();
  void ReopenEmptiedSlots(Session& session);
  // A robot action in flight whose cube moved (was placed, deleted) since it was planned is withdrawn
  // (execution::WhyPickNoLongerHolds): its worker is told to stop it, and it is dispatched again with a
  // new plan. Holds session.mutex; looked at before each report and at each scene change.
  void WithdrawStaleActions(Session& session);
  // Drops ended executions past options_.kept_ended_executions or kept_ended_s from memory (their state
  // is stored). Holds mutex_.
  void EvictEnded();

  const AccessControl& access_;
  db::SceneStore& store_;
  db::ExecutionStore& executions_;
  SceneService& scene_;
  SceneChangeHub& changes_;
  MosaicDurations durations_;
  const robot::RobotModel& robot_;
  std::shared_ptr<const robot::InverseKinematics> ik_;
  WorldCache& worlds_;
  PlanningLimits& limits_;  // a start's planning takes a turn like PlanProcess's
  const ExecutionServiceOptions options_;

  // Guards the list of sessions and the cell's claim; held for moments, never while planning.
  std::mutex mutex_;
  bool starting_ = false;  // a StartExecution has claimed the cell and is planning
  std::atomic<int> open_watchers_{0};
  std::atomic<int> open_worker_streams_{0};
  std::vector<std::shared_ptr<Session>> sessions_;  // in start order
  int next_id_ = 1;
  bool closed_ = false;
  std::condition_variable ticker_wake_;
  std::thread ticker_;
  std::thread scene_follower_;
  // Last member: destroyed first, it runs the reports still queued while everything else is there.
  SerialExecutor reports_;
};

}  // namespace tandem::server
