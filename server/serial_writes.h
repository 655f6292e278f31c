#pragma once
// A callback stream's writes, one at a time: gRPC takes one operation of a kind at a time, so a write
// waits for the one in flight, and a finish asked for meanwhile waits for it too. Not locked: its
// reactor calls it under the lock that guards the reactor's state.

#include <grpcpp/support/status.h>

#include <optional>
#include <utility>

namespace tandem::server {

template <typename Message, typename Reactor>
class SerialWrites {
 public:
  explicit SerialWrites(Reactor& reactor) : reactor_(reactor) {}
  SerialWrites(const SerialWrites&) = delete;
  SerialWrites& operator=(const SerialWrites&) = delete;

  // A write may start: none in flight, the stream not finished.
  bool ready() const { return !finished_ && !in_flight_; }
  bool finished() const { return finished_; }

  // Only when ready().
  void Write(Message message) {
    writing_ = std::move(message);
    in_flight_ = true;
    reactor_.StartWrite(&writing_);
  }

  // Finishes the stream now, or once the write in flight is done; the first status asked for wins.
  void Finish(grpc::Status status) {
    if (finished_) return;
    if (in_flight_) {
      if (!finish_after_write_) finish_after_write_ = std::move(status);
      return;
    }
    finished_ = true;
    reactor_.Finish(std::move(status));
  }

  // For the reactor's OnWriteDone: true when the stream goes on (the next write may start); false when it
  // finished: the write failed (the peer is gone: CANCELLED) or a finish was waiting for it.
  bool WriteDone(bool ok) {
    in_flight_ = false;
    if (!ok) {
      Finish(grpc::Status::CANCELLED);
      return false;
    }
    if (finish_after_write_) {
      Finish(*std::exchange(finish_after_write_, std::nullopt));
      return false;
    }
    return true;
  }

 private:
  Reactor& reactor_;
  Message writing_;
  bool in_flight_ = false;
  bool finished_ = false;
  std::optional<grpc::Status> finish_after_write_;
};

}  // namespace tandem::server
