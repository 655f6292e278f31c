#pragma once
// Validation of scene data at the boundary of the core. Every function returns OK or INVALID_ARGUMENT
// whose message starts with the path of the offending field (e.g. "objects[3].pose.orientation") and names
// the offending value, so that a user can find and fix it in the file or request they sent.

#include <cstddef>
#include <string_view>

#include "absl/status/status.h"
#include "core/model/scene.h"

namespace tandem::model {

// Quaternions whose norm differs from 1 by more than this are rejected, not normalized.
inline constexpr double kUnitQuaternionTolerance = 1e-6;
// Physical ranges: every coordinate of a position lies within this many metres of the cell's origin, and
// every size, radius and length is at most kMaxSize_m. Far beyond any cell, they keep every geometry that
// reaches FCL finite and bounded (a 1e200 m cube made its distance queries crash).
inline constexpr double kMaxCoordinate_m = 100.0;
inline constexpr double kMaxSize_m = 20.0;
// Speed-and-separation monitoring slows the robot from at most this far from the human: beyond a few
// metres the whole cell would run slowed, which is a mistyped value rather than a setting.
inline constexpr double kMaxSlowdownDistance_m = 5.0;
// Caps on what one scene and one request may hold (a cell has tens of each): beyond them a request is
// refused before any work, naming the cap.
inline constexpr std::size_t kMaxObstacles = 1000;
inline constexpr std::size_t kMaxObjects = 10000;
inline constexpr std::size_t kMaxSlots = 10000;
inline constexpr std::size_t kMaxTagFilters = 16;  // tags of one listing's filter
inline constexpr std::size_t kMaxTagsPerItem = 32;  // tags of one object, or required tags of one slot

// An id: 1 to 64 characters of [A-Za-z0-9_.-].
absl::Status ValidateId(std::string_view id, std::string_view field);
// A slot label: column letters then row number, e.g. "A1", "J5", "AB12".
absl::Status ValidateSlotLabel(std::string_view label, std::string_view field);
// At most kMaxTagsPerItem tags; keys [a-z][a-z0-9_]{0,31}; values 1 to 64 printable characters without spaces.
absl::Status ValidateTags(const Tags& tags, std::string_view field);
// A listing's tag filter: ValidateTags, and at most kMaxTagFilters of them.
absl::Status ValidateTagFilter(const Tags& tags, std::string_view field);
// A position within kMaxCoordinate_m of the origin on every axis and a unit quaternion.
absl::Status ValidatePose(const Pose& pose, std::string_view field);

absl::Status ValidateObject(const Object& object, std::string_view field);
absl::Status ValidateSlot(const Slot& slot, std::string_view field);
absl::Status ValidateObstacle(const Obstacle& obstacle, std::string_view field);
// Unique non-empty joint names, one finite position each. An empty configuration is valid (not set).
absl::Status ValidateRobotConfiguration(const RobotConfiguration& robot, std::string_view field);
absl::Status ValidateHumanState(const HumanState& human, std::string_view field);
// Finite distances with 0 <= protective < slowdown <= kMaxSlowdownDistance_m, and a reduced speed fraction
// in (0, 1].
absl::Status ValidateSeparationMonitoring(const SeparationMonitoring& m, std::string_view field);

// Every part of the scene plus its cross references: unique ids and labels, placed objects name an
// existing slot (one object per slot), a slot's filled_by (when given) names the object placed there.
absl::Status ValidateScene(const Scene& scene);

}  // namespace tandem::model
