// The executive's benchmark (bench/run.sh execution): replanning time after a late human on mosaic-16 and
// mosaic-50, the executive's own overhead per event (action planning left out), and the wall time of a
// whole mosaic-50 execution on the virtual clock with scripted workers and every robot action planned
// online (multi-goal, with the human reaching), the scene following the work as the server makes it.

#include <chrono>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <memory>

#include "bench/driver_util.h"
#include "core/collision/allowed_collision_sampling.h"
#include "core/collision/collision_world.h"
#include "core/execution/executive.h"
#include "core/execution/scene_action_planner.h"
#include "core/process/mosaic_model.h"
#include "core/process/robot_durations.h"

namespace tandem {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point start) { return std::chrono::duration<double, std::milli>(Clock::now() - start).count(); }

// No geometry: every robot task's action is an empty plan, so that only the executive's own work is timed.
class NoGeometry final : public execution::RobotActionPlanner {
 public:
  absl::StatusOr<action::ActionPlan> Plan(const execution::RobotActionRequest&) override { return action::ActionPlan{}; }
};

struct RunTimes {
  double wall_s = 0.0;
  double executive_ms = 0.0;   // inside Step() and Report(), action planning included
  double replan_ms = -1.0;     // the call in which the replan happened
  double replan_gap_pct = -1.0;  // the replan's distance to its lower bound
  int events = 0;              // reports and dispatches
  int replans = 0;
  execution::ExecutionState state = execution::ExecutionState::kRunning;
  double process_time_s = 0.0;
};

// Scripted workers on a virtual clock: each starts what it is sent at once and takes `duration`.
RunTimes Execute(const model::ProcessModel& model, const model::ProcessPlan& plan, execution::RobotActionPlanner& planner,
                 const std::function<double(const model::TaskDuration&, const std::string&)>& duration,
                 std::function<std::string(const execution::TaskProgress&)> on_done = {}) {
  RunTimes times;
  const auto start = Clock::now();
  execution::VirtualClock clock;
  execution::ExecutiveOptions options;
  options.on_task_done = std::move(on_done);
  auto executive = execution::Executive::Start(model, plan, clock, planner, options);
  if (!executive.ok()) {
    std::cerr << executive.status() << "\n";
    return times;
  }
  std::multimap<double, execution::WorkerEvent> pending;
  auto timed = [&](auto&& call) {
    const int replans_before = (*executive)->Metrics().replans;
    const auto begin = Clock::now();
    auto result = call();
    const double ms = MsSince(begin);
    times.executive_ms += ms;
    if ((*executive)->Metrics().replans > replans_before && times.replan_ms < 0) times.replan_ms = ms;
    return result;
  };
  for (int step = 0; step < 100000 && (*executive)->state() == execution::ExecutionState::kRunning; ++step) {
    const std::vector<execution::Dispatch> dispatches = timed([&] { return (*executive)->Step(); });
    for (const execution::Dispatch& dispatch : dispatches) {
      ++times.events;
      const double now = clock.NowS();
      const model::Task& task = *std::find_if(model.tasks.begin(), model.tasks.end(), [&](const auto& t) { return t.id == dispatch.task_id; });
      const model::TaskDuration& d = *std::find_if(task.durations.begin(), task.durations.end(),
                                                   [&](const auto& x) { return x.worker_id == dispatch.worker_id; });
      execution::WorkerEvent started{execution::WorkerEventKind::kStarted, dispatch.worker_id, task.id, now, {}, 0.0, {}};
      const double end = now + duration(d, task.id);
      execution::WorkerEvent finished{execution::WorkerEventKind::kFinished, dispatch.worker_id, task.id, end, {}, 0.0, {}};
      pending.insert({now, started});
      pending.insert({end, finished});
    }
    const double next = std::min(pending.empty() ? temporal::kInfinity : pending.begin()->first, (*executive)->NextDueS());
    if (!std::isfinite(next)) break;
    (void)clock.AdvanceTo(std::max(next, clock.NowS()));
    while (!pending.empty() && pending.begin()->first <= clock.NowS()) {
      const execution::WorkerEvent event = pending.begin()->second;
      pending.erase(pending.begin());
      ++times.events;
      (void)timed([&] { return (*executive)->Report(event); });
    }
  }
  times.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  if (!(*executive)->replans().empty()) {
    const execution::ReplanRecord& replan = (*executive)->replans().front();
    times.replan_gap_pct = 100.0 * (replan.makespan_s - replan.lower_bound_s) / replan.lower_bound_s;
  }
  times.replans = (*executive)->Metrics().replans;
  times.state = (*executive)->state();
  times.process_time_s = (*executive)->Metrics().process_time_s;
  return times;
}

struct Cell {
  robot::RobotModel robot;
  std::shared_ptr<const robot::InverseKinematics> ik;
  collision::AllowedCollisionMatrix acm;
};

struct Mosaic {
  model::Scene scene;
  model::ProcessModel model;
  model::ProcessPlan plan;
};

absl::StatusOr<Mosaic> PlanMosaic(const Cell& cell, const std::string& data_dir, const std::string& name) {
  auto scene = bench::LoadScene(data_dir, name);
  if (!scene.ok()) return scene.status();
  process::MosaicModelOptions options;
  options.robot_duration = process::RobotJointMotionDuration(cell.ik, *scene);
  options.human_duration = process::HumanReachDuration(scene->human);
  auto model = process::BuildMosaicModel(*scene, options);
  if (!model.ok()) return model.status();
  Termination termination;
  termination.max_iterations = 200000;
  process::ProcessPlanningOptions planning;
  planning.stop_gap = 0.01;
  auto planned = process::PlanProcess(*model, planning, termination);
  if (!planned.ok()) return planned.status();
  return Mosaic{*std::move(scene), *std::move(model), std::move(planned->plan)};
}

// The human's first task of `plan` (it runs 3 s past its longest duration in the replanning runs).
std::string FirstHumanTask(const model::ProcessPlan& plan) {
  for (const auto& timeline : plan.timelines) {
    if (timeline.worker_id == "human" && !timeline.tokens.empty()) return timeline.tokens.front().value;
  }
  return {};
}

}  // namespace
}  // namespace tandem

int main(int argc, char** argv) {
  using namespace tandem;
  const auto arguments = bench::ParseDriverArguments(argc, argv, "execution");
  if (!arguments) return 2;
  const int repetitions = arguments->quick ? 3 : 10;
  auto robot = robot::RobotModel::FromUrdfFile(arguments->data_dir + "/robot/ur5_track.urdf");
  if (!robot.ok()) {
    std::cerr << robot.status() << "\n";
    return 1;
  }
  auto fixtures = bench::LoadScene(arguments->data_dir, "mosaic-50");
  if (!fixtures.ok()) {
    std::cerr << fixtures.status() << "\n";
    return 1;
  }
  auto acm = collision::ComputeAllowedCollisionMatrix(*robot, *fixtures, {2000, 1});
  if (!acm.ok()) {
    std::cerr << acm.status() << "\n";
    return 1;
  }
  const Cell cell{*robot, std::make_shared<const robot::InverseKinematics>(*robot), *acm};

  std::map<std::string, std::vector<double>> replan_ms;
  std::map<std::string, std::vector<double>> replan_gap_pct;
  std::vector<double> overhead_ms;
  for (const char* name : {"mosaic-16", "mosaic-50"}) {
    auto mosaic = PlanMosaic(cell, arguments->data_dir, name);
    if (!mosaic.ok()) {
      std::cerr << name << ": " << mosaic.status() << "\n";
      return 1;
    }
    const std::string late = FirstHumanTask(mosaic->plan);
    NoGeometry planner;
    for (int r = 0; r < repetitions; ++r) {
      const RunTimes run = Execute(mosaic->model, mosaic->plan, planner, [&](const model::TaskDuration& d, const std::string& task) {
        return task == late ? d.max_s() + 3.0 : d.nominal_s;
      });
      if (run.state != execution::ExecutionState::kSucceeded || run.replans != 1) {
        std::cerr << name << ": the late-human run ended " << execution::ToString(run.state) << " after " << run.replans
                  << " replans\n";
        return 1;
      }
      replan_ms[name].push_back(run.replan_ms);
      replan_gap_pct[name].push_back(run.replan_gap_pct);
      if (std::string(name) == "mosaic-50") {
        const RunTimes nominal = Execute(mosaic->model, mosaic->plan, planner,
                                         [](const model::TaskDuration& d, const std::string&) { return d.nominal_s; });
        overhead_ms.push_back(nominal.executive_ms / nominal.events);
      }
    }
    std::cout << name << ": replan after a late human " << bench::Median(replan_ms[name]) << " ms (median of "
              << repetitions << ")\n";
  }

  // A whole mosaic-50 on the virtual clock, every robot action planned online on the scene as it stands.
  auto mosaic = PlanMosaic(cell, arguments->data_dir, "mosaic-50");
  if (!mosaic.ok()) {
    std::cerr << mosaic.status() << "\n";
    return 1;
  }
  std::vector<double> virtual_run_s;
  double process_time_s = 0.0;
  for (int r = 0; r < (arguments->quick ? 1 : 3); ++r) {
    model::Scene scene = mosaic->scene;
    action::PickAndPlaceRequest options;
    options.movement_budget_s = 1.0;
    options.seed = static_cast<std::uint64_t>(r + 1);
    std::map<std::string, action::ActionPlan> actions;
    execution::SceneActionPlanner geometry(
        [&]() -> absl::StatusOr<model::Scene> { return scene; },
        [&](const model::Scene& current) { return collision::CollisionWorld::Create(cell.robot, current, cell.acm); },
        *cell.ik, options);
    // Keep each dispatched action, as the server does, to record its cube and the robot's final configuration.
    struct Recording final : execution::RobotActionPlanner {
      execution::RobotActionPlanner& inner;
      std::map<std::string, action::ActionPlan>& actions;
      Recording(execution::RobotActionPlanner& i, std::map<std::string, action::ActionPlan>& a) : inner(i), actions(a) {}
      absl::StatusOr<action::ActionPlan> Plan(const execution::RobotActionRequest& request) override {
        auto plan = inner.Plan(request);
        if (plan.ok()) actions[request.task_id] = *plan;
        return plan;
      }
    } recording(geometry, actions);
    const RunTimes run = Execute(
        mosaic->model, mosaic->plan, recording, [](const model::TaskDuration& d, const std::string&) { return d.nominal_s; },
        [&](const execution::TaskProgress& done) -> std::string {
          const std::string slot = *process::SlotOfMosaicTask(done.task_id);
          std::string object;
          if (auto action = actions.find(done.task_id); action != actions.end()) {
            object = action->second.object_id;
            scene.robot = {cell.robot.joint_names(), action->second.movements.back().goal};
          } else {
            const model::Slot* target = model::FindSlot(scene, slot);
            for (const auto& o : scene.objects) {
              if (o.state == model::ObjectState::kFree && model::HasAllTags(o.tags, target->required_tags)) {
                object = o.id;
                break;
              }
            }
          }
          model::PlaceObjectInSlot(scene, object, slot);
          return object;
        });
    if (run.state != execution::ExecutionState::kSucceeded) {
      std::cerr << "mosaic-50 online run ended " << execution::ToString(run.state) << "\n";
      return 1;
    }
    virtual_run_s.push_back(run.wall_s);
    process_time_s = run.process_time_s;
  }
  std::cout << "mosaic-50 virtual run: " << bench::Median(virtual_run_s) << " s wall, process time " << process_time_s << " s\n";

  std::ofstream json(arguments->out_file);
  json << "{\n  \"replan_ms\": {";
  bool first = true;
  for (const auto& [name, values] : replan_ms) {
    json << (first ? "" : ", ") << "\"" << name << "\": {\"median\": " << bench::Median(values)
         << ", \"gap_pct\": " << bench::Median(replan_gap_pct[name]) << ", \"runs\": " << values.size() << "}";
    first = false;
  }
  json << "},\n  \"dispatch_overhead_ms\": {\"median\": " << bench::Median(overhead_ms) << ", \"runs\": " << overhead_ms.size()
       << "},\n  \"virtual_run_s\": {\"mosaic-50\": " << bench::Median(virtual_run_s) << ", \"runs\": " << virtual_run_s.size()
       << ", \"process_time_s\": " << process_time_s << "}\n}\n";
  std::ofstream md(arguments->markdown_file);
  md << "| measure | median | target |\n|---|---:|---:|\n";
  for (const char* name : {"mosaic-16", "mosaic-50"}) {
    md << "| replan after a late human, " << name << " (ms) | " << bench::Number(bench::Median(replan_ms[name]), 2)
       << " | " << (std::string(name) == "mosaic-50" ? "<= 100" : "") << " |\n";
    md << "| its plan's gap to the lower bound, " << name << " (%) | "
       << bench::Number(bench::Median(replan_gap_pct[name]), 2) << " | |\n";
  }
  md << "| executive overhead per event, mosaic-50 (ms) | " << bench::Number(bench::Median(overhead_ms), 3) << " | |\n";
  md << "| mosaic-50 on the virtual clock, robot actions planned online (s wall) | " << bench::Number(bench::Median(virtual_run_s), 1)
     << " | <= 60 |\n\n";
  md << repetitions << " runs per replanning row (the human's first task runs 3 s past its longest duration; no geometry, "
     << "so the executive alone is timed); overhead = time inside Step() and Report() per dispatch or report; the "
     << "virtual run's process time is " << bench::Number(process_time_s, 1) << " s.\n";
  std::cout << "wrote " << arguments->out_file << " and " << arguments->markdown_file << "\n";
  return 0;
}
