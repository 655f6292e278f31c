#pragma once
// The robot's durations for the stored mosaic, estimated by planning (cell::EstimateRobotDurations), once per
// content of the scene: kept in memory and in the execution store, so that neither a second plan nor a
// restart redoes it; a moved fixture or cube, or another slot filled, gives another digest and so a new
// estimate. One estimate is computed at a time: a second caller waits for it and then finds it kept.

#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include "absl/status/statusor.h"
#include "core/cell/duration_estimate.h"
#include "core/common/termination.h"
#include "core/model/process_model.h"
#include "core/model/scene.h"
#include "core/robot/inverse_kinematics.h"
#include "db/execution_store.h"
#include "server/world_cache.h"
#include "tandem/v1/planner.pb.h"

namespace tandem::server {

// The estimate as the API gives it, and back. FromProto: INVALID_ARGUMENT for a stored estimate that does
// not read back.
v1::DurationEstimate ToProto(const cell::DurationEstimate& estimate);
cell::DurationEstimate FromProto(const v1::DurationEstimate& estimate);

class DurationEstimates {
 public:
  DurationEstimates(db::ExecutionStore& store, const robot::RobotModel& robot,
                    std::shared_ptr<const robot::InverseKinematics> ik, WorldCache& worlds,
                    cell::DurationEstimateOptions options = {})
      : store_(store), robot_(robot), ik_(std::move(ik)), worlds_(worlds), options_(options) {}

  struct Found {
    v1::DurationEstimate estimate;  // with the scene version and digest it was computed on
    bool kept = false;              // found kept (memory or store), not computed by this call
  };
  // The estimate of `model`'s robot tasks in `scene`, beside a person at `human_pace`
  // (cell::DurationEstimateOptions::human_pace): the kept one for the digest of both, or computed within
  // `termination` (then kept; `recompute` computes it anyway). A caller that waits for another's estimate
  // waits within `termination` too. The estimator's errors as they come; a store that cannot keep it is
  // logged and the estimate still returned.
  absl::StatusOr<Found> For(const model::Scene& scene, const model::ProcessModel& model, double human_pace,
                            const Termination& termination, const cell::EstimateProgress& progress = {},
                            bool recompute = false);

 private:
  static constexpr size_t kKeptInMemory = 4;

  db::ExecutionStore& store_;
  const robot::RobotModel& robot_;
  std::shared_ptr<const robot::InverseKinematics> ik_;
  WorldCache& worlds_;
  const cell::DurationEstimateOptions options_;
  std::timed_mutex computing_;  // one estimate at a time
  std::mutex mutex_;      // guards kept_
  std::list<std::pair<std::string, v1::DurationEstimate>> kept_;  // digest -> estimate, newest first
};

}  // namespace tandem::server
