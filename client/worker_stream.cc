#include "client/worker_stream.h"

#include "absl/strings/str_cat.h"

namespace tandem::client {

WorkerStream::WorkerStream(v1::ExecutionService::Stub& stub, std::string execution_id, std::string worker_id)
    : execution_id_(std::move(execution_id)), worker_id_(std::move(worker_id)) {
  stream_ = stub.ConnectWorker(&context_);
  reader_ = std::thread([this] { Read(); });
}

WorkerStream::~WorkerStream() {
  if (closed_) return;
  stream_->WritesDone();
  context_.TryCancel();
  if (reader_.joinable()) reader_.join();
  stream_->Finish();
}

grpc::Status WorkerStream::Close() {
  closed_ = true;
  stream_->WritesDone();
  if (reader_.joinable()) reader_.join();
  return stream_->Finish();
}

void WorkerStream::Read() {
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

absl::Status WorkerStream::Ended() const {
  return absl::UnavailableError(
      absl::StrCat("worker ", worker_id_, ": the server closed the stream of execution ", execution_id_));
}

absl::StatusOr<std::uint64_t> WorkerStream::Send(v1::ConnectWorkerRequest request) {
  const std::uint64_t sequence = next_sequence_++;
  request.set_execution_id(execution_id_);
  request.set_worker_id(worker_id_);
  request.set_sequence(sequence);
  if (!stream_->Write(request)) return Ended();
  return sequence;
}

absl::StatusOr<v1::ConnectWorkerResponse> WorkerStream::Next(std::chrono::steady_clock::time_point deadline) {
  std::unique_lock lock(mutex_);
  const auto ready = [&] { return !inbox_.empty() || stream_ended_; };
  if (deadline == std::chrono::steady_clock::time_point::max()) {
    received_.wait(lock, ready);
  } else if (!received_.wait_until(lock, deadline, ready)) {
    return absl::DeadlineExceededError(absl::StrCat("worker ", worker_id_, ": nothing from the server in time"));
  }
  if (inbox_.empty()) return Ended();
  v1::ConnectWorkerResponse message = std::move(inbox_.front());
  inbox_.pop_front();
  if (message.stop()) stopped_ = true;
  return message;
}

absl::StatusOr<std::vector<v1::ConnectWorkerResponse>> WorkerStream::Exchange(v1::ConnectWorkerRequest request,
                                                                              double timeout_s) {
  std::vector<v1::ConnectWorkerResponse> before;
  if (stopped_) return before;
  auto sequence = Send(std::move(request));
  if (!sequence.ok()) return sequence.status();
  const auto deadline =
      std::chrono::steady_clock::now() +
      std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(timeout_s));
  while (true) {
    auto message = Next(deadline);
    if (absl::IsDeadlineExceeded(message.status())) {
      return absl::DeadlineExceededError(
          absl::StrCat("worker ", worker_id_, ": no answer to message ", *sequence, " within ", timeout_s, " s"));
    }
    if (!message.ok()) return message.status();
    if (message->acknowledged_sequence() == *sequence) return before;
    if (message->acknowledged_sequence() != 0) continue;  // an earlier message's, answered late
    if (message->has_rejected()) {
      if (message->rejected().sequence() != *sequence) continue;
      return absl::Status(static_cast<absl::StatusCode>(message->rejected().code()),
                          absl::StrCat("worker ", worker_id_, ": message ", *sequence,
                                       " was refused: ", message->rejected().message()));
    }
    const bool stop = message->stop();
    before.push_back(*std::move(message));
    if (stop) return before;  // the server writes nothing after a stop
  }
}

}  // namespace tandem::client
