#pragma once
// AccessService: tells a caller who the server takes it for (its role, name and workers), so that a front
// end offers only what the caller may do. It grants nothing; every other service still asks AccessControl.

#include "server/access_control.h"
#include "tandem/v1/access.grpc.pb.h"

namespace tandem::server {

class AccessService final : public v1::AccessService::Service {
 public:
  explicit AccessService(const AccessControl& access) : access_(access) {}

  grpc::Status GetCaller(grpc::ServerContext* context, const v1::GetCallerRequest* request,
                         v1::GetCallerResponse* response) override;

 private:
  const AccessControl& access_;
};

}  // namespace tandem::server
