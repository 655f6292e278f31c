#include "client/exec_commands.h"

#include <chrono>
#include <cmath>
#include <iostream>
#include <map>
#include <optional>

#include <unistd.h>

#include "client/execution_report.h"
#include "client/strategy_names.h"
#include "client/table.h"
#include "tandem/v1/execution.grpc.pb.h"

namespace tandem::client {
namespace {

struct StartArguments {
  std::string strategy = "optimized";
  std::string action_strategy = "multi-goal";
  bool virtual_clock = false;
  std::uint64_t seed = 1;
};

struct ShowArguments {
  std::string id;
  std::string svg_file;
};

int Start(const GlobalOptions& options, const StartArguments& arguments) {
  const auto& process = ProcessStrategyNames();
  const auto& action = ActionStrategyNames();
  v1::StartExecutionRequest request;
  request.mutable_mosaic();
  auto p = process.find(arguments.strategy);
  auto a = action.find(arguments.action_strategy);
  if (p == process.end() || a == action.end()) {
    std::cerr << "tandem: unknown --strategy \"" << arguments.strategy << "\" or --action-strategy \""
              << arguments.action_strategy << "\"\n";
    return kExitUsage;
  }
  request.set_process_strategy(p->second);
  request.set_action_strategy(a->second);
  request.set_clock(arguments.virtual_clock ? v1::CLOCK_MODE_VIRTUAL : v1::CLOCK_MODE_REAL);
  request.set_seed(arguments.seed);
  GlobalOptions call = options;
  call.timeout_s = std::max(options.timeout_s, 30.0);
  v1::StartExecutionResponse response;
  const grpc::Status status = v1::ExecutionService::NewStub(Channel(options))->StartExecution(CallContext(call).get(), request, &response);
  if (!status.ok()) return ReportFailure("exec start", status, options);
  if (options.json) {
    PrintJson(response);
  } else {
    std::cout << "execution " << response.execution().id() << " started (" << response.execution().tasks_size()
              << " tasks, expected process time " << FormatNumber(response.execution().plan().objectives().makespan_s(), 1)
              << " s, " << (arguments.virtual_clock ? "virtual" : "real") << " clock)\n";
  }
  return kExitOk;
}

std::optional<v1::Execution> Get(const GlobalOptions& options, const std::string& id, int* exit_code) {
  v1::GetExecutionRequest request;
  request.set_execution_id(id);
  v1::GetExecutionResponse response;
  const grpc::Status status = v1::ExecutionService::NewStub(Channel(options))->GetExecution(CallContext(options).get(), request, &response);
  if (!status.ok()) {
    *exit_code = ReportFailure("exec get", status, options);
    return std::nullopt;
  }
  return response.execution();
}

int Show(const GlobalOptions& options, const ShowArguments& arguments) {
  int exit_code = kExitOk;
  auto execution = Get(options, arguments.id, &exit_code);
  if (!execution) return exit_code;
  if (options.json) {
    PrintJson(*execution);
  } else {
    PrintExecution(*execution, arguments.svg_file);
  }
  return kExitOk;
}

int List(const GlobalOptions& options) {
  v1::ListExecutionsRequest request;
  v1::ListExecutionsResponse response;
  const grpc::Status status = v1::ExecutionService::NewStub(Channel(options))->ListExecutions(CallContext(options).get(), request, &response);
  if (!status.ok()) return ReportFailure("exec list", status, options);
  if (options.json) {
    PrintJson(response);
    return kExitOk;
  }
  Table table({"ID", "STATE", "CLOCK", "NOW (s)", "PROCESS TIME (s)", "REPLANS"});
  for (const auto& e : response.executions()) {
    table.AddRow({e.id(), StateName(e.state()), v1::ClockMode_Name(e.clock()).substr(std::string("CLOCK_MODE_").size()),
                  FormatNumber(e.now_s(), 1), FormatNumber(e.metrics().process_time_s(), 1), std::to_string(e.metrics().replans())});
  }
  table.Print(std::cout);
  return kExitOk;
}

int Cancel(const GlobalOptions& options, const std::string& id) {
  v1::CancelExecutionRequest request;
  request.set_execution_id(id);
  v1::CancelExecutionResponse response;
  const grpc::Status status = v1::ExecutionService::NewStub(Channel(options))->CancelExecution(CallContext(options).get(), request, &response);
  if (!status.ok()) return ReportFailure("exec cancel", status, options);
  if (options.json) PrintJson(response);
  else std::cout << "execution " << id << ": " << StateName(response.execution().state()) << "\n";
  return kExitOk;
}

int Resume(const GlobalOptions& options, const std::string& id) {
  v1::ResumeExecutionRequest request;
  request.set_execution_id(id);
  v1::ResumeExecutionResponse response;
  // Resuming plans the rest of the process: the call gets the start's time.
  const grpc::Status status = v1::ExecutionService::NewStub(Channel(options))->ResumeExecution(CallContext(options).get(), request, &response);
  if (!status.ok()) return ReportFailure("exec resume", status, options);
  if (options.json) {
    PrintJson(response);
    return kExitOk;
  }
  const v1::Execution& execution = response.execution();
  int done = 0;
  for (const v1::TaskProgress& task : execution.tasks()) done += task.status() == v1::TASK_STATUS_DONE ? 1 : 0;
  std::cout << "execution " << execution.id() << ": " << StateName(execution.state()) << " again at "
            << FormatNumber(execution.now_s(), 1) << " s, " << execution.tasks_size() - done
            << " tasks to do; its workers connect to it as before\n";
  return kExitOk;
}

int Watch(const GlobalOptions& options, const ShowArguments& arguments) {
  grpc::ClientContext context;  // no deadline: a watch lasts as long as the execution
  v1::WatchExecutionRequest request;
  request.set_execution_id(arguments.id);
  auto reader = v1::ExecutionService::NewStub(Channel(options))->WatchExecution(&context, request);
  v1::WatchExecutionResponse update;
  std::optional<v1::Execution> last;
  // On a terminal, a live table redrawn at every change; otherwise (a log, a pipe) one line per change.
  const bool live = !options.json && isatty(STDOUT_FILENO);
  while (reader->Read(&update)) {
    if (options.json) {
      PrintJson(update);
    } else if (live) {
      std::cout << "\033[H\033[2J" << FormatNumber(update.execution().now_s(), 1) << " s  " << update.description() << "\n";
      PrintTasks(update.execution());
      std::cout << std::flush;
    } else {
      std::cout << FormatNumber(update.execution().now_s(), 1) << " s  " << update.description() << "\n";
    }
    last = update.execution();
  }
  const grpc::Status status = reader->Finish();
  if (!status.ok()) return ReportFailure("exec watch", status, options);
  if (last && !options.json) {
    std::cout << "\n";
    PrintExecution(*last, arguments.svg_file);
  }
  return kExitOk;
}

// Scripted workers on one execution with a virtual clock: every worker of the plan starts what it is sent
// at once and finishes it after its expected duration; time jumps to the next end. The executive's own
// feedback loop, without a simulated body (tandem-cell is that).
}  // namespace

void AddExecCommands(CLI::App& app, const GlobalOptions& options, int& exit_code) {
  CLI::App* exec = app.add_subcommand("exec", "run the process plan in the cell: start, watch, get, list, cancel, resume");
  exec->require_subcommand(1);

  static StartArguments start;
  CLI::App* start_command = exec->add_subcommand("start", "plan the stored mosaic and start executing it");
  start_command->add_option("--strategy", start.strategy, "process strategy of the plan and of every replan")->capture_default_str();
  start_command
      ->add_option("--action-strategy", start.action_strategy,
                   "how robot actions are planned at dispatch: multi-goal, single-goal, joint-nearest-goal, "
                   "precomputed, lookahead")
      ->capture_default_str();
  start_command->add_flag("--virtual", start.virtual_clock, "virtual clock: time moves with the workers' reports");
  start_command->add_option("--seed", start.seed, "planners' seed")->capture_default_str();
  start_command->callback([&] { exit_code = Start(options, start); });

  static ShowArguments show;
  for (const char* name : {"get", "watch"}) {
    CLI::App* command = exec->add_subcommand(
        name, std::string(name) == "get" ? "show an execution: tasks, planned windows vs actual, metrics, Gantt"
                                         : "follow an execution's every change until it ends");
    command->add_option("id", show.id, "execution id")->required();
    command->add_option("--svg", show.svg_file, "also write the Gantt chart of what happened as SVG");
    const std::string which = name;
    command->callback([&, which] {
      exit_code = which == "get" ? Show(options, show) : Watch(options, show);
    });
  }
  exec->add_subcommand("list", "executions, newest first")->callback([&] { exit_code = List(options); });
  static std::string cancel_id;
  CLI::App* cancel = exec->add_subcommand("cancel", "stop an execution (its workers are told to stop)");
  cancel->add_option("id", cancel_id, "execution id")->required();
  cancel->callback([&] { exit_code = Cancel(options, cancel_id); });
  static std::string resume_id;
  CLI::App* resume = exec->add_subcommand(
      "resume", "continue an execution the server's stop interrupted: its done tasks kept, the rest planned anew");
  resume->add_option("id", resume_id, "execution id")->required();
  resume->callback([&] { exit_code = Resume(options, resume_id); });
}

}  // namespace tandem::client
