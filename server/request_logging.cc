#include "server/request_logging.h"

#include <grpcpp/server_context.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "core/common/stopwatch.h"
#include "server/call_log.h"

namespace tandem::server {
namespace {

constexpr char kRequestIdKey[] = "x-request-id";
constexpr std::size_t kMaxRequestIdLength = 64;

// gRPC's and Abseil's canonical codes share their numbers and names.
std::string CodeName(grpc::StatusCode code) { return absl::StatusCodeToString(static_cast<absl::StatusCode>(code)); }

bool UsableRequestId(std::string_view id) {
  if (id.empty() || id.size() > kMaxRequestIdLength) return false;
  for (const char c : id) {
    const bool allowed = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
                         c == '_' || c == ':' || c == '-';
    if (!allowed) return false;
  }
  return true;
}

// This process's random prefix and a counter: unique across restarts and replicas without coordination.
std::string NewRequestId() {
  static const std::uint32_t prefix = std::random_device{}();
  static std::atomic<std::uint64_t> counter{0};
  char id[32];
  std::snprintf(id, sizeof id, "%08x-%06llx", prefix, static_cast<unsigned long long>(++counter));
  return id;
}

class RequestLogging final : public grpc::experimental::Interceptor {
 public:
  RequestLogging(grpc::experimental::ServerRpcInfo* info, const AccessControl& access, Metrics* metrics)
      : info_(info), access_(access), metrics_(metrics), start_(std::chrono::steady_clock::now()) {}

  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    using grpc::experimental::InterceptionHookPoints;
    if (methods->QueryInterceptionHookPoint(InterceptionHookPoints::POST_RECV_INITIAL_METADATA)) {
      const auto* metadata = methods->GetRecvInitialMetadata();
      if (const auto it = metadata->find(kRequestIdKey); it != metadata->end()) {
        const std::string_view sent(it->second.data(), it->second.size());
        if (UsableRequestId(sent)) request_id_ = std::string(sent);
      }
      if (request_id_.empty()) request_id_ = NewRequestId();
    }
    if (methods->QueryInterceptionHookPoint(InterceptionHookPoints::PRE_SEND_INITIAL_METADATA)) {
      methods->GetSendInitialMetadata()->emplace(kRequestIdKey, RequestId());
    }
    if (methods->QueryInterceptionHookPoint(InterceptionHookPoints::PRE_SEND_STATUS)) {
      const grpc::Status status = methods->GetSendStatus();
      const double seconds = SecondsSince(start_);
      CallRecord record;
      record.request_id = RequestId();
      record.method = info_->method();
      record.code = CodeName(status.error_code());
      record.latency_ms = seconds * 1000;
      if (const grpc::ServerContextBase* context = info_->server_context(); context != nullptr) {
        record.peer = context->peer();
        const Caller caller = access_.Identify(*context);
        record.role = std::string(ToString(caller.role));
        record.caller = caller.name;
      }
      if (!status.ok()) record.message = status.error_message();
      LogCall(record);
      if (metrics_ != nullptr) metrics_->RecordCall(record.method, record.code, seconds);
    }
    methods->Proceed();
  }

 private:
  const std::string& RequestId() {
    if (request_id_.empty()) request_id_ = NewRequestId();
    return request_id_;
  }

  grpc::experimental::ServerRpcInfo* info_;
  const AccessControl& access_;
  Metrics* metrics_;
  std::string request_id_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace

grpc::experimental::Interceptor* RequestLoggingFactory::CreateServerInterceptor(
    grpc::experimental::ServerRpcInfo* info) {
  return new RequestLogging(info, access_, metrics_);
}

}  // namespace tandem::server
