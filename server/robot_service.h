#pragma once
// RobotService: kinematics and collision queries on the cell's robot against the stored scene, for users
// debugging a cell. The collision world comes from the WorldCache; each call checks with its own
// CollisionChecker.

#include <memory>
#include <mutex>

#include "core/collision/collision_world.h"
#include "core/robot/inverse_kinematics.h"
#include "core/robot/robot_model.h"
#include "db/scene_store.h"
#include "server/access_control.h"
#include "server/world_cache.h"
#include "tandem/v1/robot.grpc.pb.h"

namespace tandem::server {

class RobotService final : public v1::RobotService::Service {
 public:
  RobotService(const robot::RobotModel& robot, std::shared_ptr<const robot::InverseKinematics> ik,
               db::SceneStore& store, WorldCache& worlds, const AccessControl& access)
      : robot_(robot), ik_(std::move(ik)), store_(store), worlds_(worlds), access_(access) {}

  grpc::Status GetRobotModel(grpc::ServerContext* context, const v1::GetRobotModelRequest* request,
                             v1::GetRobotModelResponse* response) override;
  grpc::Status ComputeFk(grpc::ServerContext* context, const v1::ComputeFkRequest* request,
                         v1::ComputeFkResponse* response) override;
  grpc::Status ComputeIk(grpc::ServerContext* context, const v1::ComputeIkRequest* request,
                         v1::ComputeIkResponse* response) override;
  grpc::Status CheckCollision(grpc::ServerContext* context, const v1::CheckCollisionRequest* request,
                              v1::CheckCollisionResponse* response) override;

 private:

  const robot::RobotModel& robot_;
  std::shared_ptr<const robot::InverseKinematics> ik_;
  db::SceneStore& store_;
  WorldCache& worlds_;
  const AccessControl& access_;
};

}  // namespace tandem::server
