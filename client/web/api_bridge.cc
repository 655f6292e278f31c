#include "client/web/api_bridge.h"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <functional>
#include <random>
#include <utility>

#include "client/web/event_relay.h"
#include "client/web/json_text.h"
#include "client/web/status_mapping.h"
#include "tandem/v1/access.grpc.pb.h"
#include "tandem/v1/execution.grpc.pb.h"
#include "tandem/v1/planner.grpc.pb.h"
#include "tandem/v1/robot.grpc.pb.h"
#include "tandem/v1/scene.grpc.pb.h"

namespace tandem::web {
namespace {

constexpr std::size_t kMaxTokenBytes = 4096;

grpc::Status ParseJson(const std::string& body, google::protobuf::Message* message) {
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const auto parsed = google::protobuf::util::JsonStringToMessage(body.empty() ? "{}" : body, message, options);
  if (parsed.ok()) return grpc::Status::OK;
  return {grpc::StatusCode::INVALID_ARGUMENT,
          "the request body is not a " + message->GetDescriptor()->full_name() + " in JSON: " +
              std::string(parsed.message())};
}

std::string PrintJson(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.always_print_primitive_fields = true;
  std::string json;
  (void)google::protobuf::util::MessageToJsonString(message, &json, options);
  return json;
}

void Answer(httplib::Response& response, const grpc::Status& status) {
  response.status = HttpStatusOf(status.error_code());
  response.set_content(StatusJson(status), "application/json");
}

using UnaryCall = std::function<grpc::Status(grpc::ClientContext&, const std::string& body, std::string* json)>;
// Parses the request; `start` then opens the stream on a relay and reads it there. A bad request is refused
// before a stream place is taken.
using StreamStart = std::function<void(EventRelay& relay)>;
using StreamCall = std::function<grpc::Status(const std::string& body, StreamStart* start)>;

template <class Stub, class Request, class Response>
UnaryCall BindUnary(std::shared_ptr<Stub> stub,
                    grpc::Status (Stub::*method)(grpc::ClientContext*, const Request&, Response*)) {
  return [stub, method](grpc::ClientContext& context, const std::string& body, std::string* json) {
    Request request;
    if (grpc::Status bad = ParseJson(body, &request); !bad.ok()) return bad;
    Response response;
    grpc::Status status = ((*stub).*method)(&context, request, &response);
    if (status.ok()) *json = PrintJson(response);
    return status;
  };
}

template <class Stub, class Request, class Response>
StreamCall BindStream(std::shared_ptr<Stub> stub,
                      std::unique_ptr<grpc::ClientReader<Response>> (Stub::*method)(grpc::ClientContext*,
                                                                                    const Request&)) {
  return [stub, method](const std::string& body, StreamStart* start) {
    auto request = std::make_shared<Request>();
    if (grpc::Status bad = ParseJson(body, request.get()); !bad.ok()) return bad;
    *start = [stub, method, request](EventRelay& relay) {
      std::shared_ptr<grpc::ClientReader<Response>> reader = ((*stub).*method)(&relay.context(), *request);
      relay.Start([&relay, reader] {
        Response response;
        while (reader->Read(&response)) relay.Send(PrintJson(response));
        relay.Finish(reader->Finish());
      });
    };
    return grpc::Status::OK;
  };
}

std::string NewSessionId() {
  static std::mutex mutex;
  static std::random_device device;
  std::lock_guard lock(mutex);
  static constexpr char kHex[] = "0123456789abcdef";
  std::string id;
  for (int i = 0; i < 4; ++i) {
    const unsigned word = device();
    for (int nibble = 0; nibble < 8; ++nibble) id += kHex[(word >> (4 * nibble)) & 0xf];
  }
  return id;
}

std::string_view RoleName(v1::CallerRole role) {
  switch (role) {
    case v1::CALLER_ROLE_VIEWER: return "viewer";
    case v1::CALLER_ROLE_OPERATOR: return "operator";
    case v1::CALLER_ROLE_ADMIN: return "admin";
    default: return "none";
  }
}

}  // namespace

struct ApiBridge::Routes {
  std::map<std::string, UnaryCall> unary;
  std::map<std::string, StreamCall> streams;
  std::shared_ptr<v1::ExecutionService::Stub> executions;
  std::shared_ptr<v1::AccessService::Stub> access;
};

// A worker's ConnectWorker stream, held open for one browser between its connect and its leaving.
class ApiBridge::WorkerSession {
 public:
  WorkerSession(std::string caller_token, std::size_t max_queued, std::chrono::milliseconds keep_alive)
      : relay(std::make_shared<EventRelay>(max_queued, keep_alive)), token(std::move(caller_token)) {}
  ~WorkerSession() { relay->Stop(); }

  // False once the stream has ended (the session is gone: reconnect).
  bool Write(const v1::ConnectWorkerRequest& request) {
    std::lock_guard lock(write_mutex);
    return !ended && stream->Write(request);
  }

  std::shared_ptr<EventRelay> relay;
  std::unique_ptr<grpc::ClientReaderWriter<v1::ConnectWorkerRequest, v1::ConnectWorkerResponse>> stream;
  const std::string token;
  std::mutex write_mutex;  // one writer at a time, and never a write beside Finish
  bool ended = false;
};

namespace {

// The token a call is made with: the browser's bearer token, or tandem-web's own.
bool TokenOf(const httplib::Request& request, const std::string& fallback, std::string* token,
             httplib::Response& response) {
  const std::string header = request.get_header_value("Authorization");
  if (header.empty()) {
    *token = fallback;
    return true;
  }
  static constexpr std::string_view kBearer = "Bearer ";
  const bool printable = std::all_of(header.begin(), header.end(), [](char c) { return (c > 0x20 && c < 0x7f) || c == ' '; });
  if (header.compare(0, kBearer.size(), kBearer) != 0 || header.size() > kMaxTokenBytes || !printable) {
    Answer(response, {grpc::StatusCode::UNAUTHENTICATED,
                      "Authorization: expected `Bearer <token>` of printable characters, at most 4096 bytes"});
    return false;
  }
  *token = header.substr(kBearer.size());
  return true;
}

void Authorize(grpc::ClientContext& context, const std::string& token) {
  if (!token.empty()) context.AddMetadata("authorization", "Bearer " + token);
}

// Refuses a request from another site's page (see the header).
bool SameOrigin(const httplib::Request& request, httplib::Response& response) {
  const std::string origin = request.get_header_value("Origin");
  const std::string host = request.get_header_value("Host");
  if (origin.empty() || origin == "http://" + host || origin == "https://" + host) return true;
  Answer(response, {grpc::StatusCode::PERMISSION_DENIED, "Origin " + origin.substr(0, 200) + " is not this host's"});
  return false;
}

bool JsonPost(const httplib::Request& request, httplib::Response& response) {
  if (!SameOrigin(request, response)) return false;
  const std::string type = request.get_header_value("Content-Type");
  if (type.compare(0, 16, "application/json") == 0) return true;
  Answer(response, {grpc::StatusCode::INVALID_ARGUMENT,
                    "Content-Type: " + type.substr(0, 100) + ": the body must be application/json"});
  response.status = 415;
  return false;
}

}  // namespace

ApiBridge::ApiBridge(std::shared_ptr<grpc::Channel> channel, BridgeOptions options)
    : channel_(std::move(channel)), options_(std::move(options)), routes_(std::make_unique<Routes>()) {
  auto scenes = std::shared_ptr<v1::SceneService::Stub>(v1::SceneService::NewStub(channel_));
  auto planner = std::shared_ptr<v1::PlannerService::Stub>(v1::PlannerService::NewStub(channel_));
  auto robot = std::shared_ptr<v1::RobotService::Stub>(v1::RobotService::NewStub(channel_));
  routes_->executions = std::shared_ptr<v1::ExecutionService::Stub>(v1::ExecutionService::NewStub(channel_));
  routes_->access = std::shared_ptr<v1::AccessService::Stub>(v1::AccessService::NewStub(channel_));
  auto& executions = routes_->executions;
  auto& unary = routes_->unary;
  unary["tandem.v1.SceneService/GetScene"] = BindUnary(scenes, &v1::SceneService::Stub::GetScene);
  unary["tandem.v1.SceneService/ListObjects"] = BindUnary(scenes, &v1::SceneService::Stub::ListObjects);
  unary["tandem.v1.SceneService/GetObject"] = BindUnary(scenes, &v1::SceneService::Stub::GetObject);
  unary["tandem.v1.SceneService/ListSlots"] = BindUnary(scenes, &v1::SceneService::Stub::ListSlots);
  unary["tandem.v1.SceneService/GetSlot"] = BindUnary(scenes, &v1::SceneService::Stub::GetSlot);
  unary["tandem.v1.PlannerService/PlanProcess"] = BindUnary(planner, &v1::PlannerService::Stub::PlanProcess);
  unary["tandem.v1.RobotService/GetRobotModel"] = BindUnary(robot, &v1::RobotService::Stub::GetRobotModel);
  unary["tandem.v1.RobotService/ComputeFk"] = BindUnary(robot, &v1::RobotService::Stub::ComputeFk);
  unary["tandem.v1.ExecutionService/StartExecution"] =
      BindUnary(executions, &v1::ExecutionService::Stub::StartExecution);
  unary["tandem.v1.ExecutionService/GetExecution"] = BindUnary(executions, &v1::ExecutionService::Stub::GetExecution);
  unary["tandem.v1.ExecutionService/ListExecutions"] =
      BindUnary(executions, &v1::ExecutionService::Stub::ListExecutions);
  unary["tandem.v1.ExecutionService/CancelExecution"] =
      BindUnary(executions, &v1::ExecutionService::Stub::CancelExecution);
  unary["tandem.v1.ExecutionService/ResumeExecution"] =
      BindUnary(executions, &v1::ExecutionService::Stub::ResumeExecution);
  routes_->streams["tandem.v1.SceneService/WatchScene"] = BindStream(scenes, &v1::SceneService::Stub::WatchScene);
  routes_->streams["tandem.v1.ExecutionService/WatchExecution"] =
      BindStream(executions, &v1::ExecutionService::Stub::WatchExecution);
}

ApiBridge::~ApiBridge() = default;

void ApiBridge::Mount(httplib::Server& server) {
  server.Get("/api/caller", [this](const httplib::Request& q, httplib::Response& r) { Caller(q, r); });
  server.Post("/api/worker/connect", [this](const httplib::Request& q, httplib::Response& r) { ConnectWorker(q, r); });
  server.Post(R"(/api/worker/send/([0-9a-f]{32}))",
              [this](const httplib::Request& q, httplib::Response& r) { SendAsWorker(q, r); });
  server.Post(R"(/api/stream/([A-Za-z0-9_.]{1,100}/[A-Za-z]{1,100}))",
              [this](const httplib::Request& q, httplib::Response& r) { Stream(q, r); });
  server.Post(R"(/api/([A-Za-z0-9_.]{1,100}/[A-Za-z]{1,100}))",
              [this](const httplib::Request& q, httplib::Response& r) { Unary(q, r); });
}

void ApiBridge::Caller(const httplib::Request& request, httplib::Response& response) {
  if (!SameOrigin(request, response)) return;
  std::string token;
  if (!TokenOf(request, options_.fallback_token, &token, response)) return;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  Authorize(context, token);
  v1::GetCallerResponse caller;
  const grpc::Status status = routes_->access->GetCaller(&context, {}, &caller);
  if (!status.ok()) return Answer(response, status);
  std::string workers;
  for (const std::string& worker : caller.workers()) workers += (workers.empty() ? "" : ",") + JsonQuoted(worker);
  response.set_content("{\"role\":" + JsonQuoted(RoleName(caller.role())) + ",\"name\":" + JsonQuoted(caller.name()) +
                           ",\"workers\":[" + workers + "],\"accessControl\":" +
                           (caller.access_control() ? "true" : "false") + "}",
                       "application/json");
}

void ApiBridge::Unary(const httplib::Request& request, httplib::Response& response) {
  if (!JsonPost(request, response)) return;
  const std::string method = request.matches[1];
  const auto found = routes_->unary.find(method);
  if (found == routes_->unary.end()) {
    return Answer(response, {grpc::StatusCode::NOT_FOUND, "method " + method + " is not bridged to the browser"});
  }
  std::string token;
  if (!TokenOf(request, options_.fallback_token, &token, response)) return;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + options_.call_timeout);
  Authorize(context, token);
  std::string json;
  const grpc::Status status = found->second(context, request.body, &json);
  if (!status.ok()) return Answer(response, status);
  response.set_content(json, "application/json");
}

bool ApiBridge::TakeStreamPlace(httplib::Response& response) {
  std::lock_guard lock(mutex_);
  if (open_streams_ < options_.max_streams) {
    ++open_streams_;
    return true;
  }
  Answer(response, {grpc::StatusCode::UNAVAILABLE,
                    "all " + std::to_string(options_.max_streams) + " streams of tandem-web are open; try again later"});
  return false;
}

void ApiBridge::Stream(const httplib::Request& request, httplib::Response& response) {
  if (!JsonPost(request, response)) return;
  const std::string method = request.matches[1];
  const auto found = routes_->streams.find(method);
  if (found == routes_->streams.end()) {
    return Answer(response, {grpc::StatusCode::NOT_FOUND, "stream " + method + " is not bridged to the browser"});
  }
  std::string token;
  if (!TokenOf(request, options_.fallback_token, &token, response)) return;
  StreamStart start;
  if (grpc::Status bad = found->second(request.body, &start); !bad.ok()) return Answer(response, bad);
  if (!TakeStreamPlace(response)) return;
  auto relay = std::make_shared<EventRelay>(options_.max_queued_messages, options_.keep_alive);
  Authorize(relay->context(), token);
  start(*relay);
  ServeEvents(response, relay, [] {});
}

void ApiBridge::ServeEvents(httplib::Response& response, const std::shared_ptr<EventRelay>& relay,
                            std::function<void()> after) {
  response.set_header("Cache-Control", "no-cache");
  response.set_chunked_content_provider(
      "text/event-stream", [relay](std::size_t, httplib::DataSink& sink) { return relay->WriteNext(sink); },
      [this, relay, after = std::move(after)](bool) {
        relay->Stop();
        after();
        std::lock_guard lock(mutex_);
        --open_streams_;
      });
}

void ApiBridge::ConnectWorker(const httplib::Request& request, httplib::Response& response) {
  if (!JsonPost(request, response)) return;
  std::string token;
  if (!TokenOf(request, options_.fallback_token, &token, response)) return;
  v1::ConnectWorkerRequest first;
  if (grpc::Status bad = ParseJson(request.body, &first); !bad.ok()) return Answer(response, bad);
  if (!TakeStreamPlace(response)) return;
  auto session = std::make_shared<WorkerSession>(token, options_.max_queued_messages, options_.keep_alive);
  Authorize(session->relay->context(), token);
  session->stream = routes_->executions->ConnectWorker(&session->relay->context());
  const std::string id = NewSessionId();
  {
    std::lock_guard lock(mutex_);
    sessions_[id] = session;
  }
  session->relay->SendEvent("session", "{\"session\":\"" + id + "\"}");
  session->Write(first);
  WorkerSession* raw = session.get();
  session->relay->Start([raw] {
    v1::ConnectWorkerResponse answer;
    while (raw->stream->Read(&answer)) {
      raw->relay->Send(PrintJson(answer));
      if (answer.stop()) {
        // The execution ended: the server closes the stream once this side has said it is done too.
        std::lock_guard lock(raw->write_mutex);
        raw->ended = true;
        raw->stream->WritesDone();
      }
    }
    std::lock_guard lock(raw->write_mutex);
    raw->ended = true;
    raw->relay->Finish(raw->stream->Finish());
  });
  // The session lives as long as its response: the callback holds it.
  ServeEvents(response, session->relay, [this, session, id] {
    std::lock_guard lock(mutex_);
    sessions_.erase(id);
  });
}

void ApiBridge::SendAsWorker(const httplib::Request& request, httplib::Response& response) {
  if (!JsonPost(request, response)) return;
  std::shared_ptr<WorkerSession> session;
  {
    std::lock_guard lock(mutex_);
    if (const auto found = sessions_.find(request.matches[1]); found != sessions_.end()) session = found->second.lock();
  }
  std::string token;
  if (!TokenOf(request, options_.fallback_token, &token, response)) return;
  if (!session || session->token != token) {
    // A session of another token is answered as one that does not exist: ids are not for guessing.
    return Answer(response, {grpc::StatusCode::NOT_FOUND, "worker session " + std::string(request.matches[1]) +
                                                              " is not open (its stream ended): connect again"});
  }
  v1::ConnectWorkerRequest report;
  if (grpc::Status bad = ParseJson(request.body, &report); !bad.ok()) return Answer(response, bad);
  if (!session->Write(report)) {
    return Answer(response, {grpc::StatusCode::NOT_FOUND, "worker session " + std::string(request.matches[1]) +
                                                              " has ended: connect again"});
  }
  response.status = 204;
}

}  // namespace tandem::web
