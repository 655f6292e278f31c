// The tandem CLI as a user's script runs it: output, --json, exit codes and one-line errors.

#include <gmock/gmock.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "tandem/v1/execution.grpc.pb.h"
#include "tandem/v1/planner.pb.h"
#include "tandem/v1/scene.pb.h"
#include "tests/integration/server_process.h"
#include "tests/integration/worker_stream.h"

namespace tandem::testing {
namespace {

using ::testing::ContainsRegex;
using ::testing::HasSubstr;
using ::testing::Not;

class CliTest : public ServerTest {
 protected:
  CommandResult Cli(std::vector<std::string> arguments, const std::string& input = {}) {
    arguments.insert(arguments.begin(), {"--server", server_->address()});
    return RunCli(arguments, {}, input);
  }

  static std::string DataPath(const std::string& relative) { return std::string(TANDEM_DATA_DIR) + "/" + relative; }

  static int Lines(const std::string& text) { return static_cast<int>(std::count(text.begin(), text.end(), '\n')); }
};

TEST_F(CliTest, HealthReportsServing) {
  const auto result = Cli({"health"});
  EXPECT_EQ(result.exit_code, 0) << result.err;
  EXPECT_THAT(result.out, HasSubstr("SERVING"));
}

TEST_F(CliTest, ImportThenListAsTableAndAsJson) {
  auto imported = Cli({"scene", "import", DataPath("scenes/mosaic-50.json")});
  EXPECT_EQ(imported.exit_code, 0) << imported.err;
  EXPECT_THAT(imported.out, HasSubstr("50 objects, 50 slots"));

  const auto table = Cli({"scene", "list"});
  EXPECT_EQ(table.exit_code, 0) << table.err;
  EXPECT_THAT(table.out, HasSubstr("ID"));
  EXPECT_THAT(table.out, HasSubstr("cube-white-12"));
  EXPECT_THAT(table.out, HasSubstr("50 objects"));
  EXPECT_EQ(Lines(table.out), 52);  // header, 50 rows, count

  const auto json = Cli({"scene", "list", "--tag", "color=blue", "--json"});
  ASSERT_EQ(json.exit_code, 0) << json.err;
  v1::ListObjectsResponse parsed;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json.out, &parsed).ok()) << json.out;
  EXPECT_EQ(parsed.objects_size(), 27);
  for (const auto& object : parsed.objects()) EXPECT_EQ(object.tags().at("color"), "blue");

  const auto slots = Cli({"scene", "slots", "--tag", "color=white"});
  EXPECT_EQ(slots.exit_code, 0) << slots.err;
  EXPECT_THAT(slots.out, HasSubstr("12 slots"));
}

TEST_F(CliTest, GetShowsOneObjectOrFailsWithItsId) {
  Cli({"scene", "import", DataPath("scenes/mosaic-4.json")});
  const auto found = Cli({"scene", "get", "cube-blue-01"});
  EXPECT_EQ(found.exit_code, 0) << found.err;
  EXPECT_THAT(found.out, HasSubstr("color=blue"));

  const auto missing = Cli({"scene", "get", "cube-nope"});
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_THAT(missing.err, HasSubstr("NOT_FOUND: object \"cube-nope\" not found"));
  EXPECT_EQ(Lines(missing.err), 1);
}

TEST_F(CliTest, BadSceneFileFailsWithTheFieldNamed) {
  const auto bad_file = directory_.path() / "bad.json";
  {
    std::ofstream out(bad_file);
    out << R"({"objects": [{"id": "c1", "kind": "OBJECT_KIND_CUBE", "size": {"x": 1, "y": 1, "z": 1},
               "pose": {"orientation": {"w": 2}}}]})";
  }
  const auto result = Cli({"scene", "import", bad_file.string()});
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_THAT(result.err, HasSubstr("INVALID_ARGUMENT: objects[0].pose.orientation"));
  EXPECT_EQ(Lines(result.err), 1);

  const auto missing = Cli({"scene", "import", (directory_.path() / "none.json").string()});
  EXPECT_EQ(missing.exit_code, 4);
  EXPECT_THAT(missing.err, HasSubstr("cannot read scene file"));
}

TEST_F(CliTest, ServerDownIsOneClearLineAndExitCodeThree) {
  const int port = std::stoi(server_->address().substr(10));
  server_->Stop();
  const auto result = RunCli({"--server", "127.0.0.1:" + std::to_string(port), "--timeout", "3", "health"});
  EXPECT_EQ(result.exit_code, 3);
  EXPECT_THAT(result.err, HasSubstr("cannot reach tandem-server at 127.0.0.1:"));
  EXPECT_EQ(Lines(result.err), 1);
}

TEST_F(CliTest, ServerAddressComesFromTheEnvironment) {
  const auto result = RunCli({"health"}, {"TANDEM_SERVER=" + server_->address()});
  EXPECT_EQ(result.exit_code, 0) << result.err;
}

TEST_F(CliTest, PlanProcessPrintsTimelinesAndAGanttChart) {
  Cli({"scene", "import", DataPath("scenes/mosaic-16.json")});
  const auto svg = directory_.path() / "gantt.svg";
  // The model's robot durations are estimated first on a fresh database: room for a slow (sanitized) build.
  const auto result =
      Cli({"--timeout", "120", "plan", "process", "--mosaic", "mosaic-16", "--budget", "300ms", "--svg", svg.string()});
  EXPECT_EQ(result.exit_code, 0) << result.err;
  EXPECT_THAT(result.out, HasSubstr("plan of mosaic-16 (optimized): makespan"));
  EXPECT_THAT(result.out, HasSubstr("robot: "));
  EXPECT_THAT(result.out, HasSubstr("human: "));
  EXPECT_THAT(result.out, HasSubstr("Gantt"));
  std::ifstream chart(svg);
  std::stringstream content;
  content << chart.rdbuf();
  EXPECT_THAT(content.str(), HasSubstr("<svg"));
  EXPECT_THAT(content.str(), HasSubstr("<rect"));

  const auto wrong = Cli({"plan", "process", "--mosaic", "mosaic-9"});
  EXPECT_EQ(wrong.exit_code, 1);
  EXPECT_THAT(wrong.err, HasSubstr("the stored scene is \"mosaic-16\""));
}

TEST_F(CliTest, PlanProcessOfTheExampleModelFile) {
  const auto result = Cli({"plan", "process", "--model", DataPath("models/kitting-cell.json"), "--json"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  v1::PlanProcessResponse parsed;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(result.out, &parsed).ok()) << result.out;
  EXPECT_EQ(parsed.model().tasks_size(), 7);
  EXPECT_LE(parsed.plan().objectives().makespan_s(), 120.0);
  EXPECT_GE(parsed.plan().objectives().makespan_s(), parsed.lower_bound_s());
}

TEST_F(CliTest, PlanEstimateShowsItsProgressThenEachRobotTasksDuration) {
  ASSERT_EQ(Cli({"scene", "import", DataPath("scenes/mosaic-9.json")}).exit_code, 0);
  const auto computed = Cli({"plan", "estimate"});
  ASSERT_EQ(computed.exit_code, 0) << computed.err;
  EXPECT_THAT(computed.err, ContainsRegex("estimating robot durations: 1/[0-9]+ PickPlace_[A-C][1-3]\n"));
  EXPECT_THAT(computed.out, HasSubstr("TASK"));
  EXPECT_THAT(computed.out, HasSubstr("NOMINAL ± DELTA (s)"));
  EXPECT_THAT(computed.out, HasSubstr("WORST INTERFERENCE (s)"));
  EXPECT_THAT(computed.out, HasSubstr("SAMPLES IDLE (s)"));
  EXPECT_THAT(computed.out, HasSubstr("SAMPLES AT WORK (s)"));
  // A row: the task, its bound, its samples idle and at work with one decimal, its worst interference and
  // synergy entries.
  EXPECT_THAT(computed.out, ContainsRegex("PickPlace_[A-C][1-3] +[0-9]+\\.[0-9]{2} ± [0-9]+\\.[0-9]{2} +"
                                          "[0-9]+\\.[0-9](, [0-9]+\\.[0-9])* +[0-9]+\\.[0-9](, [0-9]+\\.[0-9])* +"
                                          "[0-9]+\\.[0-9]{2} +[0-9]+\n"));
  EXPECT_THAT(computed.out, ContainsRegex("[0-9]+ robot tasks, [1-9][0-9]* actions planned, computation time "
                                          "[0-9.]+ s, computed now, scene version [1-9][0-9]*, beside a person at pace "
                                          "1\\.00\n"));

  const auto kept = Cli({"plan", "estimate", "--json"});
  ASSERT_EQ(kept.exit_code, 0) << kept.err;
  EXPECT_THAT(kept.err, Not(HasSubstr("estimating")));
  v1::EstimateDurationsResponse parsed;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(kept.out, &parsed).ok()) << kept.out;
  EXPECT_TRUE(parsed.kept());
  EXPECT_GT(parsed.estimate().robot_tasks_size(), 0);
  EXPECT_THAT(Cli({"plan", "estimate"}).out, HasSubstr("kept (computed before)"));
  // No execution yet: the person's pace from the history is the reach estimate's, and the estimate the same.
  const auto at_pace = Cli({"plan", "estimate", "--human-pace-from-history", "--json"});
  ASSERT_EQ(at_pace.exit_code, 0) << at_pace.err;
  v1::EstimateDurationsResponse paced;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(at_pace.out, &paced).ok()) << at_pace.out;
  EXPECT_TRUE(paced.kept());
  EXPECT_EQ(paced.estimate().scene_digest(), parsed.estimate().scene_digest());

  const auto recomputed = Cli({"plan", "estimate", "--recompute", "--json"});
  ASSERT_EQ(recomputed.exit_code, 0) << recomputed.err;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(recomputed.out, &parsed).ok()) << recomputed.out;
  EXPECT_FALSE(parsed.kept());
  EXPECT_THAT(recomputed.err, HasSubstr("estimating robot durations: "));
}

TEST_F(CliTest, PlanEstimateOfNoMosaicIsOneLine) {
  const auto result = Cli({"plan", "estimate"});
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_THAT(result.err, HasSubstr("FAILED_PRECONDITION"));
  EXPECT_EQ(Lines(result.err), 1);
}

TEST_F(CliTest, PlanActionPrintsEachMovementAndWhereItsPathCameFrom) {
  // mosaic-4 keeps PRECOMPUTED's offline phase (run by the first call) short.
  Cli({"scene", "import", DataPath("scenes/mosaic-4.json")});
  const std::vector<std::string> precomputed = {"plan", "action", "--object", "color=blue", "--slot", "A1",
                                                "--strategy", "precomputed", "--budget", "500ms"};
  const auto first = Cli(precomputed);
  ASSERT_EQ(first.exit_code, 0) << first.err;
  EXPECT_THAT(first.out, HasSubstr("into A1"));
  EXPECT_THAT(first.out, HasSubstr("pre_pick"));
  EXPECT_THAT(first.out, HasSubstr("cache hit"));
  EXPECT_THAT(Cli(precomputed).out, HasSubstr("cache hit"));
  Cli({"scene", "import", DataPath("scenes/mosaic-50.json")});
  const auto lookahead = Cli({"plan", "action", "--object", "color=blue", "--slot", "B2", "--strategy", "lookahead",
                              "--human-reach", "E3", "--budget", "500ms", "--json"});
  ASSERT_EQ(lookahead.exit_code, 0) << lookahead.err;
  v1::PlanActionResponse parsed;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(lookahead.out, &parsed).ok()) << lookahead.out;
  EXPECT_EQ(parsed.movements_size(), 9);
  const auto bad = Cli({"plan", "action", "--object", "color=blue", "--slot", "B2", "--strategy", "psychic"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("--strategy \"psychic\""));
}

TEST_F(CliTest, UsageErrorsExitTwo) {
  EXPECT_EQ(Cli({"scene", "frobnicate"}).exit_code, 2);
  EXPECT_EQ(Cli({}).exit_code, 2);
  const auto bad_tag = Cli({"scene", "list", "--tag", "blue"});
  EXPECT_EQ(bad_tag.exit_code, 2);
  EXPECT_THAT(bad_tag.err, HasSubstr("--tag \"blue\" is not KEY=VALUE"));
  EXPECT_THAT(Cli({"--help"}).out, Not(HasSubstr("error")));
  const auto bad_budget = Cli({"plan", "process", "--stored-mosaic", "--budget", "soon"});
  EXPECT_EQ(bad_budget.exit_code, 2);
  EXPECT_THAT(bad_budget.err, HasSubstr("--budget \"soon\""));
}


TEST_F(CliTest, TheSimulatedCellRunsAVirtualExecutionAndTheCliShowsWhatHappened) {
  ASSERT_EQ(Cli({"scene", "import", DataPath("scenes/mosaic-9.json")}).exit_code, 0);
  const auto started = Cli({"exec", "start", "--virtual"});
  ASSERT_EQ(started.exit_code, 0) << started.err;
  EXPECT_THAT(started.out, HasSubstr("execution exec-1 started (9 tasks"));
  const std::string svg = (directory_.path() / "execution.svg").string();
  const auto run = testing::Run(TANDEM_CELL_BIN, {"--server", server_->address(), "--execution", "exec-1", "--svg", svg});
  EXPECT_EQ(run.exit_code, 0) << run.err << run.out;
  EXPECT_THAT(run.out, HasSubstr("execution exec-1: SUCCEEDED"));
  EXPECT_THAT(run.out, HasSubstr("Gantt (what happened"));
  EXPECT_THAT(run.out, HasSubstr("least distance to the human"));
  // Executed against planned, and how many tasks took longer or shorter than their bounds allowed.
  EXPECT_THAT(run.out, ContainsRegex("process time ET_P [0-9.]+ s, planned [0-9.]+ s \\(robot"));
  EXPECT_THAT(run.out, ContainsRegex("tasks outside their duration bounds [0-9]+"));
  EXPECT_TRUE(std::filesystem::exists(svg));
  // Only an execution a server's stop interrupted can be resumed.
  const auto ended = Cli({"exec", "resume", "exec-1"});
  EXPECT_NE(ended.exit_code, 0);
  EXPECT_THAT(ended.err, HasSubstr("only an INTERRUPTED execution can be resumed"));
  const auto bad = testing::Run(TANDEM_CELL_BIN, {"--server", server_->address(), "--move-cube", "cube-blue-01@soon"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("--move-cube \"cube-blue-01@soon\" is not ID@T:x,y,z"));
  const auto listed = Cli({"exec", "list"});
  EXPECT_THAT(listed.out, HasSubstr("exec-1  SUCCEEDED  VIRTUAL"));
  // Watching an execution that has ended shows where it stands, then the summary, and returns.
  const auto watched = Cli({"exec", "watch", "exec-1"});
  EXPECT_EQ(watched.exit_code, 0) << watched.err;
  EXPECT_THAT(watched.out, HasSubstr("current state"));
  EXPECT_THAT(watched.out, HasSubstr("execution exec-1: SUCCEEDED"));
  const auto got = Cli({"exec", "get", "exec-1", "--json"});
  EXPECT_EQ(got.exit_code, 0);
  EXPECT_THAT(got.out, HasSubstr("\"state\": \"EXECUTION_STATE_SUCCEEDED\""));
  EXPECT_THAT(got.out, HasSubstr("\"initialPlan\": {"));
  EXPECT_THAT(got.out, HasSubstr("\"plannedMakespanS\": "));
  EXPECT_THAT(got.out, HasSubstr("\"tasksOutsideBounds\": "));
  const auto shown = Cli({"exec", "get", "exec-1"});
  EXPECT_EQ(shown.exit_code, 0) << shown.err;
  EXPECT_THAT(shown.out, ContainsRegex("process time ET_P [0-9.]+ s, planned [0-9.]+ s"));
  EXPECT_THAT(shown.out, HasSubstr("tasks outside their duration bounds "));
  const auto missing = Cli({"exec", "get", "exec-7"});
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_THAT(missing.err, HasSubstr("NOT_FOUND"));
}

TEST_F(CliTest, TheSimulatedCellsJsonHasThePlannedMakespanAndTheTasksOutsideTheirBounds) {
  ASSERT_EQ(Cli({"scene", "import", DataPath("scenes/mosaic-9.json")}).exit_code, 0);
  const auto run = testing::Run(TANDEM_CELL_BIN, {"--server", server_->address(), "--json"});
  EXPECT_EQ(run.exit_code, 0) << run.err << run.out;
  EXPECT_THAT(run.out, ContainsRegex("\"initialPlan\": ?\\{\"timelines\""));
  EXPECT_THAT(run.out, ContainsRegex("\"plannedMakespanS\": ?[1-9]"));
  EXPECT_THAT(run.out, ContainsRegex("\"tasksOutsideBounds\": ?[0-9]"));
}

TEST_F(CliTest, TheHmiReportsWhatThePersonTypes) {
  ASSERT_EQ(Cli({"scene", "import", DataPath("scenes/mosaic-9.json")}).exit_code, 0);
  ASSERT_EQ(Cli({"exec", "start"}).exit_code, 0);
  // The simulated robot beside the person: the person's first task may wait for a robot task that it blocks.
  const auto robot = testing::BackgroundProcess::Start(
      {TANDEM_CELL_BIN, "--server", server_->address(), "--execution", "exec-1", "--robot-only"},
      directory_.path() / "robot.log");
  ASSERT_NE(robot, nullptr);
  // Enter: the offered task started; a cube that is not in the scene: refused, the task asked for again;
  // Enter: finished; then q.
  const auto hmi = Cli({"hmi", "--execution", "exec-1", "--worker", "human"}, "\ncube-nowhere\n\nq\n");
  EXPECT_EQ(hmi.exit_code, 0) << hmi.err;
  EXPECT_THAT(hmi.out, HasSubstr("connected to exec-1 as human"));
  EXPECT_THAT(hmi.out, HasSubstr("started PickPlace_"));
  EXPECT_THAT(hmi.out, HasSubstr("the server did not take that: "));
  EXPECT_THAT(hmi.out, HasSubstr("cube-nowhere"));
  EXPECT_THAT(hmi.out, ContainsRegex("task PickPlace_[A-Z0-9]+ is still yours"));
  EXPECT_THAT(hmi.out, HasSubstr("finished PickPlace_"));
  const auto got = Cli({"exec", "get", "exec-1"});
  EXPECT_THAT(got.out, HasSubstr("human   DONE"));
  EXPECT_TRUE(robot->Running()) << robot->Log();
  // A virtual-clock execution is no place for a person.
  ASSERT_EQ(Cli({"exec", "cancel", "exec-1"}).exit_code, 0);
  ASSERT_EQ(Cli({"exec", "start", "--virtual"}).exit_code, 0);
  EXPECT_EQ(Cli({"hmi", "--execution", "exec-2"}).exit_code, 2);
}

}  // namespace
}  // namespace tandem::testing
