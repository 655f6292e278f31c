#include "client/cell/worker_link.h"

#include <chrono>

#include "core/common/str_cat.h"

namespace tandem::cell {

WorkerLink::WorkerLink(v1::ExecutionService::Stub& stub, std::string execution_id, std::string worker_id)
    : execution_id_(std::move(execution_id)), worker_id_(std::move(worker_id)) {
  stream_ = stub.ConnectWorker(&context_);
  reader_ = std::thread([this] { Read(); });
}

WorkerLink::~WorkerLink() {
  stream_->WritesDone();
  context_.TryCancel();  // the server may still hold the stream open for a stop it will not send
  if (reader_.joinable()) reader_.join();
  stream_->Finish();
}

void WorkerLink::Read() {
  v1::ConnectWorkerResponse response;
  while (stream_->Read(&response)) {
    std::lock_guard lock(mutex_);
    inbox_.push_back(response);
    received_.notify_all();
  }
  std::lock_guard lock(mutex_);
  stream_ended_ = true;
  received_.notify_all();
}

absl::Status WorkerLink::Ended() {
  return absl::UnavailableError(StrCat("worker ", worker_id_, ": the server closed the stream of execution ",
                                       execution_id_));
}

absl::StatusOr<std::vector<v1::ConnectWorkerResponse>> WorkerLink::Exchange(v1::ConnectWorkerRequest request,
                                                                            double timeout_s) {
  std::vector<v1::ConnectWorkerResponse> before;
  if (stopped_) return before;
  const std::uint64_t sequence = next_sequence_++;
  request.set_execution_id(execution_id_);
  request.set_worker_id(worker_id_);
  request.set_sequence(sequence);
  if (!stream_->Write(request)) return Ended();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  std::unique_lock lock(mutex_);
  while (true) {
    if (!received_.wait_until(lock, deadline, [&] { return !inbox_.empty() || stream_ended_; })) {
      return absl::DeadlineExceededError(StrCat("worker ", worker_id_, ": no answer to message ", sequence, " within ",
                                                timeout_s, " s"));
    }
    if (inbox_.empty()) return Ended();
    v1::ConnectWorkerResponse message = std::move(inbox_.front());
    inbox_.pop_front();
    if (message.acknowledged_sequence() == sequence) return before;
    if (message.acknowledged_sequence() != 0) continue;  // an earlier message's, answered late
    if (message.has_rejected()) {
      if (message.rejected().sequence() != sequence) continue;
      return absl::Status(static_cast<absl::StatusCode>(message.rejected().code()),
                          StrCat("worker ", worker_id_, ": message ", sequence, " was refused: ", message.rejected().message()));
    }
    const bool stop = message.stop();
    before.push_back(std::move(message));
    if (stop) {
      stopped_ = true;  // the server writes nothing after a stop
      return before;
    }
  }
}

}  // namespace tandem::cell
