#include "client/cli.h"

#include <google/protobuf/util/json_util.h>

#include <chrono>
#include <iostream>

#include "absl/status/status.h"

namespace tandem::client {

std::shared_ptr<grpc::Channel> Channel(const GlobalOptions& options) {
  static std::shared_ptr<grpc::Channel> channel;
  if (!channel) {
    grpc::ChannelArguments arguments;
    arguments.SetMaxReceiveMessageSize(64 * 1024 * 1024);
    channel = grpc::CreateCustomChannel(options.server, grpc::InsecureChannelCredentials(), arguments);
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
