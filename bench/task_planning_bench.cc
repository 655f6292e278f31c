// task_planning: the paper's Experiment 1 on our cell. For mosaic-4/9/16/50 and each strategy, the
// planning time (median of repeated runs), the expected makespan f_d, the synergy f_s, the human/robot
// split and the gap to the lower bound, beside the paper's planning times; for mosaic-4 and -9 also the
// exact optimum by exhaustive enumeration of the allocations (without precedences the expected makespan
// is the larger worker load, so the best allocation is the optimum).
//
// Protocol: the models are built from data/scenes/mosaic-N.json exactly as the server builds them (robot
// durations from IK and joint speed, human durations from reach). "optimized" is the default strategy
// with stop_gap 0.01 (stop once proven within 1 % of the lower bound) and a 1 s budget;
// "optimized_full_budget" runs the same search with stop_gap 0 (stop only when proven optimal or at 1 s);
// "optimized_proven" reports that run as the proof it is meant to be (proven: the search completed).
//
// Beyond the shipped mosaics: "scale", multi-agent cells of 2 x 2 and 3 x 3 workers with 100, 200 and 500
// tasks in rows (each task after the one below it) with synergy (process::GenerateCellModel), OPTIMIZED
// with stop_gap 0.05 and a 5 s budget; "generated", 20 seeded mosaics of 16-64 slots with their own
// colour patterns, allocations, table poses and posts (process::GenerateMosaic), OPTIMIZED with stop_gap
// 0.01 and a 1 s budget, summarized by the worst and the median.
//
// Usage: task_planning_bench --data DIR --out FILE.json --markdown FILE.md [--quick]

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "bench/driver_util.h"
#include "core/model/process_bounds.h"
#include "core/process/model_families.h"
#include "core/process/mosaic_model.h"
#include "core/process/movement_level.h"
#include "core/process/plan_checker.h"
#include "core/process/process_planner.h"
#include "core/process/robot_durations.h"
#include "core/robot/inverse_kinematics.h"

namespace {

using namespace tandem;

struct Row {
  std::string name;
  timeline::Strategy strategy;
  double stop_gap;
  bool fixed_durations = false;
};

using bench::Median;
using bench::Number;

// One planning run as the benchmark sees it: the result and the model its plan is checked against.
struct Run {
  process::ProcessPlanningResult planning;
  model::ProcessModel checked_model;
  bool fixed_durations = false;
  int alternatives = 0;  // movement level only
};

// A row of the table: `repetitions` runs (seeds 1..n) of `plan`, timed as wall clock.
struct Measured {
  std::vector<double> times_ms;
  Run last;
  bool checked = true;
};

template <typename Plan>
absl::StatusOr<Measured> Measure(int repetitions, Plan plan, double budget_s = 1.0) {
  Measured measured;
  for (int r = 0; r < repetitions; ++r) {
    const Termination termination = Termination::After(budget_s);
    const auto start = std::chrono::steady_clock::now();
    absl::StatusOr<Run> run = plan(static_cast<std::uint64_t>(r + 1), termination);
    measured.times_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    if (!run.ok()) return run.status();
    measured.checked = measured.checked &&
                       process::CheckPlan(run->checked_model, run->planning.plan, run->fixed_durations).ok();
    measured.last = *std::move(run);
  }
  return measured;
}

int Tasks(const model::ProcessPlan& plan, const std::string& worker) {
  for (const auto& timeline : plan.timelines) {
    if (timeline.worker_id == worker) return static_cast<int>(timeline.tokens.size());
  }
  return 0;
}

// The "scale" and "generated" families (see the top of this file), as JSON members and markdown tables.
bool MeasureFamilies(bool quick, const std::string& data_dir, const std::shared_ptr<const robot::InverseKinematics>& ik,
                     std::ostringstream& json, std::ostringstream& scale_md, std::ostringstream& generated_md) {
  const int repetitions = quick ? 1 : 3;
  auto plan = [](const model::ProcessModel& m, double stop_gap, double budget_s, int reps) -> absl::StatusOr<Measured> {
    return Measure(reps, [&](std::uint64_t seed, const Termination& termination) -> absl::StatusOr<Run> {
      process::ProcessPlanningOptions planning;
      planning.stop_gap = stop_gap;
      planning.seed = seed;
      auto result = process::PlanProcess(m, planning, termination);
      if (!result.ok()) return result.status();
      return Run{*std::move(result), m, false, 0};
    }, budget_s);
  };
  auto gap_pct = [](const process::ProcessPlanningResult& r) {
    return 100.0 * (r.plan.makespan_s - r.lower_bound_s) / r.lower_bound_s;
  };
  json << ",\n  \"scale\": {";
  scale_md << "| cell (robots x humans - tasks) | planning time median (ms) | makespan (s) | lower bound (s) | gap (%) | checker |\n"
           << "|---|---:|---:|---:|---:|---|\n";
  bool first = true;
  for (const int workers : {2, 3}) {
    for (const int tasks : {100, 200, 500}) {
      process::CellFamilyOptions cell;
      cell.robots = workers;
      cell.humans = workers;
      cell.tasks = tasks;
      const model::ProcessModel m = process::GenerateCellModel(cell);
      const std::string key = std::to_string(workers) + "x" + std::to_string(workers) + "-" + std::to_string(tasks);
      auto measured = plan(m, 0.05, 5.0, repetitions);
      if (!measured.ok()) {
        std::cerr << "scale " << key << ": " << measured.status() << "\n";
        return false;
      }
      const auto& r = measured->last.planning;
      const double median = Median(measured->times_ms);
      json << (first ? "" : ",") << "\n    \"" << key << "\": {\"planning_time_ms\": {\"median\": " << Number(median)
           << "}, \"makespan\": " << Number(r.plan.makespan_s, 4) << ", \"lower_bound\": " << Number(r.lower_bound_s, 4)
           << ", \"gap_pct\": " << Number(gap_pct(r), 2) << ", \"nodes_expanded\": " << r.nodes_expanded
           << ", \"plan_checker_passed\": " << (measured->checked ? "true" : "false") << "}";
      first = false;
      scale_md << "| " << key << " | " << Number(median, 1) << " | " << Number(r.plan.makespan_s, 2) << " | "
               << Number(r.lower_bound_s, 2) << " | " << Number(gap_pct(r), 2) << " | " << (measured->checked ? "ok" : "FAILED")
               << " |\n";
      std::cerr << "scale " << key << ": " << Number(median, 1) << " ms, gap " << Number(gap_pct(r), 2) << " %\n";
    }
  }
  json << "\n  }";
  scale_md << "\nOPTIMIZED, stop_gap 0.05, budget 5 s, " << repetitions << " run(s) per row; rows of 10 tasks, each task after\n"
           << "the one below it; about 30 % robot only, 20 % human only, the rest either kind.\n";

  auto base = bench::LoadScene(data_dir, "mosaic-50");
  if (!base.ok()) {
    std::cerr << base.status() << "\n";
    return false;
  }
  constexpr int kGenerated = 20;
  std::vector<double> medians;
  double worst_time = 0.0;
  double worst_gap = 0.0;
  std::string worst_time_name;
  std::string worst_gap_name;
  bool all_checked = true;
  std::ostringstream list;
  for (int k = 0; k < kGenerated; ++k) {
    const int slots = 16 + k * 48 / (kGenerated - 1);
    const process::GeneratedMosaic generated = process::GenerateMosaic(*base, slots, static_cast<std::uint64_t>(k + 1));
    process::MosaicModelOptions options;
    options.allocation = generated.allocation;
    options.robot_duration = process::RobotJointMotionDuration(ik, generated.scene);
    options.human_duration = process::HumanReachDuration(generated.scene.human);
    auto m = process::BuildMosaicModel(generated.scene, options);
    if (!m.ok()) {
      std::cerr << generated.scene.name << ": " << m.status() << "\n";
      return false;
    }
    auto measured = plan(*m, 0.01, 1.0, quick ? 3 : 5);
    if (!measured.ok()) {
      std::cerr << generated.scene.name << ": " << measured.status() << "\n";
      return false;
    }
    const double median = Median(measured->times_ms);
    const double gap = gap_pct(measured->last.planning);
    medians.push_back(median);
    all_checked = all_checked && measured->checked;
    if (median > worst_time) {
      worst_time = median;
      worst_time_name = generated.scene.name;
    }
    if (gap > worst_gap) {
      worst_gap = gap;
      worst_gap_name = generated.scene.name;
    }
    list << (k == 0 ? "" : ", ") << "{\"name\": \"" << generated.scene.name << "\", \"slots\": " << slots
         << ", \"planning_time_ms\": " << Number(median) << ", \"gap_pct\": " << Number(gap, 3) << "}";
  }
  json << ",\n  \"generated\": {\"count\": " << kGenerated << ", \"worst_time_ms\": " << Number(worst_time)
       << ", \"worst_time_mosaic\": \"" << worst_time_name << "\", \"worst_gap_pct\": " << Number(worst_gap, 3)
       << ", \"worst_gap_mosaic\": \"" << worst_gap_name << "\", \"median_time_ms\": " << Number(Median(medians))
       << ", \"plan_checker_passed\": " << (all_checked ? "true" : "false") << ",\n    \"mosaics\": [" << list.str() << "]}";
  generated_md << "| generated mosaics | count | median time (ms) | worst time (ms) | worst gap (%) | checker |\n"
               << "|---|---:|---:|---:|---:|---|\n"
               << "| 16-64 slots | " << kGenerated << " | " << Number(Median(medians), 1) << " | " << Number(worst_time, 1) << " ("
               << worst_time_name << ") | " << Number(worst_gap, 3) << " (" << worst_gap_name << ") | "
               << (all_checked ? "ok" : "FAILED") << " |\n\nOPTIMIZED, stop_gap 0.01, budget 1 s; time per mosaic is the median of "
               << (quick ? 3 : 5) << " runs.\n";
  std::cerr << "generated: worst " << Number(worst_time, 1) << " ms, worst gap " << Number(worst_gap, 3) << " %\n";
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  const auto arguments = bench::ParseDriverArguments(argc, argv, "task_planning");
  if (!arguments) return 2;
  const std::string& data_dir = arguments->data_dir;
  const std::string& out_file = arguments->out_file;
  const std::string& markdown_file = arguments->markdown_file;
  const bool quick = arguments->quick;
  const int repetitions = quick ? 3 : 10;
  auto robot = robot::RobotModel::FromUrdfFile(data_dir + "/robot/ur5_track.urdf");
  if (!robot.ok()) {
    std::cerr << robot.status() << "\n";
    return 1;
  }
  auto ik = std::make_shared<const robot::InverseKinematics>(*robot);
  const std::map<std::string, double> paper_ms = {{"mosaic-4", 392}, {"mosaic-9", 1991}, {"mosaic-16", 8942}};
  const std::vector<Row> rows = {{"optimized", timeline::Strategy::kOptimized, 0.01},
                                 {"optimized_full_budget", timeline::Strategy::kOptimized, 0.0},
                                 {"hr_balancing", timeline::Strategy::kHrBalancing, 0.01},
                                 {"weighted_a_star", timeline::Strategy::kWeightedAStar, 0.01},
                                 {"depth_first", timeline::Strategy::kDepthFirst, 0.01},
                                 {"feasible", timeline::Strategy::kFeasible, 0.0},
                                 {"fixed_duration", timeline::Strategy::kDepthFirst, 0.0, true}};

  std::ostringstream json;
  std::ostringstream md;
  json << "{\n  \"benchmark\": \"task_planning\",\n  \"quick\": " << (quick ? "true" : "false")
       << ",\n  \"repetitions\": " << repetitions << ",\n  \"budget_s\": 1.0,\n  \"mosaics\": {";
  md << "| mosaic | strategy | planning time median (ms) | paper (ms) | makespan (s) | synergy (s) | lower bound (s) | gap (%) | robot/human | checker |\n";
  md << "|---|---|---:|---:|---:|---:|---:|---:|---|---|\n";
  bool first_mosaic = true;
  for (const std::string name : {"mosaic-4", "mosaic-9", "mosaic-16", "mosaic-50"}) {
    const auto loaded = bench::LoadScene(data_dir, name);
    if (!loaded.ok()) {
      std::cerr << loaded.status() << "\n";
      return 1;
    }
    const model::Scene& scene = *loaded;
    process::MosaicModelOptions options;
    options.robot_duration = process::RobotJointMotionDuration(ik, scene);
    options.human_duration = process::HumanReachDuration(scene.human);
    auto built = process::BuildMosaicModel(scene, options);
    if (!built.ok()) {
      std::cerr << built.status() << "\n";
      return 1;
    }
    const model::ProcessModel& model = *built;
    json << (first_mosaic ? "" : ",") << "\n    \"" << name << "\": {\n      \"tasks\": " << model.tasks.size();
    first_mosaic = false;
    if (paper_ms.count(name)) json << ",\n      \"paper_planning_time_ms\": " << paper_ms.at(name);
    // The exact optimum where enumerating the allocations is cheap (mosaic-4 and -9).
    std::optional<double> optimum;
    if (model.tasks.size() <= 9) optimum = *model::ExhaustiveMakespanOptimum(model);
    if (optimum) json << ",\n      \"exact_optimum_makespan\": " << Number(*optimum, 4);
    auto emit = [&](const std::string& row_name, const Measured& m, bool with_synergy) {
      const auto& planning = m.last.planning;
      const double makespan = planning.plan.makespan_s;
      const double gap = 100.0 * (makespan - planning.lower_bound_s) / planning.lower_bound_s;
      const double median = Median(m.times_ms);
      json << ",\n      \"" << row_name << "\": {\"planning_time_ms\": {\"median\": " << Number(median)
           << ", \"min\": " << Number(*std::min_element(m.times_ms.begin(), m.times_ms.end()))
           << ", \"max\": " << Number(*std::max_element(m.times_ms.begin(), m.times_ms.end())) << "}, \"makespan\": "
           << Number(makespan, 4) << ", \"synergy\": " << (with_synergy ? Number(planning.plan.synergy_s, 4) : "null")
           << ", \"lower_bound\": " << Number(planning.lower_bound_s, 4) << ", \"gap_percent\": " << Number(gap, 2)
           << ", \"robot_tasks\": " << Tasks(planning.plan, "robot") << ", \"human_tasks\": " << Tasks(planning.plan, "human")
           << ", \"nodes_expanded\": " << planning.nodes_expanded
           << ", \"plan_checker_passed\": " << (m.checked ? "true" : "false");
      if (m.last.alternatives > 0) json << ", \"alternatives\": " << m.last.alternatives;
      if (optimum) json << ", \"gap_to_exact_optimum_percent\": " << Number(100.0 * (makespan - *optimum) / *optimum, 2);
      json << "}";
      md << "| " << name << " | " << row_name
         << (m.last.alternatives > 0 ? " (" + std::to_string(m.last.alternatives) + " alternatives)" : "") << " | "
         << Number(median, 1) << " | " << (paper_ms.count(name) ? Number(paper_ms.at(name), 0) : "-") << " | "
         << Number(makespan, 2) << " | " << (with_synergy ? Number(planning.plan.synergy_s, 2) : "-") << " | "
         << Number(planning.lower_bound_s, 2) << " | " << Number(gap, 2) << " | " << Tasks(planning.plan, "robot") << "/"
         << Tasks(planning.plan, "human") << " | " << (m.checked ? "ok" : "FAILED") << " |\n";
      std::cerr << name << " " << row_name << ": " << Number(median, 1) << " ms, makespan " << Number(makespan, 2) << "\n";
    };
    std::optional<Measured> full_budget;
    for (const Row& row : rows) {
      auto measured = Measure(repetitions, [&](std::uint64_t seed, const Termination& termination) -> absl::StatusOr<Run> {
        process::ProcessPlanningOptions planning;
        planning.strategy = row.strategy;
        planning.fixed_durations = row.fixed_durations;
        planning.stop_gap = row.stop_gap;
        planning.seed = seed;
        auto result = process::PlanProcess(model, planning, termination);
        if (!result.ok()) return result.status();
        return Run{*std::move(result), model, row.fixed_durations, 0};
      });
      if (!measured.ok()) {
        std::cerr << name << " " << row.name << ": " << measured.status() << "\n";
        return 1;
      }
      emit(row.name, *measured, true);
      if (row.name == "optimized_full_budget") full_budget = *measured;
    }
    // The stop_gap 0 run, as the proof of optimality it is meant to be.
    const auto& proof = full_budget->last.planning;
    json << ",\n      \"optimized_proven\": {\"planning_time_ms\": {\"median\": " << Number(Median(full_budget->times_ms))
         << "}, \"makespan\": " << Number(proof.plan.makespan_s, 4) << ", \"lower_bound\": " << Number(proof.lower_bound_s, 4)
         << ", \"proven\": " << (proof.search_complete ? "true" : "false") << ", \"nodes_expanded\": " << proof.nodes_expanded << "}";
    md << "| " << name << " | optimized_proven (" << (proof.search_complete ? "proven" : "NOT proven") << ") | "
       << Number(Median(full_budget->times_ms), 1) << " | | " << Number(proof.plan.makespan_s, 2) << " | | "
       << Number(proof.lower_bound_s, 2) << " | | | |\n";
    // MOVEMENT_LEVEL: the same search on the movement-level model of the same scene (no synergy in it).
    auto movement = Measure(repetitions, [&](std::uint64_t seed, const Termination& termination) -> absl::StatusOr<Run> {
      process::ProcessPlanningOptions planning;
      planning.stop_gap = 0.01;
      planning.seed = seed;
      auto result = process::PlanMovementLevel(scene, options, planning, termination);
      if (!result.ok()) return result.status();
      return Run{std::move(result->planning), std::move(result->realized_model), false, result->alternatives};
    });
    if (!movement.ok()) {
      std::cerr << name << " movement_level: " << movement.status() << "\n";
      return 1;
    }
    emit("movement_level", *movement, false);
    if (optimum) {
      md << "| " << name << " | exact optimum (exhaustive) | | | " << Number(*optimum, 2) << " | | | | | |\n";
    }
    json << "\n    }";
  }
  json << "\n  }";
  std::ostringstream scale_md;
  std::ostringstream generated_md;
  if (!MeasureFamilies(quick, data_dir, ik, json, scale_md, generated_md)) return 1;
  json << "\n}\n";
  md << "\n" << repetitions << " runs per row" << (quick ? " (quick)" : "")
     << "; budget 1 s; times are wall-clock medians on this machine. movement_level leaves synergy out and its\n"
     << "lower bound is its own model's (cube choice included).\n";
  md << "\n" << scale_md.str() << "\n" << generated_md.str();
  std::ofstream(out_file) << json.str();
  std::ofstream(markdown_file) << md.str();
  return 0;
}
