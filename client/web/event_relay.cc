#include "client/web/event_relay.h"

#include "client/web/json_text.h"
#include "client/web/status_mapping.h"

namespace tandem::web {

void EventRelay::Start(std::function<void()> read) { reader_ = std::thread(std::move(read)); }

void EventRelay::Push(std::string frame) {
  bool overflow = false;
  {
    std::lock_guard lock(mutex_);
    if (finished_) return;
    if (frames_.size() >= max_queued_) {
      frames_.push_back("event: end\ndata: " +
                        StatusJson({grpc::StatusCode::RESOURCE_EXHAUSTED,
                                    "the browser took the updates too slowly; reconnect to read the state afresh"}) +
                        "\n\n");
      finished_ = true;
      overflow = true;
    } else {
      frames_.push_back(std::move(frame));
    }
  }
  changed_.notify_all();
  if (overflow) context_.TryCancel();
}

void EventRelay::Send(const std::string& json) {
  Push("data: " + json + "\n\n");
}

void EventRelay::SendEvent(const std::string& event, const std::string& json) {
  Push("event: " + event + "\ndata: " + json + "\n\n");
}

void EventRelay::Finish(const grpc::Status& status) {
  {
    std::lock_guard lock(mutex_);
    if (finished_) return;
    frames_.push_back("event: end\ndata: " + StatusJson(status) + "\n\n");
    finished_ = true;
  }
  changed_.notify_all();
}

bool EventRelay::WriteNext(httplib::DataSink& sink) {
  std::deque<std::string> ready;
  bool last = false;
  {
    std::unique_lock lock(mutex_);
    changed_.wait_for(lock, keep_alive_, [this] { return !frames_.empty(); });
    ready.swap(frames_);
    last = finished_;
  }
  if (ready.empty()) {
    static constexpr char kKeepAlive[] = ": keep-alive\n\n";
    return sink.write(kKeepAlive, sizeof(kKeepAlive) - 1);
  }
  for (const std::string& frame : ready) {
    if (!sink.write(frame.data(), frame.size())) return false;
  }
  if (last) sink.done();
  return true;
}

void EventRelay::Stop() {
  {
    std::lock_guard lock(mutex_);
    if (stopped_) return;
    stopped_ = true;
  }
  context_.TryCancel();
  if (reader_.joinable()) reader_.join();
}

std::string StatusJson(const grpc::Status& status) {
  return "{\"code\":" + std::to_string(static_cast<int>(status.error_code())) + ",\"codeName\":" +
         JsonQuoted(CodeName(status.error_code())) + ",\"message\":" + JsonQuoted(status.error_message()) + "}";
}

}  // namespace tandem::web
