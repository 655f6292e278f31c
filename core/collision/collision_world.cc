#include "core/collision/collision_world.h"

#include <algorithm>
#include <cstdlib>
#include <map>
#include <string>
#include <utility>

#include "absl/status/status.h"
#include "core/collision/internal/world_data.h"
#include "core/common/quote.h"
#include "core/common/str_cat.h"
#include "core/model/eigen_pose.h"
#include "core/model/scene_validation.h"
#include "core/robot/joint_vector.h"

namespace tandem::collision {
namespace {

using internal::StaticEntity;
using internal::WorldData;

absl::Status AddStatics(const model::Scene& scene, WorldData& data) {
  if (auto s = CheckEntityIds(data.robot, scene); !s.ok()) return s;
  data.statics.reserve(scene.obstacles.size() + scene.objects.size());
  auto add = [&](EntityKind kind, const std::string& id, const model::Shape& shape, const model::Pose& pose) {
    const int index = static_cast<int>(data.statics.size());
    data.statics.push_back(
        StaticEntity{{kind, id}, index, internal::PosedObject(internal::MakeGeometry(shape), model::ToIsometry(pose))});
  };
  for (size_t i = 0; i < scene.obstacles.size(); ++i) {
    const model::Obstacle& obstacle = scene.obstacles[i];
    if (auto s = model::ValidateObstacle(obstacle, StrCat("obstacles[", i, "]")); !s.ok()) return s;
    add(EntityKind::kObstacle, obstacle.id, obstacle.shape, obstacle.pose);
  }
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const model::Object& object = scene.objects[i];
    if (auto s = model::ValidateObject(object, StrCat("objects[", i, "]")); !s.ok()) return s;
    add(EntityKind::kObject, object.id, model::Box{object.size}, object.pose);
  }
  return absl::OkStatus();
}

// Resolves the ACM, by name, into the index tables the checkers' hot path reads.
void ResolveAllowedPairs(WorldData& data) {
  const auto body_name = [&](int body) -> const std::string& {
    return data.robot.links()[data.robot.body_link(body)].name;
  };
  const auto& primitives = data.primitives;
  for (size_t i = 0; i < primitives.size(); ++i) {
    for (size_t j = i + 1; j < primitives.size(); ++j) {
      const int a = primitives[i].body;
      const int b = primitives[j].body;
      if (a == b || std::abs(a - b) == 1 || data.acm.IsAllowed(body_name(a), body_name(b))) continue;
      data.self_pairs.emplace_back(static_cast<int>(i), static_cast<int>(j));
    }
  }
  data.static_allowed.assign(data.robot.num_bodies() * data.statics.size(), 0);
  for (int body = 0; body < data.robot.num_bodies(); ++body) {
    for (const StaticEntity& entity : data.statics) {
      data.static_allowed[body * data.statics.size() + entity.index] =
          data.acm.IsAllowed(body_name(body), entity.entity.name) ? 1 : 0;
    }
  }
}

// Points each static's FCL object back at it and builds the broad phase over them; `data.statics` is final.
void BuildBroadPhase(WorldData& data) {
  for (StaticEntity& entity : data.statics) {
    entity.object.setUserData(&entity);
    data.manager.registerObject(&entity.object);
  }
  data.manager.setup();
}

}  // namespace

absl::Status ValidateStorableScene(const robot::RobotModel& robot, const model::Scene& scene) {
  if (absl::Status valid = model::ValidateScene(scene); !valid.ok()) return valid;
  if (absl::Status ids = CheckEntityIds(robot, scene); !ids.ok()) return ids;
  if (scene.robot.positions.empty()) return absl::OkStatus();
  return robot::JointVector(robot, scene.robot, "scene.robot").status();
}

absl::Status CheckEntityIds(const robot::RobotModel& robot, const model::Scene& scene) {
  std::map<std::string, std::string> users;  // id -> what uses it
  for (const robot::Link& link : robot.links()) users.emplace(link.name, "robot link " + link.name);
  const auto claim = [&](const std::string& id, const std::string& field) -> absl::Status {
    const auto [it, inserted] = users.emplace(id, field);
    if (inserted) return absl::OkStatus();
    return absl::InvalidArgumentError(StrCat(field, ".id: ", Quoted(id), " is already the id of ", it->second));
  };
  for (size_t i = 0; i < scene.obstacles.size(); ++i) {
    if (auto s = claim(scene.obstacles[i].id, StrCat("obstacles[", i, "]")); !s.ok()) return s;
  }
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    if (auto s = claim(scene.objects[i].id, StrCat("objects[", i, "]")); !s.ok()) return s;
  }
  return absl::OkStatus();
}

absl::StatusOr<std::shared_ptr<const CollisionWorld>> CollisionWorld::Create(const robot::RobotModel& robot,
                                                                             const model::Scene& scene,
                                                                             const AllowedCollisionMatrix& acm) {
  if (auto s = model::ValidatePose(scene.robot_base, "robot_base"); !s.ok()) return s;
  auto data = std::make_unique<WorldData>(robot);
  data->base = model::ToIsometry(scene.robot_base);
  data->acm = acm;
  data->primitives = internal::RobotPrimitives(robot);
  if (auto s = AddStatics(scene, *data); !s.ok()) return s;
  ResolveAllowedPairs(*data);
  BuildBroadPhase(*data);
  return std::shared_ptr<const CollisionWorld>(new CollisionWorld(std::move(data)));
}

absl::StatusOr<std::shared_ptr<const CollisionWorld>> CollisionWorld::WithObjectAt(const std::string& object_id,
                                                                                   const model::Pose& pose) const {
  if (auto s = model::ValidatePose(pose, "pose"); !s.ok()) return s;
  const auto moved = std::find_if(data_->statics.begin(), data_->statics.end(), [&](const StaticEntity& e) {
    return e.entity.kind == EntityKind::kObject && e.entity.name == object_id;
  });
  if (moved == data_->statics.end()) return absl::NotFoundError(StrCat("object_id: no object ", Quoted(object_id)));
  auto data = std::make_unique<WorldData>(data_->robot);
  data->base = data_->base;
  data->acm = data_->acm;
  data->primitives = data_->primitives;
  data->self_pairs = data_->self_pairs;
  data->static_allowed = data_->static_allowed;
  data->statics.reserve(data_->statics.size());
  for (const StaticEntity& entity : data_->statics) data->statics.push_back(entity);  // the geometry is shared
  data->statics[moved->index].object.SetPose(model::ToIsometry(pose));
  BuildBroadPhase(*data);
  return std::shared_ptr<const CollisionWorld>(new CollisionWorld(std::move(data)));
}

CollisionWorld::CollisionWorld(std::unique_ptr<internal::WorldData> data) : data_(std::move(data)) {}
CollisionWorld::~CollisionWorld() = default;

const robot::RobotModel& CollisionWorld::robot() const { return data_->robot; }
const robot::Kinematics& CollisionWorld::kinematics() const { return data_->kinematics; }
const AllowedCollisionMatrix& CollisionWorld::acm() const { return data_->acm; }
const Eigen::Isometry3d& CollisionWorld::robot_base() const { return data_->base; }
int CollisionWorld::num_self_collision_pairs() const { return static_cast<int>(data_->self_pairs.size()); }

}  // namespace tandem::collision
