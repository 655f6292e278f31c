// PlanAction over real gRPC on the 50-cube scene: the trajectories start at the start configuration, are
// continuous, within joint and velocity limits and collision-free at every sample, end with the tool at
// the slot, move an object with the requested tags; multi-goal is not worse than single-goal on the same
// seeded problems; bad requests are named.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <thread>
#include <utility>
#include <vector>

#include "tandem/v1/planner.grpc.pb.h"
#include "tandem/v1/robot.grpc.pb.h"
#include "tandem/v1/scene.grpc.pb.h"
#include "tests/integration/server_process.h"

namespace tandem::testing {
namespace {

using ::testing::HasSubstr;

// Calls of this suite get 60 s unless they say otherwise.
constexpr double kCallS = 60;

class PlanActionTest : public ServerTest {
 protected:
  void SetUp() override {
    ServerTest::SetUp();
    if (HasFatalFailure()) return;
    scenes_ = v1::SceneService::NewStub(server_->channel());
    ASSERT_TRUE(ImportDataScene(server_->channel(), "scenes/mosaic-50.json").ok());
    planner_ = v1::PlannerService::NewStub(server_->channel());
    robot_ = v1::RobotService::NewStub(server_->channel());
  }

  static v1::PlanActionRequest Request(const std::string& color, const std::string& slot, v1::ActionStrategy strategy,
                                       uint64_t seed) {
    v1::PlanActionRequest request;
    (*request.mutable_object()->mutable_tags())["color"] = color;
    request.set_slot_label(slot);
    request.set_strategy(strategy);
    request.set_time_budget_s(0.5);
    request.set_seed(seed);
    return request;
  }

  grpc::Status Plan(const std::string& color, const std::string& slot, v1::ActionStrategy strategy, uint64_t seed,
                    v1::PlanActionResponse* response) {
    return planner_->PlanAction(CallContext(kCallS).get(), Request(color, slot, strategy, seed), response);
  }

  // The server's own account of each PlanAction call so far, from its request log: (status code, ms).
  std::vector<std::pair<std::string, double>> LoggedPlanActions() const {
    std::vector<std::pair<std::string, double>> calls;
    std::istringstream log(server_->Log());
    const std::string key = "/tandem.v1.PlannerService/PlanAction ";
    for (std::string line; std::getline(log, line);) {
      const size_t at = line.find(key);
      if (at == std::string::npos) continue;
      std::istringstream fields(line.substr(at + key.size()));
      std::string code;
      double ms = -1.0;
      fields >> code >> ms;
      calls.push_back({code, ms});
    }
    return calls;
  }

  // The log entry of call number `index` (0-based), waiting up to 2 s for the server to write it.
  std::pair<std::string, double> LoggedPlanAction(size_t index) const {
    for (int i = 0; i < 100; ++i) {
      const auto calls = LoggedPlanActions();
      if (calls.size() > index) return calls[index];
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return {"(not logged)", -1.0};
  }

  std::unique_ptr<v1::SceneService::Stub> scenes_;
  std::unique_ptr<v1::PlannerService::Stub> planner_;
  std::unique_ptr<v1::RobotService::Stub> robot_;
};

TEST_F(PlanActionTest, TrajectoriesAreContinuousWithinLimitsCollisionFreeAndEndAtTheSlot) {
  v1::PlanActionResponse plan;
  const grpc::Status status = Plan("blue", "B2", v1::ACTION_STRATEGY_MULTI_GOAL, 1, &plan);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(plan.movements_size(), 9);

  v1::GetObjectRequest get;
  get.set_id(plan.object_id());
  v1::GetObjectResponse object;
  ASSERT_TRUE(scenes_->GetObject(CallContext(kCallS).get(), get, &object).ok());
  EXPECT_EQ(object.object().tags().at("color"), "blue");

  v1::GetRobotModelResponse model;
  ASSERT_TRUE(robot_->GetRobotModel(CallContext(kCallS).get(), {}, &model).ok());
  v1::GetSceneResponse scene;
  ASSERT_TRUE(scenes_->GetScene(CallContext(kCallS).get(), {}, &scene).ok());
  std::vector<double> previous(scene.scene().robot().positions().begin(), scene.scene().robot().positions().end());

  for (const auto& movement : plan.movements()) {
    SCOPED_TRACE(movement.name());
    const auto& points = movement.trajectory().points();
    if (points.empty()) {  // a gripper command holds the configuration
      for (int j = 0; j < movement.goal().positions_size(); ++j) EXPECT_NEAR(movement.goal().positions(j), previous[j], 1e-9);
      continue;
    }
    for (int j = 0; j < model.joints_size(); ++j) EXPECT_NEAR(points[0].positions(j), previous[j], 1e-9) << "jump at the start";
    for (const auto& point : points) {
      for (int j = 0; j < model.joints_size(); ++j) {
        const auto& joint = model.joints(j);
        EXPECT_GE(point.positions(j), joint.lower_limit() - 1e-9);
        EXPECT_LE(point.positions(j), joint.upper_limit() + 1e-9);
        EXPECT_LE(std::abs(point.velocities(j)), joint.velocity_limit() * (1 + 1e-3));
      }
      v1::CheckCollisionRequest check;
      for (double q : point.positions()) check.mutable_configuration()->add_positions(q);
      v1::CheckCollisionResponse contacts;
      ASSERT_TRUE(robot_->CheckCollision(CallContext(kCallS).get(), check, &contacts).ok());
      EXPECT_FALSE(contacts.in_collision()) << "at t = " << point.time_from_start_s() << " s";
    }
    previous.assign(points.rbegin()->positions().begin(), points.rbegin()->positions().end());
  }

  // The place movement ends with the tool at the slot's place pose, pointing down.
  const auto& place = plan.movements(6);
  ASSERT_EQ(place.name(), "place");
  v1::ComputeFkRequest fk;
  *fk.mutable_configuration() = place.goal();
  v1::ComputeFkResponse tool;
  ASSERT_TRUE(robot_->ComputeFk(CallContext(kCallS).get(), fk, &tool).ok());
  v1::GetSlotRequest get_slot;
  get_slot.set_label("B2");
  v1::GetSlotResponse slot;
  ASSERT_TRUE(scenes_->GetSlot(CallContext(kCallS).get(), get_slot, &slot).ok());
  const auto& p = tool.tool().pose().position();
  const auto& s = slot.slot().pose().position();
  EXPECT_LT(std::hypot(p.x() - s.x(), p.y() - s.y(), p.z() - s.z()), 1e-3);
  const auto& q = tool.tool().pose().orientation();
  const double tool_z_z = 1 - 2 * (q.x() * q.x() + q.y() * q.y());  // z component of the tool's z axis
  EXPECT_NEAR(tool_z_z, -1.0, 1e-6);
}

TEST_F(PlanActionTest, MultiGoalIsNotWorseThanSingleGoalOnTheSameSeededProblems) {
  for (const char* slot : {"B2", "E3"}) {
    for (uint64_t seed : {1, 2}) {
      SCOPED_TRACE(std::string(slot) + " seed " + std::to_string(seed));
      // An iteration cap and a budget no movement reaches: the same calls give the same plans on any machine
      // under any load, so both strategies must succeed here and the comparison always runs.
      auto request = [&](v1::ActionStrategy strategy) {
        v1::PlanActionRequest r = Request("blue", slot, strategy, seed);
        r.set_time_budget_s(60.0);
        r.set_max_iterations(3000);
        return r;
      };
      v1::PlanActionResponse multi;
      v1::PlanActionResponse single;
      const grpc::Status multi_status = planner_->PlanAction(CallContext(kCallS).get(), request(v1::ACTION_STRATEGY_MULTI_GOAL), &multi);
      ASSERT_TRUE(multi_status.ok()) << multi_status.error_message();
      const grpc::Status single_status =
          planner_->PlanAction(CallContext(kCallS).get(), request(v1::ACTION_STRATEGY_SINGLE_GOAL), &single);
      ASSERT_TRUE(single_status.ok()) << single_status.error_message();
      // The multi-goal set holds the single goal; RRT*'s sampling noise is the only way to lose, bounded here.
      EXPECT_LE(multi.cost_rad(), single.cost_rad() * 1.10) << multi.cost_rad() << " vs " << single.cost_rad();
    }
  }
}

TEST_F(PlanActionTest, AnIterationCapMakesASeededCallRepeatExactly) {
  v1::PlanActionRequest request = Request("blue", "E3", v1::ACTION_STRATEGY_MULTI_GOAL, 3);
  request.set_time_budget_s(60.0);
  request.set_max_iterations(3000);
  v1::PlanActionResponse first;
  v1::PlanActionResponse second;
  ASSERT_TRUE(planner_->PlanAction(CallContext(kCallS).get(), request, &first).ok());
  ASSERT_TRUE(planner_->PlanAction(CallContext(kCallS).get(), request, &second).ok());
  EXPECT_EQ(first.object_id(), second.object_id());
  EXPECT_DOUBLE_EQ(first.cost_rad(), second.cost_rad());
  ASSERT_EQ(first.movements_size(), second.movements_size());
  for (int i = 0; i < first.movements_size(); ++i) {
    EXPECT_EQ(first.movements(i).goal().positions_size(), second.movements(i).goal().positions_size());
    for (int j = 0; j < first.movements(i).goal().positions_size(); ++j) {
      EXPECT_DOUBLE_EQ(first.movements(i).goal().positions(j), second.movements(i).goal().positions(j));
    }
  }
  request.set_max_iterations(1000001);
  v1::PlanActionResponse refused;
  const grpc::Status status = planner_->PlanAction(CallContext(kCallS).get(), request, &refused);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("max_iterations: 1000001"));
}

TEST_F(PlanActionTest, PrecomputedRunsItsOfflinePhaseOnceThenReplaysFromIt) {
  // The small mosaic keeps the offline phase short: 4 cubes, 4 slots.
  ASSERT_TRUE(ImportDataScene(server_->channel(), "scenes/mosaic-4.json").ok());
  v1::PlanActionResponse first;
  grpc::Status status = Plan("blue", "A1", v1::ACTION_STRATEGY_PRECOMPUTED, 1, &first);
  ASSERT_TRUE(status.ok()) << status.error_message();
  v1::PlanActionResponse second;
  status = Plan("blue", "A1", v1::ACTION_STRATEGY_PRECOMPUTED, 1, &second);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(second.object_id(), first.object_id());
  EXPECT_DOUBLE_EQ(second.cost_rad(), first.cost_rad());
  int moves = 0;
  for (int i = 0; i < second.movements_size(); ++i) {
    if (second.movements(i).trajectory().points_size() == 0) continue;
    SCOPED_TRACE(second.movements(i).name());
    ++moves;
    // The first call ran the offline phase from the stored configuration, where it starts: every movement
    // replays a stored path, in both calls.
    EXPECT_EQ(first.movements(i).path_source(), v1::PATH_SOURCE_CACHE_HIT);
    EXPECT_EQ(second.movements(i).path_source(), v1::PATH_SOURCE_CACHE_HIT);
  }
  EXPECT_EQ(moves, 6);
  // A start that is no key point has no stored path for its first movement: planned online.
  v1::PlanActionRequest elsewhere = Request("blue", "A1", v1::ACTION_STRATEGY_PRECOMPUTED, 1);
  v1::GetSceneResponse scene;
  ASSERT_TRUE(scenes_->GetScene(CallContext(kCallS).get(), {}, &scene).ok());
  *elsewhere.mutable_start() = scene.scene().robot();
  elsewhere.mutable_start()->set_positions(0, 0.2);  // along the track
  v1::PlanActionResponse moved;
  status = planner_->PlanAction(CallContext(kCallS).get(), elsewhere, &moved);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(moved.movements(0).path_source(), v1::PATH_SOURCE_CACHE_MISS);
}

TEST_F(PlanActionTest, LookaheadWithTheHumanReaching) {
  v1::PlanActionRequest request = Request("blue", "B2", v1::ACTION_STRATEGY_LOOKAHEAD, 1);
  request.mutable_human()->set_reach_slot_label("E3");
  v1::PlanActionResponse plan;
  const grpc::Status status = planner_->PlanAction(CallContext(kCallS).get(), request, &plan);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(plan.movements_size(), 9);
  EXPECT_GT(plan.cost_rad(), 0.0);
  for (const auto& movement : plan.movements()) {
    if (movement.trajectory().points_size() > 0) {
      EXPECT_EQ(movement.path_source(), v1::PATH_SOURCE_PLANNED);
    }
  }
}

TEST_F(PlanActionTest, AReachingArmStopsShortOfTheRobotAtItsStart) {
  // The robot starts with its tool right at slot E5, where the human reaches: the arm holds back instead of
  // the call failing on the human in the robot (as it did while the server posed the full reach).
  v1::ComputeIkRequest ik;
  ik.set_slot_label("E5");
  v1::ComputeIkResponse solutions;
  ASSERT_TRUE(robot_->ComputeIk(CallContext(kCallS).get(), ik, &solutions).ok());
  const auto free = std::find_if(solutions.solutions().begin(), solutions.solutions().end(),
                                 [](const auto& s) { return !s.in_collision(); });
  ASSERT_NE(free, solutions.solutions().end());
  v1::PlanActionRequest request = Request("blue", "B2", v1::ACTION_STRATEGY_MULTI_GOAL, 1);
  *request.mutable_start() = free->configuration();
  request.mutable_human()->set_reach_slot_label("E5");
  v1::PlanActionResponse plan;
  const grpc::Status status = planner_->PlanAction(CallContext(kCallS).get(), request, &plan);
  EXPECT_TRUE(status.ok()) << status.error_message();
}

TEST_F(PlanActionTest, AHumanStandingInTheRobotIsNamedAndChangesNothing) {
  v1::SetHumanStateRequest set;
  set.mutable_human()->mutable_pose()->mutable_position()->set_x(0.0);  // on the track, where the robot stands
  set.mutable_human()->mutable_pose()->mutable_orientation()->set_w(1.0);
  v1::SetHumanStateResponse set_response;
  ASSERT_TRUE(scenes_->SetHumanState(CallContext(kCallS).get(), set, &set_response).ok());
  v1::GetSceneResponse before;
  ASSERT_TRUE(scenes_->GetScene(CallContext(kCallS).get(), {}, &before).ok());
  v1::PlanActionResponse plan;
  grpc::Status status = Plan("blue", "B2", v1::ACTION_STRATEGY_MULTI_GOAL, 1, &plan);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(status.error_message(), HasSubstr("human: the mannequin"));
  v1::GetSceneResponse after;
  ASSERT_TRUE(scenes_->GetScene(CallContext(kCallS).get(), {}, &after).ok());
  EXPECT_EQ(after.scene().SerializeAsString(), before.scene().SerializeAsString());
  // Leaving the human out is for a guarded cell only.
  v1::PlanActionRequest without = Request("blue", "B2", v1::ACTION_STRATEGY_MULTI_GOAL, 1);
  without.mutable_human()->set_absent(true);
  status = planner_->PlanAction(CallContext(kCallS).get(), without, &plan);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(status.error_message(), HasSubstr("human.absent: the cell is not guarded"));
  v1::ImportSceneRequest guarded;
  *guarded.mutable_scene() = after.scene();
  guarded.mutable_scene()->set_guarded(true);
  v1::ImportSceneResponse imported;
  ASSERT_TRUE(scenes_->ImportScene(CallContext(kCallS).get(), guarded, &imported).ok());
  status = planner_->PlanAction(CallContext(kCallS).get(), without, &plan);
  EXPECT_TRUE(status.ok()) << status.error_message();
}

TEST_F(PlanActionTest, DeadlineAndCancellationStopThePlannerLongBeforeItsWorkIsDone) {
  // The scene's collision world (and its allowed-collision matrix, sampled once per scene version, not
  // cancellable) is built by the first call: a call that fails at its slot builds it here.
  v1::PlanActionResponse warm_up;
  ASSERT_EQ(Plan("blue", "Z9", v1::ACTION_STRATEGY_MULTI_GOAL, 1, &warm_up).error_code(), grpc::StatusCode::NOT_FOUND);
  // This look-ahead pick-and-place takes about 130 ms here: the deadline or the cancellation, 20 ms in,
  // comes first, the call fails with it, and the server stops planning. The server's account of the call
  // tells that it stopped: a planner that planned on to the end would return its plan, and the call would
  // be logged OK however late it answered (a loaded machine slows the plan, and only makes this surer).
  v1::PlanActionRequest request = Request("blue", "J5", v1::ACTION_STRATEGY_LOOKAHEAD, 1);
  request.set_time_budget_s(60);
  v1::PlanActionResponse plan;
  size_t call = LoggedPlanActions().size();
  grpc::Status status = planner_->PlanAction(CallContext(60).get(), request, &plan);
  ASSERT_TRUE(status.ok()) << status.error_message();
  const double whole_ms = LoggedPlanAction(call).second;
  ASSERT_GT(whole_ms, 80.0) << "the plan is too quick for a deadline 20 ms in to come first";
  call = LoggedPlanActions().size();
  status = planner_->PlanAction(CallContext(0.02).get(), request, &plan);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << status.error_message();
  {
    // The server may see the expired deadline as a cancellation of the call: either way it stopped.
    const std::string code = LoggedPlanAction(call).first;
    EXPECT_TRUE(code == "DEADLINE_EXCEEDED" || code == "CANCELLED") << code;
  }
  grpc::ClientContext context;
  std::thread cancel([&context] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    context.TryCancel();
  });
  call = LoggedPlanActions().size();
  status = planner_->PlanAction(&context, request, &plan);
  cancel.join();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::CANCELLED) << status.error_message();
  { EXPECT_EQ(LoggedPlanAction(call).first, "CANCELLED"); }
  // The server is still serving.
  status = Plan("blue", "B2", v1::ACTION_STRATEGY_MULTI_GOAL, 1, &plan);
  EXPECT_TRUE(status.ok()) << status.error_message();
}

TEST_F(PlanActionTest, BadRequestsAreNamed) {
  v1::PlanActionResponse response;
  grpc::Status status = Plan("purple", "B2", v1::ACTION_STRATEGY_MULTI_GOAL, 1, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(status.error_message(), HasSubstr("purple"));
  status = Plan("blue", "Z9", v1::ACTION_STRATEGY_MULTI_GOAL, 1, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_THAT(status.error_message(), HasSubstr("Z9"));
  v1::PlanActionRequest request = Request("blue", "B2", v1::ACTION_STRATEGY_MULTI_GOAL, 1);
  request.mutable_human()->set_reach_slot_label("Q9");
  status = planner_->PlanAction(CallContext(kCallS).get(), request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_THAT(status.error_message(), HasSubstr("human.reach_slot_label: slot \"Q9\" unknown"));
  request.mutable_human()->set_reach_slot_label("E3");
  request.mutable_human()->set_absent(true);
  status = planner_->PlanAction(CallContext(kCallS).get(), request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("human.reach_slot_label"));
  request.set_strategy(static_cast<v1::ActionStrategy>(42));
  status = planner_->PlanAction(CallContext(kCallS).get(), request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("strategy: unknown enum value 42"));
  v1::PlanActionRequest empty;
  empty.set_slot_label("B2");
  status = planner_->PlanAction(CallContext(kCallS).get(), empty, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("object"));
}

}  // namespace
}  // namespace tandem::testing
