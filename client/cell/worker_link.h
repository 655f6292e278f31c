#pragma once
// One worker's ConnectWorker stream, driven in lockstep: every message asks for an acknowledgement, and an
// exchange returns what the server sent before it (dispatches, a stop). On a virtual clock this makes a
// simulated run a function of its seed alone.

#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/statusor.h"
#include "tandem/v1/execution.grpc.pb.h"

namespace tandem::cell {

class WorkerLink {
 public:
  WorkerLink(v1::ExecutionService::Stub& stub, std::string execution_id, std::string worker_id);
  ~WorkerLink();
  WorkerLink(const WorkerLink&) = delete;
  WorkerLink& operator=(const WorkerLink&) = delete;

  // Sends `request` (execution, worker and sequence filled in) and waits until the server has handled it.
  // Returns the messages that came before its acknowledgement, a stop included (after which nothing more
  // comes). The server's rejection (its code and message) when it did not take the message; UNAVAILABLE
  // when the stream ends first; DEADLINE_EXCEEDED after `timeout_s` without an answer.
  absl::StatusOr<std::vector<v1::ConnectWorkerResponse>> Exchange(v1::ConnectWorkerRequest request,
                                                                   double timeout_s = 60.0);
  const std::string& worker_id() const { return worker_id_; }
  bool stopped() const { return stopped_; }

 private:
  void Read();
  absl::Status Ended();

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
};

}  // namespace tandem::cell
