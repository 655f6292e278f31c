#include "server/execution_service.h"

#include <google/protobuf/util/json_util.h>
#include <spdlog/spdlog.h>

#include "server/execution_session.h"

namespace tandem::server {

ExecutionService::ExecutionService(db::SceneStore& store, db::ExecutionStore& executions, SceneService& scene,
                                   SceneChangeHub& changes, MosaicDurations durations,
                                   const robot::RobotModel& robot,
                                   std::shared_ptr<const robot::InverseKinematics> ik, WorldCache& worlds,
                                   PlanningLimits& limits, const AccessControl& access, ExecutionServiceOptions options)
    : access_(access),
      store_(store),
      executions_(executions),
      scene_(scene),
      changes_(changes),
      durations_(std::move(durations)),
      robot_(robot),
      ik_(std::move(ik)),
      worlds_(worlds),
      limits_(limits),
      options_(options) {
  if (auto interrupted = executions_.MarkRunningInterrupted(); !interrupted.ok()) {
    spdlog::error("{}", interrupted.status().ToString());
  } else {
    for (const std::string& id : *interrupted) spdlog::warn("execution {} was interrupted by a server stop", id);
  }
  // Ids continue after the stored ones.
  if (auto stored = executions_.List(); stored.ok()) {
    for (const db::StoredExecution& execution : *stored) {
      if (execution.id.rfind(kIdPrefix, 0) != 0) continue;
      const std::string number = execution.id.substr(kIdPrefix.size());
      if (!number.empty() && number.size() < 9 && std::all_of(number.begin(), number.end(), ::isdigit)) {
        next_id_ = std::max(next_id_, std::stoi(number) + 1);
      }
    }
  }
  ticker_ = std::thread([this] { Tick(); });
  scene_follower_ = std::thread([this] { FollowScene(); });
}

ExecutionService::~ExecutionService() {
  Close();
  if (ticker_.joinable()) ticker_.join();
  if (scene_follower_.joinable()) scene_follower_.join();
}

void ExecutionService::Close() {
  std::vector<std::shared_ptr<Session>> sessions;
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
    sessions = sessions_;
  }
  ticker_wake_.notify_all();
  for (const auto& session : sessions) {
    std::lock_guard lock(session->mutex);
    session->closed = true;
    session->Changed();
  }
}

std::shared_ptr<ExecutionService::Session> ExecutionService::Find(const std::string& id) {
  std::lock_guard lock(mutex_);
  for (const auto& session : sessions_) {
    if (session->id == id) return session;
  }
  return nullptr;
}

std::map<std::string, std::string> ExecutionService::CubesInFlight(const Session& session) {
  std::map<std::string, std::string> held;
  for (const execution::TaskProgress& task : session.executive->Progress()) {
    if (!InFlight(task)) continue;
    if (auto action = session.actions.find(task.task_id); action != session.actions.end()) {
      held[action->second.object_id] = task.task_id;
    }
  }
  return held;
}

std::vector<std::string> ExecutionService::ObjectChoices(const Session& session, const std::string& task_id) {
  std::set<std::string> taken;
  for (const auto& [object, task] : CubesInFlight(session)) taken.insert(object);
  const std::optional<std::string> slot_label = process::SlotOfMosaicTask(task_id);
  if (!slot_label) return {};
  auto scene = store_.GetScene();
  if (!scene.ok()) return {};
  const model::Slot* slot = model::FindSlot(*scene, *slot_label);
  if (slot == nullptr) return {};
  // The movement level's plan chose the cube: it is offered while it is free.
  if (auto planned = session.planned_cubes.find(task_id); planned != session.planned_cubes.end() && !taken.count(planned->second)) {
    const model::Object* cube = model::FindObject(*scene, planned->second);
    if (cube != nullptr && cube->state == model::ObjectState::kFree) return {planned->second};
  }
  return execution::OfferedObjects(*scene, *slot, taken);
}

absl::Status ExecutionService::StepAndPublish(Session& session, const std::string& cause) {
  // Nothing is dispatched on a scene that lacks a finished task's effect: the next robot action would be
  // planned around a cube already placed. An ended execution still tells its workers to stop.
  if (!session.scene_effects.empty()) {
    if (auto stored = Persist(session); !stored.ok() && session.Running()) return stored;
  }
  ForgetEndedActions(session);
  ReleaseStoppedGrasps(session);  // before the step: a task dispatched again may take its cube again
  const std::vector<execution::Dispatch> dispatches = session.executive->Step();
  // Robot actions first: the cubes they take are no human's choice.
  for (const execution::Dispatch& dispatch : dispatches) {
    if (!dispatch.action) continue;
    session.actions[dispatch.task_id] = *dispatch.action;
    // Drawn by a console only: a scene that cannot be read leaves the path out, not the dispatch.
    const auto scene = store_.GetScene();
    session.tool_paths[dispatch.task_id] =
        scene.ok() ? action::ToolPath(ik_->kinematics(), model::ToIsometry(scene->robot_base), *dispatch.action)
                   : std::vector<Eigen::Vector3d>{};
  }
  for (const execution::Dispatch& dispatch : dispatches) {
    v1::ConnectWorkerResponse message = ToProto(dispatch, robot_.joint_names());
    if (!dispatch.action) {
      std::vector<std::string> offered = ObjectChoices(session, dispatch.task_id);
      for (const std::string& choice : offered) message.add_object_choices(choice);
      session.offers[dispatch.task_id] = std::move(offered);
    }
    session.dispatched[dispatch.task_id] = {++session.dispatch_count, message};
    session.workers[dispatch.worker_id].outbox.push_back(std::move(message));
  }
  const auto& history = session.executive->history();
  if (history.size() > session.published_history || !cause.empty()) {
    std::string description = cause;
    for (size_t i = session.published_history; i < history.size(); ++i) {
      const auto& event = history[i];
      description += StrCat(description.empty() ? "" : "; ", execution::ToString(event.kind),
                            event.task_id.empty() ? "" : StrCat(" ", event.task_id),
                            event.worker_id.empty() ? "" : StrCat(" (", event.worker_id, ")"));
    }
    session.published_history = history.size();
    v1::WatchExecutionResponse update;
    *update.mutable_execution() = Snapshot(session, /*details=*/true);
    update.set_description(description);
    for (const auto& watcher : session.watchers) watcher->updates.Offer(update);
  }
  absl::Status stored = Persist(session);
  if (!session.Running() && !session.stop_sent) {
    session.stop_sent = true;
    session.ended_at_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                              std::chrono::steady_clock::now().time_since_epoch()).count();
    for (const model::Worker& worker : session.model.workers)
      session.workers[worker.id].outbox.push_back(StopMessage(session));
  }
  session.Changed();
  return stored;
}

v1::ConnectWorkerResponse ExecutionService::StopMessage(const Session& session) {
  v1::ConnectWorkerResponse stop;
  stop.set_stop(true);
  stop.set_stop_reason(StrCat("execution ", session.id, " ", execution::ToString(session.executive->state()),
                              session.executive->failure().empty() ? "" : StrCat(": ", session.executive->failure())));
  return stop;
}

absl::StatusOr<std::string> ExecutionService::RecordInScene(Session& session, const execution::TaskProgress& done) {
  // Chosen on the scene as stored (HandleReport stores an earlier task's effect before it takes a report).
  if (!session.scene_effects.empty()) {
    return absl::UnavailableError(StrCat("execution ", session.id, ": an earlier task's effect is not stored yet"));
  }
  if (done.actual_start_s && done.actual_end_s) {
    const double took = *done.actual_end_s - *done.actual_start_s;
    if (auto s = executions_.RecordTaskDuration(done.worker_id, done.task_id, took, session.id); !s.ok()) {
      spdlog::warn("execution {}: cannot record how long {} took: {}", session.id, done.task_id, s.ToString());
    }
  }
  const std::optional<std::string> slot = process::SlotOfMosaicTask(done.task_id);
  if (!slot) return done.object_id;  // not a mosaic task: nothing in the scene to record
  std::string object = done.object_id;
  std::optional<model::RobotConfiguration> at_end;
  if (auto action = session.actions.find(done.task_id); action != session.actions.end()) {
    if (object.empty()) object = action->second.object_id;
    if (!action->second.movements.empty()) {
      at_end = model::RobotConfiguration{robot_.joint_names(), action->second.movements.back().goal};
    }
  }
  if (object.empty()) {
    // The worker did not say which cube it used.
    auto scene = store_.GetScene();
    if (!scene.ok()) return scene.status();
    const model::Slot* filled = model::FindSlot(*scene, *slot);
    const auto offered = session.offers.find(done.task_id);
    if (filled != nullptr) {
      object = execution::CubeThatFilled(*scene, *filled,
                                         offered != session.offers.end() ? offered->second : std::vector<std::string>{});
    }
  }
  if (object.empty()) {
    spdlog::warn("execution {}: {} done, but no free object for slot {} is in the scene", session.id, done.task_id, *slot);
    if (at_end) {
      if (auto s = scene_.RecordRobotConfiguration(*at_end); !s.ok()) {
        spdlog::warn("execution {}: cannot record the robot's configuration after {}: {}", session.id, done.task_id,
                     s.ToString());
      }
    }
    return std::string();
  }
  // Checked as the write will check it; the write itself comes with the task's event (Persist), so that
  // the scene never holds a cube whose task the history does not have, nor the other way round.
  execution::TaskProgress recorded = done;
  recorded.object_id = object;
  if (auto s = CheckUsedObject(session, recorded); !s.ok()) {
    if (s.code() == absl::StatusCode::kUnavailable) return s;
    return absl::Status(s.code(), StrCat("the scene cannot record ", Quoted(object), " in slot ", *slot, ": ", s.message()));
  }
  session.scene_effects.push_back({object, *slot, at_end});
  return object;
}

absl::Status ExecutionService::CheckUsedObject(const Session& session, const execution::TaskProgress& done) {
  const std::optional<std::string> label = process::SlotOfMosaicTask(done.task_id);
  if (!label || done.object_id.empty()) return absl::OkStatus();  // no cube named: one is chosen when recorded
  auto scene = store_.GetScene();
  if (!scene.ok()) return scene.status();
  const model::Slot* slot = model::FindSlot(*scene, *label);
  if (slot == nullptr) return absl::FailedPreconditionError(StrCat("slot ", *label, " is no longer in the scene"));
  return execution::CheckUsedObject(*scene, *slot, done.task_id, done.object_id, CubesInFlight(session));
}

grpc::Status ExecutionService::StartExecution(grpc::ServerContext* context, const v1::StartExecutionRequest* request,
                                              v1::StartExecutionResponse* response) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.ExecutionService/StartExecution"); !denied.ok()) return denied;
  return Begin(context, *request, nullptr, response->mutable_execution());
}

absl::StatusOr<ExecutionService::StartSettings> ExecutionService::ValidateStart(
    const v1::StartExecutionRequest& request) {
  StartSettings settings;
  auto process_strategy = PlanningOptionsFromProto(request.process_strategy());
  if (!process_strategy.ok())
    return absl::InvalidArgumentError(StrCat("process_", process_strategy.status().message()));
  settings.process = *process_strategy;
  auto action_strategy = ActionStrategyFromProto(request.action_strategy());
  if (!action_strategy.ok()) return absl::InvalidArgumentError(StrCat("action_", action_strategy.status().message()));
  settings.action = *action_strategy;
  settings.clock_mode = request.clock() == v1::CLOCK_MODE_UNSPECIFIED ? v1::CLOCK_MODE_REAL : request.clock();
  if (!v1::ClockMode_IsValid(settings.clock_mode)) {
    return absl::InvalidArgumentError(StrCat("clock: unknown enum value ", static_cast<int>(request.clock())));
  }
  settings.seed = request.seed() == 0 ? 1 : request.seed();
  auto latency = FromProto(request.planning_latency());
  if (!latency.ok()) return latency.status();
  if (latency->charge != execution::PlanningLatency::Charge::kNone && settings.clock_mode != v1::CLOCK_MODE_VIRTUAL) {
    return absl::InvalidArgumentError(StrCat("planning_latency.charge: ", execution::ToString(latency->charge),
                                             " needs clock VIRTUAL (a real clock runs on while the server plans)"));
  }
  if (auto valid = execution::ValidatePlanningLatency(*latency); !valid.ok()) return valid;
  settings.latency = *latency;
  if (request.has_mosaic() && (request.has_model() || request.has_plan())) {
    return absl::InvalidArgumentError("mosaic: give either mosaic or model and plan, not both");
  }
  if (!request.has_mosaic() && (!request.has_model() || !request.has_plan())) {
    return absl::InvalidArgumentError("model, plan: give both (e.g. PlanProcess's model and plan), or mosaic");
  }
  if (!v1::MosaicLevel_IsValid(request.mosaic().level())) {
    return absl::InvalidArgumentError(
        StrCat("mosaic.level: unknown enum value ", static_cast<int>(request.mosaic().level())));
  }
  // The movement-level baseline (Pellegrinelli et al. 2017): its plan chooses each slot's cube, and the
  // robot's actions are planned offline with them and replayed (execution::OfflineActions).
  settings.movement_level = request.has_mosaic() && request.mosaic().level() == v1::MOSAIC_LEVEL_MOVEMENT;
  if (!settings.movement_level) return settings;
  if (request.action_strategy() != v1::ACTION_STRATEGY_UNSPECIFIED) {
    return absl::InvalidArgumentError(
        "action_strategy: a movement-level execution replays the actions its offline phase planned with the "
        "plan's cubes; leave it unset");
  }
  if (settings.process.fixed_durations) {
    return absl::InvalidArgumentError(
        "process_strategy: PROCESS_STRATEGY_FIXED_DURATION is a task-level baseline; the movement level is "
        "searched as planned");
  }
  if (request.mosaic().durations_from_history()) {
    return absl::InvalidArgumentError(
        "mosaic.durations_from_history: the movement-level model times each (cube, slot) movement from the "
        "geometry; plan the task level for durations from history");
  }
  return settings;
}

absl::Status ExecutionService::ClaimCell() {
  std::lock_guard lock(mutex_);
  if (starting_) return absl::FailedPreconditionError("another execution is being started in the cell; wait for it");
  for (const auto& session : sessions_) {
    if (session->ended_at_ns.load() == 0) {
      return absl::FailedPreconditionError(
          StrCat("execution ", session->id, " is running in the cell; cancel it or wait for it to end"));
    }
  }
  starting_ = true;
  return absl::OkStatus();
}

void ExecutionService::UnclaimCell() {
  std::lock_guard lock(mutex_);
  starting_ = false;
}

grpc::Status ExecutionService::PlanStart(const grpc::ServerContext& context, const v1::StartExecutionRequest& request,
                                         const StartSettings& settings, const Resumption* resumed,
                                         const Termination& termination, Session& session, StartPlan& start) {
  process::ProcessPlanningOptions planning;
  planning.strategy = settings.process.strategy;
  planning.fixed_durations = settings.process.fixed_durations;
  planning.seed = settings.seed;
  if (settings.movement_level) {
    auto scene = store_.GetScene();
    if (!scene.ok()) return ToGrpcStatus(scene.status());
    auto planned = process::PlanMovementLevel(*scene, MosaicOptionsFor(*scene, durations_.geometric), planning,
                                              termination.Within(options_.planning_budget_s));
    if (!planned.ok()) return PlanningStatus(planned.status(), context);
    session.model = std::move(planned->realized_model);
    session.planned_cubes = std::move(planned->cube_of_task);
    start.plan = std::move(planned->planning.plan);
    start.offline_scene = *std::move(scene);
    return grpc::Status::OK;
  }
  if (request.has_mosaic()) {
    // A resumed mosaic's model is rebuilt from the scene, where its done tasks' cubes are placed.
    auto mosaic = MosaicModelFor(request.mosaic(), store_, executions_, durations_, termination);
    if (!mosaic.ok()) return ToGrpcStatus(mosaic.status());
    session.model = std::move(mosaic->model);
  } else {
    auto model = FromProto(request.model());
    if (!model.ok()) return ToGrpcStatus(model.status());
    if (resumed == nullptr) {
      auto converted = FromProto(request.plan());
      if (!converted.ok()) return ToGrpcStatus(converted.status());
      session.model = *std::move(model);
      start.plan = *std::move(converted);
      return grpc::Status::OK;
    }
    // The given plan is the interrupted run's: the rest of its model is planned anew, as its replans are.
    auto rest = execution::ResumedModel(*model, resumed->done, resumed->now_s);
    if (!rest.ok()) return ToGrpcStatus(rest.status());
    session.model = *std::move(rest);
  }
  // The budget is the search's, from here: building the model (an estimate of the robot's durations) had
  // the call's own.
  auto planned = process::PlanProcess(session.model, planning, termination.Within(options_.planning_budget_s));
  if (!planned.ok()) return PlanningStatus(planned.status(), context);
  start.plan = std::move(planned->plan);
  return grpc::Status::OK;
}

absl::Status ExecutionService::StartClock(Session& session, v1::ClockMode clock_mode, double start_s) {
  session.clock_mode = clock_mode;
  if (clock_mode == v1::CLOCK_MODE_VIRTUAL) {
    auto clock = std::make_unique<execution::VirtualClock>();
    if (auto s = clock->AdvanceTo(start_s); !s.ok()) return s;
    session.virtual_clock = clock.get();
    session.clock = std::move(clock);
  } else {
    session.clock = std::make_unique<execution::SteadyClock>(start_s);
  }
  return absl::OkStatus();
}

grpc::Status ExecutionService::PrepareRobotActions(const grpc::ServerContext& context, const StartSettings& settings,
                                                   const Termination& termination, Session& session, StartPlan& start) {
  action::PickAndPlaceRequest action_policy;
  action_policy.strategy = settings.action;
  action_policy.movement_budget_s = options_.action_budget_s;
  action_policy.safety = options_.safety;
  action_policy.seed = settings.seed;
  if (settings.action == action::ActionStrategy::kPrecomputed) {
    // The baseline's paths are computed for the cell as it stands at the start, then replayed blind.
    auto scene = store_.GetScene();
    if (!scene.ok()) return ToGrpcStatus(scene.status());
    auto world = worlds_.World(*scene);
    if (!world.ok()) return ToGrpcStatus(world.status());
    session.path_cache = std::make_unique<action::PathCache>(*world);
    // Offline, before the execution starts: the paths between the key points, from the stored
    // configuration (within this call's deadline; the execution is not started when it runs out).
    auto home = robot::JointVector(robot_, scene->robot, "stored robot configuration");
    if (!home.ok()) return ToGrpcStatus(home.status());
    action::OfflinePhaseOptions offline;
    offline.movement.seed = settings.seed;
    offline.movement_budget_s = options_.action_budget_s;
    offline.safety = options_.safety;
    auto phase =
        action::PrecomputePaths(*session.path_cache, *scene, *ik_, action::PickAndPlace(), *home, offline, termination);
    if (!phase.ok()) return PlanningStatus(phase.status(), context);
  }
  std::optional<execution::OfflineActions> offline_actions;
  if (settings.movement_level) {
    // The baseline's offline phase: each robot task's action with the plan's cube, in the robot's order.
    action_policy.strategy = action::ActionStrategy::kJointNearestGoal;  // for the actions that no longer apply
    auto offline = execution::PlanOfflineActions(
        *start.offline_scene, [this](const model::Scene& scene) { return worlds_.World(scene); }, *ik_, action_policy,
        execution::RobotTasksInOrder(session.model, start.plan), session.planned_cubes, termination);
    if (!offline.ok()) return PlanningStatus(offline.status(), context);
    auto retimed = execution::RetimeWithOfflineActions(session.model, start.plan, *offline, settings.seed,
                                                       termination.Within(options_.planning_budget_s));
    if (!retimed.ok()) return PlanningStatus(retimed.status(), context);
    start.plan = *std::move(retimed);
    offline_actions = *std::move(offline);
  }
  // Read while the executive steps, under the session's mutex like every change to the offers.
  auto offers = [session = &session](const std::string& human_task) {
    const auto offered = session->offers.find(human_task);
    return offered != session->offers.end() ? offered->second : std::vector<std::string>{};
  };
  session.action_planner = std::make_unique<execution::SceneActionPlanner>(
      [this] { return store_.GetScene(); }, [this](const model::Scene& scene) { return worlds_.World(scene); }, *ik_,
      action_policy, session.path_cache.get(), std::move(offers));
  if (offline_actions) session.action_planner->ReplayOffline(*std::move(offline_actions));
  return grpc::Status::OK;
}

execution::ExecutiveOptions ExecutionService::ExecutiveOptionsFor(const StartSettings& settings,
                                                                  const Resumption* resumed, Session& session) {
  execution::ExecutiveOptions executive_options;
  // Real workers' clocks are their own: a report stamped a little before its dispatch is no error.
  if (settings.clock_mode == v1::CLOCK_MODE_REAL) executive_options.worker_clock_skew_s = kRealClockSkew_s;
  executive_options.dispatch_timeout_s = options_.dispatch_timeout_s;
  executive_options.replanning.strategy = settings.process.strategy;
  executive_options.replanning.fixed_durations = settings.process.fixed_durations;
  executive_options.replanning.seed = settings.seed;
  // The movement level's plan is its commitments (the cubes, each action's path): a replan repairs it
  // (re-timed, its allocation and order kept) and searches anew only after a refusal or a failure, never
  // re-optimizes it with the task level's freedom.
  if (settings.movement_level) executive_options.replanning.strategy = timeline::Strategy::kFeasible;
  executive_options.latency = settings.latency;
  Session* raw = &session;
  executive_options.check_used_object = [this, raw](const execution::TaskProgress& done) {
    return CheckUsedObject(*raw, done);
  };
  executive_options.on_task_done = [this, raw](const execution::TaskProgress& done) { return RecordInScene(*raw, done); };
  if (resumed != nullptr) {
    executive_options.resumed = StrCat("after the server stopped at ", resumed->now_s, " s: ", resumed->done.size(),
                                       " tasks were done, ", session.model.tasks.size(), " are planned anew");
  }
  return executive_options;
}

grpc::Status ExecutionService::Register(const v1::StartExecutionRequest& request, const Resumption* resumed,
                                        const std::shared_ptr<Session>& session, v1::Execution* started) {
  // Its id under the service's lock; its first write and its first step (the first robot action planned)
  // without it: nobody can call for the execution before this call returns its id.
  if (resumed != nullptr) {
    session->id = resumed->id;
    session->earlier_history = resumed->history;
  } else {
    std::string stored_request;
    if (auto printed = google::protobuf::util::MessageToJsonString(request, &stored_request); !printed.ok()) {
      return {grpc::StatusCode::INTERNAL, StrCat("the request cannot be written as JSON: ", printed.message())};
    }
    {
      std::lock_guard lock(mutex_);
      session->id = StrCat(kIdPrefix, next_id_++);
    }
    if (auto s = executions_.Create({session->id, StoredState(session->executive->state()), "{}", stored_request});
        !s.ok()) {
      return ToGrpcStatus(s);
    }
  }
  {
    std::lock_guard session_lock(session->mutex);
    if (auto stored = StepAndPublish(*session, "started"); !stored.ok()) return ToGrpcStatus(stored);
    *started = Snapshot(*session, /*details=*/true);
  }
  std::lock_guard lock(mutex_);
  sessions_.push_back(session);
  EvictEnded();
  return grpc::Status::OK;
}

grpc::Status ExecutionService::Begin(grpc::ServerContext* context, const v1::StartExecutionRequest& request,
                                     const Resumption* resumed, v1::Execution* started) {
  auto settings = ValidateStart(request);
  if (!settings.ok()) return ToGrpcStatus(settings.status());
  // One execution at a time in the cell. The cell is claimed under the service's lock, and the planning
  // below (the estimate, the plan, PRECOMPUTED's offline paths: seconds) runs without it, so that no other
  // call waits for it.
  if (auto claimed = ClaimCell(); !claimed.ok()) return ToGrpcStatus(claimed);
  struct Unclaim {
    ExecutionService* service;
    ~Unclaim() { service->UnclaimCell(); }
  } unclaim{this};
  // Its planning takes a turn like any other call's.
  const Termination termination = limits_.Bounded(TerminationOf(*context));
  auto turn = limits_.Acquire(termination);
  if (!turn.ok()) return PlanningStatus(turn.status(), *context);

  auto session = std::make_shared<Session>();
  StartPlan start;
  if (grpc::Status s = PlanStart(*context, request, *settings, resumed, termination, *session, start); !s.ok())
    return s;
  // A resumed execution's time goes on from where it stopped.
  if (auto s = StartClock(*session, settings->clock_mode, resumed != nullptr ? resumed->now_s : 0.0); !s.ok()) {
    return ToGrpcStatus(s);
  }
  if (grpc::Status s = PrepareRobotActions(*context, *settings, termination, *session, start); !s.ok()) return s;
  auto executive =
      execution::Executive::Start(session->model, std::move(start.plan), *session->clock, *session->action_planner,
                                  ExecutiveOptionsFor(*settings, resumed, *session));
  if (!executive.ok()) return ToGrpcStatus(executive.status());
  session->executive = *std::move(executive);
  if (grpc::Status s = Register(request, resumed, session, started); !s.ok()) return s;
  spdlog::info("execution {} {}: {} tasks, {} clock", session->id, resumed != nullptr ? "resumed" : "started",
               session->model.tasks.size(), v1::ClockMode_Name(settings->clock_mode));
  return grpc::Status::OK;
}

grpc::Status ExecutionService::ResumeExecution(grpc::ServerContext* context, const v1::ResumeExecutionRequest* request,
                                               v1::ResumeExecutionResponse* response) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.ExecutionService/ResumeExecution"); !denied.ok()) return denied;
  const std::string& id = request->execution_id();
  if (id.empty()) return {grpc::StatusCode::INVALID_ARGUMENT, "execution_id: empty; give the id of an interrupted execution"};
  if (Find(id) != nullptr) {
    return {grpc::StatusCode::FAILED_PRECONDITION,
            StrCat("execution ", Quoted(id), " ran on this server; only an INTERRUPTED execution can be resumed")};
  }
  auto stored = executions_.Get(id);
  if (!stored.ok()) return ToGrpcStatus(stored.status());
  if (stored->state != kInterrupted) {
    return {grpc::StatusCode::FAILED_PRECONDITION,
            StrCat("execution ", Quoted(id), " is ", stored->state, "; only an INTERRUPTED execution can be resumed")};
  }
  v1::StartExecutionRequest started_with;
  if (stored->request.empty() || !google::protobuf::util::JsonStringToMessage(stored->request, &started_with).ok()) {
    return {grpc::StatusCode::FAILED_PRECONDITION,
            StrCat("execution ", Quoted(id), " was stored without its start request (before this server's version): "
                   "start a new one")};
  }
  auto execution = FromStored(*stored, /*details=*/true);
  if (!execution.ok()) return ToGrpcStatus(execution.status());
  // A cube held when the server stopped may be anywhere now: a person puts it down and records where first.
  auto scene = store_.GetScene();
  if (!scene.ok()) return ToGrpcStatus(scene.status());
  for (const model::Object& object : scene->objects) {
    if (object.state == model::ObjectState::kGrasped) {
      return {grpc::StatusCode::FAILED_PRECONDITION,
              StrCat("object ", Quoted(object.id), " is GRASPED: nobody knows where it is since the server stopped; put "
                     "it down and record where (UpdateObject: pose and state FREE, or its slot), then resume")};
    }
  }
  Resumption resumption;
  resumption.id = id;
  resumption.now_s = std::max(0.0, execution->now_s());
  for (const v1::TaskProgress& task : execution->tasks()) {
    if (task.status() == v1::TASK_STATUS_DONE) resumption.done[task.task_id()] = task.actual_end_s();
  }
  resumption.history.assign(execution->history().begin(), execution->history().end());
  return Begin(context, started_with, &resumption, response->mutable_execution());
}

grpc::Status ExecutionService::CancelExecution(grpc::ServerContext* context, const v1::CancelExecutionRequest* request,
                                               v1::CancelExecutionResponse* response) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.ExecutionService/CancelExecution"); !denied.ok()) return denied;
  const std::shared_ptr<Session> session = Find(request->execution_id());
  if (!session) {
    auto stored = Stored(request->execution_id(), /*details=*/false);
    if (!stored.ok()) return ToGrpcStatus(stored.status());
    return {grpc::StatusCode::FAILED_PRECONDITION,
            StrCat("execution ", request->execution_id(), " has already ended (", v1::ExecutionState_Name(stored->state()), ")")};
  }
  std::lock_guard lock(session->mutex);
  if (!session->Running()) {
    return {grpc::StatusCode::FAILED_PRECONDITION,
            StrCat("execution ", session->id, " has already ended (", execution::ToString(session->executive->state()), ")")};
  }
  session->executive->Cancel("cancelled by a caller");
  // Cancelled in memory: the workers are stopped whatever the store says; a failed store is logged and
  // tried again at the next change.
  (void)StepAndPublish(*session, {});
  *response->mutable_execution() = Snapshot(*session, /*details=*/true);
  return grpc::Status::OK;
}

void ExecutionService::WithdrawStaleActions(Session& session) {
  if (!session.Running()) return;
  // Looked at before every report: the scene is read only while a robot action is in flight.
  std::vector<std::pair<execution::TaskProgress, execution::PlannedPick>> picks;
  for (const execution::TaskProgress& task : session.executive->Progress()) {
    if (!InFlight(task) || !session.actions.count(task.task_id)) continue;
    if (std::optional<execution::PlannedPick> pick = session.action_planner->PickOf(task.task_id)) {
      picks.emplace_back(task, *std::move(pick));
    }
  }
  if (picks.empty()) return;
  auto scene = store_.GetScene();  // cached by version: a read of one row while nothing changed
  if (!scene.ok()) return;
  bool withdrew = false;
  for (const auto& entry : picks) {
    const execution::TaskProgress& task = entry.first;
    const execution::PlannedPick& pick = entry.second;
    const std::optional<std::string> why =
        execution::WhyPickNoLongerHolds(*scene, pick, /*grasped_by_it=*/session.grasped.count(task.task_id) > 0);
    if (!why) continue;
    if (auto s = session.executive->Withdraw(task.task_id, *why); !s.ok()) {
      spdlog::warn("execution {}: {}", session.id, s.ToString());
      continue;
    }
    spdlog::warn("execution {}: {} withdrawn from {}: {}", session.id, task.task_id, task.worker_id, *why);
    session.actions.erase(task.task_id);
    session.tool_paths.erase(task.task_id);
    Session::Worker& worker = session.workers[task.worker_id];
    // A dispatch of it not yet written is not written at all.
    std::erase_if(worker.outbox, [&](const v1::ConnectWorkerResponse& m) { return m.task_id() == task.task_id; });
    v1::ConnectWorkerResponse withdrawn;
    withdrawn.set_withdrawn_task_id(task.task_id);
    withdrawn.set_withdrawn_reason(*why);
    worker.outbox.push_back(std::move(withdrawn));
    withdrew = true;
  }
  if (withdrew) (void)StepAndPublish(session, {});  // a failed store is logged and tried again at the next change
}

void ExecutionService::ForgetEndedActions(Session& session) {
  if (session.actions.empty()) return;
  std::set<std::string> in_flight;
  for (const execution::TaskProgress& task : session.executive->Progress()) {
    if (InFlight(task)) in_flight.insert(task.task_id);
  }
  for (auto it = session.actions.begin(); it != session.actions.end();) {
    if (in_flight.count(it->first)) {
      ++it;
      continue;
    }
    session.tool_paths.erase(it->first);
    it = session.actions.erase(it);
  }
}

void ExecutionService::ReopenEmptiedSlots(Session& session) {
  auto scene = store_.GetScene();
  if (!scene.ok()) return;  // looked at again at the next change
  std::set<std::string> recording;
  for (const db::TaskDoneInScene& effect : session.scene_effects) recording.insert(effect.slot_label);
  for (const std::string& task : execution::TasksWhoseSlotEmptied(session.executive->Progress(), *scene, recording)) {
    if (!session.Running()) break;
    const std::string why = StrCat("slot ", *process::SlotOfMosaicTask(task), " is empty again");
    if (auto s = session.executive->Reopen(task, why); !s.ok()) spdlog::warn("execution {}: {}", session.id, s.ToString());
  }
  (void)StepAndPublish(session, {});  // a failed store is logged and tried again at the next change
}

void ExecutionService::EvictEnded() {
  const auto now = std::chrono::steady_clock::now();
  const auto max_age = std::chrono::duration<double>(options_.kept_ended_s);
  int kept = 0;
  // Newest first: the most recent ended executions are the ones kept.
  for (auto it = sessions_.rbegin(); it != sessions_.rend();) {
    bool evict = false;
    if (const std::int64_t ended_ns = (*it)->ended_at_ns.load(); ended_ns != 0) {
      const SteadyTime ended_at{std::chrono::nanoseconds(ended_ns)};
      evict = ++kept > options_.kept_ended_executions || now - ended_at > max_age;
    }
    if (evict) {
      it = std::make_reverse_iterator(sessions_.erase(std::next(it).base()));
    } else {
      ++it;
    }
  }
}

int ExecutionService::sessions_in_memory() {
  std::lock_guard lock(mutex_);
  return static_cast<int>(sessions_.size());
}

int ExecutionService::running_executions() {
  // Read without the sessions' locks (a running one may hold its lock while it plans a robot action): a
  // metrics scrape never waits for the cell.
  std::lock_guard lock(mutex_);
  return static_cast<int>(std::count_if(sessions_.begin(), sessions_.end(),
                                        [](const auto& session) { return session->ended_at_ns.load() == 0; }));
}

void ExecutionService::FollowScene() {
  auto subscription = changes_.Subscribe();
  v1::WatchSceneResponse change;
  while (true) {
    {
      std::lock_guard lock(mutex_);
      if (closed_) break;
    }
    const auto wait = subscription->Next(kWriterPoll, change);
    if (wait == SceneChangeHub::Subscription::Wait::kClosed) break;
    if (wait == SceneChangeHub::Subscription::Wait::kTimeout) continue;
    if (wait == SceneChangeHub::Subscription::Wait::kOverflowed) {
      // Changes were lost: look at every slot all the same, on a fresh subscription.
      changes_.Unsubscribe(subscription);
      subscription = changes_.Subscribe();
    } else if (change.kind() != v1::SCENE_CHANGE_KIND_OBJECT_UPDATED &&
               change.kind() != v1::SCENE_CHANGE_KIND_OBJECT_DELETED && change.kind() != v1::SCENE_CHANGE_KIND_IMPORTED) {
      continue;  // nothing that can empty a slot
    }
    std::vector<std::shared_ptr<Session>> sessions;
    {
      std::lock_guard lock(mutex_);
      sessions = sessions_;
    }
    for (const auto& session : sessions) {
      std::lock_guard lock(session->mutex);
      if (session->Running()) WithdrawStaleActions(*session);
      if (session->Running()) ReopenEmptiedSlots(*session);
    }
  }
  changes_.Unsubscribe(subscription);
}

void ExecutionService::Tick() {
  const auto period = std::chrono::microseconds(static_cast<std::int64_t>(options_.tick_s * 1e6));
  const auto timeout = std::chrono::microseconds(static_cast<std::int64_t>(options_.worker_timeout_s * 1e6));
  std::unique_lock lock(mutex_);
  while (!closed_) {
    ticker_wake_.wait_for(lock, period);
    if (closed_) break;
    EvictEnded();
    const std::vector<std::shared_ptr<Session>> sessions = sessions_;
    lock.unlock();
    for (const auto& session : sessions) {
      std::lock_guard session_lock(session->mutex);
      if (!session->Running()) continue;
      // A worker gone longer than the timeout: its task has failed.
      for (auto& [worker_id, worker] : session->workers) {
        if (!worker.disconnected_at || std::chrono::steady_clock::now() - *worker.disconnected_at < timeout) continue;
        worker.disconnected_at.reset();
        for (const execution::TaskProgress& task : session->executive->Progress()) {
          const bool held = task.worker_id == worker_id && (task.status == execution::TaskStatus::kDispatched ||
                                                            task.status == execution::TaskStatus::kRunning);
          if (!held || !session->Running()) continue;
          execution::WorkerEvent failed;
          failed.kind = task.status == execution::TaskStatus::kRunning ? execution::WorkerEventKind::kFailed
                                                                       : execution::WorkerEventKind::kRefused;
          failed.worker_id = worker_id;
          failed.task_id = task.task_id;
          failed.time_s = session->clock->NowS();
          failed.reason = StrCat("worker disconnected for more than ", options_.worker_timeout_s, " s");
          if (auto s = session->executive->Report(failed); !s.ok()) {
            spdlog::warn("execution {}: {}", session->id, s.ToString());
          }
        }
      }
      // A failed store is logged and tried again at the next change.
      if (session->Running() && session->clock_mode == v1::CLOCK_MODE_REAL) (void)StepAndPublish(*session, {});
      else if (session->published_history != session->executive->history().size()) (void)StepAndPublish(*session, {});
    }
    lock.lock();
  }
}

}  // namespace tandem::server
