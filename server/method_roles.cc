#include "server/method_roles.h"

namespace tandem::server {

const std::map<std::string, Role, std::less<>>& MethodRoles() {
  static const auto* const roles = new std::map<std::string, Role, std::less<>>{
      // Scene: reading it is a viewer's; reporting what moves in the cell an operator's; editing it an admin's.
      {"/tandem.v1.SceneService/ImportScene", Role::kAdmin},
      {"/tandem.v1.SceneService/GetScene", Role::kViewer},
      {"/tandem.v1.SceneService/ListObjects", Role::kViewer},
      {"/tandem.v1.SceneService/GetObject", Role::kViewer},
      {"/tandem.v1.SceneService/CreateObject", Role::kAdmin},
      {"/tandem.v1.SceneService/UpdateObject", Role::kOperator},
      {"/tandem.v1.SceneService/DeleteObject", Role::kAdmin},
      {"/tandem.v1.SceneService/ListSlots", Role::kViewer},
      {"/tandem.v1.SceneService/GetSlot", Role::kViewer},
      {"/tandem.v1.SceneService/CreateSlot", Role::kAdmin},
      {"/tandem.v1.SceneService/UpdateSlot", Role::kAdmin},
      {"/tandem.v1.SceneService/DeleteSlot", Role::kAdmin},
      {"/tandem.v1.SceneService/SetRobotConfiguration", Role::kOperator},
      {"/tandem.v1.SceneService/SetHumanState", Role::kOperator},
      {"/tandem.v1.SceneService/WatchScene", Role::kViewer},
      {"/tandem.v1.SceneService/BackupDatabase", Role::kAdmin},
      // Planning costs the cell's compute: an operator's.
      {"/tandem.v1.PlannerService/PlanProcess", Role::kOperator},
      {"/tandem.v1.PlannerService/PlanAction", Role::kOperator},
      {"/tandem.v1.PlannerService/EstimateDurations", Role::kOperator},
      {"/tandem.v1.RobotService/GetRobotModel", Role::kViewer},
      {"/tandem.v1.RobotService/ComputeFk", Role::kViewer},
      {"/tandem.v1.RobotService/ComputeIk", Role::kViewer},
      {"/tandem.v1.RobotService/CheckCollision", Role::kViewer},
      // Executions move the cell: running them, and being one of its workers, is an operator's.
      {"/tandem.v1.ExecutionService/StartExecution", Role::kOperator},
      {"/tandem.v1.ExecutionService/ConnectWorker", Role::kOperator},
      {"/tandem.v1.ExecutionService/WatchExecution", Role::kViewer},
      {"/tandem.v1.ExecutionService/GetExecution", Role::kViewer},
      {"/tandem.v1.ExecutionService/ListExecutions", Role::kViewer},
      {"/tandem.v1.ExecutionService/CancelExecution", Role::kOperator},
      {"/tandem.v1.ExecutionService/ResumeExecution", Role::kOperator},
      // Anyone may ask who they are (a front end offers only what its caller may do).
      {"/tandem.v1.AccessService/GetCaller", Role::kNone},
  };
  return *roles;
}

std::optional<Role> RequiredRole(std::string_view full_method) {
  const auto& roles = MethodRoles();
  if (auto found = roles.find(full_method); found != roles.end()) return found->second;
  return std::nullopt;
}

}  // namespace tandem::server
