// The real server as a plant network would meet it:
// - hostile requests to every RPC, each answered with its status code and a short message, the stored
//   scene and executions left exactly as they were, the server still serving;
// - kill -9 in the middle of a stream of writes: every acknowledged write is there after the restart;
// - four clients of mixed calls at once: no errors, and the server's memory stays flat.

#include <google/protobuf/descriptor.h>
#include <google/protobuf/dynamic_message.h>
#include <google/protobuf/util/json_util.h>
#include <gmock/gmock.h>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/impl/codegen/client_unary_call.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "tandem/v1/execution.grpc.pb.h"
#include "tandem/v1/planner.grpc.pb.h"
#include "tandem/v1/robot.grpc.pb.h"
#include "tandem/v1/scene.grpc.pb.h"
#include "tests/integration/server_process.h"

namespace tandem::testing {
namespace {

namespace pb = google::protobuf;
using grpc::StatusCode;

constexpr double kCallS = 30;

// One hostile request: the method's full name ("SceneService/GetObject"), the request in the protobuf
// JSON mapping, and the code it must get.
struct Hostile {
  std::string method;
  std::string request_json;
  StatusCode expected;
};

// What the database holds, as bytes: the whole scene and the executions' list.
std::string Stored(const std::shared_ptr<grpc::Channel>& channel) {
  v1::GetSceneResponse scene;
  EXPECT_TRUE(v1::SceneService::NewStub(channel)->GetScene(CallContext(kCallS).get(), {}, &scene).ok());
  v1::ListExecutionsResponse executions;
  EXPECT_TRUE(v1::ExecutionService::NewStub(channel)->ListExecutions(CallContext(kCallS).get(), {}, &executions).ok());
  return scene.SerializeAsString() + "|" + executions.SerializeAsString();
}

// Calls `method` with the request parsed from `json`, through the generated message types.
grpc::Status CallByName(const std::shared_ptr<grpc::Channel>& channel, const std::string& method, const std::string& json) {
  const pb::MethodDescriptor* descriptor =
      pb::DescriptorPool::generated_pool()->FindMethodByName("tandem.v1." + std::string(method).replace(method.find('/'), 1, "."));
  if (descriptor == nullptr) return {StatusCode::INTERNAL, "test: no method " + method};
  const pb::Message* prototype = pb::MessageFactory::generated_factory()->GetPrototype(descriptor->input_type());
  std::unique_ptr<pb::Message> request(prototype->New());
  if (const auto parsed = pb::util::JsonStringToMessage(json, request.get()); !parsed.ok()) {
    return {StatusCode::INTERNAL, "test: request JSON does not parse: " + std::string(parsed.message())};
  }
  std::unique_ptr<pb::Message> response(
      pb::MessageFactory::generated_factory()->GetPrototype(descriptor->output_type())->New());
  const std::string path = "/tandem.v1." + method;
  grpc::internal::RpcMethod rpc(path.c_str(), grpc::internal::RpcMethod::NORMAL_RPC);
  return grpc::internal::BlockingUnaryCall<pb::Message, pb::Message>(channel.get(), rpc, CallContext(kCallS).get(),
                                                                    *request, response.get());
}

constexpr char kCube[] =
    R"({"id":"cube-x","kind":"OBJECT_KIND_CUBE","pose":{"position":{"x":0.5,"y":0.3,"z":0.8},"orientation":{"w":1}},)"
    R"("size":{"x":0.05,"y":0.05,"z":0.05}})";
constexpr char kJoints[] =
    R"("jointNames":["track_joint","shoulder_pan_joint","shoulder_lift_joint","elbow_joint","wrist_1_joint","wrist_2_joint","wrist_3_joint"])";

std::string Cube(const std::string& replace, const std::string& with) {
  std::string cube = kCube;
  return cube.replace(cube.find(replace), replace.size(), with);
}

std::string Configuration(const std::string& positions, const std::string& names = kJoints) {
  return "{" + names + ",\"positions\":" + positions + "}";
}

// A process model of `tasks` tasks, each for the robot only, `nominal` seconds long.
std::string ProcessModel(int tasks, const std::string& nominal = "2", const std::string& extra = "") {
  std::string ids, list;
  for (int i = 0; i < tasks; ++i) {
    ids += (i ? "," : "") + ("\"t" + std::to_string(i) + "\"");
    list += (i ? "," : "") + ("{\"id\":\"t" + std::to_string(i) + "\",\"durations\":[{\"workerId\":\"robot\",\"nominalS\":" +
                              nominal + ",\"deltaS\":0}]}");
  }
  return R"({"name":"m","workers":[{"id":"robot","kind":"WORKER_KIND_ROBOT"}],"targets":[{"id":"all","taskIds":[)" + ids +
         "]}],\"tasks\":[" + list + "]" + extra + "}";
}

std::vector<Hostile> HostileRequests() {
  const std::string many_tags = [] {
    std::string tags;
    for (int i = 0; i < 1000; ++i) tags += (i ? "," : "") + ("\"k" + std::to_string(i) + "\":\"v\"");
    return "{" + tags + "}";
  }();
  const std::string long_value(10000, 'v');
  const std::string pose_far = R"({"position":{"x":1e308,"y":0,"z":0},"orientation":{"w":1}})";
  const std::string pose_nan = R"({"position":{"x":"NaN","y":0,"z":0},"orientation":{"w":1}})";
  std::string far_cube = Cube("cube-x", "cube-blue-01");
  far_cube.replace(far_cube.find("\"x\":0.5"), 7, "\"x\":1e308");
  const std::string pose_zero_rotation = R"({"position":{"x":0.5,"y":0,"z":0.8},"orientation":{}})";
  return {
      // SceneService: imports.
      {"SceneService/ImportScene", "{}", StatusCode::INVALID_ARGUMENT},
      {"SceneService/ImportScene", R"({"sceneJson":"not json"})", StatusCode::INVALID_ARGUMENT},
      {"SceneService/ImportScene", R"({"sceneJson":"{\"objects\":[{\"id\":1e999}]}"})", StatusCode::INVALID_ARGUMENT},
      {"SceneService/ImportScene", R"({"scene":{"objects":[)" + Cube("\"x\":0.05", "\"x\":1e200") + "]}}",
       StatusCode::INVALID_ARGUMENT},
      {"SceneService/ImportScene", R"({"scene":{"objects":[)" + Cube("\"x\":0.5", "\"x\":1e308") + "]}}",
       StatusCode::INVALID_ARGUMENT},
      {"SceneService/ImportScene", R"({"scene":{"objects":[)" + Cube("\"x\":0.5", "\"x\":\"NaN\"") + "]}}",
       StatusCode::INVALID_ARGUMENT},
      {"SceneService/ImportScene", R"({"scene":{"objects":[)" + std::string(kCube) + "," + kCube + "]}}",
       StatusCode::INVALID_ARGUMENT},
      {"SceneService/ImportScene",
       R"({"scene":{"objects":[)" + Cube("\"kind\"", "\"tags\":{\"color\":\"" + long_value + "\"},\"kind\"") + "]}}",
       StatusCode::INVALID_ARGUMENT},
      {"SceneService/ImportScene", R"({"scene":{"robot":)" + Configuration("[0,0,0,0,0,0,1e9]") + "}}",
       StatusCode::INVALID_ARGUMENT},
      {"SceneService/ImportScene", R"({"scene":{"human":{"pose":)" + pose_far + "}}}", StatusCode::INVALID_ARGUMENT},
      {"SceneService/ImportScene",
       R"({"scene":{"separationMonitoring":{"protectiveDistanceM":0.05,"slowdownDistanceM":1e308)"
       R"(,"reducedSpeedFraction":0.1}}})",
       StatusCode::INVALID_ARGUMENT},
      {"SceneService/ImportScene",
       R"({"scene":{"separationMonitoring":{"protectiveDistanceM":"NaN","slowdownDistanceM":0.3)"
       R"(,"reducedSpeedFraction":0.1}}})",
       StatusCode::INVALID_ARGUMENT},
      {"SceneService/ImportScene", R"({"scene":{"obstacles":[{"id":"wall","shape":{"sphere":{"radius":-1}},"pose":{"orientation":{"w":1}}}]}})",
       StatusCode::INVALID_ARGUMENT},
      // SceneService: reads.
      {"SceneService/GetObject", R"({"id":"missing"})", StatusCode::NOT_FOUND},
      {"SceneService/GetObject", R"({"id":""})", StatusCode::INVALID_ARGUMENT},
      {"SceneService/GetObject", R"({"id":"line\nbreak"})", StatusCode::INVALID_ARGUMENT},
      {"SceneService/ListObjects", R"({"pageSize":-1})", StatusCode::INVALID_ARGUMENT},
      {"SceneService/ListObjects", R"({"pageToken":"garbage\n{forged}"})", StatusCode::INVALID_ARGUMENT},
      {"SceneService/ListObjects", R"({"tags":)" + many_tags + "}", StatusCode::INVALID_ARGUMENT},
      {"SceneService/ListObjects", R"({"state":99})", StatusCode::INVALID_ARGUMENT},
      {"SceneService/ListSlots", R"({"pageSize":-5})", StatusCode::INVALID_ARGUMENT},
      {"SceneService/ListSlots", R"({"requiredTags":)" + many_tags + "}", StatusCode::INVALID_ARGUMENT},
      {"SceneService/GetSlot", R"({"label":"Z99"})", StatusCode::NOT_FOUND},
      // SceneService: writes.
      {"SceneService/CreateObject", "{}", StatusCode::INVALID_ARGUMENT},
      // An id a robot link has: the scene would make no collision world (the libFuzzer target found it).
      {"SceneService/CreateObject", R"({"object":)" + Cube("cube-x", "shoulder_link") + "}", StatusCode::INVALID_ARGUMENT},
      {"SceneService/ImportScene", R"({"scene":{"objects":[)" + Cube("cube-x", "wrist_1_link") + "]}}",
       StatusCode::INVALID_ARGUMENT},
      {"SceneService/CreateObject", R"({"object":)" + Cube("\"kind\"", "\"tags\":" + many_tags + ",\"kind\"") + "}",
       StatusCode::INVALID_ARGUMENT},
      {"SceneService/CreateObject", R"({"object":)" + Cube("cube-x", "cube-blue-01") + "}", StatusCode::ALREADY_EXISTS},
      {"SceneService/CreateObject", R"({"object":)" + Cube("\"x\":0.05", "\"x\":1e200") + "}", StatusCode::INVALID_ARGUMENT},
      {"SceneService/CreateObject", R"({"object":)" + Cube("\"x\":0.05", "\"x\":-0.05") + "}", StatusCode::INVALID_ARGUMENT},
      {"SceneService/CreateObject", R"({"object":)" + Cube("\"x\":0.5", "\"x\":1e308") + "}", StatusCode::INVALID_ARGUMENT},
      {"SceneService/CreateObject", R"({"object":)" + Cube("{\"w\":1}", "{}") + "}", StatusCode::INVALID_ARGUMENT},
      {"SceneService/CreateObject", R"({"object":)" + Cube("OBJECT_KIND_CUBE", "OBJECT_KIND_UNSPECIFIED") + "}",
       StatusCode::INVALID_ARGUMENT},
      {"SceneService/UpdateObject", R"({"object":)" + std::string(kCube) + R"(,"updateMask":"pose"})", StatusCode::NOT_FOUND},
      {"SceneService/UpdateObject", R"({"object":)" + Cube("cube-x", "cube-blue-01") + R"(,"updateMask":"id"})",
       StatusCode::INVALID_ARGUMENT},
      {"SceneService/UpdateObject", R"({"object":)" + far_cube + R"(,"updateMask":"pose"})", StatusCode::INVALID_ARGUMENT},
      {"SceneService/UpdateObject",
       R"({"object":{"id":"cube-blue-01","state":"OBJECT_STATE_PLACED","slotLabel":"Z99"},"updateMask":"state,slotLabel"})",
       StatusCode::INVALID_ARGUMENT},
      {"SceneService/DeleteObject", R"({"id":"missing"})", StatusCode::NOT_FOUND},
      {"SceneService/DeleteObject", R"({"id":""})", StatusCode::INVALID_ARGUMENT},
      {"SceneService/CreateSlot", R"({"slot":{"label":"A1","pose":{"position":{"x":0.5},"orientation":{"w":1}}}})",
       StatusCode::ALREADY_EXISTS},
      {"SceneService/CreateSlot", R"({"slot":{"label":"N1","pose":)" + pose_nan + "}}", StatusCode::INVALID_ARGUMENT},
      {"SceneService/CreateSlot", R"({"slot":{"label":"N2","pose":)" + pose_zero_rotation + "}}", StatusCode::INVALID_ARGUMENT},
      {"SceneService/UpdateSlot", R"({"slot":{"label":"Z99","pose":{"orientation":{"w":1}}},"updateMask":"pose"})",
       StatusCode::NOT_FOUND},
      {"SceneService/DeleteSlot", R"({"label":"Z99"})", StatusCode::NOT_FOUND},
      {"SceneService/SetRobotConfiguration",
       R"({"configuration":)" + Configuration("[0,0,0,0,0,0,0]", R"("jointNames":["a","b","c","d","e","f","g"])") + "}",
       StatusCode::INVALID_ARGUMENT},
      {"SceneService/SetRobotConfiguration", R"({"configuration":)" + Configuration("[0,0,0,0,0,0,1e9]") + "}",
       StatusCode::INVALID_ARGUMENT},
      {"SceneService/SetRobotConfiguration", R"({"configuration":)" + Configuration("[0,0,0,0,0,0,\"NaN\"]") + "}",
       StatusCode::INVALID_ARGUMENT},
      {"SceneService/SetRobotConfiguration", R"({"configuration":)" + Configuration("[0,0]") + "}",
       StatusCode::INVALID_ARGUMENT},
      {"SceneService/SetHumanState", R"({"human":{"pose":)" + pose_far + "}}", StatusCode::INVALID_ARGUMENT},
      {"SceneService/SetHumanState", R"({"human":{"pose":)" + pose_nan + "}}", StatusCode::INVALID_ARGUMENT},
      // PlannerService.
      {"PlannerService/PlanProcess", "{}", StatusCode::INVALID_ARGUMENT},
      {"PlannerService/PlanProcess", R"({"modelJson":"{\"tasks\":"})", StatusCode::INVALID_ARGUMENT},
      {"PlannerService/PlanProcess", R"({"model":)" + ProcessModel(3, "1e308") + "}", StatusCode::INVALID_ARGUMENT},
      {"PlannerService/PlanProcess", R"({"model":)" + ProcessModel(1001) + "}", StatusCode::INVALID_ARGUMENT},
      {"PlannerService/PlanProcess",
       R"({"model":)" + ProcessModel(3, "2", R"(,"precedences":[{"before":"t0","after":"t1"},{"before":"t1","after":"t0"}])") +
           "}",
       StatusCode::FAILED_PRECONDITION},  // well formed but unplannable, as process_validation.h says
      {"PlannerService/PlanProcess", R"({"model":)" + ProcessModel(3) + R"(,"timeBudgetS":-1})", StatusCode::INVALID_ARGUMENT},
      {"PlannerService/PlanProcess", R"({"model":)" + ProcessModel(3) + R"(,"timeBudgetS":1e9})", StatusCode::INVALID_ARGUMENT},
      {"PlannerService/PlanProcess", R"({"model":)" + ProcessModel(3) + R"(,"stopGap":"NaN"})", StatusCode::INVALID_ARGUMENT},
      {"PlannerService/PlanProcess", R"({"model":)" + ProcessModel(3) + R"(,"strategy":99})", StatusCode::INVALID_ARGUMENT},
      {"PlannerService/PlanProcess", R"({"mosaic":{"level":99}})", StatusCode::INVALID_ARGUMENT},
      {"PlannerService/PlanAction", "{}", StatusCode::INVALID_ARGUMENT},
      {"PlannerService/PlanAction", R"({"object":{"objectId":"cube-blue-01"},"slotLabel":"Z99"})", StatusCode::NOT_FOUND},
      {"PlannerService/PlanAction", R"({"object":{"objectId":"missing"},"slotLabel":"A1"})", StatusCode::NOT_FOUND},
      {"PlannerService/PlanAction", R"({"object":{"objectId":"cube-blue-01"},"slotLabel":"A1","timeBudgetS":-1})",
       StatusCode::INVALID_ARGUMENT},
      {"PlannerService/PlanAction",
       R"({"object":{"objectId":"cube-blue-01"},"slotLabel":"A1","maxIterations":2000000})", StatusCode::INVALID_ARGUMENT},
      {"PlannerService/PlanAction", R"({"object":{"objectId":"cube-blue-01"},"slotLabel":"A1","human":{"absent":true}})",
       StatusCode::FAILED_PRECONDITION},
      {"PlannerService/PlanAction",
       R"({"object":{"objectId":"cube-blue-01"},"slotLabel":"A1","start":)" + Configuration("[0,0,0,0,0,0,1e9]") + "}",
       StatusCode::INVALID_ARGUMENT},
      // RobotService.
      {"RobotService/ComputeFk",
       R"({"configuration":)" + Configuration("[0,0,0,0,0,0,0]", R"("jointNames":["a","b","c","d","e","f","g"])") + "}",
       StatusCode::INVALID_ARGUMENT},
      {"RobotService/ComputeFk", R"({"configuration":)" + Configuration("[0,0,0,0,0,0,\"Infinity\"]") + "}",
       StatusCode::INVALID_ARGUMENT},
      {"RobotService/ComputeIk", "{}", StatusCode::INVALID_ARGUMENT},
      {"RobotService/ComputeIk", R"({"pose":)" + pose_far + "}", StatusCode::INVALID_ARGUMENT},
      {"RobotService/ComputeIk", R"({"slotLabel":"Z99"})", StatusCode::NOT_FOUND},
      {"RobotService/ComputeIk", R"({"objectId":"missing"})", StatusCode::NOT_FOUND},
      {"RobotService/CheckCollision", R"({"configuration":)" + Configuration("[0,0,0,0,0,0,1e300]") + "}",
       StatusCode::INVALID_ARGUMENT},
      // ExecutionService.
      {"ExecutionService/StartExecution", "{}", StatusCode::INVALID_ARGUMENT},
      {"ExecutionService/StartExecution", R"({"mosaic":{},"processStrategy":99})", StatusCode::INVALID_ARGUMENT},
      {"ExecutionService/StartExecution", R"({"model":)" + ProcessModel(3, "1e308") + "}", StatusCode::INVALID_ARGUMENT},
      {"ExecutionService/GetExecution", R"({"executionId":"missing"})", StatusCode::NOT_FOUND},
      {"ExecutionService/CancelExecution", R"({"executionId":"missing"})", StatusCode::NOT_FOUND},
      {"ExecutionService/ListExecutions", R"({"pageSize":-1})", StatusCode::INVALID_ARGUMENT},
      {"ExecutionService/ListExecutions", R"({"pageToken":"bm90IGEgdG9rZW4"})", StatusCode::INVALID_ARGUMENT},
  };
}

class ReliabilityTest : public ServerTest {
 protected:
  void SetUp() override {
    ServerTest::SetUp();
    ASSERT_TRUE(ImportDataScene(server_->channel(), "scenes/mosaic-9.json").ok());
  }
};

TEST_F(ReliabilityTest, HostileRequestsGetTheirCodeAShortMessageAndChangeNothing) {
  const std::vector<Hostile> requests = HostileRequests();
  ASSERT_GE(requests.size(), 60u);
  const std::string before = Stored(server_->channel());
  for (const Hostile& hostile : requests) {
    SCOPED_TRACE(hostile.method + " " + hostile.request_json.substr(0, 200));
    const grpc::Status status = CallByName(server_->channel(), hostile.method, hostile.request_json);
    EXPECT_EQ(status.error_code(), hostile.expected) << status.error_message();
    EXPECT_FALSE(status.error_message().empty());
    EXPECT_LT(status.error_message().size(), 2000u) << "messages quote only a prefix of what was sent";
    EXPECT_EQ(status.error_message().find('\n'), std::string::npos) << status.error_message();
    EXPECT_EQ(Stored(server_->channel()), before) << "the database changed";
  }
}

TEST_F(ReliabilityTest, HostileStreamsAreRefusedAndChangeNothing) {
  const std::string before = Stored(server_->channel());
  {
    // Watching an execution that does not exist.
    v1::WatchExecutionRequest request;
    request.set_execution_id("missing");
    auto context = CallContext(kCallS);
    auto reader = v1::ExecutionService::NewStub(server_->channel())->WatchExecution(context.get(), request);
    v1::WatchExecutionResponse event;
    while (reader->Read(&event)) {
    }
    EXPECT_EQ(reader->Finish().error_code(), StatusCode::NOT_FOUND);
  }
  {
    // A worker stream whose first message names no execution, then one of an execution that does not exist.
    for (const std::string& execution_id : {std::string(), std::string("missing")}) {
      auto context = CallContext(kCallS);
      auto stream = v1::ExecutionService::NewStub(server_->channel())->ConnectWorker(context.get());
      v1::ConnectWorkerRequest hello;
      hello.set_execution_id(execution_id);
      hello.set_worker_id("robot");
      stream->Write(hello);
      stream->WritesDone();
      v1::ConnectWorkerResponse response;
      while (stream->Read(&response)) {
      }
      const StatusCode code = stream->Finish().error_code();
      EXPECT_TRUE(code == StatusCode::INVALID_ARGUMENT || code == StatusCode::NOT_FOUND) << execution_id << ": " << code;
    }
  }
  {
    // An import larger than the largest message the server takes (16 MiB).
    v1::ImportSceneRequest request;
    request.set_scene_json(std::string(17 << 20, ' '));
    v1::ImportSceneResponse response;
    EXPECT_EQ(v1::SceneService::NewStub(server_->channel())->ImportScene(CallContext(kCallS).get(), request, &response).error_code(),
              StatusCode::RESOURCE_EXHAUSTED);
  }
  EXPECT_EQ(Stored(server_->channel()), before);
}

// A process model at every cap: 1000 tasks each for any of 32 workers, 10000 precedences, and `synergy`
// entries (each of 16 robots x 16 humans: 256 worker pairs).
v1::ProcessModel ModelAtTheCaps(int synergy) {
  v1::ProcessModel model;
  model.set_name("at-the-caps");
  for (int w = 0; w < 32; ++w) {
    auto* worker = model.add_workers();
    worker->set_id("w" + std::to_string(w));
    worker->set_kind(w % 2 == 0 ? v1::WORKER_KIND_ROBOT : v1::WORKER_KIND_HUMAN);
  }
  auto* target = model.add_targets();
  target->set_id("all");
  for (int t = 0; t < 1000; ++t) {
    auto* task = model.add_tasks();
    task->set_id("t" + std::to_string(t));
    target->add_task_ids(task->id());
    for (int w = 0; w < 32; ++w) {
      auto* duration = task->add_durations();
      duration->set_worker_id("w" + std::to_string(w));
      duration->set_nominal_s(2 + w % 3);
      duration->set_delta_s(w % 2 == 0 ? 0 : 0.5);
    }
  }
  std::mt19937 random(7);
  for (int p = 0; p < 10000; ++p) {
    const int before = std::uniform_int_distribution<int>(0, 998)(random);
    auto* precedence = model.add_precedences();
    precedence->set_before("t" + std::to_string(before));
    precedence->set_after("t" + std::to_string(std::uniform_int_distribution<int>(before + 1, 999)(random)));
  }
  for (int e = 0; e < synergy; ++e) {
    auto* entry = model.add_synergy();
    entry->set_robot_task_id("t" + std::to_string(e % 1000));
    entry->set_human_task_id("t" + std::to_string((e * 7 + 3) % 1000));
    entry->set_extra_s(1);
  }
  return model;
}

TEST_F(ReliabilityTest, AModelAtEveryCapIsAnsweredNearItsBudgetAndOnePastThemAtOnce) {
  auto planner = v1::PlannerService::NewStub(server_->channel());
  {
    // Under the caps (976 entries x 256 pairs = 249856 overlap costs): reading, validating and compiling
    // count against the 0.2 s budget; what is left of it goes to the search.
    v1::PlanProcessRequest request;
    *request.mutable_model() = ModelAtTheCaps(976);
    request.set_time_budget_s(0.2);
    v1::PlanProcessResponse response;
    const auto start = std::chrono::steady_clock::now();
    const grpc::Status status = planner->PlanProcess(CallContext(kCallS).get(), request, &response);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    // A budget that ran out is told apart from the caller's deadline.
    EXPECT_TRUE(status.ok() || status.error_code() == StatusCode::RESOURCE_EXHAUSTED) << status.error_message();
    EXPECT_LT(seconds, 5.0) << "a 0.2 s budget";
  }
  {
    // 100000 entries would make 25.6 million: refused before any of the work.
    v1::PlanProcessRequest request;
    *request.mutable_model() = ModelAtTheCaps(100000);
    request.set_time_budget_s(0.2);
    v1::PlanProcessResponse response;
    const grpc::Status status = planner->PlanProcess(CallContext(kCallS).get(), request, &response);
    EXPECT_EQ(status.error_code(), StatusCode::INVALID_ARGUMENT);
    EXPECT_THAT(status.error_message(), ::testing::HasSubstr("at most 250000"));
  }
}

// What the human's pose x is in the stored scene, and its version.
std::pair<std::int64_t, double> StoredHuman(const std::shared_ptr<grpc::Channel>& channel) {
  v1::GetSceneResponse response;
  EXPECT_TRUE(v1::SceneService::NewStub(channel)->GetScene(CallContext(kCallS).get(), {}, &response).ok());
  return {response.scene().version(), response.scene().human().pose().position().x()};
}

TEST_F(ReliabilityTest, EveryAcknowledgedWriteSurvivesKillDashNine) {
  for (int round = 0; round < 3; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    std::atomic<bool> stop{false};
    std::int64_t acknowledged_version = 0;
    double acknowledged_x = 0;
    int acknowledged = 0;
    std::thread writer([&] {
      auto stub = v1::SceneService::NewStub(server_->channel());
      for (int i = 0; !stop; ++i) {
        v1::SetHumanStateRequest request;
        const double x = 0.2 + 0.0001 * i;
        request.mutable_human()->mutable_pose()->mutable_position()->set_x(x);
        request.mutable_human()->mutable_pose()->mutable_orientation()->set_w(1);
        v1::SetHumanStateResponse response;
        if (!stub->SetHumanState(CallContext(5).get(), request, &response).ok()) break;
        acknowledged_version = response.version();
        acknowledged_x = x;
        ++acknowledged;
      }
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(300 + 100 * round));
    server_->Kill();
    stop = true;
    writer.join();
    ASSERT_GT(acknowledged, 10);
    server_ = ServerProcess::Start(directory_.path() / "tandem.db", directory_.path() / "server.log");
    ASSERT_NE(server_, nullptr);
    const auto [version, x] = StoredHuman(server_->channel());
    // One writer: what is stored is the last acknowledged write, or the one after it if that committed
    // before the kill but its answer never came.
    ASSERT_TRUE(version == acknowledged_version || version == acknowledged_version + 1) << version;
    if (version == acknowledged_version) {
      EXPECT_DOUBLE_EQ(x, acknowledged_x);
    } else {
      EXPECT_NEAR(x, acknowledged_x + 0.0001, 1e-9);
    }
  }
}

long ResidentKiB(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

// One round of a client's mixed calls; the number that failed.
int MixedCalls(const std::shared_ptr<grpc::Channel>& channel, int client, int round) {
  int failed = 0;
  const auto check = [&](const grpc::Status& status, const char* what) {
    if (!status.ok()) {
      ++failed;
      ADD_FAILURE() << "client " << client << " round " << round << " " << what << ": " << status.error_code() << " "
                    << status.error_message();
    }
  };
  auto scenes = v1::SceneService::NewStub(channel);
  auto robot = v1::RobotService::NewStub(channel);
  auto planner = v1::PlannerService::NewStub(channel);
  {
    v1::GetSceneResponse response;
    check(scenes->GetScene(CallContext(kCallS).get(), {}, &response), "GetScene");
  }
  {
    v1::ListObjectsRequest request;
    request.set_page_size(4);
    v1::ListObjectsResponse response;
    check(scenes->ListObjects(CallContext(kCallS).get(), request, &response), "ListObjects");
    request.set_page_token(response.next_page_token());
    check(scenes->ListObjects(CallContext(kCallS).get(), request, &response), "ListObjects page 2");
  }
  {
    v1::GetObjectRequest request;
    request.set_id("cube-blue-01");
    v1::GetObjectResponse response;
    check(scenes->GetObject(CallContext(kCallS).get(), request, &response), "GetObject");
  }
  {
    v1::SetHumanStateRequest request;
    // On the human's side of the table (mosaic-9 puts the human at y 1.25), a little apart per client.
    request.mutable_human()->mutable_pose()->mutable_position()->set_x(0.01 * client);
    request.mutable_human()->mutable_pose()->mutable_position()->set_y(1.25);
    request.mutable_human()->mutable_pose()->mutable_orientation()->set_w(1);
    v1::SetHumanStateResponse response;
    check(scenes->SetHumanState(CallContext(kCallS).get(), request, &response), "SetHumanState");
  }
  {
    v1::CheckCollisionResponse response;
    check(robot->CheckCollision(CallContext(kCallS).get(), {}, &response), "CheckCollision");
    v1::ComputeIkRequest request;
    request.set_slot_label("A1");
    v1::ComputeIkResponse ik;
    check(robot->ComputeIk(CallContext(kCallS).get(), request, &ik), "ComputeIk");
  }
  {
    v1::PlanProcessRequest request;
    request.mutable_mosaic();
    // The wait for a planning turn counts against the budget (four clients share two turns), and the
    // search of mosaic-9 ends as soon as it has proven its plan: a budget with room, not a short one.
    request.set_time_budget_s(10);
    request.set_seed(static_cast<std::uint64_t>(1 + client));
    v1::PlanProcessResponse response;
    check(planner->PlanProcess(CallContext(kCallS).get(), request, &response), "PlanProcess");
  }
  {
    v1::PlanActionRequest request;
    request.mutable_object()->set_object_id("cube-blue-0" + std::to_string(1 + client % 3));
    request.set_slot_label("A" + std::to_string(1 + client % 3));
    request.set_time_budget_s(0.5);
    request.set_seed(static_cast<std::uint64_t>(1 + round));
    v1::PlanActionResponse response;
    check(planner->PlanAction(CallContext(kCallS).get(), request, &response), "PlanAction");
  }
  return failed;
}

TEST_F(ReliabilityTest, FourClientsOfMixedCallsSeeNoErrorsAndFlatMemory) {
  const auto run_rounds = [&](int first, int rounds) {
    std::atomic<int> failed{0};
    std::vector<std::thread> clients;
    for (int client = 0; client < 4; ++client) {
      clients.emplace_back([&, client] {
        // Each client its own channel, as separate HMIs and drivers would be.
        auto channel = grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials());
        for (int round = first; round < first + rounds; ++round) failed += MixedCalls(channel, client, round);
      });
    }
    for (auto& client : clients) client.join();
    return failed.load();
  };
  ASSERT_EQ(run_rounds(0, 2), 0);  // warm-up: caches, allocator pools, gRPC's threads
  // Resident memory after the warm-up and after each of four batches of two rounds. A leak grows it in
  // every batch. malloc's per-thread arenas under parallel load grow it too, but by fits and starts: one
  // batch adds 15 MiB after one that gave memory back. So the test asks that some batch adds little,
  // besides a bound on the whole.
  constexpr int kBatches = 4;
  std::vector<long> resident = {ResidentKiB(server_->pid())};
  ASSERT_GT(resident.front(), 0);
  for (int batch = 0; batch < kBatches; ++batch) {
    EXPECT_EQ(run_rounds(2 + 2 * batch, 2), 0);
    resident.push_back(ResidentKiB(server_->pid()));
  }
  for (size_t i = 0; i < resident.size(); ++i) RecordProperty("resident_kib_" + std::to_string(i), static_cast<int>(resident[i]));
  std::string trace;
  long least_growth = std::numeric_limits<long>::max();
  for (size_t i = 0; i < resident.size(); ++i) {
    trace += std::to_string(resident[i]) + " KiB ";
    if (i > 0) least_growth = std::min(least_growth, resident[i] - resident[i - 1]);
  }
#if defined(__SANITIZE_ADDRESS__)
  // Under ASan the server holds freed memory in its quarantine (256 MiB by default) and a shadow beside
  // it: resident memory says nothing of leaks there, and LeakSanitizer checks them at exit instead.
  std::cout << "resident memory not bounded under ASan: " << trace << "\n";
#else
  EXPECT_LT(least_growth, 8 * 1024) << "every batch grew resident memory: " << trace;
  EXPECT_LT(resident.back() - resident.front(), 48 * 1024) << "resident memory grew too much: " << trace;
#endif
}

}  // namespace
}  // namespace tandem::testing
