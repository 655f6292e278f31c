#pragma once
// The browser's way into the API: tandem-web's /api routes, each a call of tandem-server's public gRPC API
// like any other caller's (no back door into its database or process).
//
// - POST /api/<service>/<Method>: a unary call; request and response in protobuf's JSON mapping.
// - POST /api/stream/<service>/<Method>: a server stream (WatchScene, WatchExecution) as server-sent events.
// - POST /api/worker/connect and /api/worker/send/<session>: a worker's ConnectWorker stream, its responses
//   as server-sent events and its reports posted one by one.
// - GET /api/caller: who the server takes the caller for (AccessService.GetCaller).
// Only the methods a console and a worker screen need are bridged; the rest (scene edits, backups) stay
// with the CLI. The caller's `Authorization: Bearer` header is passed on; without one, tandem-web's own
// --token. A call's gRPC status becomes an HTTP status and a JSON body {"code", "codeName", "message"}.
//
// A browser cannot be made to call it from another site: a POST must be application/json (which a page of
// another origin can only send after a CORS preflight that is never granted), and a request whose Origin is
// not this host is refused.

#include <grpcpp/grpcpp.h>
#include <httplib.h>

#include <chrono>
#include <cstddef>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>

namespace tandem::web {

class EventRelay;

struct BridgeOptions {
  std::string fallback_token;  // sent when the browser sends none (tandem-web --token)
  std::chrono::milliseconds call_timeout{120000};  // deadline of a unary call (planning may take a while)
  std::size_t max_streams = 64;  // open server and worker streams, all browsers together
  std::size_t max_queued_messages = 512;  // per stream, before a slow browser is told to reconnect
  std::chrono::milliseconds keep_alive{5000};
};

class ApiBridge {
 public:
  ApiBridge(std::shared_ptr<grpc::Channel> channel, BridgeOptions options);
  ~ApiBridge();
  ApiBridge(const ApiBridge&) = delete;
  ApiBridge& operator=(const ApiBridge&) = delete;

  // Adds the /api routes to `server`.
  void Mount(httplib::Server& server);

  class WorkerSession;

 private:
  struct Routes;
  void Unary(const httplib::Request& request, httplib::Response& response);
  void Stream(const httplib::Request& request, httplib::Response& response);
  void ConnectWorker(const httplib::Request& request, httplib::Response& response);
  void SendAsWorker(const httplib::Request& request, httplib::Response& response);
  void Caller(const httplib::Request& request, httplib::Response& response);
  // Takes a stream place; false (and a 503 in `response`) when all are taken.
  bool TakeStreamPlace(httplib::Response& response);
  // Answers with `relay`'s events; when the response ends (the stream's end, or the browser gone) the relay
  // stops, `after` runs and the stream's place is given back.
  void ServeEvents(httplib::Response& response, const std::shared_ptr<EventRelay>& relay, std::function<void()> after);

  std::shared_ptr<grpc::Channel> channel_;
  BridgeOptions options_;
  std::unique_ptr<Routes> routes_;
  std::mutex mutex_;  // open_streams_ and sessions_
  std::size_t open_streams_ = 0;
  std::map<std::string, std::weak_ptr<WorkerSession>> sessions_;
};

}  // namespace tandem::web
