#include "client/plan_commands.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "client/gantt.h"
#include "client/strategy_names.h"
#include "client/table.h"
#include "tandem/v1/planner.grpc.pb.h"
#include "tandem/v1/scene.grpc.pb.h"

namespace tandem::client {
namespace {

struct ProcessArguments {
  std::string mosaic;      // the expected stored scene's name, or empty
  bool use_mosaic = false;
  bool durations_from_history = false;
  std::string model_file;
  std::string strategy = "optimized";
  std::string level = "task";  // the mosaic's: task or movement
  std::string budget = "1s";
  double stop_gap = 0.0;
  std::uint64_t seed = 1;
  std::string svg_file;
};

// "2s", "500ms", "1.5" (seconds) -> seconds; negative when malformed.
double ParseBudget(const std::string& text) {
  try {
    size_t used = 0;
    const double value = std::stod(text, &used);
    const std::string unit = text.substr(used);
    if (unit.empty() || unit == "s") return value;
    if (unit == "ms") return value / 1000.0;
    if (unit == "min") return value * 60.0;
  } catch (const std::exception&) {
  }
  return -1.0;
}

// The request's goal: the model file's, or the stored scene's mosaic. The exit code when it has none.
std::optional<int> SetProcessGoal(const GlobalOptions& options, const ProcessArguments& arguments,
                                  v1::PlanProcessRequest& request) {
  if (arguments.use_mosaic == !arguments.model_file.empty()) {
    std::cerr << "tandem: plan process needs exactly one of --mosaic [NAME] and --model FILE\n";
    return kExitUsage;
  }
  if (!arguments.model_file.empty()) {
    std::ifstream in(arguments.model_file);
    if (!in) {
      std::cerr << "tandem: cannot read model file \"" << arguments.model_file << "\"\n";
      return kExitInputError;
    }
    std::stringstream content;
    content << in.rdbuf();
    request.set_model_json(content.str());
  } else {
    request.mutable_mosaic()->set_durations_from_history(arguments.durations_from_history);
    if (arguments.level != "task" && arguments.level != "movement") {
      std::cerr << "tandem: --level \"" << arguments.level << "\" is not one of: task movement\n";
      return kExitUsage;
    }
    request.mutable_mosaic()->set_level(arguments.level == "movement" ? v1::MOSAIC_LEVEL_MOVEMENT : v1::MOSAIC_LEVEL_TASK);
    if (!arguments.mosaic.empty()) {
      // The mosaic is the stored scene's: make sure it is the one the user means.
      auto scenes = v1::SceneService::NewStub(Channel(options));
      v1::GetSceneResponse scene;
      const grpc::Status status = scenes->GetScene(CallContext(options).get(), {}, &scene);
      if (!status.ok()) return ReportFailure("plan process", status, options);
      if (scene.scene().name() != arguments.mosaic) {
        std::cerr << "tandem: the stored scene is \"" << scene.scene().name() << "\", not \"" << arguments.mosaic
                  << "\"; import it first: tandem scene import data/scenes/" << arguments.mosaic << ".json\n";
        return kExitCallFailed;
      }
    }
  }
  return std::nullopt;
}

// The plan: its figures, each worker's tasks in a table, the Gantt chart.
void PrintProcessPlan(const v1::PlanProcessResponse& response, const ProcessArguments& arguments) {
  const double makespan = response.plan().objectives().makespan_s();
  const double bound = response.lower_bound_s();
  std::cout << "plan of " << response.model().name() << " (" << arguments.strategy << "): makespan "
            << FormatNumber(makespan, 2) << " s, synergy " << FormatNumber(response.plan().objectives().synergy_s(), 2)
            << " s, lower bound " << FormatNumber(bound, 2) << " s (gap "
            << FormatNumber(bound > 0 ? 100.0 * (makespan - bound) / bound : 0.0, 1) << " %), "
            << response.statistics().nodes_expanded() << " nodes in "
            << FormatNumber(response.statistics().planning_time_s(), 3) << " s"
            << (response.statistics().search_complete() ? " (search complete)" : "") << "\n";
  for (const auto& timeline : response.plan().timelines()) {
    if (timeline.worker_id().empty()) continue;
    std::cout << "\n" << timeline.worker_id() << ": " << timeline.tokens_size() << " tasks\n";
    Table table({"TASK", "START WINDOW", "END WINDOW", "DURATION", "EXPECTED START", "EXPECTED END"});
    for (const auto& token : timeline.tokens()) {
      table.AddRow({token.value(), Window(token.start()), Window(token.end()), Window(token.duration()),
                    FormatNumber(token.expected_start_s(), 1), FormatNumber(token.expected_end_s(), 1)});
    }
    table.Print(std::cout);
  }
  std::cout << "\n";
  PrintGantt(response.plan(), makespan, std::cout);
  if (!arguments.svg_file.empty()) std::cout << "Gantt chart written to " << arguments.svg_file << "\n";
}

int PlanProcess(const GlobalOptions& options, const ProcessArguments& arguments) {
  v1::PlanProcessRequest request;
  if (auto failed = SetProcessGoal(options, arguments, request)) return *failed;
  auto strategy = ProcessStrategyNames().find(arguments.strategy);
  if (strategy == ProcessStrategyNames().end()) {
    std::cerr << "tandem: --strategy \"" << arguments.strategy << "\" is not one of:";
    for (const auto& [name, unused] : ProcessStrategyNames()) std::cerr << " " << name;
    std::cerr << "\n";
    return kExitUsage;
  }
  request.set_strategy(strategy->second);
  const double budget = ParseBudget(arguments.budget);
  if (budget < 0) {
    std::cerr << "tandem: --budget \"" << arguments.budget << "\" is not a duration (e.g. 2s, 500ms)\n";
    return kExitUsage;
  }
  request.set_time_budget_s(budget);
  request.set_stop_gap(arguments.stop_gap);
  request.set_seed(arguments.seed);
  // The output names the model, and --json's is a plan with its model that a script can start.
  request.set_return_model(true);

  GlobalOptions call = options;
  call.timeout_s = std::max(options.timeout_s, budget + 10.0);
  auto stub = v1::PlannerService::NewStub(Channel(options));
  v1::PlanProcessResponse response;
  const grpc::Status status = stub->PlanProcess(CallContext(call).get(), request, &response);
  if (!status.ok()) return ReportFailure("plan process", status, options);
  if (!arguments.svg_file.empty()) WriteSvg(response.plan(), response.plan().objectives().makespan_s(), arguments.svg_file);
  if (options.json) {
    PrintJson(response);
    return kExitOk;
  }
  PrintProcessPlan(response, arguments);
  return kExitOk;
}

struct ActionArguments {
  std::vector<std::string> object_tags;
  std::string object_id;
  std::string slot;
  std::string strategy = "multi-goal";
  std::string budget = "1s";
  std::uint64_t seed = 1;
  std::uint32_t max_iterations = 0;  // per movement; 0: no cap
  std::string human_reach;  // the slot the human reaches toward
  bool no_human = false;
};

std::string PathSourceName(v1::PathSource source) {
  switch (source) {
    case v1::PATH_SOURCE_PLANNED: return "planned";
    case v1::PATH_SOURCE_CACHE_HIT: return "cache hit";
    case v1::PATH_SOURCE_CACHE_MISS: return "cache miss";
    case v1::PATH_SOURCE_CACHE_FALLBACK: return "cache fallback";
    default: return "-";
  }
}

int PlanAction(const GlobalOptions& options, const ActionArguments& arguments) {
  v1::PlanActionRequest request;
  for (const auto& tag : arguments.object_tags) {
    const auto equals = tag.find('=');
    if (equals == std::string::npos || equals == 0) {
      std::cerr << "tandem: --object \"" << tag << "\" is not KEY=VALUE (e.g. --object color=blue)\n";
      return kExitUsage;
    }
    (*request.mutable_object()->mutable_tags())[tag.substr(0, equals)] = tag.substr(equals + 1);
  }
  request.mutable_object()->set_object_id(arguments.object_id);
  request.set_slot_label(arguments.slot);
  auto strategy = ActionStrategyNames().find(arguments.strategy);
  if (strategy == ActionStrategyNames().end()) {
    std::cerr << "tandem: --strategy \"" << arguments.strategy << "\" is not one of: " << NamesOf(ActionStrategyNames()) << "\n";
    return kExitUsage;
  }
  request.set_strategy(strategy->second);
  const double budget = ParseBudget(arguments.budget);
  if (budget <= 0) {
    std::cerr << "tandem: --budget \"" << arguments.budget << "\" is not a positive duration (e.g. 1s, 500ms)\n";
    return kExitUsage;
  }
  request.set_time_budget_s(budget);
  request.set_seed(arguments.seed);
  request.set_max_iterations(arguments.max_iterations);
  request.mutable_human()->set_absent(arguments.no_human);
  request.mutable_human()->set_reach_slot_label(arguments.human_reach);
  GlobalOptions call = options;
  // Up to two budgets per movement (look-ahead's candidates), plus goal generation.
  call.timeout_s = std::max(options.timeout_s, 10 * budget + 30.0);
  auto stub = v1::PlannerService::NewStub(Channel(options));
  v1::PlanActionResponse response;
  const grpc::Status status = stub->PlanAction(CallContext(call).get(), request, &response);
  if (!status.ok()) return ReportFailure("plan action", status, options);
  if (options.json) {
    PrintJson(response);
    return kExitOk;
  }
  std::cout << "object " << response.object_id() << " into " << arguments.slot << ": " << FormatNumber(response.cost_rad(), 3)
            << " rad, " << FormatNumber(response.duration_s(), 2) << " s of motion, planned in "
            << FormatNumber(response.planning_time_s(), 3) << " s\n";
  Table table({"MOVEMENT", "GOALS", "COST (rad)", "DURATION (s)", "POINTS", "PATH"});
  for (const auto& movement : response.movements()) {
    const bool moves = movement.trajectory().points_size() > 0;
    table.AddRow({movement.name(), movement.goal_count() ? std::to_string(movement.goal_count()) : "-",
                  FormatNumber(movement.cost_rad(), 3), FormatNumber(movement.duration_s(), 2),
                  std::to_string(movement.trajectory().points_size()), moves ? PathSourceName(movement.path_source()) : "-"});
  }
  table.Print(std::cout);
  return kExitOk;
}

// The estimate by planning takes seconds per robot task the first time: a call this long at least.
constexpr double kEstimateTimeoutS = 120.0;

// "6.1, 6.5, 7.0": each sample with one decimal.
std::string Samples(const google::protobuf::RepeatedField<double>& samples) {
  std::string text;
  for (double sample : samples) text += (text.empty() ? "" : ", ") + FormatNumber(sample, 1);
  return text.empty() ? "-" : text;
}

void PrintEstimate(const v1::DurationEstimate& estimate, bool kept) {
  std::map<std::string, int> synergy_entries;  // robot task id -> its entries
  for (const auto& entry : estimate.synergy()) ++synergy_entries[entry.robot_task_id()];
  Table table({"TASK", "NOMINAL ± DELTA (s)", "SAMPLES IDLE (s)", "SAMPLES AT WORK (s)", "WORST INTERFERENCE (s)",
               "SYNERGY ENTRIES"});
  for (const auto& task : estimate.robot_tasks()) {
    table.AddRow({task.task_id(), FormatNumber(task.nominal_s(), 2) + " ± " + FormatNumber(task.delta_s(), 2),
                  Samples(task.samples_s()), Samples(task.at_work_samples_s()), FormatNumber(task.worst_interference_s(), 2),
                  std::to_string(synergy_entries[task.task_id()])});
  }
  table.Print(std::cout);
  if (estimate.unplannable_task_ids_size() > 0) {
    std::cout << "unplannable robot tasks (left to the human where it may do them):";
    for (const auto& task : estimate.unplannable_task_ids()) std::cout << " " << task;
    std::cout << "\n";
  }
  std::cout << "\n"
            << estimate.robot_tasks_size() << " robot tasks, " << estimate.actions_planned()
            << " actions planned, computation time " << FormatNumber(estimate.computation_s(), 1) << " s, "
            << (kept ? "kept (computed before)" : "computed now") << ", scene version " << estimate.scene_version()
            << ", beside a person at pace " << FormatNumber(estimate.human_pace(), 2) << "\n";
}

struct EstimateArguments {
  bool recompute = false;
  bool human_pace_from_history = false;
};

int PlanEstimate(const GlobalOptions& options, const EstimateArguments& arguments) {
  v1::EstimateDurationsRequest request;
  request.set_recompute(arguments.recompute);
  request.set_human_pace_from_history(arguments.human_pace_from_history);
  GlobalOptions call = options;
  call.timeout_s = std::max(options.timeout_s, kEstimateTimeoutS);
  auto context = CallContext(call);
  auto reader = v1::PlannerService::NewStub(Channel(options))->EstimateDurations(context.get(), request);
  v1::EstimateDurationsResponse update;
  std::optional<v1::EstimateDurationsResponse> last;
  while (reader->Read(&update)) {
    if (update.has_progress()) {
      std::cerr << "estimating robot durations: " << update.progress().tasks_done() << "/"
                << update.progress().tasks_total() << " " << update.progress().task_id() << std::endl;
    } else if (update.has_estimate()) {
      last = update;
    }
  }
  const grpc::Status status = reader->Finish();
  if (!status.ok()) return ReportFailure("plan estimate", status, options);
  if (!last) {
    std::cerr << "tandem: plan estimate failed: the server's stream ended without an estimate\n";
    return kExitCallFailed;
  }
  if (options.json) {
    PrintJson(*last);
  } else {
    PrintEstimate(last->estimate(), last->kept());
  }
  return kExitOk;
}

}  // namespace

void AddPlanCommands(CLI::App& app, const GlobalOptions& options, int& exit_code) {
  CLI::App* plan = app.add_subcommand("plan", "plan the process or a robot action");
  plan->require_subcommand(1);
  auto arguments = std::make_shared<ProcessArguments>();
  CLI::App* process = plan->add_subcommand("process", "plan which worker does which task, when");
  process->add_option("--mosaic", arguments->mosaic, "plan the stored scene's mosaic (optionally: check its name)")
      ->expected(0, 1)
      ->each([arguments](const std::string&) { arguments->use_mosaic = true; });
  process->add_flag_callback("--stored-mosaic", [arguments] { arguments->use_mosaic = true; },
                             "plan the stored scene's mosaic, whatever its name");
  process->add_flag("--durations-from-history", arguments->durations_from_history,
                    "the mosaic's durations as executions measured them, the estimate where none did");
  process->add_option("--model", arguments->model_file, "a process model file (JSON of tandem.v1.ProcessModel)");
  process->add_option("--strategy", arguments->strategy,
                      "optimized, depth-first, hr-balancing, weighted-a-star, feasible, fixed-duration")
      ->capture_default_str();
  process->add_option("--level", arguments->level,
                      "the mosaic's model: task (the action planner picks the cube) or movement (the baseline "
                      "that plans every cube and slot)")
      ->capture_default_str();
  process->add_option("--budget", arguments->budget, "search time budget, e.g. 2s or 500ms")->capture_default_str();
  process->add_option("--stop-gap", arguments->stop_gap, "stop once within this fraction of the lower bound");
  process->add_option("--seed", arguments->seed, "seed of the random choices")->capture_default_str();
  process->add_option("--svg", arguments->svg_file, "also write the Gantt chart as SVG to this file");
  process->callback([&options, &exit_code, arguments] { exit_code = PlanProcess(options, *arguments); });

  auto estimated = std::make_shared<EstimateArguments>();
  CLI::App* estimate = plan->add_subcommand(
      "estimate", "estimate the stored mosaic's robot durations by planning, as plan process uses them");
  estimate->add_flag("--recompute", estimated->recompute,
                     "compute the estimate anew even when one is kept for the scene");
  estimate->add_flag("--human-pace-from-history", estimated->human_pace_from_history,
                     "play the person at the pace executions measured of them (as plan process "
                     "--durations-from-history does)");
  estimate->callback([&options, &exit_code, estimated] { exit_code = PlanEstimate(options, *estimated); });

  auto action = std::make_shared<ActionArguments>();
  CLI::App* action_command = plan->add_subcommand("action", "plan one robot pick-and-place against the stored scene");
  action_command->add_option("--object", action->object_tags, "pick a free object with this tag, KEY=VALUE (repeatable)");
  action_command->add_option("--object-id", action->object_id, "or exactly this object");
  action_command->add_option("--slot", action->slot, "the target slot, e.g. B2")->required();
  action_command->add_option("--strategy", action->strategy, "multi-goal, single-goal, precomputed or lookahead")
      ->capture_default_str();
  action_command->add_option("--budget", action->budget, "planning budget per movement, e.g. 1s")->capture_default_str();
  action_command->add_option("--seed", action->seed, "seed of the random planner")->capture_default_str();
  action_command->add_option("--max-iterations", action->max_iterations,
                             "planner iterations per movement at most (0: none); with it, a seeded plan repeats exactly");
  action_command->add_option("--human-reach", action->human_reach, "the slot the human reaches toward meanwhile");
  action_command->add_flag("--no-human", action->no_human,
                           "plan as if nobody were in the cell (a guarded cell only: scene guarded true)");
  action_command->callback([&options, &exit_code, action] { exit_code = PlanAction(options, *action); });
}

}  // namespace tandem::client
