#include "server/request_logging.h"

#include "core/common/quote.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstddef>
#include <string>

namespace tandem::server {
namespace {

constexpr std::size_t kMaxLoggedMessage = 1000;

const char* CodeName(grpc::StatusCode code) {
  static constexpr const char* kNames[] = {
      "OK",           "CANCELLED",        "UNKNOWN",        "INVALID_ARGUMENT",   "DEADLINE_EXCEEDED",
      "NOT_FOUND",    "ALREADY_EXISTS",   "PERMISSION_DENIED", "RESOURCE_EXHAUSTED", "FAILED_PRECONDITION",
      "ABORTED",      "OUT_OF_RANGE",     "UNIMPLEMENTED",  "INTERNAL",           "UNAVAILABLE",
      "DATA_LOSS",    "UNAUTHENTICATED"};
  const int index = static_cast<int>(code);
  return index >= 0 && index < static_cast<int>(std::size(kNames)) ? kNames[index] : "UNKNOWN";
}

class RequestLogging final : public grpc::experimental::Interceptor {
 public:
  explicit RequestLogging(grpc::experimental::ServerRpcInfo* info)
      : method_(info->method()), start_(std::chrono::steady_clock::now()) {}

  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(grpc::experimental::InterceptionHookPoints::PRE_SEND_STATUS)) {
      const grpc::Status status = methods->GetSendStatus();
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
      if (status.ok()) {
        spdlog::info("{} {} {:.2f} ms", method_, CodeName(status.error_code()), ms);
      } else {
        // Messages quote what callers sent: escaped and cut short, a log line stays one line of ours.
        spdlog::warn("{} {} {:.2f} ms: {}", method_, CodeName(status.error_code()), ms,
                     Escaped(status.error_message(), kMaxLoggedMessage, /*quotes=*/false));
      }
    }
    methods->Proceed();
  }

 private:
  std::string method_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace

grpc::experimental::Interceptor* RequestLoggingFactory::CreateServerInterceptor(
    grpc::experimental::ServerRpcInfo* info) {
  return new RequestLogging(info);
}

}  // namespace tandem::server
