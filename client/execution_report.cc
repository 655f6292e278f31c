#include "client/execution_report.h"

#include <iostream>
#include <map>

#include "client/gantt.h"
#include "client/table.h"

namespace tandem::client {

std::string StateName(v1::ExecutionState state) {
  std::string name = v1::ExecutionState_Name(state);
  return name.substr(std::string("EXECUTION_STATE_").size());
}

std::string TaskStatusName(v1::TaskStatus status) {
  std::string name = v1::TaskStatus_Name(status);
  return name.substr(std::string("TASK_STATUS_").size());
}

namespace {

std::string Time(double seconds) { return seconds < 0 ? "-" : FormatNumber(seconds, 1); }

}  // namespace

v1::ProcessPlan ActualTimelines(const v1::Execution& execution, double* end) {
  v1::ProcessPlan actual;
  std::map<std::string, v1::Timeline*> by_worker;
  *end = 0.0;
  for (const auto& task : execution.tasks()) {
    if (task.actual_start_s() < 0) continue;
    v1::Timeline*& timeline = by_worker[task.worker_id()];
    if (!timeline) {
      timeline = actual.add_timelines();
      timeline->set_worker_id(task.worker_id());
    }
    auto* token = timeline->add_tokens();
    token->set_value(task.task_id());
    const double finish = task.actual_end_s() >= 0 ? task.actual_end_s() : execution.now_s();
    token->set_expected_start_s(task.actual_start_s());
    token->set_expected_end_s(finish);
    *token->mutable_start() = task.start_window();
    *token->mutable_end() = task.end_window();
    *end = std::max(*end, finish);
  }
  return actual;
}

void PrintMetrics(const v1::ExecutionMetrics& m) {
  // An execution stored before the initial plan was kept has no planned makespan.
  const std::string planned =
      m.planned_makespan_s() > 0 ? ", planned " + FormatNumber(m.planned_makespan_s(), 1) + " s" : std::string();
  std::cout << "process time ET_P " << FormatNumber(m.process_time_s(), 1) << " s" << planned << " (robot "
            << FormatNumber(m.robot_time_s(), 1) << " s, human " << FormatNumber(m.human_time_s(), 1) << " s), idle IT "
            << FormatNumber(m.idle_time_percent(), 1) << " %, concurrent CT " << FormatNumber(m.concurrent_time_percent(), 1)
            << " %, safety holds ST " << FormatNumber(m.safety_stop_time_s(), 1) << " s, robot distance "
            << FormatNumber(m.robot_distance_rad(), 2) << " rad, replans " << m.replans()
            << ", tasks outside their duration bounds " << m.tasks_outside_bounds() << "\n";
}

void PrintTasks(const v1::Execution& execution) {
  std::cout << "execution " << execution.id() << ": " << StateName(execution.state())
            << (execution.failure().empty() ? "" : " (" + execution.failure() + ")") << ", at "
            << FormatNumber(execution.now_s(), 1) << " s\n";
  Table table({"TASK", "WORKER", "STATUS", "START WINDOW", "END WINDOW", "STARTED", "ENDED", "OBJECT"});
  for (const auto& task : execution.tasks()) {
    table.AddRow({task.task_id(), task.worker_id(), TaskStatusName(task.status()), Window(task.start_window()),
                  Window(task.end_window()), Time(task.actual_start_s()), Time(task.actual_end_s()), task.object_id()});
  }
  table.Print(std::cout);
  PrintMetrics(execution.metrics());
}

void PrintExecution(const v1::Execution& execution, const std::string& svg_file) {
  PrintTasks(execution);
  double end = 0.0;
  const v1::ProcessPlan actual = ActualTimelines(execution, &end);
  if (end > 0) {
    std::cout << "\n";
    PrintGantt(actual, end, std::cout, "what happened");
    if (!svg_file.empty()) {
      WriteSvg(actual, end, svg_file);
      std::cout << "Gantt chart written to " << svg_file << "\n";
    }
  }
}

}  // namespace tandem::client
