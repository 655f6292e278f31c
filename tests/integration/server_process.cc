#include "tests/integration/server_process.h"

#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

extern char** environ;

namespace tandem::testing {
namespace {

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream content;
  content << in.rdbuf();
  return content.str();
}

// posix_spawn with stdout/stderr redirected to files; returns the pid or -1.
pid_t Spawn(const std::vector<std::string>& argv, const std::vector<std::string>& extra_environment,
            const std::filesystem::path& out, const std::filesystem::path& err,
            const std::filesystem::path& in = "/dev/null") {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  std::vector<std::string> environment_strings(extra_environment);
  for (char** e = environ; *e; ++e) environment_strings.emplace_back(*e);
  std::vector<char*> environment;
  for (auto& e : environment_strings) environment.push_back(e.data());
  environment.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, in.c_str(), O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  pid_t pid = -1;
  const int error = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environment.data());
  posix_spawn_file_actions_destroy(&actions);
  return error == 0 ? pid : -1;
}

// Waits for `pid` up to `timeout_s`; the exit status, or nullopt while it still runs.
std::optional<int> WaitFor(pid_t pid, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) {
      return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    if (std::chrono::steady_clock::now() > deadline) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

// The port `pid` wrote to `port_file` (its --port-file), waiting up to 20 s; nullopt when it did not, with
// `*ended` set when that is because the process ended (it is reaped then).
std::optional<int> PortWhenWritten(pid_t pid, const std::filesystem::path& port_file, bool* ended) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!std::filesystem::exists(port_file)) {
    if (WaitFor(pid, 0.0)) {
      *ended = true;
      return std::nullopt;
    }
    if (std::chrono::steady_clock::now() > deadline) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return std::stoi(ReadFile(port_file));
}

}  // namespace

TemporaryDirectory::TemporaryDirectory() {
  std::random_device seed;
  path_ = std::filesystem::temp_directory_path() / ("tandem-test-" + std::to_string(getpid()) + "-" +
                                                    std::to_string(std::mt19937_64(seed())() % 1000000000));
  std::filesystem::create_directories(path_);
}

TemporaryDirectory::~TemporaryDirectory() {
  std::error_code ignored;
  std::filesystem::remove_all(path_, ignored);
}

ServerProcess::ServerProcess(pid_t pid, int port, std::filesystem::path log_file)
    : pid_(pid), port_(port), log_file_(std::move(log_file)) {
  channel_ = grpc::CreateChannel(address(), grpc::InsecureChannelCredentials());
}

std::unique_ptr<ServerProcess> ServerProcess::Start(const std::filesystem::path& database,
                                                    const std::filesystem::path& log_file,
                                                    const std::vector<std::string>& extra_arguments) {
  const std::filesystem::path port_file = log_file.string() + ".port";
  std::filesystem::remove(port_file);
  std::vector<std::string> argv = {TANDEM_SERVER_BIN, "--listen", "127.0.0.1:0",    "--db",
                                   database.string(), "--port-file", port_file.string(), "--log-level", "info"};
  argv.insert(argv.end(), extra_arguments.begin(), extra_arguments.end());
  const pid_t pid = Spawn(argv, {}, log_file, log_file);
  if (pid < 0) {
    ADD_FAILURE() << "cannot spawn " << TANDEM_SERVER_BIN;
    return nullptr;
  }
  bool ended = false;
  const std::optional<int> port = PortWhenWritten(pid, port_file, &ended);
  if (!port) {
    if (!ended) {
      kill(pid, SIGKILL);
      WaitFor(pid, 5.0);
    }
    ADD_FAILURE() << "tandem-server did not start; its log:\n" << ReadFile(log_file);
    return nullptr;
  }
  return std::unique_ptr<ServerProcess>(new ServerProcess(pid, *port, log_file));
}

ServerProcess::~ServerProcess() {
  if (const auto ended = pid_ > 0 ? WaitFor(pid_, 0.0) : std::nullopt; ended) {
    if (*ended != 0) std::fprintf(stderr, "tandem-server ended on its own (%d); its log:\n%s\n", *ended, ReadFile(log_file_).c_str());
    pid_ = -1;
  }
  if (pid_ > 0) {
    kill(pid_, SIGKILL);
    WaitFor(pid_, 5.0);
  }
}

int ServerProcess::Stop(double timeout_s) {
  // Our own idle connection would hold a graceful shutdown to its grace deadline (the server waits for
  // connected clients to leave), so close it first, as a client that is done would.
  channel_.reset();
  kill(pid_, SIGTERM);
  auto status = WaitFor(pid_, timeout_s);
  if (!status) {
    kill(pid_, SIGKILL);
    WaitFor(pid_, 5.0);
  }
  pid_ = -1;
  // A server that did not stop cleanly (a sanitizer's report, a crash) says why in its log.
  if (status.value_or(-1) != 0) std::fprintf(stderr, "tandem-server exited %d; its log:\n%s\n", status.value_or(-1), ReadFile(log_file_).c_str());
  return status.value_or(-1);
}

std::unique_ptr<BackgroundProcess> BackgroundProcess::Start(const std::vector<std::string>& argv,
                                                            const std::filesystem::path& log_file) {
  const pid_t pid = Spawn(argv, {}, log_file, log_file);
  if (pid < 0) {
    ADD_FAILURE() << "cannot spawn " << argv.front();
    return nullptr;
  }
  return std::unique_ptr<BackgroundProcess>(new BackgroundProcess(pid, log_file));
}

BackgroundProcess::~BackgroundProcess() {
  if (Ended()) return;
  kill(pid_, SIGTERM);
  if (!WaitFor(pid_, 5.0)) {
    kill(pid_, SIGKILL);
    WaitFor(pid_, 5.0);
  }
}

bool BackgroundProcess::Ended() const {
  if (!ended_ && WaitFor(pid_, 0.0)) ended_ = true;
  return ended_;
}

bool BackgroundProcess::Running() const { return !Ended(); }

std::string BackgroundProcess::Log() const { return ReadFile(log_file_); }

int BackgroundProcess::WaitForPort(const std::filesystem::path& port_file) const {
  bool ended = false;
  const std::optional<int> port = Ended() ? std::nullopt : PortWhenWritten(pid_, port_file, &ended);
  if (ended) ended_ = true;
  if (!port) {
    ADD_FAILURE() << "no port in " << port_file << "; the process's log:\n" << Log();
    return -1;
  }
  return *port;
}

void ServerProcess::Kill() {
  kill(pid_, SIGKILL);
  WaitFor(pid_, 5.0);
  pid_ = -1;
}

std::string ServerProcess::Log() const { return ReadFile(log_file_); }

CommandResult Run(const std::string& binary, const std::vector<std::string>& arguments,
                  const std::vector<std::string>& environment, const std::string& input) {
  TemporaryDirectory directory;
  std::vector<std::string> argv = {binary};
  argv.insert(argv.end(), arguments.begin(), arguments.end());
  const auto out = directory.path() / "out";
  const auto err = directory.path() / "err";
  const auto in = directory.path() / "in";
  std::ofstream(in) << input;
  CommandResult result;
  const pid_t pid = Spawn(argv, environment, out, err, in);
  if (pid < 0) return result;
  result.exit_code = WaitFor(pid, 60.0).value_or(-1);
  result.out = ReadFile(out);
  result.err = ReadFile(err);
  return result;
}

std::string ReadDataFile(const std::string& relative_path) {
  return ReadFile(std::filesystem::path(TANDEM_DATA_DIR) / relative_path);
}

std::unique_ptr<grpc::ClientContext> CallContext(double seconds) {
  auto context = std::make_unique<grpc::ClientContext>();
  context->set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000)));
  return context;
}

grpc::Status ImportDataScene(const std::shared_ptr<grpc::Channel>& channel, const std::string& relative_path,
                             v1::ImportSceneResponse* response) {
  v1::ImportSceneRequest request;
  request.set_scene_json(ReadDataFile(relative_path));
  v1::ImportSceneResponse ignored;
  return v1::SceneService::NewStub(channel)->ImportScene(CallContext(30).get(), request, response ? response : &ignored);
}

grpc::Status StartMosaicExecution(const std::shared_ptr<grpc::Channel>& channel, std::uint64_t seed, v1::ClockMode clock,
                                  v1::StartExecutionResponse* response) {
  v1::StartExecutionRequest request;
  request.mutable_mosaic();
  request.set_clock(clock);
  request.set_seed(seed);
  return v1::ExecutionService::NewStub(channel)->StartExecution(CallContext(60).get(), request, response);
}

}  // namespace tandem::testing
