#include "server/planner_service.h"

#include <chrono>
#include <cmath>
#include <optional>
#include <string>

#include "core/action/pick_and_place.h"
#include "core/common/str_cat.h"
#include "core/model/scene_validation.h"
#include "core/process/duration_history.h"
#include "core/process/movement_level.h"
#include "core/process/process_planner.h"
#include "proto/convert/execution/action_convert.h"
#include "proto/convert/json_files.h"
#include "proto/convert/process_convert.h"
#include "proto/convert/scene_convert.h"
#include "server/call_termination.h"
#include "server/grpc_status.h"

namespace tandem::server {

using convert::FromProto;
using convert::ToProto;
namespace {

// The anytime search's budget when the request gives none.
constexpr double kDefaultBudgetS = 1.0;

// The stored scene and its mosaic's model with the geometric robot durations: the model's first draft,
// which the estimate by planning is made for.
struct MosaicDraft {
  model::Scene scene;
  model::ProcessModel model;
};

absl::StatusOr<MosaicDraft> GeometricMosaicDraft(db::SceneStore& store, const RobotDurationFactory& geometric) {
  auto scene = store.GetScene();
  if (!scene.ok()) return scene.status();
  auto model = process::MosaicProcessModel(*scene, MosaicOptionsFor(*scene, geometric), nullptr);
  if (!model.ok()) return model.status();
  return MosaicDraft{*std::move(scene), *std::move(model)};
}

// Whether the request plans the mosaic's movement level; why it cannot be planned as asked.
absl::StatusOr<bool> PlansMovementLevel(const v1::PlanProcessRequest& request,
                                        const process::ProcessPlanningOptions& options) {
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"  // the deprecated strategy still asks for the level
  const bool movement_level_strategy = request.strategy() == v1::PROCESS_STRATEGY_MOVEMENT_LEVEL;
#pragma GCC diagnostic pop
  if (movement_level_strategy && request.model_source_case() != v1::PlanProcessRequest::kMosaic) {
    return absl::InvalidArgumentError(
        "strategy: PROCESS_STRATEGY_MOVEMENT_LEVEL (deprecated) plans movements from the scene's cubes: use the "
        "mosaic goal with level MOSAIC_LEVEL_MOVEMENT");
  }
  const v1::MosaicLevel level = request.mosaic().level();
  if (!v1::MosaicLevel_IsValid(level)) {
    return absl::InvalidArgumentError(StrCat("mosaic.level: unknown enum value ", static_cast<int>(level)));
  }
  const bool movement_level =
      movement_level_strategy ||
      (request.model_source_case() == v1::PlanProcessRequest::kMosaic && level == v1::MOSAIC_LEVEL_MOVEMENT);
  if (movement_level && request.mosaic().durations_from_history()) {
    return absl::InvalidArgumentError(
        "mosaic.durations_from_history: the movement-level model times each (cube, slot) movement from the "
        "geometry; plan the task level for durations from history");
  }
  if (movement_level && options.fixed_durations) {
    return absl::InvalidArgumentError(
        "strategy: PROCESS_STRATEGY_FIXED_DURATION is a task-level baseline; the movement level is searched as "
        "planned");
  }
  return movement_level;
}

// The plan, its Pareto front, its bound and the search's statistics; the model that was planned only when
// the caller asked for it (PlanProcessRequest.return_model).
void WriteProcessPlan(const process::ProcessPlanningResult& result, const model::ProcessModel* model,
                      v1::PlanProcessResponse& response) {
  *response.mutable_plan() = ToProto(result.plan);
  for (const auto& estimate : result.pareto_front) {
    auto* point = response.add_pareto_front();
    point->set_makespan_s(estimate.makespan);
    point->set_synergy_s(estimate.synergy);
  }
  response.set_lower_bound_s(result.lower_bound_s);
  if (model != nullptr) *response.mutable_model() = ToProto(*model);
  auto* statistics = response.mutable_statistics();
  statistics->set_nodes_expanded(result.nodes_expanded);
  statistics->set_nodes_generated(result.nodes_generated);
  statistics->set_planning_time_s(result.planning_time_s);
  statistics->set_search_complete(result.search_complete);
}

}  // namespace

absl::StatusOr<process::ProcessPlanningOptions> PlanningOptionsFromProto(v1::ProcessStrategy strategy) {
  process::ProcessPlanningOptions options;
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"  // the deprecated value is still accepted
  switch (strategy) {
    case v1::PROCESS_STRATEGY_UNSPECIFIED:
    case v1::PROCESS_STRATEGY_OPTIMIZED:
    case v1::PROCESS_STRATEGY_MOVEMENT_LEVEL:  // the movement-level model (MosaicLevelOf), searched as OPTIMIZED
      options.strategy = timeline::Strategy::kOptimized;
      return options;
#pragma GCC diagnostic pop
    case v1::PROCESS_STRATEGY_DEPTH_FIRST:
      options.strategy = timeline::Strategy::kDepthFirst;
      return options;
    case v1::PROCESS_STRATEGY_HR_BALANCING:
      options.strategy = timeline::Strategy::kHrBalancing;
      return options;
    case v1::PROCESS_STRATEGY_WEIGHTED_A_STAR:
      options.strategy = timeline::Strategy::kWeightedAStar;
      return options;
    case v1::PROCESS_STRATEGY_FEASIBLE:
      options.strategy = timeline::Strategy::kFeasible;
      return options;
    case v1::PROCESS_STRATEGY_FIXED_DURATION:
      options.fixed_durations = true;
      return options;
    default:
      return absl::InvalidArgumentError(StrCat("strategy: unknown enum value ", static_cast<int>(strategy)));
  }
}

absl::StatusOr<action::ActionStrategy> ActionStrategyFromProto(v1::ActionStrategy strategy) {
  switch (strategy) {
    case v1::ACTION_STRATEGY_UNSPECIFIED:
    case v1::ACTION_STRATEGY_MULTI_GOAL:
      return action::ActionStrategy::kMultiGoal;
    case v1::ACTION_STRATEGY_SINGLE_GOAL:
      return action::ActionStrategy::kSingleGoal;
    case v1::ACTION_STRATEGY_PRECOMPUTED:
      return action::ActionStrategy::kPrecomputed;
    case v1::ACTION_STRATEGY_LOOKAHEAD:
      return action::ActionStrategy::kLookahead;
    case v1::ACTION_STRATEGY_JOINT_NEAREST_GOAL:
      return action::ActionStrategy::kJointNearestGoal;
    default:
      return absl::InvalidArgumentError(StrCat("strategy: unknown enum value ", static_cast<int>(strategy)));
  }
}

process::MosaicModelOptions MosaicOptionsFor(const model::Scene& scene, const RobotDurationFactory& robot_durations) {
  process::MosaicModelOptions options;
  options.robot_duration = robot_durations(scene);
  options.human_duration = process::HumanReachDuration(scene.human);
  return options;
}

absl::StatusOr<MosaicModel> MosaicModelFor(const v1::MosaicGoal& goal, db::SceneStore& store,
                                           db::ExecutionStore& executions, const MosaicDurations& durations,
                                           const Termination& estimate_termination) {
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"  // refusing the deprecated field reads it
  const bool action_planner_durations = goal.use_action_planner_durations();
#pragma GCC diagnostic pop
  if (action_planner_durations) {
    return absl::InvalidArgumentError(
        "mosaic.use_action_planner_durations: deprecated and never built; set mosaic.durations_from_history to plan "
        "with the durations executions measured");
  }
  if (!v1::DurationsSource_IsValid(goal.durations_source())) {
    return absl::InvalidArgumentError(
        StrCat("mosaic.durations_source: unknown enum value ", static_cast<int>(goal.durations_source())));
  }
  auto draft = GeometricMosaicDraft(store, durations.geometric);
  if (!draft.ok()) return draft.status();
  MosaicModel built;
  built.model = std::move(draft->model);
  built.durations_source = v1::DURATIONS_SOURCE_GEOMETRIC;
  std::optional<process::DurationHistory> observed;
  if (goal.durations_from_history()) {
    auto history = executions.TaskDurations();
    if (!history.ok()) return history.status();
    observed = *std::move(history);
  }
  if (goal.durations_source() != v1::DURATIONS_SOURCE_GEOMETRIC) {
    auto pace = observed ? process::HumanPace(*observed, built.model) : absl::StatusOr<double>(1.0);
    if (!pace.ok()) return pace.status();
    auto estimate = durations.planned.For(draft->scene, built.model, *pace, estimate_termination);
    if (!estimate.ok()) return estimate.status();
    if (auto s = cell::ApplyDurationEstimate(FromProto(estimate->estimate), built.model); !s.ok()) return s;
    built.durations_source = v1::DURATIONS_SOURCE_PLANNED;
  }
  if (observed) {
    if (auto s = process::ApplyDurationHistory(*observed, built.model); !s.ok()) return s;
  }
  return built;
}

absl::StatusOr<MosaicModel> PlannerService::ModelOf(const v1::PlanProcessRequest& request,
                                                    const Termination& estimate_termination) {
  const auto given = [](absl::StatusOr<model::ProcessModel> model) -> absl::StatusOr<MosaicModel> {
    if (!model.ok()) return model.status();
    return MosaicModel{*std::move(model), v1::DURATIONS_SOURCE_UNSPECIFIED};
  };
  switch (request.model_source_case()) {
    case v1::PlanProcessRequest::kModel:
      return given(FromProto(request.model()));
    case v1::PlanProcessRequest::kModelJson:
      return given(convert::ProcessModelFromJson(request.model_json(), "model_json"));
    case v1::PlanProcessRequest::kMosaic:
      return MosaicModelFor(request.mosaic(), store_, executions_, durations_, estimate_termination);
    case v1::PlanProcessRequest::MODEL_SOURCE_NOT_SET:
      break;
  }
  return absl::InvalidArgumentError("model_source: set model, model_json or mosaic");
}

grpc::Status PlannerService::PlanProcess(grpc::ServerContext* context, const v1::PlanProcessRequest* request,
                                         v1::PlanProcessResponse* response) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.PlannerService/PlanProcess"); !denied.ok()) return denied;
  auto options = PlanningOptionsFromProto(request->strategy());
  if (!options.ok()) return ToGrpcStatus(options.status());
  const double budget = request->time_budget_s() == 0.0 ? kDefaultBudgetS : request->time_budget_s();
  if (!std::isfinite(budget) || budget < 0.0 || budget > 3600.0) {
    return {grpc::StatusCode::INVALID_ARGUMENT,
            StrCat("time_budget_s: ", request->time_budget_s(), " must be in [0, 3600] seconds")};
  }
  const Termination call = TerminationOf(*context);
  if (!std::isfinite(request->stop_gap()) || request->stop_gap() < 0.0) {
    return {grpc::StatusCode::INVALID_ARGUMENT, StrCat("stop_gap: ", request->stop_gap(), " must be >= 0")};
  }
  const auto movement_level = PlansMovementLevel(*request, *options);
  if (!movement_level.ok()) return ToGrpcStatus(movement_level.status());

  // A mosaic's duration estimate (computed once per scene content, seconds the first time) is bounded by
  // the call alone, its deadline and cancellation: it measures the cell, and is no part of the search.
  std::optional<MosaicModel> built;
  if (!*movement_level) {
    auto made = ModelOf(*request, call);
    if (!made.ok()) return ToGrpcStatus(made.status());
    built = *std::move(made);
  }
  // The budget runs from here: compiling the model counts against it, as does the wait for a planning
  // turn. It ends at the call's deadline or --max-plan-seconds if either comes first.
  const Termination termination = limits_.Bounded(call).Within(budget);
  auto turn = limits_.Acquire(termination);
  if (!turn.ok()) return PlanningStatus(turn.status(), *context);
  options->seed = request->seed() == 0 ? 1 : request->seed();
  options->stop_gap = request->stop_gap();

  absl::StatusOr<process::ProcessPlanningResult> result;
  model::ProcessModel model;
  if (*movement_level) {
    auto scene = store_.GetScene();
    if (!scene.ok()) return ToGrpcStatus(scene.status());
    auto planned = process::PlanMovementLevel(*scene, MosaicOptionsFor(*scene, durations_.geometric), *options, termination);
    if (!planned.ok()) return PlanningStatus(planned.status(), *context);
    model = std::move(planned->realized_model);
    result = std::move(planned->planning);
  } else {
    model = std::move(built->model);
    response->set_durations_source(built->durations_source);
    result = process::PlanProcess(model, *options, termination);
  }
  if (!result.ok()) return PlanningStatus(result.status(), *context);
  if (context->IsCancelled()) return {grpc::StatusCode::CANCELLED, "PlanProcess cancelled by the caller"};
  WriteProcessPlan(*result, request->return_model() ? &model : nullptr, *response);
  process_planning_seconds_.Observe(result->planning_time_s);
  return grpc::Status::OK;
}

grpc::Status PlannerService::PlanAction(grpc::ServerContext* context, const v1::PlanActionRequest* request,
                                        v1::PlanActionResponse* response) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.PlannerService/PlanAction"); !denied.ok()) return denied;
  auto strategy = ActionStrategyFromProto(request->strategy());
  if (!strategy.ok()) return ToGrpcStatus(strategy.status());
  action::PickAndPlaceRequest task;
  task.strategy = *strategy;
  task.object = {FromProto(request->object().tags()), request->object().object_id(), {}};
  task.slot_label = request->slot_label();
  if (request->has_start()) task.start = FromProto(request->start());
  task.human = {request->human().absent(), request->human().reach_slot_label()};
  task.movement_budget_s = request->time_budget_s() == 0.0 ? kDefaultBudgetS : request->time_budget_s();
  task.seed = request->seed() == 0 ? 1 : request->seed();
  task.max_iterations = request->max_iterations();
  task.safety = safety_;
  const Termination termination = limits_.Bounded(TerminationOf(*context));
  auto turn = limits_.Acquire(termination);
  if (!turn.ok()) return PlanningStatus(turn.status(), *context);
  auto scene = store_.GetScene();
  if (!scene.ok()) return ToGrpcStatus(scene.status());
  auto world = worlds_.World(*scene, termination);
  if (!world.ok()) return PlanningStatus(world.status(), *context);
  // Kept alive for the call, even if the fixtures change meanwhile.
  std::shared_ptr<action::PathCache> path_cache;
  if (task.strategy == action::ActionStrategy::kPrecomputed) path_cache = path_caches_.For(*scene, *world);
  auto plan = action::PlanPickAndPlace(*scene, *world, *ik_, task, path_cache.get(), termination);
  if (!plan.ok()) return PlanningStatus(plan.status(), *context);
  const std::vector<std::string> names = robot_.joint_names();
  response->set_object_id(plan->object_id);
  for (const auto& movement : plan->movements) *response->add_movements() = ToProto(movement, names);
  response->set_cost_rad(plan->cost_rad);
  response->set_duration_s(plan->duration_s);
  response->set_planning_time_s(plan->planning_time_s);
  action_planning_seconds_.Observe(plan->planning_time_s);
  return grpc::Status::OK;
}

grpc::Status PlannerService::EstimateDurations(grpc::ServerContext* context, const v1::EstimateDurationsRequest* request,
                                               grpc::ServerWriter<v1::EstimateDurationsResponse>* writer) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.PlannerService/EstimateDurations"); !denied.ok()) return denied;
  auto draft = GeometricMosaicDraft(store_, durations_.geometric);
  if (!draft.ok()) return ToGrpcStatus(draft.status());
  // The estimator reports one call at a time and none after it returns (cell::EstimateProgress), so the
  // writer never takes two messages at once.
  const cell::EstimateProgress progress = [&](int done, int total, const std::string& task_id) {
    v1::EstimateDurationsResponse message;
    v1::EstimateDurationsProgress* update = message.mutable_progress();
    update->set_tasks_done(done);
    update->set_tasks_total(total);
    update->set_task_id(task_id);
    writer->Write(message);  // a caller gone cancels the call, and the termination ends the estimate
  };
  double pace = 1.0;
  if (request->human_pace_from_history()) {
    auto observed = executions_.TaskDurations();
    if (!observed.ok()) return ToGrpcStatus(observed.status());
    auto measured = process::HumanPace(*observed, draft->model);
    if (!measured.ok()) return ToGrpcStatus(measured.status());
    pace = *measured;
  }
  // Bounded by the call alone, as PlanProcess bounds it: the estimate measures the cell, it plans nothing.
  auto found =
      durations_.planned.For(draft->scene, draft->model, pace, TerminationOf(*context), progress, request->recompute());
  if (!found.ok()) return ToGrpcStatus(found.status());
  v1::EstimateDurationsResponse last;
  *last.mutable_estimate() = std::move(found->estimate);
  last.set_kept(found->kept);
  if (!writer->Write(last)) return {grpc::StatusCode::CANCELLED, "EstimateDurations: the caller went away"};
  return grpc::Status::OK;
}

}  // namespace tandem::server
