// tandem-web's bridge over HTTP, against the real tandem-server and tandem-web processes: the JSON calls,
// their errors as HTTP statuses, the caller's token passed on, streams as server-sent events (and closed
// when the browser leaves), a worker's stream bound to the token that opened it. The pages themselves are
// tested in a real browser (tests/web).

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <httplib.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <string>
#include <thread>

#include "server/access_control.h"
#include "tests/integration/server_process.h"

namespace tandem::testing {
namespace {

constexpr const char* kViewerToken = "web-viewer-5be1";
constexpr const char* kOperatorToken = "web-operator-90ad";
constexpr const char* kAdminToken = "web-admin-11f4";

httplib::Headers Json(const std::string& token = {}) {
  httplib::Headers headers;
  if (!token.empty()) headers.emplace("Authorization", "Bearer " + token);
  return headers;
}

class WebBridgeTest : public ::testing::Test {
 protected:
  // tandem-server (with `server_flags`) and tandem-web before it (with `web_flags`).
  void Start(const std::vector<std::string>& server_flags, const std::vector<std::string>& web_flags) {
    server_ = ServerProcess::Start(directory_.path() / "tandem.db", directory_.path() / "server.log", server_flags);
    ASSERT_NE(server_, nullptr);
    std::vector<std::string> argv = {TANDEM_WEB_BIN, "--server", server_->address(), "--listen", "127.0.0.1:0",
                                     "--port-file", (directory_.path() / "web.port").string(), "--keep-alive", "0.2"};
    argv.insert(argv.end(), web_flags.begin(), web_flags.end());
    web_ = BackgroundProcess::Start(argv, directory_.path() / "web.log");
    ASSERT_NE(web_, nullptr);
    port_ = web_->WaitForPort(directory_.path() / "web.port");
    ASSERT_GT(port_, 0);
  }
  std::string TokensFile() {
    const std::string path = (directory_.path() / "tokens").string();
    std::ofstream(path) << "sha256:" << server::Sha256Hex(kViewerToken) << " viewer wall-screen\n"
                        << "sha256:" << server::Sha256Hex(kOperatorToken) << " operator table-tablet\n"
                        << "sha256:" << server::Sha256Hex(kAdminToken) << " admin engineer\n";
    return path;
  }
  httplib::Client Client() {
    httplib::Client client("127.0.0.1", port_);
    client.set_read_timeout(30, 0);
    return client;
  }
  void Import(const std::string& scene) {
    const CommandResult imported = RunCli({"--server", server_->address(), "scene", "import",
                                           std::string(TANDEM_DATA_DIR) + "/scenes/" + scene});
    ASSERT_EQ(imported.exit_code, 0) << imported.err;
  }

  TemporaryDirectory directory_;
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<BackgroundProcess> web_;
  int port_ = -1;
};

TEST_F(WebBridgeTest, ServesThePagesAndTheApiInJsonWithErrorsAsHttpStatuses) {
  Start({}, {});
  Import("mosaic-4.json");
  auto client = Client();
  for (const char* page : {"/", "/worker/human"}) {
    const auto got = client.Get(page);
    ASSERT_TRUE(got) << page;
    EXPECT_EQ(got->status, 200) << page;
    EXPECT_THAT(got->body, ::testing::HasSubstr("<script")) << page;
    EXPECT_EQ(got->get_header_value("Cache-Control"), "no-cache");
    EXPECT_THAT(got->get_header_value("Content-Security-Policy"), ::testing::HasSubstr("frame-ancestors 'none'"));
  }
  EXPECT_EQ(client.Get("/worker/not%20an%20id")->status, 404);

  const auto scene = client.Post("/api/tandem.v1.SceneService/GetScene", Json(), "{}", "application/json");
  ASSERT_TRUE(scene);
  EXPECT_EQ(scene->status, 200);
  EXPECT_THAT(scene->body, ::testing::HasSubstr("\"name\":\"mosaic-4\""));
  EXPECT_THAT(scene->body, ::testing::HasSubstr("\"requiredTags\":{\"color\":"));

  const auto unknown_field = client.Post("/api/tandem.v1.SceneService/GetObject", Json(), "{\"colour\":1}", "application/json");
  EXPECT_EQ(unknown_field->status, 400);
  EXPECT_THAT(unknown_field->body, ::testing::HasSubstr("colour"));
  const auto missing = client.Post("/api/tandem.v1.SceneService/GetObject", Json(), "{\"id\":\"cube-nope\"}", "application/json");
  EXPECT_EQ(missing->status, 404);
  EXPECT_THAT(missing->body, ::testing::HasSubstr("\"codeName\":\"NOT_FOUND\""));
  EXPECT_THAT(missing->body, ::testing::HasSubstr("cube-nope"));
  // Scene edits stay with the CLI: not bridged.
  const auto import = client.Post("/api/tandem.v1.SceneService/ImportScene", Json(), "{}", "application/json");
  EXPECT_EQ(import->status, 404);
  EXPECT_THAT(import->body, ::testing::HasSubstr("not bridged"));
  // Another site's page can send neither a simple form post nor a request with its own Origin.
  EXPECT_EQ(client.Post("/api/tandem.v1.SceneService/GetScene", Json(), "{}", "text/plain")->status, 415);
  httplib::Headers foreign = Json();
  foreign.emplace("Origin", "http://elsewhere.example");
  EXPECT_EQ(client.Post("/api/tandem.v1.SceneService/GetScene", foreign, "{}", "application/json")->status, 403);
  EXPECT_EQ(client.Post("/api/tandem.v1.SceneService/GetScene", Json(), std::string(2 << 20, ' '), "application/json")->status,
            413);
  const auto caller = client.Get("/api/caller");
  EXPECT_EQ(caller->body, "{\"role\":\"admin\",\"name\":\"admin\",\"workers\":[],\"accessControl\":false}");
}

TEST_F(WebBridgeTest, TheBrowsersTokenDecidesWhatItMayDoAndTandemWebsOwnIsTheFallback) {
  Start({"--tokens", TokensFile()}, {"--token", kViewerToken});
  auto client = Client();
  EXPECT_THAT(client.Get("/api/caller")->body, ::testing::HasSubstr("\"role\":\"viewer\",\"name\":\"wall-screen\""));
  EXPECT_THAT(client.Get("/api/caller", Json(kOperatorToken))->body,
              ::testing::HasSubstr("\"role\":\"operator\",\"name\":\"table-tablet\""));
  EXPECT_THAT(client.Get("/api/caller", Json("not-a-token"))->body, ::testing::HasSubstr("\"role\":\"none\""));
  const std::string start = "{\"mosaic\":{},\"clock\":\"CLOCK_MODE_REAL\"}";
  const auto as_viewer = client.Post("/api/tandem.v1.ExecutionService/StartExecution", Json(), start, "application/json");
  EXPECT_EQ(as_viewer->status, 403);
  EXPECT_THAT(as_viewer->body, ::testing::HasSubstr("needs the role operator"));
  const auto unknown = client.Post("/api/tandem.v1.ExecutionService/ListExecutions", Json("not-a-token"), "{}", "application/json");
  EXPECT_EQ(unknown->status, 401);
  httplib::Headers malformed;
  malformed.emplace("Authorization", "Basic dXNlcg==");
  EXPECT_EQ(client.Post("/api/tandem.v1.ExecutionService/ListExecutions", malformed, "{}", "application/json")->status, 401);
  // An operator's token passes: the plan fails for want of a scene, not of a role.
  const auto as_operator = client.Post("/api/tandem.v1.ExecutionService/StartExecution", Json(kOperatorToken), start, "application/json");
  EXPECT_NE(as_operator->status, 403);
  EXPECT_NE(as_operator->status, 401);
}

// Reads a POST's server-sent events into `events` until `stop` says so or the stream ends.
std::thread ReadEvents(int port, const std::string& path, const std::string& body, const std::string& token,
                       std::string* events, std::mutex* mutex, std::atomic<bool>* stop, std::atomic<bool>* ended) {
  return std::thread([=] {
    httplib::Client client("127.0.0.1", port);
    client.set_read_timeout(30, 0);
    httplib::Request request;
    request.method = "POST";
    request.path = path;
    request.headers = Json(token);
    request.headers.emplace("Content-Type", "application/json");
    request.body = body;
    request.content_receiver = [=](const char* data, size_t length, uint64_t, uint64_t) {
      std::lock_guard lock(*mutex);
      events->append(data, length);
      return !stop->load();
    };
    client.send(request);
    ended->store(true);
  });
}

// The HTTP status a stream's POST is answered with (the response is dropped after its headers).
int StreamStatus(int port, const std::string& path, const std::string& body) {
  httplib::Client client("127.0.0.1", port);
  httplib::Request request;
  request.method = "POST";
  request.path = path;
  request.headers = {{"Content-Type", "application/json"}};
  request.body = body;
  int status = 0;
  request.response_handler = [&](const httplib::Response& response) {
    status = response.status;
    return false;
  };
  client.send(request);
  return status;
}

// Polls `condition` for up to 5 s; true as soon as it holds (it is not asked again).
template <typename Condition>
bool WaitFor(Condition condition) {
  for (int i = 0; i < 500; ++i) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

TEST_F(WebBridgeTest, WatchSceneStreamsChangesAndABrowserThatLeavesFreesItsStream) {
  Start({}, {"--max-streams", "1"});
  std::string events;
  std::mutex mutex;
  std::atomic<bool> stop{false}, ended{false};
  std::thread watcher = ReadEvents(port_, "/api/stream/tandem.v1.SceneService/WatchScene", "{}", "", &events, &mutex,
                                   &stop, &ended);
  auto contains = [&](const std::string& text) {
    std::lock_guard lock(mutex);
    return events.find(text) != std::string::npos;
  };
  ASSERT_TRUE(WaitFor([&] { return contains(": keep-alive"); })) << "the stream is open";
  Import("mosaic-4.json");
  EXPECT_TRUE(WaitFor([&] { return contains("data: {\"version\":\"1\",\"kind\":\"SCENE_CHANGE_KIND_IMPORTED\""); }))
      << events;
  // The one place is taken.
  EXPECT_EQ(StreamStatus(port_, "/api/stream/tandem.v1.SceneService/WatchScene", "{}"), 503);
  // A bad request is refused before any stream opens.
  EXPECT_EQ(StreamStatus(port_, "/api/stream/tandem.v1.ExecutionService/WatchExecution", "{\"executionId\":7}"), 400);
  stop = true;  // the browser leaves
  watcher.join();
  // Its place comes back once the bridge notices (at the next keep-alive, 0.2 s).
  EXPECT_TRUE(WaitFor([&] {
    return StreamStatus(port_, "/api/stream/tandem.v1.SceneService/WatchScene", "{}") == 200;
  }));
  // A watch of an execution that does not exist opens, then ends with the server's error as its last event
  // (once the probe's place is back).
  std::string missing;
  std::atomic<bool> keep{false}, missing_ended{false};
  EXPECT_TRUE(WaitFor([&] {
    {
      std::lock_guard lock(mutex);
      missing.clear();
    }
    ReadEvents(port_, "/api/stream/tandem.v1.ExecutionService/WatchExecution", "{\"executionId\":\"exec-404\"}", "",
               &missing, &mutex, &keep, &missing_ended)
        .join();
    std::lock_guard lock(mutex);
    return missing.find("event: end") != std::string::npos && missing.find("503") == std::string::npos &&
           missing.find("all 1 streams") == std::string::npos;
  }));
  EXPECT_THAT(missing, ::testing::HasSubstr("event: end\ndata: {\"code\":5,\"codeName\":\"NOT_FOUND\""));
}

TEST_F(WebBridgeTest, AWorkersStreamTakesReportsOnlyWithTheTokenThatOpenedIt) {
  Start({"--tokens", TokensFile()}, {});
  const CommandResult imported =
      RunCli({"--server", server_->address(), "scene", "import", std::string(TANDEM_DATA_DIR) + "/scenes/mosaic-4.json"},
             {"TANDEM_TOKEN=" + std::string(kAdminToken)});
  ASSERT_EQ(imported.exit_code, 0) << imported.err;
  auto client = Client();
  const auto started = client.Post("/api/tandem.v1.ExecutionService/StartExecution", Json(kOperatorToken),
                                   "{\"mosaic\":{},\"clock\":\"CLOCK_MODE_REAL\",\"seed\":\"3\"}", "application/json");
  ASSERT_EQ(started->status, 200) << started->body;
  ASSERT_THAT(started->body, ::testing::HasSubstr("\"id\":\"exec-1\""));
  std::string events;
  std::mutex mutex;
  std::atomic<bool> stop{false}, ended{false};
  std::thread worker = ReadEvents(port_, "/api/worker/connect", "{\"executionId\":\"exec-1\",\"workerId\":\"human\"}",
                                  kOperatorToken, &events, &mutex, &stop, &ended);
  std::string session;
  ASSERT_TRUE(WaitFor([&] {
    std::lock_guard lock(mutex);
    const std::string head = "event: session\ndata: {\"session\":\"";
    const size_t at = events.find(head);
    if (at != std::string::npos && events.size() >= at + head.size() + 32) session = events.substr(at + head.size(), 32);
    return !session.empty();
  })) << events;
  // A heartbeat answered by its sequence: the report went through the stream.
  const std::string heartbeat = "{\"sequence\":\"7\"}";
  EXPECT_EQ(client.Post("/api/worker/send/" + session, Json(kViewerToken), heartbeat, "application/json")->status, 404)
      << "another token's session does not exist for it";
  EXPECT_EQ(client.Post("/api/worker/send/" + session, Json(kOperatorToken), heartbeat, "application/json")->status, 204);
  EXPECT_TRUE(WaitFor([&] {
    std::lock_guard lock(mutex);
    return events.find("\"acknowledgedSequence\":\"7\"") != std::string::npos;
  })) << events;
  EXPECT_EQ(client.Post("/api/worker/send/" + session, Json(kOperatorToken), "{\"event\":\"NOT_AN_EVENT\"}",
                        "application/json")->status,
            400);
  const auto cancelled = client.Post("/api/tandem.v1.ExecutionService/CancelExecution", Json(kOperatorToken),
                                     "{\"executionId\":\"exec-1\"}", "application/json");
  EXPECT_EQ(cancelled->status, 200);
  // The execution's end stops the worker: its stream ends, and the session with it.
  worker.join();
  EXPECT_THAT(events, ::testing::HasSubstr("\"stop\":true"));
  EXPECT_THAT(events, ::testing::HasSubstr("event: end\ndata: {\"code\":0"));
  EXPECT_EQ(client.Post("/api/worker/send/" + session, Json(kOperatorToken), heartbeat, "application/json")->status, 404);
}

}  // namespace
}  // namespace tandem::testing
