#pragma once
// A worker's ConnectWorker stream for integration tests: sends reports as a test scripts them, and queues
// what the server sends down (dispatches, answers, a stop) for the test to read.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "tandem/v1/execution.grpc.pb.h"
#include "tests/integration/server_process.h"

namespace tandem::testing {

using WorkerStream = grpc::ClientReaderWriter<v1::ConnectWorkerRequest, v1::ConnectWorkerResponse>;

// One worker's stream, with a thread that queues what the server sends down.
class Worker {
 public:
  Worker(v1::ExecutionService::Stub& stub, const std::string& execution, const std::string& id)
      : id_(id), execution_(execution), context_(CallContext(120)), stream_(stub.ConnectWorker(context_.get())) {
    Send(v1::TASK_EVENT_KIND_UNSPECIFIED, "", 0.0);
    reader_ = std::thread([this] {
      v1::ConnectWorkerResponse response;
      while (stream_->Read(&response)) {
        std::lock_guard lock(mutex_);
        received_.push_back(response);
        ready_.notify_all();
      }
    });
  }
  ~Worker() { Close(); }

  void Send(v1::TaskEventKind event, const std::string& task, double time_s, const std::string& object_id = {},
            std::uint64_t sequence = 0, const std::string& message = {}) {
    v1::ConnectWorkerRequest request;
    request.set_sequence(sequence);
    request.set_message(message);
    request.set_execution_id(execution_);
    request.set_worker_id(id_);
    request.set_task_id(task);
    request.set_event(event);
    request.set_time_s(time_s);
    request.set_object_id(object_id);
    ASSERT_TRUE(stream_->Write(request)) << id_;
  }

  // Writes `request` as it is (its execution, worker and sequence as the test set them).
  void Write(const v1::ConnectWorkerRequest& request) { ASSERT_TRUE(stream_->Write(request)) << id_; }

  // The next message down, waiting up to `wait`.
  std::optional<v1::ConnectWorkerResponse> Next(std::chrono::milliseconds wait = std::chrono::seconds(20)) {
    std::unique_lock lock(mutex_);
    if (!ready_.wait_for(lock, wait, [&] { return !received_.empty(); })) return std::nullopt;
    v1::ConnectWorkerResponse response = received_.front();
    received_.pop_front();
    return response;
  }

  // The server's answer to the message with `sequence`: its acknowledgement or its rejection (waiting up to
  // 20 s); every other message stays queued for Next().
  std::optional<v1::ConnectWorkerResponse> AnswerTo(std::uint64_t sequence) {
    std::unique_lock lock(mutex_);
    std::optional<v1::ConnectWorkerResponse> answer;
    ready_.wait_for(lock, std::chrono::seconds(20), [&] {
      for (auto it = received_.begin(); it != received_.end(); ++it) {
        if (it->acknowledged_sequence() == sequence || (it->has_rejected() && it->rejected().sequence() == sequence)) {
          answer = *it;
          received_.erase(it);
          return true;
        }
      }
      return false;
    });
    return answer;
  }

  // The next dispatch (a message with a task) or stop, skipping answers, waiting up to `wait` for each
  // message.
  std::optional<v1::ConnectWorkerResponse> NextDispatch(std::chrono::milliseconds wait = std::chrono::seconds(20)) {
    while (auto message = Next(wait)) {
      if (!message->task_id().empty() || message->stop()) return message;
    }
    return std::nullopt;
  }

  // The stop, skipping every message before it, waiting up to 20 s for each message.
  std::optional<v1::ConnectWorkerResponse> NextStop() {
    std::optional<v1::ConnectWorkerResponse> message;
    do {
      message = Next();
    } while (message && !message->stop());
    return message;
  }

  // Ends the stream from this side without a half-close, as a peer that vanished would leave it.
  void Abandon() { context_->TryCancel(); }

  grpc::Status Close() {
    if (closed_) return status_;
    closed_ = true;
    stream_->WritesDone();
    if (reader_.joinable()) reader_.join();
    status_ = stream_->Finish();
    return status_;
  }

 private:
  std::string id_;
  std::string execution_;
  std::unique_ptr<grpc::ClientContext> context_;
  std::unique_ptr<WorkerStream> stream_;
  std::thread reader_;
  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<v1::ConnectWorkerResponse> received_;
  bool closed_ = false;
  grpc::Status status_;
};

}  // namespace tandem::testing
