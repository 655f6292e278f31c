#include "server/robot_service.h"

#include <algorithm>
#include <cmath>

#include "core/collision/collision_checker.h"
#include "core/common/str_cat.h"
#include "core/model/eigen_pose.h"
#include "core/model/scene_validation.h"
#include "core/robot/tool_pose.h"
#include "server/grpc_status.h"
#include "server/joint_vector.h"
#include "proto/convert/scene_convert.h"

namespace tandem::server {

using convert::FromProto;
using convert::ToProto;
namespace {

constexpr int kDefaultMaxSolutions = 1000;
constexpr double kDefaultTrackResolution = 0.05;

v1::JointType ToProto(robot::JointType type) {
  switch (type) {
    case robot::JointType::kRevolute:
      return v1::JOINT_TYPE_REVOLUTE;
    case robot::JointType::kContinuous:
      return v1::JOINT_TYPE_CONTINUOUS;
    case robot::JointType::kPrismatic:
      return v1::JOINT_TYPE_PRISMATIC;
  }
  return v1::JOINT_TYPE_UNSPECIFIED;
}

v1::RobotConfiguration Configuration(const std::vector<std::string>& names, const std::vector<double>& q) {
  v1::RobotConfiguration out;
  for (const auto& name : names) out.add_joint_names(name);
  for (double value : q) out.add_positions(value);
  return out;
}

void AddContacts(const std::vector<collision::Contact>& contacts, google::protobuf::RepeatedPtrField<v1::Contact>* out) {
  for (const auto& contact : contacts) {
    auto* c = out->Add();
    c->set_link(contact.robot.name);
    c->set_other(contact.other.name);
    c->set_depth_m(contact.penetration_depth);
  }
}

}  // namespace

grpc::Status RobotService::GetRobotModel(grpc::ServerContext* context, const v1::GetRobotModelRequest*,
                                         v1::GetRobotModelResponse* response) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.RobotService/GetRobotModel"); !denied.ok()) return denied;
  response->set_name(robot_.name());
  for (const auto& joint : robot_.joints()) {
    auto* j = response->add_joints();
    j->set_name(joint.name);
    j->set_type(ToProto(joint.type));
    j->set_lower_limit(joint.limits.lower);
    j->set_upper_limit(joint.limits.upper);
    j->set_velocity_limit(joint.limits.velocity);
  }
  response->set_tool_link(robot_.tip_link());
  response->set_analytic_ik(ik_->method() == robot::IkMethod::kAnalytic);
  return grpc::Status::OK;
}

grpc::Status RobotService::ComputeFk(grpc::ServerContext* context, const v1::ComputeFkRequest* request,
                                     v1::ComputeFkResponse* response) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.RobotService/ComputeFk"); !denied.ok()) return denied;
  auto q = JointVectorFromProto(robot_, request->configuration(), "configuration");
  if (!q.ok()) return ToGrpcStatus(q.status());
  auto scene = store_.GetScene();
  if (!scene.ok()) return ToGrpcStatus(scene.status());
  const Eigen::Isometry3d base = model::ToIsometry(scene->robot_base);
  const auto& kinematics = ik_->kinematics();
  response->mutable_tool()->set_link(robot_.tip_link());
  *response->mutable_tool()->mutable_pose() = ToProto(model::ToPose(base * kinematics.TipPose(*q)));
  if (request->all_links()) {
    std::vector<Eigen::Isometry3d> poses(static_cast<size_t>(kinematics.num_links()));
    kinematics.LinkPoses(*q, poses);
    for (size_t i = 0; i < poses.size(); ++i) {
      auto* link = response->add_links();
      link->set_link(robot_.links()[i].name);
      *link->mutable_pose() = ToProto(model::ToPose(base * poses[i]));
    }
  }
  return grpc::Status::OK;
}

grpc::Status RobotService::ComputeIk(grpc::ServerContext* context, const v1::ComputeIkRequest* request,
                                     v1::ComputeIkResponse* response) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.RobotService/ComputeIk"); !denied.ok()) return denied;
  auto scene = store_.GetScene();
  if (!scene.ok()) return ToGrpcStatus(scene.status());
  if (!std::isfinite(request->yaw_rad())) {
    return {grpc::StatusCode::INVALID_ARGUMENT, StrCat("yaw_rad: ", request->yaw_rad(), " is not finite")};
  }
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  std::vector<std::string> allowed;  // the object being grasped touches the gripper by design
  switch (request->target_case()) {
    case v1::ComputeIkRequest::kPose: {
      const model::Pose pose = FromProto(request->pose());
      if (auto s = model::ValidatePose(pose, "pose"); !s.ok()) return ToGrpcStatus(s);
      tool = model::ToIsometry(pose);
      break;
    }
    case v1::ComputeIkRequest::kSlotLabel: {
      auto slot = store_.GetSlot(request->slot_label());
      if (!slot.ok()) return ToGrpcStatus(slot.status());
      tool = robot::TopDownToolPose(model::ToIsometry(slot->pose).translation(), request->yaw_rad());
      break;
    }
    case v1::ComputeIkRequest::kObjectId: {
      auto object = store_.GetObject(request->object_id());
      if (!object.ok()) return ToGrpcStatus(object.status());
      tool = robot::TopDownToolPose(model::ToIsometry(object->pose).translation(), request->yaw_rad());
      allowed.push_back(object->id);
      break;
    }
    case v1::ComputeIkRequest::TARGET_NOT_SET:
      return {grpc::StatusCode::INVALID_ARGUMENT, "target: set pose, slot_label or object_id"};
  }
  const double resolution = request->track_resolution_m() == 0.0 ? kDefaultTrackResolution : request->track_resolution_m();
  if (!(resolution >= 0.001 && resolution <= 10.0)) {
    return {grpc::StatusCode::INVALID_ARGUMENT, StrCat("track_resolution_m: ", request->track_resolution_m(),
                                                       " must be in [0.001, 10] m")};
  }
  const int max_solutions = request->max_solutions() == 0 ? kDefaultMaxSolutions : request->max_solutions();
  if (max_solutions < 0) {
    return {grpc::StatusCode::INVALID_ARGUMENT, StrCat("max_solutions: ", request->max_solutions(), " must be >= 0")};
  }
  robot::IkOptions options;
  options.track_resolution = resolution;
  const Eigen::Isometry3d base = model::ToIsometry(scene->robot_base);
  auto solved = ik_->Solve(base.inverse() * tool, options);
  if (!solved.ok()) return ToGrpcStatus(solved.status());
  auto world = worlds_.World(*scene);
  if (!world.ok()) return ToGrpcStatus(world.status());
  collision::CollisionChecker checker(*world);
  if (auto s = checker.SetAllowedObjects(allowed); !s.ok()) return ToGrpcStatus(s);

  const std::vector<std::string> names = robot_.joint_names();
  std::vector<v1::IkSolution> free;
  std::vector<v1::IkSolution> colliding;
  for (const auto& q : solved->solutions) {
    if (context->IsCancelled()) return {grpc::StatusCode::CANCELLED, "ComputeIk cancelled by the caller"};
    v1::IkSolution solution;
    *solution.mutable_configuration() = Configuration(names, q);
    const std::vector<collision::Contact> contacts = checker.Contacts(q);
    solution.set_in_collision(!contacts.empty());
    AddContacts(contacts, solution.mutable_contacts());
    (contacts.empty() ? free : colliding).push_back(std::move(solution));
  }
  *response->mutable_tool_pose() = ToProto(model::ToPose(tool));
  response->set_total_solutions(static_cast<int>(free.size() + colliding.size()));
  response->set_collision_free_solutions(static_cast<int>(free.size()));
  for (auto* group : {&free, &colliding}) {
    for (auto& solution : *group) {
      if (response->solutions_size() >= max_solutions) break;
      *response->add_solutions() = std::move(solution);
    }
  }
  return grpc::Status::OK;
}

grpc::Status RobotService::CheckCollision(grpc::ServerContext* context, const v1::CheckCollisionRequest* request,
                                          v1::CheckCollisionResponse* response) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.RobotService/CheckCollision"); !denied.ok()) return denied;
  auto scene = store_.GetScene();
  if (!scene.ok()) return ToGrpcStatus(scene.status());
  v1::RobotConfiguration configuration = request->configuration();
  const bool stored = !request->has_configuration();
  if (stored) configuration = ToProto(scene->robot);
  auto q = JointVectorFromProto(robot_, configuration, stored ? "stored robot configuration" : "configuration");
  if (!q.ok()) return ToGrpcStatus(q.status());
  auto world = worlds_.World(*scene);
  if (!world.ok()) return ToGrpcStatus(world.status());
  collision::CollisionChecker checker(*world);
  const std::vector<collision::Contact> contacts = checker.Contacts(*q);
  response->set_in_collision(!contacts.empty());
  AddContacts(contacts, response->mutable_contacts());
  const collision::DistanceResult distance = checker.Distance(*q);
  const collision::Clearance& nearest = distance.environment.distance <= distance.human.distance ? distance.environment
                                                                                                 : distance.human;
  response->set_min_distance_m(contacts.empty() && std::isfinite(nearest.distance) ? nearest.distance : 0.0);
  response->set_closest_link(nearest.robot.name);
  response->set_closest_other(nearest.other.name);
  return grpc::Status::OK;
}

}  // namespace tandem::server
