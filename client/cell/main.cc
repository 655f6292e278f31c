// tandem-cell: the simulated cell, the robot's driver and the human of an execution over the service's
// gRPC API. Starts an execution of the stored scene's mosaic (or joins --execution ID), runs it to its end
// and prints the metrics and a Gantt chart of planned vs actual. Exit: 0 when the execution succeeded, 1 when
// it did not or a call failed, 2 for a bad command line.

#include <google/protobuf/util/json_util.h>

#include <iostream>
#include <set>
#include <sstream>
#include <thread>

#include "CLI/CLI.hpp"
#include "client/cell/simulated_cell.h"
#include "client/cli.h"
#include "client/execution_report.h"
#include "client/strategy_names.h"
#include "client/table.h"
#include "core/common/shipped_data.h"
#include "proto/convert/json_files.h"
#include "tandem/v1/execution.grpc.pb.h"
#include "tandem/v1/planner.grpc.pb.h"

namespace {

using tandem::client::kExitCallFailed;
using tandem::client::kExitOk;
using tandem::client::kExitUsage;

struct StartOptions {
  std::string strategy = "optimized";
  std::string action_strategy = "multi-goal";
  std::uint64_t seed = 1;
  bool durations_from_history = false;
  std::string model_file;  // a ProcessModel (JSON) to plan and execute instead of the stored mosaic
  std::string latency = "none";  // none, measured, or REPLAN_S,ACTION_S
  std::string level = "task";    // the stored mosaic's model: task, or movement (the baseline)
};

// --latency: "none", "measured" or "REPLAN_S,ACTION_S" (fixed); false if it is none of them.
bool ParseLatency(const std::string& text, tandem::v1::PlanningLatency& out) {
  namespace v1 = tandem::v1;
  if (text == "none" || text == "measured") {
    out.set_charge(text == "none" ? v1::PlanningLatency::CHARGE_NONE : v1::PlanningLatency::CHARGE_MEASURED);
    return true;
  }
  std::stringstream times(text);
  double replan = 0.0, action = 0.0;
  char comma = 0;
  std::string trailing;
  if (!(times >> replan >> comma >> action) || comma != ',' || (times >> trailing)) return false;
  out.set_charge(v1::PlanningLatency::CHARGE_FIXED);
  out.set_replan_s(replan);
  out.set_action_s(action);
  return true;
}

// "ID@T" -> (ID, T); "ID@T:x,y,z" also sets the position.
bool ParsePerturbation(const std::string& text, bool with_position, tandem::cell::ScenePerturbation& out) {
  const size_t at = text.rfind('@');
  if (at == std::string::npos || at == 0) return false;
  out.object_id = text.substr(0, at);
  std::string rest = text.substr(at + 1);
  try {
    size_t used = 0;
    if (with_position) {
      const size_t colon = rest.find(':');
      if (colon == std::string::npos) return false;
      out.at_s = std::stod(rest.substr(0, colon), &used);
      if (used != colon) return false;
      std::stringstream coordinates(rest.substr(colon + 1));
      char c1 = 0, c2 = 0;
      if (!(coordinates >> out.position.x >> c1 >> out.position.y >> c2 >> out.position.z) || c1 != ',' || c2 != ',') return false;
      std::string trailing;
      if (coordinates >> trailing) return false;
    } else {
      out.at_s = std::stod(rest, &used);
      if (used != rest.size()) return false;
    }
  } catch (const std::exception&) {
    return false;
  }
  return true;
}

std::string CellJson(const tandem::cell::CellReport& report) {
  google::protobuf::util::JsonPrintOptions options;
  options.always_print_primitive_fields = true;
  std::string execution;
  if (!google::protobuf::util::MessageToJsonString(report.execution, &execution, options).ok()) execution = "{}";
  const auto number = [](double v) { return std::isfinite(v) ? tandem::client::FormatNumber(v, 4) : std::string("null"); };
  std::ostringstream out;
  out << "{\"execution\": " << execution << ", \"cell\": {\"robotTasks\": " << report.robot_tasks
      << ", \"humanTasks\": " << report.human_tasks << ", \"refusals\": " << report.refusals
      << ", \"graspFailures\": " << report.grasp_failures << ", \"withdrawnTasks\": " << report.withdrawn_tasks
      << ", \"reconnects\": " << report.reconnects << ", \"robotHeldS\": " << number(report.robot_held_s)
      << ", \"robotSlowedS\": " << number(report.robot_slowed_s)
      << ", \"minDistanceMovingM\": " << number(report.min_distance_moving_m)
      << ", \"minDistanceM\": " << number(report.min_distance_m) << ", \"wallTimeS\": " << number(report.wall_time_s)
      << "}}\n";
  return out.str();
}

int StartMosaicExecution(const tandem::client::GlobalOptions& global, const StartOptions& start, bool real_time,
                         std::string* id) {
  namespace v1 = tandem::v1;
  const auto process = tandem::client::ProcessStrategyNames().find(start.strategy);
  const auto action = tandem::client::ActionStrategyNames().find(start.action_strategy);
  if (process == tandem::client::ProcessStrategyNames().end() || action == tandem::client::ActionStrategyNames().end()) {
    std::cerr << "tandem-cell: --strategy is one of: " << tandem::client::NamesOf(tandem::client::ProcessStrategyNames())
              << "; --action-strategy one of: " << tandem::client::NamesOf(tandem::client::ActionStrategyNames()) << "\n";
    return kExitUsage;
  }
  v1::StartExecutionRequest request;
  if (!ParseLatency(start.latency, *request.mutable_planning_latency())) {
    std::cerr << "tandem-cell: --latency \"" << start.latency
              << "\" is not none, measured or REPLAN_S,ACTION_S (e.g. 0.95,2.65)\n";
    return kExitUsage;
  }
  if (start.level != "task" && start.level != "movement") {
    std::cerr << "tandem-cell: --level is task or movement, not \"" << start.level << "\"\n";
    return kExitUsage;
  }
  const bool movement_level = start.level == "movement";
  if (movement_level && !start.model_file.empty()) {
    std::cerr << "tandem-cell: --level movement plans the stored mosaic; it takes no --model\n";
    return kExitUsage;
  }
  if (start.model_file.empty()) {
    request.mutable_mosaic()->set_durations_from_history(start.durations_from_history);
    if (movement_level) request.mutable_mosaic()->set_level(v1::MOSAIC_LEVEL_MOVEMENT);
  } else {
    // The given model: planned here (PlanProcess), then executed with its plan.
    const absl::StatusOr<std::string> content = tandem::convert::ReadTextFile(start.model_file);
    if (!content.ok()) {
      std::cerr << "tandem-cell: --model: " << content.status().message() << "\n";
      return tandem::client::kExitInputError;
    }
    v1::PlanProcessRequest plan_request;
    plan_request.set_model_json(*content);
    plan_request.set_strategy(process->second);
    plan_request.set_seed(start.seed);
    plan_request.set_return_model(true);  // the model as the server read it, for StartExecution
    v1::PlanProcessResponse planned;
    tandem::client::GlobalOptions call = global;
    call.timeout_s = std::max(global.timeout_s, 60.0);
    const grpc::Status status = v1::PlannerService::NewStub(tandem::client::Channel(global))
                                    ->PlanProcess(tandem::client::CallContext(call).get(), plan_request, &planned);
    if (!status.ok()) return tandem::client::ReportFailure("plan process", status, global);
    *request.mutable_model() = planned.model();
    *request.mutable_plan() = planned.plan();
  }
  request.set_process_strategy(process->second);
  // The movement level replays the actions its offline phase planned: no action strategy of its own.
  if (!movement_level) request.set_action_strategy(action->second);
  request.set_clock(real_time ? v1::CLOCK_MODE_REAL : v1::CLOCK_MODE_VIRTUAL);
  request.set_seed(start.seed);
  v1::StartExecutionResponse response;
  tandem::client::GlobalOptions call = global;
  call.timeout_s = std::max(global.timeout_s, 60.0);
  const grpc::Status status = v1::ExecutionService::NewStub(tandem::client::Channel(global))
                                  ->StartExecution(tandem::client::CallContext(call).get(), request, &response);
  if (!status.ok()) return tandem::client::ReportFailure("start execution", status, global);
  *id = response.execution().id();
  return kExitOk;
}

// --robot-only without --execution: the robot's driver of a cell that a person shares. Joins each running
// real-clock execution in turn (newest first), until the process is stopped.
int ServeEveryExecution(const tandem::client::GlobalOptions& global, const tandem::robot::RobotModel& robot,
                        const tandem::cell::CellOptions& options) {
  namespace v1 = tandem::v1;
  std::set<std::string> served;
  bool said_waiting = false;
  auto executions = v1::ExecutionService::NewStub(tandem::client::Channel(global));
  while (true) {
    v1::ListExecutionsRequest request;
    request.set_page_size(20);
    v1::ListExecutionsResponse response;
    const grpc::Status listed = executions->ListExecutions(tandem::client::CallContext(global).get(), request, &response);
    if (!listed.ok() && listed.error_code() != grpc::StatusCode::UNAVAILABLE) {
      return tandem::client::ReportFailure("list executions", listed, global);
    }
    if (!listed.ok()) {  // the server restarts: wait for it
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
      continue;
    }
    const v1::Execution* next = nullptr;
    for (const v1::Execution& execution : response.executions()) {
      if (execution.state() == v1::EXECUTION_STATE_RUNNING && execution.clock() == v1::CLOCK_MODE_REAL &&
          !served.count(execution.id())) {
        next = &execution;
        break;
      }
    }
    if (!next) {
      if (!said_waiting) std::cout << "tandem-cell: the robot waits for a running real-clock execution" << std::endl;
      said_waiting = true;
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
      continue;
    }
    said_waiting = false;
    tandem::cell::CellOptions joined = options;
    joined.execution_id = next->id();
    served.insert(joined.execution_id);
    std::cout << "tandem-cell: the robot joins execution " << joined.execution_id << std::endl;
    auto report = tandem::cell::RunSimulatedCell(tandem::client::Channel(global), robot, joined);
    if (!report.ok()) {
      std::cerr << "tandem-cell: execution " << joined.execution_id << ": " << report.status().ToString() << "\n";
      continue;
    }
    std::cout << "tandem-cell: execution " << joined.execution_id << " ended "
              << v1::ExecutionState_Name(report->execution.state()) << "; the robot did " << report->robot_tasks
              << " tasks, held " << tandem::client::FormatNumber(report->robot_held_s, 1) << " s" << std::endl;
  }
}

// What the command line sets.
struct CommandLine {
  tandem::client::GlobalOptions global;
  tandem::cell::CellOptions cell;
  StartOptions start;
  std::string robot_urdf = tandem::ShippedDataFile(TANDEM_DATA_DIR_FROM_BINARY, "robot/ur5_track.urdf");
  std::string svg_file;
  std::vector<std::string> moves, removals, late_humans;
  double human_delta = -1.0;
};

void AddCellOptions(CLI::App& app, CommandLine& line) {
  tandem::client::GlobalOptions& global = line.global;
  tandem::cell::CellOptions& cell = line.cell;
  StartOptions& start = line.start;
  app.add_option("--server", global.server, "tandem-server address, host:port")->envname("TANDEM_SERVER")->capture_default_str();
  tandem::client::AddConnectionOptions(app, global);
  app.add_option("--execution", cell.execution_id, "join this execution (default: start one on the stored mosaic)");
  app.add_option("--strategy", start.strategy, "process strategy of a started execution")->capture_default_str();
  app.add_option("--action-strategy", start.action_strategy, "action strategy of a started execution")->capture_default_str();
  app.add_option("--seed", cell.seed, "seed of the cell (human durations, refusals) and of a started execution's planners")
      ->capture_default_str();
  app.add_option("--latency", start.latency,
                 "planning time charged to a started execution's virtual clock: none, measured (each plan's wall "
                 "time), or REPLAN_S,ACTION_S (these per replan and per robot action)")
      ->capture_default_str();
  app.add_option("--level", start.level,
                 "model of the stored mosaic: task, or movement (the baseline of Pellegrinelli et al. 2017: the plan "
                 "chooses each slot's cube, the robot's actions are planned offline and replayed)")
      ->capture_default_str();
  app.add_option("--model", start.model_file, "plan and execute this process model (JSON) instead of the stored mosaic");
  app.add_flag("--durations-from-history", start.durations_from_history,
               "plan a started execution with the task durations earlier executions measured");
  app.add_flag("--real-time", cell.real_time, "run on the real clock (default: the execution's virtual clock)");
  app.add_flag("--robot-only", cell.robot_only,
               "the simulated robot alone, on the real clock: a person does the human's tasks (tandem-web's worker "
               "screen, tandem hmi). Without --execution it waits for each running execution and joins it, until "
               "stopped");
  app.add_option("--step", cell.step_s, "simulation step, seconds")->capture_default_str();
  app.add_option("--reconnect-every", cell.reconnect_every,
                 "replace each worker's stream after every N of its messages, alternately closed and left open and "
                 "silent (a test of the server's takeover); 0: never")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--human-delta", line.human_delta,
                 "human durations drawn in nominal +- this, seconds (default: the plan's bound)");
  app.add_option("--refusal-probability", cell.refusal_probability, "probability the human refuses a task")->capture_default_str();
  app.add_option("--move-cube", line.moves, "move a cube at an execution time: ID@T:x,y,z");
  app.add_option("--remove-cube", line.removals, "take a cube out of the cell at an execution time: ID@T");
  app.add_option("--late-human", line.late_humans,
                 "the human starts TASK this many seconds after its dispatch: TASK@S");
  app.add_option("--robot-worker", cell.robot_worker, "the robot's worker id")->capture_default_str();
  app.add_option("--human-worker", cell.human_worker, "the human's worker id")->capture_default_str();
  app.add_option("--robot-urdf", line.robot_urdf, "URDF of the cell's robot (the server's)")->capture_default_str();
  app.add_option("--svg", line.svg_file, "also write the Gantt chart of what happened as SVG");
  app.add_flag("--json", global.json, "print the execution and the cell's figures as JSON");
}

// The perturbations and late starts the command line gives, into line.cell; false (having said why) for
// one that does not parse.
bool ParseEvents(CommandLine& line) {
  for (const std::string& text : line.moves) {
    tandem::cell::ScenePerturbation p;
    if (!ParsePerturbation(text, true, p)) {
      std::cerr << "tandem-cell: --move-cube \"" << text << "\" is not ID@T:x,y,z (e.g. cube-blue-01@20:0.3,0.3,0.775)\n";
      return false;
    }
    line.cell.perturbations.push_back(p);
  }
  for (const std::string& text : line.removals) {
    tandem::cell::ScenePerturbation p;
    p.kind = tandem::cell::ScenePerturbation::Kind::kRemoveCube;
    if (!ParsePerturbation(text, false, p)) {
      std::cerr << "tandem-cell: --remove-cube \"" << text << "\" is not ID@T (e.g. cube-blue-01@20)\n";
      return false;
    }
    line.cell.perturbations.push_back(p);
  }
  for (const std::string& text : line.late_humans) {
    tandem::cell::ScenePerturbation p;  // same ID@T shape
    if (!ParsePerturbation(text, false, p)) {
      std::cerr << "tandem-cell: --late-human \"" << text << "\" is not TASK@S (e.g. PickPlace_A1@8)\n";
      return false;
    }
    line.cell.late_starts.push_back({p.object_id, p.at_s});
  }
  return true;
}

void PrintCellReport(const tandem::cell::CellReport& report, const std::string& svg_file) {
  tandem::client::PrintExecution(report.execution, svg_file);
  std::cout << "cell: " << report.robot_tasks << " robot and " << report.human_tasks << " human tasks taken, "
            << report.refusals << " refused, " << report.grasp_failures << " grasps failed, " << report.withdrawn_tasks
            << " robot tasks withdrawn"
            << (report.reconnects > 0 ? ", " + std::to_string(report.reconnects) + " streams replaced" : std::string())
            << "; robot held " << tandem::client::FormatNumber(report.robot_held_s, 1) << " s, slowed "
            << tandem::client::FormatNumber(report.robot_slowed_s, 1) << " s; least distance to the human "
            << tandem::client::FormatNumber(report.min_distance_m, 3) << " m, while moving "
            << tandem::client::FormatNumber(report.min_distance_moving_m, 3) << " m; "
            << tandem::client::FormatNumber(report.wall_time_s, 1) << " s wall time\n";
}

// Runs the cell on its execution (started here when none was given) and prints what happened.
int RunCell(CommandLine& line, const tandem::robot::RobotModel& robot) {
  const tandem::client::GlobalOptions& global = line.global;
  tandem::cell::CellOptions& cell = line.cell;
  const bool started_here = cell.execution_id.empty();
  if (started_here) {
    line.start.seed = cell.seed;  // --seed: the planners' of the execution started here too, as its help says
    if (int code = StartMosaicExecution(global, line.start, cell.real_time, &cell.execution_id); code != kExitOk) {
      return code;
    }
  }
  auto report = tandem::cell::RunSimulatedCell(tandem::client::Channel(global), robot, cell);
  if (!report.ok()) {
    std::cerr << "tandem-cell: execution " << cell.execution_id << ": " << report.status().ToString() << "\n";
    if (started_here) {  // nobody else drives it: do not leave the cell blocked by it
      tandem::v1::CancelExecutionRequest request;
      request.set_execution_id(cell.execution_id);
      tandem::v1::CancelExecutionResponse response;
      (void)tandem::v1::ExecutionService::NewStub(tandem::client::Channel(global))
          ->CancelExecution(tandem::client::CallContext(global).get(), request, &response);
    }
    return kExitCallFailed;
  }
  if (global.json) {
    std::cout << CellJson(*report);
  } else {
    PrintCellReport(*report, line.svg_file);
  }
  return report->execution.state() == tandem::v1::EXECUTION_STATE_SUCCEEDED ? kExitOk : kExitCallFailed;
}

}  // namespace

int main(int argc, char** argv) {
  CommandLine line;
  CLI::App app{"tandem-cell: the simulated cell (robot driver + human) executing a plan over tandem-server's API"};
  AddCellOptions(app, line);
  app.require_subcommand(0, 1);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    return app.exit(error) == 0 ? kExitOk : kExitUsage;
  }
  tandem::cell::CellOptions& cell = line.cell;
  if (line.human_delta >= 0.0) cell.human_delta_s = line.human_delta;
  if (cell.robot_only) cell.real_time = true;
  if (!ParseEvents(line)) return kExitUsage;
  auto robot = tandem::robot::RobotModel::FromUrdfFile(line.robot_urdf);
  if (!robot.ok()) {
    std::cerr << "tandem-cell: " << robot.status().message() << "\n";
    return tandem::client::kExitInputError;
  }
  tandem::cell::CellOptions check = cell;
  if (check.execution_id.empty()) check.execution_id = "-";
  if (auto s = tandem::cell::ValidateCellOptions(check); !s.ok()) {
    std::cerr << "tandem-cell: " << s.message() << "\n";
    return kExitUsage;
  }
  if (cell.robot_only && cell.execution_id.empty()) return ServeEveryExecution(line.global, *robot, cell);
  return RunCell(line, *robot);
}
