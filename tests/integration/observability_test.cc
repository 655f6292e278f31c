// What an operator sees of the running server: one structured record per call (--log-format json), the
// request id carried back to the caller, Prometheus metrics on --metrics-listen, and WatchScene streams
// on the callback API under their cap (--max-watchers), without a thread each.

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/integration/loopback_http.h"
#include "tests/integration/server_process.h"

namespace tandem::testing {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) lines.push_back(line);
  }
  return lines;
}

std::string Field(const google::protobuf::Struct& record, const std::string& name) {
  const auto it = record.fields().find(name);
  return it == record.fields().end() ? std::string() : it->second.string_value();
}

int Threads(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("Threads:", 0) == 0) return std::stoi(line.substr(8));
  }
  return -1;
}

class ObservabilityTest : public ::testing::Test {
 protected:
  void StartServer(const std::vector<std::string>& arguments) {
    std::vector<std::string> all = {"--metrics-listen", "127.0.0.1:0", "--metrics-port-file",
                                    (directory_.path() / "metrics.port").string()};
    all.insert(all.end(), arguments.begin(), arguments.end());
    server_ = ServerProcess::Start(directory_.path() / "tandem.db", directory_.path() / "server.log", all);
    ASSERT_NE(server_, nullptr);
    metrics_port_ = ReadPort(directory_.path() / "metrics.port");
    ASSERT_GT(metrics_port_, 0);
  }

  TemporaryDirectory directory_;
  std::unique_ptr<ServerProcess> server_;
  int metrics_port_ = 0;
};

TEST_F(ObservabilityTest, JsonLogHasOneParsableRecordPerCallWithItsRequestIdPeerRoleAndCode) {
  StartServer({"--log-format", "json"});
  auto stub = v1::SceneService::NewStub(server_->channel());
  {
    grpc::ClientContext context;
    context.AddMetadata("x-request-id", "hmi-0042");
    v1::GetSceneResponse response;
    ASSERT_TRUE(stub->GetScene(&context, {}, &response).ok());
    const auto& echoed = context.GetServerInitialMetadata();
    ASSERT_EQ(echoed.count("x-request-id"), 1u);
    EXPECT_EQ(std::string(echoed.find("x-request-id")->second.data(), echoed.find("x-request-id")->second.size()),
              "hmi-0042");
  }
  std::string generated_id;
  {
    // A page token that tries to forge a log line; the id sent is not usable, so the server makes one.
    grpc::ClientContext context;
    context.AddMetadata("x-request-id", "has spaces");
    v1::ListObjectsRequest request;
    request.set_page_token("x\n{\"level\":\"critical\",\"forged\":true}");
    v1::ListObjectsResponse response;
    ASSERT_EQ(stub->ListObjects(&context, request, &response).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    const auto& echoed = context.GetServerInitialMetadata();
    ASSERT_EQ(echoed.count("x-request-id"), 1u);
    generated_id = std::string(echoed.find("x-request-id")->second.data(), echoed.find("x-request-id")->second.size());
    EXPECT_NE(generated_id, "has spaces");
    EXPECT_FALSE(generated_id.empty());
  }
  {
    // A request libprotobuf refuses to parse (invalid UTF-8 in a string): its own error line is JSON too.
    grpc::ClientContext context;
    v1::GetObjectRequest request;
    request.set_id(std::string("\xff\xfe not utf-8"));
    v1::GetObjectResponse response;
    EXPECT_FALSE(stub->GetObject(&context, request, &response).ok());
  }
  ASSERT_EQ(server_->Stop(), 0);
  EXPECT_THAT(server_->Log(), HasSubstr("protobuf: ")) << "libprotobuf's error did not reach the log";

  bool saw_get_scene = false, saw_list_objects = false;
  for (const std::string& line : Lines(server_->Log())) {
    google::protobuf::Struct record;
    ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(line, &record).ok()) << "not a JSON object: " << line;
    EXPECT_FALSE(record.fields().contains("forged")) << line;
    EXPECT_FALSE(Field(record, "time").empty()) << line;
    EXPECT_FALSE(Field(record, "level").empty()) << line;
    if (Field(record, "request_id") == "hmi-0042") {
      saw_get_scene = true;
      EXPECT_EQ(Field(record, "method"), "/tandem.v1.SceneService/GetScene");
      EXPECT_EQ(Field(record, "code"), "OK");
      EXPECT_EQ(Field(record, "role"), "admin");  // no tokens file: every caller is admin
      EXPECT_THAT(Field(record, "peer"), StartsWith("ipv4:127.0.0.1:"));
      EXPECT_GE(record.fields().at("latency_ms").number_value(), 0.0);
      EXPECT_EQ(Field(record, "level"), "info");
    }
    if (Field(record, "request_id") == generated_id) {
      saw_list_objects = true;
      EXPECT_EQ(Field(record, "code"), "INVALID_ARGUMENT");
      EXPECT_EQ(Field(record, "level"), "warning");
      EXPECT_THAT(Field(record, "message"), HasSubstr("page_token"));
    }
  }
  EXPECT_TRUE(saw_get_scene);
  EXPECT_TRUE(saw_list_objects);
}

TEST_F(ObservabilityTest, TextLogNamesTheRoleOfATokenHolder) {
  // viewer's token "view-token"; its SHA-256 in the tokens file.
  const std::filesystem::path tokens = directory_.path() / "tokens";
  std::ofstream(tokens) << "sha256:5e17bb983b1ff3b4acbcaa8451a4173faa5575c682e7cf8615e2ed5e50fad7bd viewer hmi\n";
  StartServer({"--tokens", tokens.string()});
  grpc::ClientContext context;
  context.AddMetadata("authorization", "Bearer not-the-token");
  context.AddMetadata("x-request-id", "text-1");
  v1::GetSceneResponse response;
  EXPECT_EQ(v1::SceneService::NewStub(server_->channel())->GetScene(&context, {}, &response).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  ASSERT_EQ(server_->Stop(), 0);
  EXPECT_THAT(server_->Log(), HasSubstr("text-1 /tandem.v1.SceneService/GetScene UNAUTHENTICATED"));
  EXPECT_THAT(server_->Log(), HasSubstr("role=none"));
}

TEST_F(ObservabilityTest, MetricsCountCallsAndShowTheServersState) {
  StartServer({});
  auto stub = v1::SceneService::NewStub(server_->channel());
  for (int i = 0; i < 3; ++i) {
    grpc::ClientContext context;
    v1::GetSceneResponse response;
    ASSERT_TRUE(stub->GetScene(&context, {}, &response).ok());
  }
  {
    grpc::ClientContext context;
    v1::GetObjectRequest request;
    request.set_id("missing");
    v1::GetObjectResponse response;
    ASSERT_EQ(stub->GetObject(&context, request, &response).error_code(), grpc::StatusCode::NOT_FOUND);
  }
  const std::string metrics = HttpGet(metrics_port_, "/metrics");
  EXPECT_THAT(metrics, StartsWith("HTTP/1.1 200 OK\r\n"));
  EXPECT_THAT(metrics, HasSubstr("Content-Type: text/plain; version=0.0.4"));
  EXPECT_THAT(metrics, HasSubstr("tandem_rpc_calls_total{method=\"/tandem.v1.SceneService/GetScene\",code=\"OK\"} 3\n"));
  EXPECT_THAT(metrics,
              HasSubstr("tandem_rpc_calls_total{method=\"/tandem.v1.SceneService/GetObject\",code=\"NOT_FOUND\"} 1\n"));
  EXPECT_THAT(metrics, HasSubstr("tandem_rpc_latency_seconds_count{method=\"/tandem.v1.SceneService/GetScene\"} 3\n"));
  EXPECT_THAT(metrics, HasSubstr("tandem_database_writable 1\n"));
  EXPECT_THAT(metrics, HasSubstr("tandem_scene_watchers 0\n"));
  EXPECT_THAT(metrics, HasSubstr("tandem_executions_running 0\n"));
  EXPECT_THAT(metrics, HasSubstr("# TYPE tandem_planning_seconds histogram\n"));
  EXPECT_THAT(metrics, HasSubstr("tandem_world_cache_hits_total "));
  EXPECT_THAT(metrics, HasSubstr("tandem_acm_samplings_total "));
  EXPECT_THAT(metrics, HasSubstr("tandem_path_cache_paths "));
  EXPECT_THAT(HttpGet(metrics_port_, "/"), StartsWith("HTTP/1.1 404 Not Found\r\n"));
  EXPECT_EQ(server_->Stop(), 0);
}

// Opens a WatchScene stream and waits for its headers (the server has subscribed it, or refused it).
struct Watch {
  grpc::ClientContext context;
  std::unique_ptr<grpc::ClientReader<v1::WatchSceneResponse>> reader;
};
std::unique_ptr<Watch> OpenWatch(v1::SceneService::Stub& stub) {
  auto watch = std::make_unique<Watch>();
  // A deadline, so that a change that never comes fails the test instead of hanging it.
  watch->context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  watch->reader = stub.WatchScene(&watch->context, {});
  watch->reader->WaitForInitialMetadata();
  return watch;
}

TEST_F(ObservabilityTest, WatchersPastTheCapAreRefusedAndAFreedPlaceCanBeTaken) {
  StartServer({"--max-watchers", "2"});
  auto stub = v1::SceneService::NewStub(server_->channel());
  auto first = OpenWatch(*stub);
  auto second = OpenWatch(*stub);
  auto third = OpenWatch(*stub);
  v1::WatchSceneResponse change;
  EXPECT_FALSE(third->reader->Read(&change));
  const grpc::Status refused = third->reader->Finish();
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(refused.error_message(), HasSubstr("--max-watchers"));

  // The two open ones still get changes.
  {
    grpc::ClientContext context;
    v1::SetHumanStateRequest request;
    request.mutable_human()->mutable_pose()->mutable_position()->set_x(0.3);
    v1::SetHumanStateResponse response;
    ASSERT_TRUE(stub->SetHumanState(&context, request, &response).ok());
  }
  ASSERT_TRUE(first->reader->Read(&change));
  EXPECT_EQ(change.kind(), v1::SCENE_CHANGE_KIND_HUMAN_MOVED);
  ASSERT_TRUE(second->reader->Read(&change));
  EXPECT_EQ(change.kind(), v1::SCENE_CHANGE_KIND_HUMAN_MOVED);

  first->context.TryCancel();
  EXPECT_EQ(first->reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
  // The server counts the place free once gRPC is done with the stream: soon, not at once.
  std::unique_ptr<Watch> again;
  for (int attempt = 0; attempt < 100; ++attempt) {
    again = OpenWatch(*stub);
    grpc::ClientContext context;
    v1::SetHumanStateRequest request;
    request.mutable_human()->mutable_pose()->mutable_position()->set_x(0.3);
    v1::SetHumanStateResponse response;
    ASSERT_TRUE(stub->SetHumanState(&context, request, &response).ok());
    if (again->reader->Read(&change)) break;
    EXPECT_EQ(again->reader->Finish().error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    again.reset();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_NE(again, nullptr);
  EXPECT_THAT(HttpGet(metrics_port_, "/metrics"), HasSubstr("tandem_scene_watchers 2\n"));
  second->context.TryCancel();
  again->context.TryCancel();
  second->reader->Finish();
  again->reader->Finish();
  EXPECT_EQ(server_->Stop(), 0);
}

// A connection to 127.0.0.1:`port` that has sent `bytes` and then nothing (a slow or idle client).
int HeldConnection(int port, const std::string& bytes) {
  const int fd = ConnectLoopback(port);
  if (fd < 0) return -1;
  if (!bytes.empty() && ::send(fd, bytes.data(), bytes.size(), 0) != static_cast<ssize_t>(bytes.size())) {
    ::close(fd);
    return -1;
  }
  return fd;
}

// Whether the server has closed `fd` (or sent on it): a read that does not block has something.
bool ClosedByServer(int fd) {
  char byte = 0;
  const ssize_t got = ::recv(fd, &byte, 1, MSG_DONTWAIT | MSG_PEEK);
  return got >= 0;
}

// Slow and idle clients hold a thread each, not the endpoint: a scrape is answered while 20 of them (and
// one sending a byte at a time) still hold their connections, before the server's read timeout frees any.
TEST_F(ObservabilityTest, AScrapeIsAnsweredWhileSlowClientsHoldConnections) {
  StartServer({});
  const auto began = std::chrono::steady_clock::now();
  std::vector<int> held;
  for (int i = 0; i < 20; ++i) {
    const int fd = HeldConnection(metrics_port_, i % 2 == 0 ? "" : "GET /metr");
    ASSERT_GE(fd, 0);
    held.push_back(fd);
  }
  const int trickle = HeldConnection(metrics_port_, "G");
  ASSERT_GE(trickle, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // every connection accepted and waiting
  EXPECT_TRUE(::send(trickle, "E", 1, MSG_NOSIGNAL) == 1);
  const double connected_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
  const std::string metrics = HttpGet(metrics_port_, "/metrics");
  EXPECT_THAT(metrics, StartsWith("HTTP/1.1 200 OK\r\n"));
  EXPECT_THAT(metrics, HasSubstr("tandem_rpc_calls_total"));
  int still_held = 0;
  for (int fd : held) still_held += ClosedByServer(fd) ? 0 : 1;
  // (Connections past a short listen backlog once waited out SYN retransmissions, seconds.)
  EXPECT_EQ(still_held, 20) << "the scrape waited for slow clients to time out: connected after " << connected_s
                            << " s, scraped after "
                            << std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count() << " s";
  // The server does let them go, after its read timeout (2 s).
  std::this_thread::sleep_for(std::chrono::milliseconds(4500));
  int closed = 0;
  for (int fd : held) closed += ClosedByServer(fd) ? 1 : 0;
  EXPECT_EQ(closed, 20);
  for (int fd : held) ::close(fd);
  ::close(trickle);
  EXPECT_THAT(HttpGet(metrics_port_, "/"), StartsWith("HTTP/1.1 404 Not Found\r\n"));
  EXPECT_EQ(server_->Stop(), 0);
}

TEST_F(ObservabilityTest, HundredsOfWatchersTakeNoThreadEach) {
  StartServer({"--max-watchers", "1000"});
  const int threads_before = Threads(server_->pid());
  ASSERT_GT(threads_before, 0);
  auto stub = v1::SceneService::NewStub(server_->channel());
  std::vector<std::unique_ptr<Watch>> watches;
  for (int i = 0; i < 300; ++i) watches.push_back(OpenWatch(*stub));
  EXPECT_THAT(HttpGet(metrics_port_, "/metrics"), HasSubstr("tandem_scene_watchers 300\n"));
  const int threads_with_watchers = Threads(server_->pid());
  EXPECT_LT(threads_with_watchers, threads_before + 20) << "before " << threads_before;
  {
    grpc::ClientContext context;
    v1::SetHumanStateRequest request;
    request.mutable_human()->mutable_pose()->mutable_position()->set_x(0.3);
    v1::SetHumanStateResponse response;
    ASSERT_TRUE(stub->SetHumanState(&context, request, &response).ok());
  }
  for (auto& watch : watches) {
    v1::WatchSceneResponse change;
    ASSERT_TRUE(watch->reader->Read(&change));
    EXPECT_EQ(change.kind(), v1::SCENE_CHANGE_KIND_HUMAN_MOVED);
  }
  // Shutdown ends every stream UNAVAILABLE and the server exits in time.
  std::thread stop([&] { EXPECT_EQ(server_->Stop(), 0); });
  for (auto& watch : watches) {
    v1::WatchSceneResponse change;
    while (watch->reader->Read(&change)) {
    }
    const grpc::StatusCode code = watch->reader->Finish().error_code();
    EXPECT_TRUE(code == grpc::StatusCode::UNAVAILABLE || code == grpc::StatusCode::CANCELLED) << code;
  }
  stop.join();
}

}  // namespace
}  // namespace tandem::testing
