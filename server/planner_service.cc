#include "server/planner_service.h"

#include <chrono>
#include <cmath>

#include "core/common/str_cat.h"
#include "core/action/action_planner.h"
#include "core/action/human_posture.h"
#include "core/model/scene_validation.h"
#include "core/process/duration_history.h"
#include "core/process/movement_level.h"
#include "proto/convert/json_files.h"
#include "proto/convert/scene_convert.h"
#include "core/process/process_planner.h"
#include "server/action_convert.h"
#include "server/grpc_status.h"
#include "server/joint_vector.h"
#include "proto/convert/process_convert.h"

namespace tandem::server {

using convert::FromProto;
using convert::ToProto;
namespace {

// The anytime search's budget when the request gives none.
constexpr double kDefaultBudgetS = 1.0;

}  // namespace

absl::StatusOr<process::ProcessStrategy> ProcessStrategyFromProto(v1::ProcessStrategy strategy) {
  switch (strategy) {
    case v1::PROCESS_STRATEGY_UNSPECIFIED:
    case v1::PROCESS_STRATEGY_OPTIMIZED:
      return process::ProcessStrategy::kOptimized;
    case v1::PROCESS_STRATEGY_DEPTH_FIRST:
      return process::ProcessStrategy::kDepthFirst;
    case v1::PROCESS_STRATEGY_HR_BALANCING:
      return process::ProcessStrategy::kHrBalancing;
    case v1::PROCESS_STRATEGY_WEIGHTED_A_STAR:
      return process::ProcessStrategy::kWeightedAStar;
    case v1::PROCESS_STRATEGY_FEASIBLE:
      return process::ProcessStrategy::kFeasible;
    case v1::PROCESS_STRATEGY_FIXED_DURATION:
      return process::ProcessStrategy::kFixedDuration;
    case v1::PROCESS_STRATEGY_MOVEMENT_LEVEL:
      return process::ProcessStrategy::kOptimized;  // the search of the movement-level model, see PlanProcess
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

absl::StatusOr<model::ProcessModel> MosaicModelFor(const v1::MosaicGoal& goal, db::SceneStore& store,
                                                   db::ExecutionStore& executions,
                                                   const RobotDurationFactory& robot_durations) {
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"  // refusing the deprecated field reads it
  const bool action_planner_durations = goal.use_action_planner_durations();
#pragma GCC diagnostic pop
  if (action_planner_durations) {
    return absl::InvalidArgumentError(
        "mosaic.use_action_planner_durations: deprecated and never built; set mosaic.durations_from_history to plan "
        "with the durations executions measured");
  }
  auto scene = store.GetScene();
  if (!scene.ok()) return scene.status();
  auto model = process::BuildMosaicModel(*scene, MosaicOptionsFor(*scene, robot_durations));
  if (model.ok() && model->tasks.empty()) {
    return absl::FailedPreconditionError(StrCat("every slot of the stored mosaic (", scene->slots.size(),
                                                ") is filled: nothing to do; import the scene again to start over"));
  }
  if (!model.ok() || !goal.durations_from_history()) return model;
  auto history = executions.TaskDurations();
  if (!history.ok()) return history.status();
  process::ApplyDurationHistory(*history, *model);
  return model;
}

absl::StatusOr<model::ProcessModel> PlannerService::ModelOf(const v1::PlanProcessRequest& request) {
  switch (request.model_source_case()) {
    case v1::PlanProcessRequest::kModel:
      return FromProto(request.model());
    case v1::PlanProcessRequest::kModelJson:
      return convert::ProcessModelFromJson(request.model_json(), "model_json");
    case v1::PlanProcessRequest::kMosaic:
      return MosaicModelFor(request.mosaic(), store_, executions_, robot_durations_);
    case v1::PlanProcessRequest::MODEL_SOURCE_NOT_SET:
      break;
  }
  return absl::InvalidArgumentError("model_source: set model, model_json or mosaic");
}

grpc::Status PlannerService::PlanProcess(grpc::ServerContext* context, const v1::PlanProcessRequest* request,
                                         v1::PlanProcessResponse* response) {
  auto strategy = ProcessStrategyFromProto(request->strategy());
  if (!strategy.ok()) return ToGrpcStatus(strategy.status());
  const double budget = request->time_budget_s() == 0.0 ? kDefaultBudgetS : request->time_budget_s();
  if (!std::isfinite(budget) || budget < 0.0 || budget > 3600.0) {
    return {grpc::StatusCode::INVALID_ARGUMENT,
            StrCat("time_budget_s: ", request->time_budget_s(), " must be in [0, 3600] seconds")};
  }
  if (!std::isfinite(request->stop_gap()) || request->stop_gap() < 0.0) {
    return {grpc::StatusCode::INVALID_ARGUMENT, StrCat("stop_gap: ", request->stop_gap(), " must be >= 0")};
  }
  const bool movement_level = request->strategy() == v1::PROCESS_STRATEGY_MOVEMENT_LEVEL;
  if (movement_level && request->model_source_case() != v1::PlanProcessRequest::kMosaic) {
    return {grpc::StatusCode::INVALID_ARGUMENT,
            "strategy: PROCESS_STRATEGY_MOVEMENT_LEVEL plans movements from the scene's cubes: use the mosaic goal"};
  }

  // The search ends at the budget or the call's deadline, whichever comes first, or when cancelled.
  timeline::Termination termination;
  termination.deadline = std::chrono::steady_clock::now() + std::chrono::microseconds(static_cast<int64_t>(budget * 1e6));
  const auto call_deadline = context->deadline();
  if (call_deadline != std::chrono::system_clock::time_point::max()) {
    const auto remaining = call_deadline - std::chrono::system_clock::now();
    termination.deadline = std::min(termination.deadline, std::chrono::steady_clock::now() +
                                                              std::chrono::duration_cast<std::chrono::steady_clock::duration>(remaining));
  }
  termination.cancel_check = [context] { return context->IsCancelled(); };
  process::ProcessPlanningOptions options;
  options.strategy = *strategy;
  options.seed = request->seed() == 0 ? 1 : request->seed();
  options.stop_gap = request->stop_gap();

  absl::StatusOr<process::ProcessPlanningResult> result;
  model::ProcessModel model;
  if (movement_level) {
    auto scene = store_.GetScene();
    if (!scene.ok()) return ToGrpcStatus(scene.status());
    auto planned = process::PlanMovementLevel(*scene, MosaicOptionsFor(*scene, robot_durations_), options, termination);
    if (!planned.ok()) return ToGrpcStatus(planned.status());
    model = std::move(planned->realized_model);
    result = std::move(planned->planning);
  } else {
    auto built = ModelOf(*request);
    if (!built.ok()) return ToGrpcStatus(built.status());
    model = *std::move(built);
    result = process::PlanProcess(model, options, termination);
  }
  if (!result.ok()) return ToGrpcStatus(result.status());
  if (context->IsCancelled()) return {grpc::StatusCode::CANCELLED, "PlanProcess cancelled by the caller"};
  *response->mutable_plan() = ToProto(result->plan);
  for (const auto& estimate : result->pareto_front) {
    auto* point = response->add_pareto_front();
    point->set_makespan_s(estimate.makespan);
    point->set_synergy_s(estimate.synergy);
  }
  response->set_lower_bound_s(result->lower_bound_s);
  *response->mutable_model() = ToProto(model);
  auto* statistics = response->mutable_statistics();
  statistics->set_nodes_expanded(result->nodes_expanded);
  statistics->set_nodes_generated(result->nodes_generated);
  statistics->set_planning_time_s(result->planning_time_s);
  statistics->set_search_complete(result->search_complete);
  return grpc::Status::OK;
}

std::shared_ptr<action::PathCache> PlannerService::PathCacheFor(const model::Scene& scene,
                                                                std::shared_ptr<const collision::CollisionWorld> world) {
  const Fixtures fixtures{scene.obstacles, scene.robot_base};
  std::lock_guard lock(path_cache_mutex_);
  if (!path_cache_ || path_cache_fixtures_ != fixtures) {
    path_cache_ = std::make_shared<action::PathCache>(std::move(world));
    path_cache_fixtures_ = fixtures;
  }
  return path_cache_;
}


grpc::Status PlannerService::PlanAction(grpc::ServerContext* context, const v1::PlanActionRequest* request,
                                        v1::PlanActionResponse* response) {
  action::ActionPlanningOptions options;
  std::shared_ptr<action::PathCache> path_cache;  // kept alive for the call, even if replaced meanwhile
  auto strategy = ActionStrategyFromProto(request->strategy());
  if (!strategy.ok()) return ToGrpcStatus(strategy.status());
  options.strategy = *strategy;
  const double budget = request->time_budget_s() == 0.0 ? kDefaultBudgetS : request->time_budget_s();
  if (!std::isfinite(budget) || budget <= 0.0 || budget > 600.0) {
    return {grpc::StatusCode::INVALID_ARGUMENT, StrCat("time_budget_s: ", request->time_budget_s(), " must be in (0, 600] s")};
  }
  if (request->slot_label().empty()) return {grpc::StatusCode::INVALID_ARGUMENT, "slot_label: must name the target slot"};
  action::ObjectSelector selector{FromProto(request->object().tags()), request->object().object_id()};
  if (auto s = model::ValidateTags(selector.tags, "object.tags"); !s.ok()) return ToGrpcStatus(s);
  if (selector.tags.empty() && selector.object_id.empty()) {
    return {grpc::StatusCode::INVALID_ARGUMENT, "object: give tags (e.g. color=blue) or an object_id"};
  }
  auto scene = store_.GetScene();
  if (!scene.ok()) return ToGrpcStatus(scene.status());
  const v1::RobotConfiguration start_proto = request->has_start() ? request->start() : ToProto(scene->robot);
  auto start = JointVectorFromProto(robot_, start_proto, request->has_start() ? "start" : "stored robot configuration");
  if (!start.ok()) return ToGrpcStatus(start.status());
  auto world = worlds_.World(*scene);
  if (!world.ok()) return ToGrpcStatus(world.status());
  auto human = action::HumanForPlanning({request->human().absent(), request->human().reach_slot_label()}, *scene,
                                        *world, *start);
  if (!human.ok()) return ToGrpcStatus(human.status());
  options.human = *std::move(human);
  if (options.strategy == action::ActionStrategy::kPrecomputed) {
    path_cache = PathCacheFor(*scene, *world);
    options.path_cache = path_cache.get();
  }

  // Goals: every object, grasp and track sample, each arm posture at its turn copy nearest to the start
  // (all copies are ~30x more goals, most of them far away); the planner keeps the 100 nearest per movement.
  // No cap here: a cap by (object, grasp) could drop the pick configuration right below the chosen pre-pick.
  options.goals.turn_copies = robot::TurnCopies::kNearest;
  // The budget is per movement; the call's deadline and cancellation stop any movement.
  options.movement.time_budget_s = budget;
  options.movement.seed = request->seed() == 0 ? 1 : request->seed();
  options.movement.cancelled = [context] {
    return context->IsCancelled() || std::chrono::system_clock::now() >= context->deadline();
  };
  auto plan = action::PlanAction(*scene, *world, *ik_, action::PickAndPlace(), selector, request->slot_label(), *start, options);
  if (!plan.ok()) {
    // gRPC marks a call whose deadline expired as cancelled, possibly a moment before this clock reaches it.
    if (std::chrono::system_clock::now() + std::chrono::milliseconds(20) >= context->deadline()) {
      return {grpc::StatusCode::DEADLINE_EXCEEDED, StrCat("PlanAction ran out of the call's deadline: ", plan.status().message())};
    }
    return ToGrpcStatus(plan.status());
  }
  const std::vector<std::string> names = robot_.joint_names();
  response->set_object_id(plan->object_id);
  for (const auto& movement : plan->movements) *response->add_movements() = ToProto(movement, names);
  response->set_cost_rad(plan->cost_rad);
  response->set_duration_s(plan->duration_s);
  response->set_planning_time_s(plan->planning_time_s);
  return grpc::Status::OK;
}

}  // namespace tandem::server
