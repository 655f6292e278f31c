#pragma once
// A server interceptor that ends every call with one log record (CallRecord: request id, method, peer,
// role, status code, latency, and the status message when the call failed) and counts it in Metrics.
// The request id is the caller's `x-request-id` when it sends a usable one (1-64 characters of letters,
// digits and . _ : -), else one the server makes; the call's initial metadata carries it back.

#include <grpcpp/support/server_interceptor.h>

#include "server/access_control.h"
#include "server/metrics.h"

namespace tandem::server {

class RequestLoggingFactory final : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  // `metrics` may be null (not counted).
  RequestLoggingFactory(const AccessControl& access, Metrics* metrics) : access_(access), metrics_(metrics) {}
  grpc::experimental::Interceptor* CreateServerInterceptor(grpc::experimental::ServerRpcInfo* info) override;

 private:
  const AccessControl& access_;
  Metrics* metrics_;
};

}  // namespace tandem::server
