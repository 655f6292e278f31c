#include "proto/convert/execution/action_convert.h"

#include <algorithm>

#include "core/common/str_cat.h"

namespace tandem::convert {

v1::PathSource ToProto(action::PathSource source) {
  switch (source) {
    case action::PathSource::kPlanned:
      return v1::PATH_SOURCE_PLANNED;
    case action::PathSource::kCacheHit:
      return v1::PATH_SOURCE_CACHE_HIT;
    case action::PathSource::kCacheMiss:
      return v1::PATH_SOURCE_CACHE_MISS;
    case action::PathSource::kCacheFallback:
      return v1::PATH_SOURCE_CACHE_FALLBACK;
  }
  return v1::PATH_SOURCE_UNSPECIFIED;
}

absl::StatusOr<action::PathSource> FromProto(v1::PathSource source) {
  switch (source) {
    case v1::PATH_SOURCE_UNSPECIFIED:
    case v1::PATH_SOURCE_PLANNED:
      return action::PathSource::kPlanned;
    case v1::PATH_SOURCE_CACHE_HIT:
      return action::PathSource::kCacheHit;
    case v1::PATH_SOURCE_CACHE_MISS:
      return action::PathSource::kCacheMiss;
    case v1::PATH_SOURCE_CACHE_FALLBACK:
      return action::PathSource::kCacheFallback;
    default:
      break;
  }
  return absl::InvalidArgumentError(StrCat("path_source: unknown enum value ", static_cast<int>(source)));
}

v1::Movement ToProto(const action::PlannedMovement& movement, const std::vector<std::string>& joint_names) {
  v1::Movement m;
  m.set_name(movement.name);
  for (const auto& name : joint_names) m.mutable_goal()->add_joint_names(name);
  for (double q : movement.goal) m.mutable_goal()->add_positions(q);
  for (const auto& name : joint_names) m.mutable_trajectory()->add_joint_names(name);
  for (const auto& sample : movement.trajectory.samples) {
    auto* point = m.mutable_trajectory()->add_points();
    for (double q : sample.positions) point->add_positions(q);
    for (double v : sample.velocities) point->add_velocities(v);
    point->set_time_from_start_s(sample.time_s);
  }
  m.set_cost_rad(movement.cost_rad);
  m.set_duration_s(movement.duration_s);
  m.set_goal_count(movement.goal_count);
  m.set_path_source(ToProto(movement.source));
  return m;
}

namespace {

// For each of `wanted`, its column among `named`; INVALID_ARGUMENT naming `what` for one that is missing.
absl::StatusOr<std::vector<int>> Columns(const google::protobuf::RepeatedPtrField<std::string>& named,
                                         const std::vector<std::string>& wanted, const std::string& what) {
  std::vector<int> columns;
  columns.reserve(wanted.size());
  for (const std::string& joint : wanted) {
    const auto found = std::find(named.begin(), named.end(), joint);
    if (found == named.end()) return absl::InvalidArgumentError(StrCat(what, ": no joint ", joint));
    columns.push_back(static_cast<int>(found - named.begin()));
  }
  return columns;
}

// `values` picked at `columns`; INVALID_ARGUMENT naming `what` when it is too short.
absl::StatusOr<std::vector<double>> Picked(const google::protobuf::RepeatedField<double>& values,
                                           const std::vector<int>& columns, const std::string& what) {
  std::vector<double> picked;
  picked.reserve(columns.size());
  for (const int column : columns) {
    if (column >= values.size()) {
      return absl::InvalidArgumentError(StrCat(what, " has ", values.size(), " values for joint column ", column));
    }
    picked.push_back(values.Get(column));
  }
  return picked;
}

}  // namespace

absl::StatusOr<action::PlannedMovement> FromProto(const v1::Movement& movement,
                                                  const std::vector<std::string>& joint_names) {
  const std::string name = StrCat("movement ", movement.name());
  action::PlannedMovement out;
  out.name = movement.name();
  out.cost_rad = movement.cost_rad();
  out.duration_s = std::max(0.0, movement.duration_s());
  out.trajectory.duration_s = out.duration_s;
  out.goal_count = movement.goal_count();
  auto source = FromProto(movement.path_source());
  if (!source.ok()) return absl::InvalidArgumentError(StrCat(name, ": ", source.status().message()));
  out.source = *source;
  if (movement.goal().positions_size() > 0) {
    auto columns = Columns(movement.goal().joint_names(), joint_names, name + " goal");
    if (!columns.ok()) return columns.status();
    auto goal = Picked(movement.goal().positions(), *columns, name + " goal");
    if (!goal.ok()) return goal.status();
    out.goal = *std::move(goal);
  }
  const v1::JointTrajectory& trajectory = movement.trajectory();
  if (trajectory.points().empty()) return out;
  auto columns = Columns(trajectory.joint_names(), joint_names, name);
  if (!columns.ok()) return columns.status();
  for (int p = 0; p < trajectory.points_size(); ++p) {
    const v1::TrajectoryPoint& point = trajectory.points(p);
    const std::string where = StrCat(name, ": point ", p);
    motion::TrajectorySample sample;
    sample.time_s = point.time_from_start_s();
    auto positions = Picked(point.positions(), *columns, where + " positions");
    if (!positions.ok()) return positions.status();
    sample.positions = *std::move(positions);
    if (point.velocities_size() > 0) {
      auto velocities = Picked(point.velocities(), *columns, where + " velocities");
      if (!velocities.ok()) return velocities.status();
      sample.velocities = *std::move(velocities);
    }
    out.trajectory.samples.push_back(std::move(sample));
  }
  out.trajectory.duration_s = out.trajectory.samples.back().time_s;
  return out;
}

}  // namespace tandem::convert
