#pragma once
// Test harness: runs the real tandem-server binary on a free loopback port with a database file in a
// fresh temporary directory, and runs the tandem CLI as a subprocess.

#include <sys/types.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <grpcpp/grpcpp.h>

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

 private:
  ServerProcess(pid_t pid, int port, std::filesystem::path log_file);
  pid_t pid_;
  int port_;
  std::filesystem::path log_file_;
  std::shared_ptr<grpc::Channel> channel_;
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

}  // namespace tandem::testing
