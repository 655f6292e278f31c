#pragma once
// Goals of an action from the scene: which objects the task's tags select, the top grasps of each, and
// for every kMove movement of the action the collision-free joint configurations that reach its pose,
// each annotated with what choosing it fixes (object, grasp). The action planner then plans to the whole
// goal set of a movement at once (DESIGN.md, "Action level").

#include <functional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "core/common/termination.h"
#include "core/action/action_model.h"
#include "core/collision/collision_checker.h"
#include "core/model/scene.h"
#include "core/robot/inverse_kinematics.h"

namespace tandem::action {

// Which objects an action may take: the one with `object_id` when it is set, else every free object that
// carries all of `tags`.
struct ObjectSelector {
  model::Tags tags;
  std::string object_id;
  // Objects the selection must not take even when they match, e.g. those a human at work may reach for.
  std::set<std::string> excluded_ids;
};

// Which goals GenerateGoals checks for collisions.
enum class GoalChecks {
  kEvery,  // every goal returned is valid
  // Per (object, grasp) and movement only until its first valid goal, which shows the pair reaches that
  // movement (what keeping complete pairs needs); the rest come unchecked (Goal::checked false), for a
  // caller that checks those it may use (GoalChecker), e.g. only the nearest of thousands.
  kWitness,
};

struct GoalGenerationOptions {
  GoalChecks checks = GoalChecks::kEvery;
  double track_resolution = 0.05;  // m between the track samples of IK
  // At most this many goals per movement, taken in turn from each (object, grasp) so that none is starved;
  // 0 keeps them all.
  int max_goals_per_movement = 0;
  int cube_yaw_symmetry = 4;  // top grasps of a cube, evenly spaced in yaw from the cube's own yaw
  // kAll returns every +-2 pi copy of each arm posture (the complete goal set DESIGN.md asks for, but up to
  // 32 copies each); kNearest keeps the copy nearest to `seed`, which shrinks the set ~30x.
  robot::TurnCopies turn_copies = robot::TurnCopies::kAll;
  std::vector<double> seed;  // the robot's current configuration, or empty (see robot::IkOptions::seed)
};

// One way of holding an object.
struct Grasp {
  double yaw = 0.0;  // relative to the object's yaw, rad
  Eigen::Isometry3d tcp_pose = Eigen::Isometry3d::Identity();       // tcp at the grasp, cell frame
  Eigen::Isometry3d object_in_tcp = Eigen::Isometry3d::Identity();  // the attached object's pose_in_link
  Eigen::Isometry3d place_tcp_pose = Eigen::Isometry3d::Identity();  // tcp when the object sits in the slot
};

// A selected object and its grasps; Goal::grasp_index indexes `grasps`.
struct ObjectGrasps {
  std::string object_id;
  std::vector<Grasp> grasps;
};

// `object` held in `grasp`, at its size, as the collision checker attaches it to the tool.
collision::AttachedObject CarriedObject(const model::Object& object, const Grasp& grasp);

// Horizontal distance from a grasp or a place within which the cubes count as its neighbours, m: the eight
// around a cube of a 6 cm grid lie within 8.5 cm, the fingers' reach around a 5 cm cube.
inline constexpr double kContactNeighbourhood = 0.12;

// Whether the robot reaches down to a grasp or a place at `target`: the goal itself (at_goal), or anywhere
// along the movement that ends there (the way down to the pick and the place, and back up after them).
// There the safety margin does not hold against the contact entities.
bool ReachesDown(TargetKind target, bool at_goal);

// What the gripper and the carried object must come close to at a grasp or place with the object's centre
// at `position`: the obstacles under it (the table) and the objects whose centres lie within
// kContactNeighbourhood of it horizontally (the neighbouring cubes, and the object itself), by id. The
// clearance margin does not apply to them where the robot ReachesDown (CollisionChecker::SetMarginExempt).
std::vector<std::string> ContactEntities(const model::Scene& scene, const Eigen::Vector3d& position,
                                         const model::Vector3& object_size);

// The entities the margin does not hold against on the way down to a grasp of `object` and back up with it
// (the pick and post-grasp movements): its ContactEntities, the object itself among them.
std::vector<std::string> PickExempt(const model::Scene& scene, const model::Object& object);

// The same for placing `object` into `slot` and leaving it there (place and post-place): the contact
// entities of the slot, and the object, placed there from the opening of the gripper.
std::vector<std::string> PlaceExempt(const model::Scene& scene, const model::Slot& slot, const model::Object& object);

// One joint configuration that ends a movement.
struct Goal {
  std::string object_id;  // the object it takes or carries
  int grasp_index = 0;    // into that object's grasps
  std::vector<double> q;  // RobotModel::joints() order
  bool checked = true;    // false: not checked yet (GoalChecks::kWitness), maybe in collision
};

// The goals of one kMove movement, sorted by (object_id, grasp_index, q).
struct MovementGoals {
  std::string movement;
  TargetKind target = TargetKind::kPrePick;
  std::vector<Goal> goals;
};

struct ActionGoals {
  std::vector<ObjectGrasps> objects;     // sorted by object id
  std::vector<MovementGoals> movements;  // one per kMove movement, in the action's order
  // Where the time went (s): inverse kinematics, and the collision checks of its solutions.
  double ik_s = 0.0;
  double collision_s = 0.0;
};

// The goals of `action` for the selected objects and the slot `slot_label`. `checker` must be built on
// the scene's world; its allowed objects and attachment are changed during the call and cleared at the end.
// Only (object, grasp) pairs with goals for every movement are kept, so that any first choice can be
// completed. Errors: NOT_FOUND "slot X unknown" or "object X unknown"; FAILED_PRECONDITION "no free object
// with tags {...}" (or the selected id not free); FAILED_PRECONDITION "no collision-free configuration for
// movement M of any object" when one movement has no goal, or "no object and grasp with a collision-free
// configuration for every movement"; CANCELLED "goal generation cancelled" and DEADLINE_EXCEEDED when
// `termination` stops it (polled once per (object, grasp) pose solved, a few hundred microseconds each:
// the whole set takes ~0.3 s on the 50-cube scene, too long to finish past a cancellation); IK errors as they
// come. The human capsules of `checker` count like any obstacle: a goal inside the human is no goal.
absl::StatusOr<ActionGoals> GenerateGoals(const model::Scene& scene, const ActionModel& action,
                                          const ObjectSelector& selector, std::string_view slot_label,
                                          const robot::InverseKinematics& ik, collision::CollisionChecker& checker,
                                          const GoalGenerationOptions& options = {}, const Termination& termination = {});

// Checks goals under the conditions GenerateGoals checks them in (the object touched at the grasp, carried
// from there to the place, the contact entities exempt from the margin where the robot reaches down), for
// those it left unchecked. Changes the checker's attachment, allowed objects and exemptions as it goes and
// leaves them so: the caller sets its own afterwards. It remembers what it set, so the checker must not be
// changed by anyone else while it is in use: one per batch of checks.
class GoalChecker {
 public:
  // `slot` and the objects of `goals` must outlive it (those GenerateGoals was given and returned).
  GoalChecker(const model::Scene& scene, const model::Slot& slot, const ActionGoals& goals,
              collision::CollisionChecker& checker);

  // Whether `goal`, one of `movement`'s, is collision-free; true without a check when it is `checked`.
  // NOT_FOUND for an object or grasp not among the goals' (a goal from elsewhere).
  absl::StatusOr<bool> IsValid(const Movement& movement, const Goal& goal);

 private:
  const model::Scene& scene_;
  const model::Slot& slot_;
  const ActionGoals& goals_;
  collision::CollisionChecker& checker_;
  // The conditions last set: (movement, object, grasp).
  const Movement* prepared_movement_ = nullptr;
  std::string prepared_object_;
  int prepared_grasp_ = -1;
};

}  // namespace tandem::action
