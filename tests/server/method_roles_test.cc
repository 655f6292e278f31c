// The one method->role table against the API itself: every method of every tandem.v1 service has its role,
// the table names no method the API lacks, and Require refuses a method the table does not name.

#include "server/method_roles.h"

#include <gtest/gtest.h>

#include <google/protobuf/descriptor.h>

#include <set>
#include <string>

#include "tandem/v1/access.grpc.pb.h"
#include "tandem/v1/execution.grpc.pb.h"
#include "tandem/v1/planner.grpc.pb.h"
#include "tandem/v1/robot.grpc.pb.h"
#include "tandem/v1/scene.grpc.pb.h"

namespace tandem::server {
namespace {

// Every method of every service the API's files declare (each file reached through one of its messages,
// which links its descriptors in).
std::set<std::string> ApiMethods() {
  std::set<std::string> methods;
  for (const google::protobuf::FileDescriptor* file :
       {v1::ImportSceneRequest::descriptor()->file(), v1::PlanProcessRequest::descriptor()->file(),
        v1::ComputeFkRequest::descriptor()->file(), v1::StartExecutionRequest::descriptor()->file(),
        v1::GetCallerRequest::descriptor()->file()}) {
    for (int s = 0; s < file->service_count(); ++s) {
      const google::protobuf::ServiceDescriptor* service = file->service(s);
      for (int m = 0; m < service->method_count(); ++m) {
        methods.insert("/" + std::string(service->full_name()) + "/" + std::string(service->method(m)->name()));
      }
    }
  }
  return methods;
}

TEST(MethodRoles, TheTableNamesEveryMethodOfTheApiAndNoOther) {
  const std::set<std::string> api = ApiMethods();
  ASSERT_GE(api.size(), 30u);
  for (const std::string& method : api) EXPECT_TRUE(RequiredRole(method).has_value()) << method << " has no role";
  for (const auto& [method, role] : MethodRoles()) EXPECT_TRUE(api.count(method)) << method << " is not in the API";
}

TEST(MethodRoles, EditingTheSceneIsAnAdminsReadingItAViewersAndAskingAnyones) {
  EXPECT_EQ(RequiredRole("/tandem.v1.SceneService/ImportScene"), Role::kAdmin);
  EXPECT_EQ(RequiredRole("/tandem.v1.SceneService/GetScene"), Role::kViewer);
  EXPECT_EQ(RequiredRole("/tandem.v1.ExecutionService/ConnectWorker"), Role::kOperator);
  EXPECT_EQ(RequiredRole("/tandem.v1.AccessService/GetCaller"), Role::kNone);
  EXPECT_EQ(RequiredRole("/tandem.v1.SceneService/DropDatabase"), std::nullopt);
}

TEST(MethodRoles, AMethodTheTableDoesNotNameIsRefusedEvenWithAccessControlOff) {
  const AccessControl off;
  grpc::ServerContext context;
  EXPECT_TRUE(off.Require(context, "/tandem.v1.SceneService/GetScene").ok());
  const grpc::Status refused = off.Require(context, "/tandem.v1.SceneService/DropDatabase");
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_NE(refused.error_message().find("DropDatabase is in no role table"), std::string::npos) << refused.error_message();
}

}  // namespace
}  // namespace tandem::server
