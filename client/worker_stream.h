#pragma once
// One worker's ConnectWorker stream, for the callers that act as a worker: the simulated cell (in lockstep,
// Exchange) and the person's terminal (tandem hmi, Send and Next). What the server sends is read on a
// thread of its own and handed out in order; every message sent carries a sequence, so the server answers
// each with an acknowledgement or a rejection.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/statusor.h"
#include "tandem/v1/execution.grpc.pb.h"

namespace tandem::client {

class WorkerStream {
 public:
  WorkerStream(v1::ExecutionService::Stub& stub, std::string execution_id, std::string worker_id);
  // Without Close, cancels the stream: the server may hold it open for a stop it will never send.
  ~WorkerStream();
  WorkerStream(const WorkerStream&) = delete;
  WorkerStream& operator=(const WorkerStream&) = delete;

  // Sends `request` with the execution, the worker and the next sequence filled in, and returns that
  // sequence; UNAVAILABLE when the stream has ended.
  absl::StatusOr<std::uint64_t> Send(v1::ConnectWorkerRequest request);
  // The next message the server sent, waiting for it until `deadline`: UNAVAILABLE once the stream has
  // ended and every message before its end was handed out, DEADLINE_EXCEEDED at the deadline.
  absl::StatusOr<v1::ConnectWorkerResponse> Next(
      std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max());
  // Sends `request` and waits until the server has handled it. Returns the messages that came before its
  // acknowledgement, a stop included (after which nothing more comes). The server's rejection (its code
  // and message) when it did not take the message; UNAVAILABLE when the stream ends first;
  // DEADLINE_EXCEEDED after `timeout_s` without an answer.
  absl::StatusOr<std::vector<v1::ConnectWorkerResponse>> Exchange(v1::ConnectWorkerRequest request,
                                                                  double timeout_s = 60.0);
  // Half-closes the stream, waits for the server to end it (once it has read everything sent before) and
  // returns how it ended.
  grpc::Status Close();

  const std::string& execution_id() const { return execution_id_; }
  const std::string& worker_id() const { return worker_id_; }
  // Whether the server has sent its stop (nothing comes after it).
  bool stopped() const { return stopped_; }

 private:
  void Read();
  absl::Status Ended() const;

  std::string execution_id_;
  std::string worker_id_;
  grpc::ClientContext context_;
  std::unique_ptr<grpc::ClientReaderWriter<v1::ConnectWorkerRequest, v1::ConnectWorkerResponse>> stream_;
  std::thread reader_;
  std::mutex mutex_;
  std::condition_variable received_;
  std::deque<v1::ConnectWorkerResponse> inbox_;  // guarded by mutex_
  bool stream_ended_ = false;                    // guarded by mutex_
  std::uint64_t next_sequence_ = 1;
  bool stopped_ = false;
  bool closed_ = false;
};

}  // namespace tandem::client
