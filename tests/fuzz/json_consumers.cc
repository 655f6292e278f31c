#include "tests/fuzz/json_consumers.h"

#include <cmath>
#include <vector>

#include "core/action/human_posture.h"
#include "core/collision/collision_checker.h"
#include "core/collision/collision_world.h"
#include "core/common/termination.h"
#include "core/model/process_validation.h"
#include "core/model/scene_validation.h"
#include "core/process/process_planner.h"
#include "core/robot/joint_vector.h"
#include "proto/convert/json_files.h"

namespace tandem::testing {
namespace {

JsonOutcome Refused(absl::Status status) {
  JsonOutcome outcome;
  outcome.violation = UnclearRefusal(status);
  outcome.refusal = std::move(status);
  return outcome;
}

}  // namespace

std::string UnclearRefusal(const absl::Status& status) {
  if (status.code() != absl::StatusCode::kInvalidArgument && status.code() != absl::StatusCode::kFailedPrecondition) {
    return "refused with " + status.ToString() + " instead of INVALID_ARGUMENT or FAILED_PRECONDITION";
  }
  if (status.message().empty()) return "refused without a message";
  if (status.message().size() > 2000) {
    return "a refusal quotes at most a short prefix of a value: " + std::string(status.message().substr(0, 300));
  }
  return {};
}

JsonOutcome ConsumeSceneJson(const std::string& json, const robot::RobotModel& robot,
                             const collision::AllowedCollisionMatrix& acm) {
  const absl::StatusOr<model::Scene> scene = convert::SceneFromJson(json, "scene_json");
  if (!scene.ok()) return Refused(scene.status());
  if (absl::Status valid = collision::ValidateStorableScene(robot, *scene); !valid.ok()) {
    return Refused(std::move(valid));
  }
  JsonOutcome outcome;
  outcome.accepted = true;
  // What the service then does with a stored scene: its world, a check and a distance with the human.
  auto world = collision::CollisionWorld::Create(robot, *scene, acm);
  if (!world.ok()) {
    outcome.violation = "a validated scene must make a world: " + world.status().ToString();
    return outcome;
  }
  collision::CollisionChecker checker(*world);
  if (!checker.SetHumanCapsules(action::HumanPosture(scene->human, std::nullopt)).ok()) {
    outcome.violation = "a validated scene's human must make a mannequin";
    return outcome;
  }
  // A scene without a robot configuration is checked with every joint at 0.
  std::vector<double> q(static_cast<std::size_t>(robot.num_joints()), 0.0);
  if (!scene->robot.positions.empty()) q = *robot::JointVector(robot, scene->robot, "scene.robot");
  (void)checker.IsValid(q);
  const collision::DistanceResult distance = checker.Distance(q, 1.0);
  if (std::isnan(distance.environment.distance) || std::isnan(distance.human.distance)) {
    outcome.violation = "a distance of a validated scene is NaN";
  }
  return outcome;
}

JsonOutcome ConsumeProcessModelJson(const std::string& json) {
  const absl::StatusOr<model::ProcessModel> model = convert::ProcessModelFromJson(json, "model_json");
  if (!model.ok()) return Refused(model.status());
  if (absl::Status valid = model::ValidateProcessModel(*model); !valid.ok()) return Refused(std::move(valid));
  JsonOutcome outcome;
  outcome.accepted = true;
  Termination capped = Termination::After(10.0);
  capped.max_iterations = 2000;
  const auto planned = process::PlanProcess(*model, {}, capped);
  if (planned.ok()) {
    if (!std::isfinite(planned->plan.makespan_s)) outcome.violation = "a plan with a makespan that is not finite";
    if (planned->lower_bound_s > planned->plan.makespan_s + 1e-9) outcome.violation = "a lower bound above the plan";
  } else if (planned.status().code() != absl::StatusCode::kFailedPrecondition &&
             planned.status().code() != absl::StatusCode::kDeadlineExceeded) {
    outcome.violation = "planning a validated model failed with " + planned.status().ToString();
  }
  return outcome;
}

}  // namespace tandem::testing
