// tandem: command-line client of tandem-server. Readable tables by default, --json for scripts; exit codes
// in client/cli.h (0 ok, 1 call failed, 2 usage, 3 server unreachable, 4 unreadable input file).

#include <iostream>

#include "CLI/CLI.hpp"
#include "client/admin_commands.h"
#include "client/cli.h"
#include "client/exec_commands.h"
#include "client/hmi_command.h"
#include "client/plan_commands.h"
#include "client/robot_commands.h"
#include "client/scene_commands.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace {

// The health status of `service` ("": the server's overall readiness; "liveness": it runs).
int CheckHealth(const tandem::client::GlobalOptions& options, const std::string& service) {
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  grpc::health::v1::HealthCheckResponse response;
  auto stub = grpc::health::v1::Health::NewStub(tandem::client::Channel(options));
  const grpc::Status status = stub->Check(tandem::client::CallContext(options).get(), request, &response);
  if (!status.ok()) return tandem::client::ReportFailure("health", status, options);
  const bool serving = response.status() == grpc::health::v1::HealthCheckResponse::SERVING;
  if (options.json) {
    tandem::client::PrintJson(response);
  } else {
    std::cout << options.server << ": "
              << grpc::health::v1::HealthCheckResponse::ServingStatus_Name(response.status()) << "\n";
  }
  return serving ? tandem::client::kExitOk : tandem::client::kExitCallFailed;
}

}  // namespace

int main(int argc, char** argv) {
  tandem::client::GlobalOptions options;
  int exit_code = tandem::client::kExitOk;
  CLI::App app{"tandem: client of the Tandem planning service"};
  app.add_option("--server", options.server, "tandem-server address, host:port")
      ->envname("TANDEM_SERVER")
      ->capture_default_str();
  app.add_flag("--json", options.json, "print results as JSON (protobuf JSON mapping)");
  tandem::client::AddConnectionOptions(app, options);
  app.add_option("--timeout", options.timeout_s, "seconds to wait for each call")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.require_subcommand(1);
  // Global options may come after the subcommand too (`tandem scene list --json`).
  app.fallthrough();

  std::string health_service;
  CLI::App* health = app.add_subcommand("health", "check that the server is serving (ready)");
  health->add_option("--service", health_service, "a service's status instead of the overall one (e.g. liveness)");
  health->callback([&] { exit_code = CheckHealth(options, health_service); });
  tandem::client::AddSceneCommands(app, options, exit_code);
  tandem::client::AddRobotCommands(app, options, exit_code);
  tandem::client::AddPlanCommands(app, options, exit_code);
  tandem::client::AddExecCommands(app, options, exit_code);
  tandem::client::AddHmiCommand(app, options, exit_code);
  tandem::client::AddAdminCommands(app, options, exit_code);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return tandem::client::kExitUsage;
  }
  return exit_code;
}
