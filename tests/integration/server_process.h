#pragma once
// Test harness: runs the real tandem-server binary on a free loopback port with a database file in a
// fresh temporary directory, and runs the tandem CLI as a subprocess.

#include <sys/types.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "tandem/v1/execution.grpc.pb.h"
#include "tandem/v1/scene.grpc.pb.h"

namespace tandem::testing {

// A temporary directory removed with everything in it when the object dies.
class TemporaryDirectory {
 public:
  TemporaryDirectory();
  ~TemporaryDirectory();
  TemporaryDirectory(const TemporaryDirectory&) = delete;
  TemporaryDirectory& operator=(const TemporaryDirectory&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

class ServerProcess {
 public:
  // Starts tandem-server with --db `database` on 127.0.0.1:0 and waits (up to 20 s) until it writes its
  // port file. Its log goes to `log_file`. Aborts the test (ADD_FAILURE + nullptr) when it does not start.
  static std::unique_ptr<ServerProcess> Start(const std::filesystem::path& database,
                                              const std::filesystem::path& log_file,
                                              const std::vector<std::string>& extra_arguments = {});
  ~ServerProcess();

  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  std::shared_ptr<grpc::Channel> channel() const { return channel_; }
  // Closes channel() and sends SIGTERM, then waits up to `timeout_s`; returns the exit status (-1 if it had
  // to be killed).
  int Stop(double timeout_s = 15.0);
  // SIGKILL, as a crash or an operator's kill -9 would.
  void Kill();
  std::string Log() const;
  pid_t pid() const { return pid_; }

 private:
  ServerProcess(pid_t pid, int port, std::filesystem::path log_file);
  pid_t pid_;
  int port_;
  std::filesystem::path log_file_;
  std::shared_ptr<grpc::Channel> channel_;
};

// A caller's process beside the server (tandem-web, tandem-cell), started in the background; SIGTERM then
// SIGKILL when it goes out of scope.
class BackgroundProcess {
 public:
  // Spawns `argv` (argv[0] the binary) with stdout and stderr to `log_file`; nullptr (and ADD_FAILURE)
  // when it cannot be spawned.
  static std::unique_ptr<BackgroundProcess> Start(const std::vector<std::string>& argv,
                                                  const std::filesystem::path& log_file);
  ~BackgroundProcess();
  // The port the process wrote to `port_file` (its --port-file), waiting up to 20 s; -1 (and ADD_FAILURE
  // with its log) when it did not, or it ended.
  int WaitForPort(const std::filesystem::path& port_file) const;
  // True while it runs.
  bool Running() const;
  std::string Log() const;

 private:
  BackgroundProcess(pid_t pid, std::filesystem::path log_file) : pid_(pid), log_file_(std::move(log_file)) {}
  // Reaps it if it ended (once: a reaped pid is never waited for or signalled again).
  bool Ended() const;
  pid_t pid_;
  std::filesystem::path log_file_;
  mutable bool ended_ = false;
};

struct CommandResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

// Runs `binary` with `arguments` (and extra environment entries "NAME=value") to its end (at most 60 s),
// capturing its output; `input` is its standard input.
CommandResult Run(const std::string& binary, const std::vector<std::string>& arguments,
                  const std::vector<std::string>& environment = {}, const std::string& input = {});
// Run() of the tandem CLI.
inline CommandResult RunCli(const std::vector<std::string>& arguments,
                            const std::vector<std::string>& environment = {}, const std::string& input = {}) {
  return Run(TANDEM_CLI_BIN, arguments, environment, input);
}

// The content of a file under data/, e.g. "scenes/mosaic-50.json".
std::string ReadDataFile(const std::string& relative_path);

// A client call's context whose deadline is `seconds` from now.
std::unique_ptr<grpc::ClientContext> CallContext(double seconds);

// Imports the scene file data/<relative_path> (e.g. "scenes/mosaic-9.json") over `channel`; the call's status.
grpc::Status ImportDataScene(const std::shared_ptr<grpc::Channel>& channel, const std::string& relative_path,
                             v1::ImportSceneResponse* response = nullptr);

// Starts an execution of the stored mosaic's optimized plan with `seed` on `clock` over `channel`.
grpc::Status StartMosaicExecution(const std::shared_ptr<grpc::Channel>& channel, std::uint64_t seed, v1::ClockMode clock,
                                  v1::StartExecutionResponse* response);

// The integration tests' fixture: the real server on a fresh database file in a fresh directory, per test.
class ServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = ServerProcess::Start(directory_.path() / "tandem.db", directory_.path() / "server.log");
    ASSERT_NE(server_, nullptr);
  }

  TemporaryDirectory directory_;
  std::unique_ptr<ServerProcess> server_;
};

}  // namespace tandem::testing
