#pragma once
// One gRPC server stream relayed to a browser as server-sent events (text/event-stream): a thread reads the
// stream into a bounded queue, and the HTTP connection's thread writes the queue out, with a keep-alive
// comment while nothing comes, so that a browser that left is noticed (the write fails) and its gRPC call
// is cancelled.
//
// Frames: `data: <json>` per message; `event: session` once for a worker's stream (its id); last,
// `event: end` with the call's status as {"code", "codeName", "message"}. A browser too slow to take the
// messages (the queue full) gets an end with RESOURCE_EXHAUSTED and reconnects: a relay never drops a
// message silently.

#include <grpcpp/grpcpp.h>
#include <httplib.h>

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

namespace tandem::web {

class EventRelay {
 public:
  EventRelay(std::size_t max_queued, std::chrono::milliseconds keep_alive)
      : max_queued_(max_queued), keep_alive_(keep_alive) {}
  ~EventRelay() { Stop(); }
  EventRelay(const EventRelay&) = delete;
  EventRelay& operator=(const EventRelay&) = delete;

  // The context of the relayed call: the reader's stream is opened with it, and Stop cancels it.
  grpc::ClientContext& context() { return context_; }

  // Runs `read` on the relay's own thread: it reads the stream, Send()s each message and Finish()es.
  void Start(std::function<void()> read);
  // A message, as one line of JSON. When the queue is full, the relay ends with RESOURCE_EXHAUSTED and the
  // call is cancelled.
  void Send(const std::string& json);
  // A named event (e.g. "session") with JSON data.
  void SendEvent(const std::string& event, const std::string& json);
  // The call's end: the last frame.
  void Finish(const grpc::Status& status);

  // For httplib's chunked content provider: waits for frames (at most the keep-alive) and writes them.
  // False once the browser is gone; after the end frame it calls sink.done().
  bool WriteNext(httplib::DataSink& sink);
  // Cancels the call and joins the reader (idempotent; the HTTP side calls it when the response ends).
  void Stop();

 private:
  void Push(std::string frame);

  const std::size_t max_queued_;
  const std::chrono::milliseconds keep_alive_;
  grpc::ClientContext context_;
  std::thread reader_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<std::string> frames_;
  bool finished_ = false;  // the end frame is queued: nothing follows it
  bool stopped_ = false;
};

// The JSON of a status: {"code": 3, "codeName": "INVALID_ARGUMENT", "message": "..."}.
std::string StatusJson(const grpc::Status& status);

}  // namespace tandem::web
