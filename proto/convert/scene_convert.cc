#include "proto/convert/scene_convert.h"

#include "core/common/str_cat.h"

namespace tandem::convert {
namespace {

absl::Status UnknownEnum(std::string_view field, int value) {
  return absl::InvalidArgumentError(StrCat(field, ": unknown enum value ", value));
}

v1::Vector3 ToProto(const model::Vector3& v) {
  v1::Vector3 out;
  out.set_x(v.x);
  out.set_y(v.y);
  out.set_z(v.z);
  return out;
}

model::Vector3 FromProto(const v1::Vector3& v) { return {v.x(), v.y(), v.z()}; }

void CopyTags(const model::Tags& tags, google::protobuf::Map<std::string, std::string>* out) {
  for (const auto& [key, value] : tags) (*out)[key] = value;
}

absl::StatusOr<model::ObjectKind> KindFromProto(v1::ObjectKind kind, std::string_view field) {
  switch (kind) {
    case v1::OBJECT_KIND_UNSPECIFIED:
      return model::ObjectKind::kUnspecified;
    case v1::OBJECT_KIND_CUBE:
      return model::ObjectKind::kCube;
    default:
      return UnknownEnum(field, kind);
  }
}

v1::ObjectKind ToProto(model::ObjectKind kind) {
  return kind == model::ObjectKind::kCube ? v1::OBJECT_KIND_CUBE : v1::OBJECT_KIND_UNSPECIFIED;
}

v1::ObjectState ToProto(model::ObjectState state) {
  switch (state) {
    case model::ObjectState::kFree:
      return v1::OBJECT_STATE_FREE;
    case model::ObjectState::kGrasped:
      return v1::OBJECT_STATE_GRASPED;
    case model::ObjectState::kPlaced:
      return v1::OBJECT_STATE_PLACED;
    case model::ObjectState::kUnspecified:
      break;
  }
  return v1::OBJECT_STATE_UNSPECIFIED;
}

model::Shape FromProto(const v1::Shape& shape) {
  switch (shape.geometry_case()) {
    case v1::Shape::kBox:
      return model::Box{FromProto(shape.box().size())};
    case v1::Shape::kCylinder:
      return model::Cylinder{shape.cylinder().radius(), shape.cylinder().length()};
    case v1::Shape::kSphere:
      return model::Sphere{shape.sphere().radius()};
    case v1::Shape::GEOMETRY_NOT_SET:
      break;
  }
  return std::monostate{};
}

v1::Shape ToProto(const model::Shape& shape) {
  v1::Shape out;
  if (const auto* box = std::get_if<model::Box>(&shape)) {
    *out.mutable_box()->mutable_size() = ToProto(box->size);
  } else if (const auto* cylinder = std::get_if<model::Cylinder>(&shape)) {
    out.mutable_cylinder()->set_radius(cylinder->radius);
    out.mutable_cylinder()->set_length(cylinder->length);
  } else if (const auto* sphere = std::get_if<model::Sphere>(&shape)) {
    out.mutable_sphere()->set_radius(sphere->radius);
  }
  return out;
}

// All three zero is what an unset message reads as: the core's defaults, as the API documents.
model::SeparationMonitoring FromProto(const v1::SeparationMonitoring& m) {
  if (m.protective_distance_m() == 0.0 && m.slowdown_distance_m() == 0.0 && m.reduced_speed_fraction() == 0.0) {
    return {};
  }
  return {m.protective_distance_m(), m.slowdown_distance_m(), m.reduced_speed_fraction()};
}

v1::SeparationMonitoring ToProto(const model::SeparationMonitoring& m) {
  v1::SeparationMonitoring out;
  out.set_protective_distance_m(m.protective_distance_m);
  out.set_slowdown_distance_m(m.slowdown_distance_m);
  out.set_reduced_speed_fraction(m.reduced_speed_fraction);
  return out;
}

}  // namespace

model::Pose FromProto(const v1::Pose& pose) {
  model::Pose out;
  out.position = FromProto(pose.position());
  if (pose.has_orientation()) {
    const auto& q = pose.orientation();
    out.orientation = {q.x(), q.y(), q.z(), q.w()};
  }
  return out;
}

model::Tags FromProto(const google::protobuf::Map<std::string, std::string>& tags) {
  return model::Tags(tags.begin(), tags.end());
}

absl::StatusOr<model::ObjectState> StateFilterFromProto(v1::ObjectState state, std::string_view field) {
  switch (state) {
    case v1::OBJECT_STATE_UNSPECIFIED:
      return model::ObjectState::kUnspecified;
    case v1::OBJECT_STATE_FREE:
      return model::ObjectState::kFree;
    case v1::OBJECT_STATE_GRASPED:
      return model::ObjectState::kGrasped;
    case v1::OBJECT_STATE_PLACED:
      return model::ObjectState::kPlaced;
    default:
      return UnknownEnum(field, state);
  }
}

absl::StatusOr<model::Object> FromProto(const v1::Object& object, std::string_view field) {
  model::Object out;
  out.id = object.id();
  auto kind = KindFromProto(object.kind(), StrCat(field, ".kind"));
  if (!kind.ok()) return kind.status();
  out.kind = *kind;
  out.tags = FromProto(object.tags());
  out.pose = FromProto(object.pose());
  out.size = FromProto(object.size());
  auto state = StateFilterFromProto(object.state(), StrCat(field, ".state"));
  if (!state.ok()) return state.status();
  // An unspecified state means FREE, as the API documents.
  out.state = *state == model::ObjectState::kUnspecified ? model::ObjectState::kFree : *state;
  out.slot_label = object.slot_label();
  return out;
}

model::Slot FromProto(const v1::Slot& slot) {
  return {slot.label(), FromProto(slot.pose()), FromProto(slot.required_tags()), slot.filled_by()};
}

model::RobotConfiguration FromProto(const v1::RobotConfiguration& robot) {
  return {{robot.joint_names().begin(), robot.joint_names().end()},
          {robot.positions().begin(), robot.positions().end()}};
}

model::HumanState FromProto(const v1::HumanState& human) { return {FromProto(human.pose())}; }

absl::StatusOr<model::Scene> FromProto(const v1::Scene& scene) {
  model::Scene out;
  out.name = scene.name();
  out.guarded = scene.guarded();
  out.separation_monitoring = FromProto(scene.separation_monitoring());
  out.robot_base = FromProto(scene.robot_base());
  for (const auto& obstacle : scene.obstacles()) {
    out.obstacles.push_back({obstacle.id(), FromProto(obstacle.shape()), FromProto(obstacle.pose())});
  }
  for (int i = 0; i < scene.objects_size(); ++i) {
    auto object = FromProto(scene.objects(i), StrCat("objects[", i, "]"));
    if (!object.ok()) return object.status();
    out.objects.push_back(*std::move(object));
  }
  for (const auto& slot : scene.slots()) out.slots.push_back(FromProto(slot));
  out.robot = FromProto(scene.robot());
  out.human = FromProto(scene.human());
  return out;
}

v1::Pose ToProto(const model::Pose& pose) {
  v1::Pose out;
  *out.mutable_position() = ToProto(pose.position);
  auto* q = out.mutable_orientation();
  q->set_x(pose.orientation.x);
  q->set_y(pose.orientation.y);
  q->set_z(pose.orientation.z);
  q->set_w(pose.orientation.w);
  return out;
}

v1::Object ToProto(const model::Object& object) {
  v1::Object out;
  out.set_id(object.id);
  out.set_kind(ToProto(object.kind));
  CopyTags(object.tags, out.mutable_tags());
  *out.mutable_pose() = ToProto(object.pose);
  *out.mutable_size() = ToProto(object.size);
  out.set_state(ToProto(object.state));
  out.set_slot_label(object.slot_label);
  return out;
}

v1::Slot ToProto(const model::Slot& slot) {
  v1::Slot out;
  out.set_label(slot.label);
  *out.mutable_pose() = ToProto(slot.pose);
  CopyTags(slot.required_tags, out.mutable_required_tags());
  out.set_filled_by(slot.filled_by);
  return out;
}

v1::RobotConfiguration ToProto(const model::RobotConfiguration& robot) {
  v1::RobotConfiguration out;
  for (const auto& name : robot.joint_names) out.add_joint_names(name);
  for (double position : robot.positions) out.add_positions(position);
  return out;
}

v1::HumanState ToProto(const model::HumanState& human) {
  v1::HumanState out;
  *out.mutable_pose() = ToProto(human.pose);
  return out;
}

v1::Scene ToProto(const model::Scene& scene) {
  v1::Scene out;
  out.set_name(scene.name);
  out.set_guarded(scene.guarded);
  *out.mutable_separation_monitoring() = ToProto(scene.separation_monitoring);
  *out.mutable_robot_base() = ToProto(scene.robot_base);
  for (const auto& obstacle : scene.obstacles) {
    auto* o = out.add_obstacles();
    o->set_id(obstacle.id);
    *o->mutable_shape() = ToProto(obstacle.shape);
    *o->mutable_pose() = ToProto(obstacle.pose);
  }
  for (const auto& object : scene.objects) *out.add_objects() = ToProto(object);
  for (const auto& slot : scene.slots) *out.add_slots() = ToProto(slot);
  *out.mutable_robot() = ToProto(scene.robot);
  *out.mutable_human() = ToProto(scene.human);
  out.set_version(scene.version);
  return out;
}

}  // namespace tandem::convert
