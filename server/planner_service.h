#pragma once
// PlannerService: PlanProcess on the timeline planner (a model inline, a model file's JSON, or the mosaic
// of the stored scene, at the task or the movement level), PlanAction on the
// multi-goal action planner against the stored scene, with the human at its stored pose, and
// EstimateDurations: the stored mosaic's robot durations estimated by planning, streamed as they come.

#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include "core/action/action_planner.h"
#include "core/action/path_cache.h"
#include "core/action/pick_and_place.h"

#include "core/model/scene.h"
#include "core/process/mosaic_model.h"
#include "core/process/process_planner.h"
#include "core/robot/inverse_kinematics.h"
#include "db/execution_store.h"
#include "db/scene_store.h"
#include "server/access_control.h"
#include "server/duration_estimates.h"
#include "server/metrics.h"
#include "server/planning_limits.h"
#include "server/world_cache.h"
#include "tandem/v1/planner.grpc.pb.h"

namespace tandem::server {

// Makes the robot's pick-and-place duration estimate for a scene (its robot base and configuration).
using RobotDurationFactory = std::function<process::PickPlaceDuration(const model::Scene&)>;

// The API's process strategy as the core's planning options (the search, or the fixed-duration baseline);
// INVALID_ARGUMENT for an unknown value. The deprecated MOVEMENT_LEVEL is OPTIMIZED: it asks for the
// movement-level model (MosaicGoal.level), searched the same way.
absl::StatusOr<process::ProcessPlanningOptions> PlanningOptionsFromProto(v1::ProcessStrategy strategy);
absl::StatusOr<action::ActionStrategy> ActionStrategyFromProto(v1::ActionStrategy strategy);

// The mosaic builder's options for `scene`: the robot's estimate from `robot_durations`, the human's reach.
process::MosaicModelOptions MosaicOptionsFor(const model::Scene& scene, const RobotDurationFactory& robot_durations);

// Where a mosaic model's robot durations come from: the geometric estimate (the fallback, and the model's
// first draft) and the estimates by planning.
struct MosaicDurations {
  RobotDurationFactory geometric;
  DurationEstimates& planned;
};

struct MosaicModel {
  model::ProcessModel model;
  v1::DurationsSource durations_source = v1::DURATIONS_SOURCE_UNSPECIFIED;
};

// The process model of the stored scene's mosaic as `goal` asks for it: the robot's durations and synergy
// estimated by planning (computed within `estimate_termination` when the scene's content has none kept),
// or the geometric fallback; with durations_from_history, what executions observed refines them.
// INVALID_ARGUMENT for the deprecated use_action_planner_durations or an unknown durations_source; the
// store's, the estimator's and the mosaic builder's errors as they come.
absl::StatusOr<MosaicModel> MosaicModelFor(const v1::MosaicGoal& goal, db::SceneStore& store,
                                           db::ExecutionStore& executions, const MosaicDurations& durations,
                                           const Termination& estimate_termination);

class PlannerService final : public v1::PlannerService::Service {
 public:
  PlannerService(db::SceneStore& store, db::ExecutionStore& executions, MosaicDurations durations,
                 const robot::RobotModel& robot, std::shared_ptr<const robot::InverseKinematics> ik, WorldCache& worlds,
                 PlanningLimits& limits, const AccessControl& access,
                 std::size_t max_cached_paths = action::kDefaultMaxCachedPaths,
                 const collision::SafetyMargin& safety = action::ActionPlanningOptions{}.safety)
      : access_(access),
        limits_(limits),
        store_(store),
        executions_(executions),
        durations_(std::move(durations)),
        robot_(robot),
        ik_(std::move(ik)),
        worlds_(worlds),
        path_caches_(max_cached_paths),
        safety_(safety) {}

  grpc::Status PlanProcess(grpc::ServerContext* context, const v1::PlanProcessRequest* request,
                           v1::PlanProcessResponse* response) override;
  grpc::Status PlanAction(grpc::ServerContext* context, const v1::PlanActionRequest* request,
                          v1::PlanActionResponse* response) override;
  // The estimate a mosaic goal's plan uses (kept, or computed within the call's deadline and
  // cancellation), after a progress message per robot task when it is computed.
  grpc::Status EstimateDurations(grpc::ServerContext* context, const v1::EstimateDurationsRequest* request,
                                 grpc::ServerWriter<v1::EstimateDurationsResponse>* writer) override;

  // The planners' own times of the plans they returned (for the metrics).
  const Histogram& process_planning_seconds() const { return process_planning_seconds_; }
  const Histogram& action_planning_seconds() const { return action_planning_seconds_; }
  // PRECOMPUTED's path cache: replayed and planned movements, stored paths, evictions.
  action::PathCacheStatistics path_cache_statistics() const { return path_caches_.statistics(); }

 private:
  absl::StatusOr<MosaicModel> ModelOf(const v1::PlanProcessRequest& request, const Termination& estimate_termination);

  const AccessControl& access_;
  PlanningLimits& limits_;
  db::SceneStore& store_;
  db::ExecutionStore& executions_;
  MosaicDurations durations_;
  const robot::RobotModel& robot_;
  std::shared_ptr<const robot::InverseKinematics> ik_;
  WorldCache& worlds_;
  action::PathCacheForFixtures path_caches_;  // PRECOMPUTED's
  const collision::SafetyMargin safety_;       // every PlanAction keeps it (--safety-margin)
  Histogram process_planning_seconds_;
  Histogram action_planning_seconds_;
};

}  // namespace tandem::server
