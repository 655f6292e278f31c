#include "server/request_logging.h"

#include "absl/status/status.h"

#include "core/common/quote.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstddef>
#include <string>

namespace tandem::server {
namespace {

constexpr std::size_t kMaxLoggedMessage = 1000;

// gRPC's and Abseil's canonical codes share their numbers and names.
std::string CodeName(grpc::StatusCode code) { return absl::StatusCodeToString(static_cast<absl::StatusCode>(code)); }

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
