#pragma once
// A mailbox that keeps only the newest of the updates offered to it, for a watcher that may read slower
// than they come: memory stays one update whatever the rate, and what it skipped is still named (the
// descriptions, joined with "; ", up to a cap).

#include <cstddef>
#include <optional>
#include <string>
#include <utility>

namespace tandem::server {

// `Update` is a message with description() / set_description() (e.g. v1::WatchExecutionResponse).
template <typename Update>
class LatestUpdate {
 public:
  explicit LatestUpdate(std::size_t max_description_bytes = 4096) : max_description_bytes_(max_description_bytes) {}

  // Replaces what is waiting with `update`, its description prefixed with those of the updates replaced.
  void Offer(Update update) {
    if (pending_) {
      std::string description = pending_->description();
      if (description.size() < max_description_bytes_) {
        if (!description.empty()) description += "; ";
        description += update.description();
      }
      if (description.size() > max_description_bytes_) description.resize(max_description_bytes_);
      update.set_description(std::move(description));
    }
    pending_ = std::move(update);
  }
  // The waiting update, if any, leaving the mailbox empty.
  std::optional<Update> Take() { return std::exchange(pending_, std::nullopt); }
  bool empty() const { return !pending_; }

 private:
  std::size_t max_description_bytes_;
  std::optional<Update> pending_;
};

}  // namespace tandem::server
