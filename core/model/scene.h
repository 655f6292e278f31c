#pragma once
// Plain domain types of the cell's scene: poses, objects, slots, obstacles, robot and human state.
// Units: metres and radians, in the cell frame (x along the robot's track, y from the robot towards the
// human, z up from the floor).

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace tandem::model {

struct Vector3 {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
  bool operator==(const Vector3&) const = default;
};

// A rotation as a quaternion (w the scalar part). Kept raw, not normalized, so that validation can reject
// a non-unit input instead of silently repairing it.
struct Quaternion {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
  double w = 1.0;
  bool operator==(const Quaternion&) const = default;
};

struct Pose {
  Vector3 position;
  Quaternion orientation;
  bool operator==(const Pose&) const = default;
};

// Key/value labels that select objects ("color" -> "blue"); ordered so that listings are stable.
using Tags = std::map<std::string, std::string>;

enum class ObjectKind { kUnspecified, kCube };
enum class ObjectState { kUnspecified, kFree, kGrasped, kPlaced };

// The stable lower-case name of a kind or state, as stored and as shown to users ("cube", "placed").
std::string_view ToString(ObjectKind kind);
std::string_view ToString(ObjectState state);
// The inverse of ToString; nullopt for an unknown name.
std::optional<ObjectKind> ParseObjectKind(std::string_view name);
std::optional<ObjectState> ParseObjectState(std::string_view name);

// A movable object of the scene, e.g. a cube of the supply.
struct Object {
  std::string id;
  ObjectKind kind = ObjectKind::kUnspecified;
  Tags tags;
  Pose pose;          // pose of the object's centre
  Vector3 size;       // full extents
  ObjectState state = ObjectState::kFree;
  std::string slot_label;  // the slot it occupies when placed, empty otherwise
  bool operator==(const Object&) const = default;
};

// A target location of the mosaic.
struct Slot {
  std::string label;  // column letter(s) and row number, e.g. "B2"
  Pose pose;          // pose a placed object's centre has
  Tags required_tags;
  std::string filled_by;  // id of the object placed here, empty while empty
  bool operator==(const Slot&) const = default;
};

struct Box {
  Vector3 size;  // full extents
  bool operator==(const Box&) const = default;
};
struct Cylinder {
  double radius = 0.0;
  double length = 0.0;  // along the pose's z axis
  bool operator==(const Cylinder&) const = default;
};
struct Sphere {
  double radius = 0.0;
  bool operator==(const Sphere&) const = default;
};
// A collision primitive centred on its pose; monostate means "not given" and fails validation.
using Shape = std::variant<std::monostate, Box, Cylinder, Sphere>;

// A static obstacle or fixture: table, track, trays.
struct Obstacle {
  std::string id;
  Shape shape;
  Pose pose;
  bool operator==(const Obstacle&) const = default;
};

// A joint configuration; positions[i] belongs to joint_names[i].
struct RobotConfiguration {
  std::vector<std::string> joint_names;
  std::vector<double> positions;
  bool operator==(const RobotConfiguration&) const = default;
};

struct HumanState {
  Pose pose;  // the human's base: feet centre, facing along its x axis
  bool operator==(const HumanState&) const = default;
};

// The cell's speed-and-separation monitoring (ISO/TS 15066 style): the robot's speed as a function of its
// least distance to the human. Full speed beyond the slowdown distance, slowing linearly to the reduced
// speed below it, held at or within the protective distance. One description, kept with the scene, so that
// the planner's duration estimates and the cell's robot (simulated or real) slow down alike.
struct SeparationMonitoring {
  // The robot must not move while the human is this close, metres. ISO/TS 15066 derives it from the
  // human's approach speed over the robot's stopping time plus an intrusion margin; in this cell the human
  // and the robot share the mosaic, so the default is the intrusion margin of a hand (5 cm) with the robot's
  // speed already reduced near the human.
  double protective_distance_m = 0.05;
  // Beyond this the robot runs at full speed, metres.
  double slowdown_distance_m = 0.30;
  // The speed at the protective distance, a fraction of full speed in (0, 1]. Not zero: a speed ramping to
  // zero would let the robot crawl towards the protective distance forever instead of reaching it and
  // stopping.
  double reduced_speed_fraction = 0.1;
  bool operator==(const SeparationMonitoring&) const = default;
};

// The whole cell as stored: fixtures, supply, slots, robot and human.
struct Scene {
  std::string name;
  Pose robot_base;  // origin of the robot's track
  std::vector<Obstacle> obstacles;
  std::vector<Object> objects;
  std::vector<Slot> slots;
  RobotConfiguration robot;
  HumanState human;
  std::int64_t version = 0;  // set by the store; increases with every committed change
  // Nobody can be inside while the robot moves (fence and interlock): only then may a plan leave the human out.
  bool guarded = false;
  SeparationMonitoring separation_monitoring;
  bool operator==(const Scene&) const = default;
};

// What the robot's cell is built of, as opposed to what moves in it (cubes, the robot's joints, the
// human): what an allowed-collision matrix or a pre-computed path depends on.
struct Fixtures {
  Pose robot_base;
  std::vector<Obstacle> obstacles;
  bool operator==(const Fixtures&) const = default;
};
Fixtures FixturesOf(const Scene& scene);

// The straight-line distance between two points, m.
double Distance(const Vector3& a, const Vector3& b);

// True when `tags` carries every key of `required` with the same value.
bool HasAllTags(const Tags& tags, const Tags& required);

// The slot labelled `label`, or nullptr.
const Slot* FindSlot(const Scene& scene, std::string_view label);
// The object `id`, or nullptr.
const Object* FindObject(const Scene& scene, std::string_view id);

// Puts the object `object_id` into the slot `slot_label`, as it is once released there: the slot's pose,
// state placed. False (the scene unchanged) when either is unknown.
bool PlaceObjectInSlot(Scene& scene, std::string_view object_id, std::string_view slot_label);

}  // namespace tandem::model
