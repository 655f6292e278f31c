#pragma once
// What the action-level tests share: worlds of the test cell's robot, seeded options that stop on an
// iteration cap instead of a clock, slots by label, the human reaching for one, and what every
// pick-and-place plan must satisfy.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/action/action_planner.h"
#include "core/action/human_posture.h"
#include "core/collision/collision_checker.h"
#include "core/collision/collision_world.h"
#include "core/collision/motion_validator.h"
#include "core/common/termination.h"
#include "core/model/eigen_pose.h"
#include "core/robot/kinematics.h"
#include "tests/core/collision/test_cell.h"

namespace tandem::action::testing {

inline std::shared_ptr<const collision::CollisionWorld> WorldOf(const model::Scene& scene) {
  auto world = collision::CollisionWorld::Create(collision::testing::Robot(), scene, collision::testing::SampledAcm());
  if (!world.ok()) throw std::runtime_error(std::string(world.status().message()));
  return *world;
}

// A budget no movement reaches on any machine and a cap on RRT* iterations per movement: convergence or
// the cap ends each movement, never a clock, so a seeded plan repeats exactly.
inline Termination Capped(std::int64_t iterations = 3000) {
  Termination termination;
  termination.max_iterations = iterations;
  return termination;
}

inline ActionPlanningOptions Options(ActionStrategy strategy, std::uint64_t seed = 1) {
  ActionPlanningOptions options;
  options.strategy = strategy;
  options.movement.seed = seed;
  options.movement_budget_s = 60.0;
  options.goals.turn_copies = robot::TurnCopies::kNearest;
  return options;
}

inline const model::Slot& SlotOf(const model::Scene& scene, const std::string& label) {
  if (const model::Slot* slot = model::FindSlot(scene, label)) return *slot;
  throw std::runtime_error("no slot " + label);
}

// The human reaching for the slot of its concurrent task.
inline std::vector<collision::HumanCapsule> HumanReachingFor(const model::Scene& scene, const std::string& label) {
  const Eigen::Vector3d point = model::ToIsometry(SlotOf(scene, label).pose).translation();
  return HumanPosture(scene.human, ReachFor(scene.human, point));
}

// Everything a pick-and-place plan must satisfy whatever its strategy: it starts at `start`, each movement
// continues where the previous one ended and ends at its goal, every sample is within the joint and velocity
// limits, every step between samples is collision-free at 5 mrad with what the gripper holds, the human, and
// after the release the cube in its slot; the tool ends at the slot, and the object is free and has `tags`.
inline void ExpectValidPickAndPlace(const model::Scene& scene,
                                    const std::shared_ptr<const collision::CollisionWorld>& world,
                                    const ActionPlan& plan, const std::vector<double>& start,
                                    const std::string& slot_label, const std::vector<collision::HumanCapsule>& human,
                                    const model::Tags& tags) {
  ASSERT_EQ(plan.movements.size(), 9u);
  const auto object = std::find_if(scene.objects.begin(), scene.objects.end(),
                                   [&](const model::Object& o) { return o.id == plan.object_id; });
  ASSERT_NE(object, scene.objects.end()) << plan.object_id;
  for (const auto& [key, value] : tags) EXPECT_EQ(object->tags.at(key), value) << key;
  EXPECT_EQ(object->state, model::ObjectState::kFree);

  auto checker = std::make_unique<collision::CollisionChecker>(world);
  ASSERT_TRUE(checker->SetHumanCapsules(human).ok());
  auto validator =
      std::make_unique<collision::MotionValidator>(*checker, collision::MotionValidatorOptions{.resolution = 0.005});
  bool carrying = false;
  const auto& joints = collision::testing::Robot().joints();
  std::vector<double> previous = start;
  for (const PlannedMovement& movement : plan.movements) {
    SCOPED_TRACE(movement.name);
    if (movement.name == "close_gripper") {
      // Re-derive the grasp from the pick configuration: the object, seen from the tool, stays put.
      const Eigen::Isometry3d tool =
          world->robot_base() * robot::Kinematics(collision::testing::Robot()).TipPose(previous);
      collision::AttachedObject carried;
      carried.id = object->id;
      carried.shape = model::Box{{0.048, 0.048, 0.048}};
      carried.pose_in_link = tool.inverse() * model::ToIsometry(object->pose);
      ASSERT_TRUE(checker->Attach(carried).ok());
      carrying = true;
    }
    if (movement.name == "open_gripper" && carrying) {
      // From here on the cube sits in the slot.
      model::Scene placed = scene;
      for (model::Object& o : placed.objects) {
        if (o.id == object->id) o.pose = SlotOf(scene, slot_label).pose;
      }
      checker = std::make_unique<collision::CollisionChecker>(WorldOf(placed));
      ASSERT_TRUE(checker->SetHumanCapsules(human).ok());
      validator = std::make_unique<collision::MotionValidator>(*checker,
                                                               collision::MotionValidatorOptions{.resolution = 0.005});
      carrying = false;
    }
    const std::vector<std::string> allowed =
        movement.name == "pick" ? std::vector<std::string>{object->id} : std::vector<std::string>{};
    ASSERT_TRUE(checker->SetAllowedObjects(allowed).ok());
    if (movement.trajectory.samples.empty()) {
      for (size_t j = 0; j < previous.size(); ++j) EXPECT_NEAR(movement.goal[j], previous[j], 1e-9);
      continue;
    }
    const auto& samples = movement.trajectory.samples;
    for (size_t j = 0; j < previous.size(); ++j) {
      EXPECT_NEAR(samples.front().positions[j], previous[j], 1e-9) << "jump at the start";
      EXPECT_NEAR(samples.back().positions[j], movement.goal[j], 1e-9) << "does not end at its goal";
    }
    for (size_t k = 0; k < samples.size(); ++k) {
      for (size_t j = 0; j < joints.size(); ++j) {
        EXPECT_GE(samples[k].positions[j], joints[j].limits.lower - 1e-9);
        EXPECT_LE(samples[k].positions[j], joints[j].limits.upper + 1e-9);
        EXPECT_LE(std::abs(samples[k].velocities[j]), joints[j].limits.velocity * (1 + 1e-3));
      }
      if (k > 0) {
        EXPECT_TRUE(validator->Check(samples[k - 1].positions, samples[k].positions).valid)
            << "collision between t = " << samples[k - 1].time_s << " and " << samples[k].time_s << " s";
      }
    }
    previous = movement.goal;
  }
  const Eigen::Isometry3d tool =
      world->robot_base() * robot::Kinematics(collision::testing::Robot()).TipPose(plan.movements[6].goal);
  ASSERT_EQ(plan.movements[6].name, "place");
  const Eigen::Vector3d slot = model::ToIsometry(SlotOf(scene, slot_label).pose).translation();
  EXPECT_LT((tool.translation() - slot).norm(), 1e-3);
  EXPECT_NEAR(tool.linear().col(2).z(), -1.0, 1e-6) << "the tool points down";
}

}  // namespace tandem::action::testing
