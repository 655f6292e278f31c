#include "client/hmi_command.h"

#include <chrono>
#include <condition_variable>
#include <deque>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "client/gantt.h"
#include "client/table.h"
#include "tandem/v1/execution.grpc.pb.h"

namespace tandem::client {
namespace {

struct HmiArguments {
  std::string execution;
  std::string worker = "human";
};

// A person's terminal on one worker stream: each offered task is shown with its window; Enter reports
// it started, Enter again finished (or type the id of the object used), r refuses it, q leaves.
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
  // Execution time: the server's at the start, moved on by this machine's steady clock.
  const double origin_s = got.execution().now_s();
  const auto origin = std::chrono::steady_clock::now();
  auto now_s = [&] { return origin_s + std::chrono::duration<double>(std::chrono::steady_clock::now() - origin).count(); };

  grpc::ClientContext context;
  auto stream = stub->ConnectWorker(&context);
  // The task each report was about, by sequence: a FINISHED the server refuses (a cube the slot does not
  // accept) is asked for again.
  std::map<std::uint64_t, std::pair<v1::TaskEventKind, std::string>> sent;
  std::uint64_t next_sequence = 1;
  auto send = [&](v1::TaskEventKind event, const std::string& task, const std::string& object = {}) {
    v1::ConnectWorkerRequest request;
    if (event != v1::TASK_EVENT_KIND_UNSPECIFIED) {
      request.set_sequence(next_sequence);
      sent[next_sequence++] = {event, task};
    }
    request.set_execution_id(arguments.execution);
    request.set_worker_id(arguments.worker);
    request.set_task_id(task);
    request.set_event(event);
    request.set_time_s(now_s());
    request.set_object_id(object);
    return stream->Write(request);
  };
  send(v1::TASK_EVENT_KIND_UNSPECIFIED, "");

  std::mutex mutex;
  std::condition_variable ready;
  std::deque<v1::ConnectWorkerResponse> offers;
  bool ended = false;
  std::thread reader([&] {
    v1::ConnectWorkerResponse message;
    while (stream->Read(&message)) {
      std::lock_guard lock(mutex);
      offers.push_back(message);
      ready.notify_all();
    }
    std::lock_guard lock(mutex);
    ended = true;
    ready.notify_all();
  });
  std::cout << "connected to " << arguments.execution << " as " << arguments.worker << "; waiting for a task\n" << std::flush;

  int exit_code = kExitOk;
  while (true) {
    std::optional<v1::ConnectWorkerResponse> offer;
    {
      std::unique_lock lock(mutex);
      ready.wait(lock, [&] { return !offers.empty() || ended; });
      if (offers.empty()) break;
      offer = offers.front();
      offers.pop_front();
    }
    if (offer->stop()) {
      std::cout << "stop: " << offer->stop_reason() << "\n";
      break;
    }
    if (offer->acknowledged_sequence() != 0) continue;
    std::string line;
    if (offer->has_rejected()) {
      std::cout << "\nthe server did not take that: " << offer->rejected().message() << "\n";
      const auto what = sent.find(offer->rejected().sequence());
      if (what == sent.end() || what->second.first != v1::TASK_EVENT_KIND_FINISHED) continue;
      const std::string task = what->second.second;
      std::cout << "task " << task << " is still yours\n  Enter = finished (or type the id of the cube used), q = quit > "
                << std::flush;
      if (!std::getline(std::cin, line) || line == "q") break;
      send(v1::TASK_EVENT_KIND_FINISHED, task, line);
      std::cout << "finished " << task << " at " << FormatNumber(now_s(), 1) << " s\n";
      continue;
    }
    std::cout << "\ntask " << offer->task_id() << ": start in " << Window(offer->start_window()) << " s, end in "
              << Window(offer->end_window()) << " s (now " << FormatNumber(now_s(), 1) << " s)\n"
              << "  Enter = started, r = refuse, q = quit > " << std::flush;
    if (!std::getline(std::cin, line) || line == "q") break;
    if (line == "r") {
      send(v1::TASK_EVENT_KIND_REFUSED, offer->task_id());
      std::cout << "refused " << offer->task_id() << "\n";
      continue;
    }
    send(v1::TASK_EVENT_KIND_STARTED, offer->task_id());
    std::cout << "started " << offer->task_id() << " at " << FormatNumber(now_s(), 1)
              << " s\n  Enter = finished (or type the id of the cube used), q = quit > " << std::flush;
    if (!std::getline(std::cin, line) || line == "q") break;
    send(v1::TASK_EVENT_KIND_FINISHED, offer->task_id(), line);
    std::cout << "finished " << offer->task_id() << " at " << FormatNumber(now_s(), 1) << " s\n";
  }
  // The server ends the stream once it has read everything sent before this half-close.
  stream->WritesDone();
  reader.join();
  const grpc::Status status = stream->Finish();
  if (!status.ok()) exit_code = ReportFailure("hmi", status, options);
  return exit_code;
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
