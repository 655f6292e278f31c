#include "client/cli.h"

#include <google/protobuf/util/json_util.h>

#include <grpcpp/support/client_interceptor.h>

#include <chrono>
#include <fstream>
#include <iostream>
#include <sstream>
#include <vector>

#include "absl/status/status.h"

namespace tandem::client {

namespace {

// Puts the caller's bearer token on every call of the channel, so that no call site can forget it (and
// over plaintext loopback too, where gRPC sends no call credentials).
class BearerToken final : public grpc::experimental::Interceptor {
 public:
  explicit BearerToken(std::string header) : header_(std::move(header)) {}
  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(grpc::experimental::InterceptionHookPoints::PRE_SEND_INITIAL_METADATA)) {
      methods->GetSendInitialMetadata()->insert({"authorization", header_});
    }
    methods->Proceed();
  }

 private:
  std::string header_;
};

class BearerTokenFactory final : public grpc::experimental::ClientInterceptorFactoryInterface {
 public:
  explicit BearerTokenFactory(std::string token) : header_("Bearer " + std::move(token)) {}
  grpc::experimental::Interceptor* CreateClientInterceptor(grpc::experimental::ClientRpcInfo*) override {
    return new BearerToken(header_);
  }

 private:
  std::string header_;
};

}  // namespace

void AddConnectionOptions(CLI::App& app, GlobalOptions& options) {
  app.add_option("--token", options.token, "bearer token of the caller's role (viewer, operator, admin)")
      ->envname("TANDEM_TOKEN");
  app.add_option("--tls-ca", options.tls_ca, "connect with TLS, verifying the server against this CA (PEM file)")
      ->envname("TANDEM_TLS_CA")
      ->check(CLI::ExistingFile);
}

std::shared_ptr<grpc::Channel> Channel(const GlobalOptions& options) {
  static std::shared_ptr<grpc::Channel> channel;
  if (!channel) {
    grpc::ChannelArguments arguments;
    arguments.SetMaxReceiveMessageSize(64 * 1024 * 1024);
    // Back within a second or two of a server that restarts (gRPC's default backoff grows to 120 s): a
    // long-running caller (tandem-web, tandem-cell) must not sit out a restart for tens of seconds.
    arguments.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, 250);
    arguments.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, 250);
    arguments.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 2000);
    std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials();
    if (!options.tls_ca.empty()) {
      std::ifstream in(options.tls_ca);
      std::stringstream pem;
      pem << in.rdbuf();
      grpc::SslCredentialsOptions ssl;
      ssl.pem_root_certs = pem.str();
      credentials = grpc::SslCredentials(ssl);
    }
    std::vector<std::unique_ptr<grpc::experimental::ClientInterceptorFactoryInterface>> interceptors;
    if (!options.token.empty()) interceptors.push_back(std::make_unique<BearerTokenFactory>(options.token));
    channel = grpc::experimental::CreateCustomChannelWithInterceptors(options.server, credentials, arguments,
                                                                      std::move(interceptors));
  }
  return channel;
}

std::unique_ptr<grpc::ClientContext> CallContext(const GlobalOptions& options) {
  auto context = std::make_unique<grpc::ClientContext>();
  context->set_deadline(std::chrono::system_clock::now() +
                        std::chrono::milliseconds(static_cast<int64_t>(options.timeout_s * 1000)));
  return context;
}

int ReportFailure(std::string_view what, const grpc::Status& status, const GlobalOptions& options) {
  // gRPC's and Abseil's canonical codes share their numbers and names.
  const std::string name = absl::StatusCodeToString(static_cast<absl::StatusCode>(status.error_code()));
  if (status.error_code() == grpc::StatusCode::UNAVAILABLE) {
    std::cerr << "tandem: cannot reach tandem-server at " << options.server << " (" << status.error_message()
              << "); is it running? (--server ADDR or TANDEM_SERVER)\n";
    return kExitUnreachable;
  }
  // The client's own deadline says "Deadline Exceeded"; a server's DEADLINE_EXCEEDED explains itself.
  if (status.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED && status.error_message() == "Deadline Exceeded") {
    std::cerr << "tandem: " << what << ": no answer from " << options.server << " within " << options.timeout_s
              << " s (--timeout)\n";
    return kExitUnreachable;
  }
  std::cerr << "tandem: " << what << " failed: " << name << ": " << status.error_message() << "\n";
  return kExitCallFailed;
}

void PrintJson(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = false;
  std::string json;
  if (!google::protobuf::util::MessageToJsonString(message, &json, options).ok()) json = "{}";
  std::cout << json;
  if (json.empty() || json.back() != '\n') std::cout << '\n';
}

}  // namespace tandem::client
