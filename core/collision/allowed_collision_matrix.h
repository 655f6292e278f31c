#pragma once
// The allowed-collision matrix (ACM): pairs of named parts of the cell that collision checking skips.
// A name is a robot body, by the link that is the body's frame (RobotModel::body_link: "carriage" stands
// for base_link too, which is welded to it), or a static scene entity, by its obstacle or object id.
// It is plain data, so that it can be computed once (ComputeAllowedCollisionMatrix), reviewed, stored as
// text beside the URDF and loaded at start-up instead of being sampled again.

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"

namespace tandem::collision {

// Why a pair is allowed. Kept with the pair so that a reviewer can tell an exclusion that holds by
// construction (adjacent) from a sampled one (never), which is only as good as the sample count.
enum class AllowedReason {
  kAdjacent,  // two bodies joined by one joint: their geometry meets at the joint by construction
  kAlways,    // in contact in every sampled configuration: two bodies, or the carriage riding inside the track
  kNever,     // in contact in no sampled configuration
  kUser,      // set by hand
};

// The stable lower-case name of a reason ("adjacent", "always", "never", "user"), as in the text format.
std::string_view ToString(AllowedReason reason);
// The inverse of ToString; nullopt for an unknown name.
std::optional<AllowedReason> ParseAllowedReason(std::string_view name);

// A symmetric set of allowed pairs, each with its reason. Names must not contain whitespace (URDF link
// names and scene ids do not), since the text format separates words by it.
class AllowedCollisionMatrix {
 public:
  // One allowed pair; first < second.
  struct Entry {
    std::string first;
    std::string second;
    AllowedReason reason = AllowedReason::kUser;
    bool operator==(const Entry&) const = default;
  };

  // Allows the pair, in either order; allowing it again replaces the reason.
  void Allow(std::string_view a, std::string_view b, AllowedReason reason);
  bool IsAllowed(std::string_view a, std::string_view b) const { return Reason(a, b).has_value(); }
  // The reason the pair is allowed; nullopt when it is checked.
  std::optional<AllowedReason> Reason(std::string_view a, std::string_view b) const;

  // Every allowed pair, sorted by (first, second).
  std::vector<Entry> entries() const;
  int size() const { return static_cast<int>(pairs_.size()); }

  // One line "first second reason" per pair, sorted, after '#' comment lines explaining the format.
  std::string ToText() const;
  // Reads ToText's format; blank lines and lines starting with '#' are skipped. INVALID_ARGUMENT naming the
  // line number and its text for a line that is not three words or has an unknown reason.
  static absl::StatusOr<AllowedCollisionMatrix> FromText(std::string_view text);

  bool operator==(const AllowedCollisionMatrix&) const = default;

 private:
  static std::pair<std::string, std::string> Key(std::string_view a, std::string_view b);

  std::map<std::pair<std::string, std::string>, AllowedReason> pairs_;
};

}  // namespace tandem::collision
