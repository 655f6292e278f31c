#pragma once
// What the action-level tests share: worlds of the test cell's robot, seeded options that stop on an
// iteration cap instead of a clock, slots by label and the human reaching for one.

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/action/action_planner.h"
#include "core/action/human_posture.h"
#include "core/collision/collision_world.h"
#include "core/common/termination.h"
#include "core/model/eigen_pose.h"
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

}  // namespace tandem::action::testing
