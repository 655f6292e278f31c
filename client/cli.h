#pragma once
// What every `tandem` command shares: the global options, the channel, exit codes and error reporting.

#include <google/protobuf/message.h>
#include <grpcpp/grpcpp.h>

#include "CLI/CLI.hpp"

#include <memory>
#include <string>
#include <string_view>

namespace tandem::client {

// Exit codes scripts can test.
enum ExitCode : int {
  kExitOk = 0,
  kExitCallFailed = 1,   // the server answered with an error status
  kExitUsage = 2,        // bad command line
  kExitUnreachable = 3,  // no server at the address (or it did not answer in time)
  kExitInputError = 4,   // a local file could not be read
};

struct GlobalOptions {
  std::string server = "127.0.0.1:50051";
  bool json = false;
  double timeout_s = 10.0;
  std::string token;   // sent as `authorization: Bearer <token>` on every call (--token, TANDEM_TOKEN)
  std::string tls_ca;  // TLS to the server, verified against this CA's PEM (--tls-ca, TANDEM_TLS_CA)
};

// Adds --token and --tls-ca (and their environment variables) to `app`.
void AddConnectionOptions(CLI::App& app, GlobalOptions& options);

// The channel to the server, created on first use.
std::shared_ptr<grpc::Channel> Channel(const GlobalOptions& options);
// A client context carrying the call deadline.
std::unique_ptr<grpc::ClientContext> CallContext(const GlobalOptions& options);
// Prints one line to stderr ("tandem: <what> failed: CODE: message", or that the server is unreachable)
// and returns the exit code for it.
int ReportFailure(std::string_view what, const grpc::Status& status, const GlobalOptions& options);
// Prints a message as JSON (protobuf JSON mapping, fields with default values included).
void PrintJson(const google::protobuf::Message& message);

}  // namespace tandem::client
