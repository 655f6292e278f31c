// Roles and transport security over real gRPC: every RPC of the API called with no token, an unknown
// token, and each role's token (UNAUTHENTICATED / PERMISSION_DENIED below the method's role, anything else
// at or above it); TLS with a certificate made here; a client certificate's common name as a role (mTLS);
// and a server that refuses to listen beyond loopback without TLS and tokens.

#include <gmock/gmock.h>
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/security/credentials.h>
#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "server/access_control.h"
#include "tandem/v1/access.grpc.pb.h"
#include "tandem/v1/execution.grpc.pb.h"
#include "tandem/v1/planner.grpc.pb.h"
#include "tandem/v1/robot.grpc.pb.h"
#include "tandem/v1/scene.grpc.pb.h"
#include "tests/integration/server_process.h"

namespace tandem::testing {
namespace {

using server::Role;

constexpr const char* kViewerToken = "viewer-token-3f9a";
constexpr const char* kOperatorToken = "operator-token-77c1";
constexpr const char* kAdminToken = "admin-token-e05d";
constexpr const char* kHmiToken = "hmi-token-51b0";            // an operator that may be the human only
constexpr const char* kSecondOperatorToken = "operator-two-9d2e";

std::string WriteTokensFile(const std::filesystem::path& directory, const std::string& extra = {}) {
  const std::string path = (directory / "tokens").string();
  std::ofstream out(path);
  out << "# role of each caller's token, by its SHA-256\n"
      << "sha256:" << server::Sha256Hex(kViewerToken) << " viewer hmi-display\n"
      << "sha256:" << server::Sha256Hex(kOperatorToken) << " operator cell-driver\n"
      << "sha256:" << server::Sha256Hex(kAdminToken) << " admin engineer\n"
      << "sha256:" << server::Sha256Hex(kHmiToken) << " operator table-tablet workers=human\n"
      << "sha256:" << server::Sha256Hex(kSecondOperatorToken) << " operator second-driver\n"
      << extra;
  return path;
}

// One call of an RPC with the given context; the call's status. Streams end at once or at the deadline.
using Call = std::function<grpc::Status(const std::shared_ptr<grpc::Channel>&, grpc::ClientContext&)>;

template <typename Stub>
std::unique_ptr<typename Stub::Stub> StubOf(const std::shared_ptr<grpc::Channel>& channel) {
  return Stub::NewStub(channel);
}

struct Rpc {
  std::string name;  // Service/Method
  Role needed;
  Call call;
};

#define UNARY(service, method, role)                                                                       \
  Rpc {                                                                                                    \
    #service "/" #method, role, [](const std::shared_ptr<grpc::Channel>& channel, grpc::ClientContext& context) { \
      v1::method##Request request;                                                                         \
      v1::method##Response response;                                                                       \
      return v1::service::NewStub(channel)->method(&context, request, &response);                          \
    }                                                                                                      \
  }

std::vector<Rpc> EveryRpc() {
  return {
      UNARY(SceneService, ImportScene, Role::kAdmin),
      UNARY(SceneService, GetScene, Role::kViewer),
      UNARY(SceneService, ListObjects, Role::kViewer),
      UNARY(SceneService, GetObject, Role::kViewer),
      UNARY(SceneService, CreateObject, Role::kAdmin),
      UNARY(SceneService, UpdateObject, Role::kOperator),
      UNARY(SceneService, DeleteObject, Role::kAdmin),
      UNARY(SceneService, ListSlots, Role::kViewer),
      UNARY(SceneService, GetSlot, Role::kViewer),
      UNARY(SceneService, CreateSlot, Role::kAdmin),
      UNARY(SceneService, UpdateSlot, Role::kAdmin),
      UNARY(SceneService, DeleteSlot, Role::kAdmin),
      UNARY(SceneService, SetRobotConfiguration, Role::kOperator),
      UNARY(SceneService, SetHumanState, Role::kOperator),
      Rpc{"SceneService/WatchScene", Role::kViewer,
          [](const std::shared_ptr<grpc::Channel>& channel, grpc::ClientContext& context) {
            auto reader = v1::SceneService::NewStub(channel)->WatchScene(&context, v1::WatchSceneRequest());
            v1::WatchSceneResponse change;
            while (reader->Read(&change)) {
            }
            return reader->Finish();
          }},
      Rpc{"SceneService/BackupDatabase", Role::kAdmin,
          [](const std::shared_ptr<grpc::Channel>& channel, grpc::ClientContext& context) {
            auto reader = v1::SceneService::NewStub(channel)->BackupDatabase(&context, v1::BackupDatabaseRequest());
            v1::BackupDatabaseResponse chunk;
            while (reader->Read(&chunk)) {
            }
            return reader->Finish();
          }},
      UNARY(PlannerService, PlanProcess, Role::kOperator),
      UNARY(PlannerService, PlanAction, Role::kOperator),
      Rpc{"PlannerService/EstimateDurations", Role::kOperator,
          [](const std::shared_ptr<grpc::Channel>& channel, grpc::ClientContext& context) {
            auto reader =
                v1::PlannerService::NewStub(channel)->EstimateDurations(&context, v1::EstimateDurationsRequest());
            v1::EstimateDurationsResponse update;
            while (reader->Read(&update)) {
            }
            return reader->Finish();
          }},
      UNARY(RobotService, GetRobotModel, Role::kViewer),
      UNARY(RobotService, ComputeFk, Role::kViewer),
      UNARY(RobotService, ComputeIk, Role::kViewer),
      UNARY(RobotService, CheckCollision, Role::kViewer),
      UNARY(ExecutionService, StartExecution, Role::kOperator),
      Rpc{"ExecutionService/ConnectWorker", Role::kOperator,
          [](const std::shared_ptr<grpc::Channel>& channel, grpc::ClientContext& context) {
            auto stream = v1::ExecutionService::NewStub(channel)->ConnectWorker(&context);
            stream->WritesDone();
            v1::ConnectWorkerResponse response;
            while (stream->Read(&response)) {
            }
            return stream->Finish();
          }},
      Rpc{"ExecutionService/WatchExecution", Role::kViewer,
          [](const std::shared_ptr<grpc::Channel>& channel, grpc::ClientContext& context) {
            auto reader = v1::ExecutionService::NewStub(channel)->WatchExecution(&context, v1::WatchExecutionRequest());
            v1::WatchExecutionResponse update;
            while (reader->Read(&update)) {
            }
            return reader->Finish();
          }},
      UNARY(ExecutionService, GetExecution, Role::kViewer),
      UNARY(ExecutionService, ListExecutions, Role::kViewer),
      UNARY(ExecutionService, CancelExecution, Role::kOperator),
      UNARY(ExecutionService, ResumeExecution, Role::kOperator),
      UNARY(AccessService, GetCaller, Role::kNone),
  };
}

class AccessTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // The table test presents dozens of unknown tokens in a row: not slowed here (the limit has its test).
    server_ = ServerProcess::Start(directory_.path() / "tandem.db", directory_.path() / "server.log",
                                   {"--tokens", WriteTokensFile(directory_.path()), "--auth-failure-burst", "10000"});
    ASSERT_NE(server_, nullptr);
  }
  TemporaryDirectory directory_;
  std::unique_ptr<ServerProcess> server_;
};

TEST_F(AccessTest, EveryRpcAnswersEachRoleAsItsTableSays) {
  // The table names every method of the API: a new RPC without a role fails here.
  std::set<std::string> api;
  for (const char* service : {"tandem.v1.SceneService", "tandem.v1.PlannerService", "tandem.v1.RobotService",
                              "tandem.v1.ExecutionService", "tandem.v1.AccessService"}) {
    const auto* descriptor = google::protobuf::DescriptorPool::generated_pool()->FindServiceByName(service);
    ASSERT_NE(descriptor, nullptr) << service;
    for (int m = 0; m < descriptor->method_count(); ++m) {
      api.insert(descriptor->name() + "/" + descriptor->method(m)->name());
    }
  }
  std::set<std::string> tabled;
  for (const Rpc& rpc : EveryRpc()) tabled.insert(rpc.name);
  EXPECT_EQ(tabled, api);

  const std::vector<std::pair<std::string, Role>> callers = {
      {"", Role::kNone}, {"not-a-token", Role::kNone}, {kViewerToken, Role::kViewer},
      {kOperatorToken, Role::kOperator}, {kAdminToken, Role::kAdmin}};
  for (const Rpc& rpc : EveryRpc()) {
    for (const auto& [token, role] : callers) {
      SCOPED_TRACE(rpc.name + " as " + std::string(server::ToString(role)) + (token.empty() ? " (no token)" : ""));
      grpc::ClientContext context;
      context.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(1500));
      if (!token.empty()) context.AddMetadata("authorization", "Bearer " + token);
      const grpc::Status status = rpc.call(server_->channel(), context);
      if (role >= rpc.needed) {
        EXPECT_NE(status.error_code(), grpc::StatusCode::UNAUTHENTICATED) << status.error_message();
        EXPECT_NE(status.error_code(), grpc::StatusCode::PERMISSION_DENIED) << status.error_message();
      } else if (role == Role::kNone) {
        EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAUTHENTICATED) << status.error_message();
        EXPECT_THAT(status.error_message(), ::testing::HasSubstr("authorization: Bearer"));
      } else {
        EXPECT_EQ(status.error_code(), grpc::StatusCode::PERMISSION_DENIED) << status.error_message();
        EXPECT_THAT(status.error_message(),
                    ::testing::HasSubstr(std::string("needs the role ") + std::string(server::ToString(rpc.needed))));
      }
    }
  }
}

TEST_F(AccessTest, TheCliSendsItsTokenAndAViewerCannotImport) {
  const std::vector<std::string> base = {"--server", server_->address()};
  auto with = [&](std::vector<std::string> arguments, const std::string& token) {
    arguments.insert(arguments.begin(), base.begin(), base.end());
    return RunCli(arguments, {"TANDEM_TOKEN=" + token});
  };
  const std::string scene = std::string(TANDEM_DATA_DIR) + "/scenes/mosaic-4.json";
  const CommandResult refused = with({"scene", "import", scene}, kViewerToken);
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_THAT(refused.err, ::testing::HasSubstr("PERMISSION_DENIED"));
  EXPECT_EQ(with({"scene", "import", scene}, kAdminToken).exit_code, 0);
  const CommandResult listed = with({"scene", "list"}, kViewerToken);
  EXPECT_EQ(listed.exit_code, 0) << listed.err;
  EXPECT_THAT(listed.out, ::testing::HasSubstr("4 objects"));
}

// openssl: a CA, a server certificate for 127.0.0.1 and a client certificate, all signed by the CA.
bool MakeCertificates(const std::filesystem::path& dir) {
  const std::string d = dir.string();
  const std::vector<std::vector<std::string>> steps = {
      {"req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", d + "/ca.key", "-out", d + "/ca.pem", "-days", "2",
       "-subj", "/CN=tandem-test-ca"},
      {"req", "-newkey", "rsa:2048", "-nodes", "-keyout", d + "/server.key", "-out", d + "/server.csr", "-subj",
       "/CN=localhost"},
      {"x509", "-req", "-in", d + "/server.csr", "-CA", d + "/ca.pem", "-CAkey", d + "/ca.key", "-CAcreateserial",
       "-out", d + "/server.pem", "-days", "2", "-extfile", d + "/san.cnf"},
      {"req", "-newkey", "rsa:2048", "-nodes", "-keyout", d + "/client.key", "-out", d + "/client.csr", "-subj",
       "/CN=cell-driver"},
      {"x509", "-req", "-in", d + "/client.csr", "-CA", d + "/ca.pem", "-CAkey", d + "/ca.key", "-CAcreateserial",
       "-out", d + "/client.pem", "-days", "2"},
  };
  std::ofstream(dir / "san.cnf") << "subjectAltName=DNS:localhost,IP:127.0.0.1\n";
  for (const auto& step : steps) {
    const CommandResult result = testing::Run("/usr/bin/openssl", step);
    if (result.exit_code != 0) {
      ADD_FAILURE() << "openssl " << step[0] << ": " << result.err;
      return false;
    }
  }
  return true;
}

std::string Read(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

grpc::Status GetScene(const std::shared_ptr<grpc::Channel>& channel, const std::string& token) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  if (!token.empty()) context.AddMetadata("authorization", "Bearer " + token);
  v1::GetSceneResponse response;
  return v1::SceneService::NewStub(channel)->GetScene(&context, {}, &response);
}

std::unique_ptr<grpc::ClientContext> As(const std::string& token, double seconds = 20) {
  auto context = CallContext(seconds);
  context->AddMetadata("authorization", "Bearer " + token);
  return context;
}

// An HMI's token may be the human and never the robot; a worker id is bound to the credentials that
// connected it (another operator cannot take the robot over, an admin can); an operator moves cubes but
// cannot change what they are; the call log names the caller's entry.
TEST_F(AccessTest, WorkersAreBoundToTheirCredentialsAndAnOperatorCannotRedefineACube) {
  v1::ImportSceneRequest import;
  import.set_scene_json(ReadDataFile("scenes/mosaic-9.json"));
  v1::ImportSceneResponse imported;
  ASSERT_TRUE(v1::SceneService::NewStub(server_->channel())->ImportScene(As(kAdminToken).get(), import, &imported).ok());
  auto executions = v1::ExecutionService::NewStub(server_->channel());
  v1::StartExecutionRequest start;
  start.mutable_mosaic();
  start.set_clock(v1::CLOCK_MODE_VIRTUAL);
  v1::StartExecutionResponse started;
  ASSERT_TRUE(executions->StartExecution(As(kOperatorToken, 60).get(), start, &started).ok());
  const std::string id = started.execution().id();
  const auto connect = [&](const std::string& token, const std::string& worker) {
    auto context = As(token);
    auto stream = executions->ConnectWorker(context.get());
    v1::ConnectWorkerRequest hello;
    hello.set_execution_id(id);
    hello.set_worker_id(worker);
    stream->Write(hello);
    stream->WritesDone();
    v1::ConnectWorkerResponse ignored;
    while (stream->Read(&ignored)) {
    }
    return stream->Finish();
  };
  grpc::Status status = connect(kHmiToken, "robot");
  EXPECT_EQ(status.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_THAT(status.error_message(), ::testing::HasSubstr("table-tablet may connect as human only"));
  EXPECT_TRUE(connect(kHmiToken, "human").ok());
  EXPECT_TRUE(connect(kOperatorToken, "robot").ok());
  status = connect(kSecondOperatorToken, "robot");
  EXPECT_EQ(status.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_THAT(status.error_message(), ::testing::HasSubstr("bound to the credentials of cell-driver"));
  EXPECT_TRUE(connect(kAdminToken, "robot").ok()) << "an admin may take a worker over";

  auto scenes = v1::SceneService::NewStub(server_->channel());
  v1::UpdateObjectRequest update;
  update.mutable_object()->set_id("cube-orange-01");
  (*update.mutable_object()->mutable_tags())["color"] = "blue";
  update.mutable_update_mask()->add_paths("tags");
  v1::UpdateObjectResponse updated;
  status = scenes->UpdateObject(As(kOperatorToken).get(), update, &updated);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_THAT(status.error_message(), ::testing::HasSubstr("\"tags\" edits the scene and needs the role admin"));
  update.clear_update_mask();  // an empty mask is every field
  EXPECT_EQ(scenes->UpdateObject(As(kOperatorToken).get(), update, &updated).error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_THAT(server_->Log(), ::testing::HasSubstr("caller=cell-driver"));
}

// GetCaller tells each caller its entry, and one without credentials that it has none.
TEST_F(AccessTest, GetCallerTellsTheRoleNameAndWorkersOfEachCaller) {
  auto access = v1::AccessService::NewStub(server_->channel());
  struct Expected {
    std::string token;
    v1::CallerRole role;
    std::string name;
    std::vector<std::string> workers;
  };
  for (const Expected& expected : std::vector<Expected>{{"", v1::CALLER_ROLE_NONE, "anonymous", {}},
                                                        {"not-a-token", v1::CALLER_ROLE_NONE, "anonymous", {}},
                                                        {kViewerToken, v1::CALLER_ROLE_VIEWER, "hmi-display", {}},
                                                        {kHmiToken, v1::CALLER_ROLE_OPERATOR, "table-tablet", {"human"}},
                                                        {kAdminToken, v1::CALLER_ROLE_ADMIN, "engineer", {}}}) {
    SCOPED_TRACE(expected.token);
    auto context = CallContext(10);
    if (!expected.token.empty()) context->AddMetadata("authorization", "Bearer " + expected.token);
    v1::GetCallerResponse response;
    const grpc::Status status = access->GetCaller(context.get(), {}, &response);
    ASSERT_TRUE(status.ok()) << status.error_message();
    EXPECT_EQ(response.role(), expected.role);
    EXPECT_EQ(response.name(), expected.name);
    EXPECT_EQ(std::vector<std::string>(response.workers().begin(), response.workers().end()), expected.workers);
    EXPECT_TRUE(response.access_control());
  }
}

// Guessing tokens is slowed: past the burst of unknown tokens, every call from that address is refused
// until the bucket refills (2 per second), a right token included; then calls go through again.
TEST(AccessLimits, UnknownTokensFromOnePeerAreSlowed) {
  TemporaryDirectory directory;
  auto server = ServerProcess::Start(directory.path() / "tandem.db", directory.path() / "server.log",
                                     {"--tokens", WriteTokensFile(directory.path()), "--auth-failure-burst", "5"});
  ASSERT_NE(server, nullptr);
  auto scenes = v1::SceneService::NewStub(server->channel());
  std::map<grpc::StatusCode, int> codes;
  for (int i = 0; i < 12; ++i) {
    v1::GetSceneResponse response;
    ++codes[scenes->GetScene(As("guess-" + std::to_string(i)).get(), {}, &response).error_code()];
  }
  EXPECT_EQ(codes[grpc::StatusCode::UNAUTHENTICATED], 5) << "the burst";
  EXPECT_EQ(codes[grpc::StatusCode::RESOURCE_EXHAUSTED], 7);
  v1::GetSceneResponse response;
  const grpc::Status throttled = scenes->GetScene(As(kViewerToken).get(), {}, &response);
  EXPECT_EQ(throttled.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << "a right guess is not told apart";
  EXPECT_THAT(throttled.error_message(), ::testing::HasSubstr("too many unknown tokens"));
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // 3 refilled
  EXPECT_TRUE(scenes->GetScene(As(kViewerToken).get(), {}, &response).ok());
  // Asking who one is spends the same bucket: it is no way around the limit.
  auto access = v1::AccessService::NewStub(server->channel());
  int refused = 0;
  for (int i = 0; i < 12; ++i) {
    v1::GetCallerResponse caller;
    const grpc::Status status = access->GetCaller(As("guess-again-" + std::to_string(i)).get(), {}, &caller);
    if (status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) ++refused;
  }
  EXPECT_GE(refused, 6);
  EXPECT_EQ(server->Stop(), 0);
}

// A server in `d` (with MakeCertificates' files) on mutual TLS: the client certificate's common name
// cell-driver is an operator, the tokens file's admin token an admin. `flags` are added.
std::unique_ptr<ServerProcess> StartMutualTlsServer(const std::filesystem::path& d,
                                                    std::vector<std::string> flags = {}) {
  const std::vector<std::string> tls = {"--tls-cert",      (d / "server.pem").string(),
                                        "--tls-key",       (d / "server.key").string(),
                                        "--tls-client-ca", (d / "ca.pem").string(),
                                        "--tokens",        WriteTokensFile(d, "subject:cell-driver operator\n")};
  flags.insert(flags.end(), tls.begin(), tls.end());
  return ServerProcess::Start(d / "tandem.db", d / "server.log", flags);
}

TEST(TransportSecurity, TlsWithTokensAndAClientCertificateAsARole) {
  TemporaryDirectory directory;
  const auto& d = directory.path();
  ASSERT_TRUE(MakeCertificates(d));
  auto server = StartMutualTlsServer(d);
  ASSERT_NE(server, nullptr);
  // With the client's certificate: TLS verified both ways; its common name is an operator.
  grpc::SslCredentialsOptions mutual;
  mutual.pem_root_certs = Read(d / "ca.pem");
  mutual.pem_private_key = Read(d / "client.key");
  mutual.pem_cert_chain = Read(d / "client.pem");
  const auto secure = grpc::CreateChannel(server->address(), grpc::SslCredentials(mutual));
  EXPECT_TRUE(GetScene(secure, "").ok()) << "the certificate's role (operator) may read";
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  v1::ImportSceneResponse imported;
  v1::ImportSceneRequest import;
  import.set_scene_json(ReadDataFile("scenes/mosaic-4.json"));
  const grpc::Status as_operator = v1::SceneService::NewStub(secure)->ImportScene(&context, import, &imported);
  EXPECT_EQ(as_operator.error_code(), grpc::StatusCode::PERMISSION_DENIED) << as_operator.error_message();
  // The admin token over the same TLS channel raises the caller to admin.
  grpc::ClientContext admin_context;
  admin_context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  admin_context.AddMetadata("authorization", std::string("Bearer ") + kAdminToken);
  EXPECT_TRUE(v1::SceneService::NewStub(secure)->ImportScene(&admin_context, import, &imported).ok());
  // Without a client certificate the handshake fails; plaintext gets nowhere.
  grpc::SslCredentialsOptions server_only;
  server_only.pem_root_certs = Read(d / "ca.pem");
  EXPECT_EQ(GetScene(grpc::CreateChannel(server->address(), grpc::SslCredentials(server_only)), kAdminToken).error_code(),
            grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(GetScene(grpc::CreateChannel(server->address(), grpc::InsecureChannelCredentials()), kAdminToken).error_code(),
            grpc::StatusCode::UNAVAILABLE);
}

// Under --log-format json, gRPC's own lines (a failed TLS handshake: a plaintext caller, one without a
// client certificate) are JSON records like the server's, not plain text in between.
TEST(TransportSecurity, HandshakeFailuresAreLoggedAsJsonRecords) {
  TemporaryDirectory directory;
  const auto& d = directory.path();
  ASSERT_TRUE(MakeCertificates(d));
  auto server = StartMutualTlsServer(d, {"--log-format", "json"});
  ASSERT_NE(server, nullptr);
  grpc::SslCredentialsOptions server_only;
  server_only.pem_root_certs = Read(d / "ca.pem");
  EXPECT_EQ(
      GetScene(grpc::CreateChannel(server->address(), grpc::SslCredentials(server_only)), kAdminToken).error_code(),
      grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(
      GetScene(grpc::CreateChannel(server->address(), grpc::InsecureChannelCredentials()), kAdminToken).error_code(),
      grpc::StatusCode::UNAVAILABLE);
  ASSERT_EQ(server->Stop(), 0);
  bool saw_handshake = false;
  std::istringstream log(server->Log());
  for (std::string line; std::getline(log, line);) {
    if (line.empty()) continue;
    google::protobuf::Struct record;
    ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(line, &record).ok()) << "not a JSON object: " << line;
    if (line.find("andshake") != std::string::npos) saw_handshake = true;
  }
  EXPECT_TRUE(saw_handshake) << "gRPC's handshake error did not reach the log:\n" << server->Log();
}

TEST(TransportSecurity, NoPlaintextOrAnonymousServerBeyondLoopback) {
  TemporaryDirectory directory;
  const std::string db = (directory.path() / "tandem.db").string();
  const CommandResult refused = testing::Run(TANDEM_SERVER_BIN, {"--listen", "0.0.0.0:0", "--db", db});
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_THAT(refused.out + refused.err, ::testing::HasSubstr("refusing to listen on 0.0.0.0:0 without TLS"));
  const CommandResult tokens_only =
      testing::Run(TANDEM_SERVER_BIN, {"--listen", "0.0.0.0:0", "--db", db, "--tokens", WriteTokensFile(directory.path())});
  EXPECT_EQ(tokens_only.exit_code, 2) << "tokens in plaintext can be read off the network";
  std::ofstream(directory.path() / "bad-tokens") << "sha256:abc admin\n";
  const CommandResult malformed =
      testing::Run(TANDEM_SERVER_BIN, {"--db", db, "--tokens", (directory.path() / "bad-tokens").string()});
  EXPECT_EQ(malformed.exit_code, 2);
  EXPECT_THAT(malformed.out + malformed.err, ::testing::HasSubstr("line 1: sha256: needs 64 lower-case hex digits"));
}

}  // namespace
}  // namespace tandem::testing
