#include "client/hmi_command.h"

#include <chrono>
#include <iostream>
#include <map>
#include <string>

#include "client/gantt.h"
#include "client/table.h"
#include "client/worker_stream.h"
#include "tandem/v1/execution.grpc.pb.h"

namespace tandem::client {
namespace {

struct HmiArguments {
  std::string execution;
  std::string worker = "human";
};

// Execution time: the server's when the terminal joined, moved on by this machine's steady clock.
class ExecutionClock {
 public:
  explicit ExecutionClock(double server_now_s) : origin_s_(server_now_s), origin_(std::chrono::steady_clock::now()) {}
  double Now() const {
    return origin_s_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - origin_).count();
  }

 private:
  double origin_s_;
  std::chrono::steady_clock::time_point origin_;
};

// A person's terminal on one worker stream: each offered task is shown with its window; Enter reports
// it started, Enter again finished (or type the id of the object used), r refuses it, q leaves.
class Terminal {
 public:
  Terminal(WorkerStream& stream, ExecutionClock clock) : stream_(stream), clock_(clock) {}

  // Until the server stops the worker, the stream ends or the person quits.
  void Run() {
    Report(v1::TASK_EVENT_KIND_UNSPECIFIED, "");  // the server dispatches to a worker once it has heard of it
    std::cout << "connected to " << stream_.execution_id() << " as " << stream_.worker_id() << "; waiting for a task\n"
              << std::flush;
    while (true) {
      auto message = stream_.Next();
      if (!message.ok()) return;  // the stream ended
      if (message->stop()) {
        std::cout << "stop: " << message->stop_reason() << "\n";
        return;
      }
      if (message->acknowledged_sequence() != 0) continue;
      const bool go_on = message->has_rejected() ? Rejected(message->rejected()) : Offered(*message);
      if (!go_on) return;
    }
  }

 private:
  // A failed write ends the stream, which the next read reports.
  void Report(v1::TaskEventKind event, const std::string& task, const std::string& object = {}) {
    v1::ConnectWorkerRequest request;
    request.set_task_id(task);
    request.set_event(event);
    request.set_time_s(clock_.Now());
    request.set_object_id(object);
    auto sequence = stream_.Send(std::move(request));
    if (sequence.ok()) sent_[*sequence] = {event, task};
  }

  // The server did not take a report: a FINISHED it refused (a cube the slot does not accept) is asked for
  // again. False when the person quits.
  bool Rejected(const v1::ReportRejection& rejection) {
    std::cout << "\nthe server did not take that: " << rejection.message() << "\n";
    const auto what = sent_.find(rejection.sequence());
    if (what == sent_.end() || what->second.first != v1::TASK_EVENT_KIND_FINISHED) return true;
    const std::string task = what->second.second;
    std::cout << "task " << task << " is still yours\n";
    return AskFinished(task);
  }

  // A task offered: the person starts it (then finishes it) or refuses it. False when they quit.
  bool Offered(const v1::ConnectWorkerResponse& offer) {
    std::cout << "\ntask " << offer.task_id() << ": start in " << Window(offer.start_window()) << " s, end in "
              << Window(offer.end_window()) << " s (now " << FormatNumber(clock_.Now(), 1) << " s)\n"
              << "  Enter = started, r = refuse, q = quit > " << std::flush;
    std::string line;
    if (!std::getline(std::cin, line) || line == "q") return false;
    if (line == "r") {
      Report(v1::TASK_EVENT_KIND_REFUSED, offer.task_id());
      std::cout << "refused " << offer.task_id() << "\n";
      return true;
    }
    Report(v1::TASK_EVENT_KIND_STARTED, offer.task_id());
    std::cout << "started " << offer.task_id() << " at " << FormatNumber(clock_.Now(), 1) << " s\n";
    return AskFinished(offer.task_id());
  }

  // Reports `task` finished when the person says so. False when they quit.
  bool AskFinished(const std::string& task) {
    std::cout << "  Enter = finished (or type the id of the cube used), q = quit > " << std::flush;
    std::string line;
    if (!std::getline(std::cin, line) || line == "q") return false;
    Report(v1::TASK_EVENT_KIND_FINISHED, task, line);
    std::cout << "finished " << task << " at " << FormatNumber(clock_.Now(), 1) << " s\n";
    return true;
  }

  WorkerStream& stream_;
  ExecutionClock clock_;
  // The report each sequence carried, for a rejection's sake.
  std::map<std::uint64_t, std::pair<v1::TaskEventKind, std::string>> sent_;
};

int RunHmi(const GlobalOptions& options, const HmiArguments& arguments) {
  auto stub = v1::ExecutionService::NewStub(Channel(options));
  v1::GetExecutionRequest get;
  get.set_execution_id(arguments.execution);
  v1::GetExecutionResponse got;
  const grpc::Status found = stub->GetExecution(CallContext(options).get(), get, &got);
  if (!found.ok()) return ReportFailure("hmi", found, options);
  if (got.execution().clock() != v1::CLOCK_MODE_REAL) {
    std::cerr << "tandem: execution " << arguments.execution << " runs on a virtual clock; a person works in real time\n";
    return kExitUsage;
  }
  WorkerStream stream(*stub, arguments.execution, arguments.worker);
  Terminal(stream, ExecutionClock(got.execution().now_s())).Run();
  // The server ends the stream once it has read everything sent before this half-close.
  const grpc::Status status = stream.Close();
  if (!status.ok()) return ReportFailure("hmi", status, options);
  return kExitOk;
}

}  // namespace

void AddHmiCommand(CLI::App& app, const GlobalOptions& options, int& exit_code) {
  static HmiArguments arguments;
  CLI::App* hmi = app.add_subcommand("hmi", "a person's terminal for a worker of a running execution");
  hmi->add_option("--execution", arguments.execution, "execution id")->required();
  hmi->add_option("--worker", arguments.worker, "the worker this person is")->capture_default_str();
  hmi->callback([&] { exit_code = RunHmi(options, arguments); });
}

}  // namespace tandem::client
