#include "server/access_service.h"

namespace tandem::server {
namespace {

v1::CallerRole ToProto(Role role) {
  switch (role) {
    case Role::kNone: return v1::CALLER_ROLE_NONE;
    case Role::kViewer: return v1::CALLER_ROLE_VIEWER;
    case Role::kOperator: return v1::CALLER_ROLE_OPERATOR;
    case Role::kAdmin: return v1::CALLER_ROLE_ADMIN;
  }
  return v1::CALLER_ROLE_UNSPECIFIED;
}

}  // namespace

grpc::Status AccessService::GetCaller(grpc::ServerContext* context, const v1::GetCallerRequest*,
                                      v1::GetCallerResponse* response) {
  Caller caller;
  if (grpc::Status refused = access_.Recognize(*context, &caller); !refused.ok()) return refused;
  response->set_role(ToProto(caller.role));
  response->set_name(caller.name);
  if (caller.workers) {
    for (const std::string& worker : *caller.workers) response->add_workers(worker);
  }
  response->set_access_control(access_.enabled());
  return grpc::Status::OK;
}

}  // namespace tandem::server
