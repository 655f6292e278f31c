#include "server/action_convert.h"

namespace tandem::server {

v1::PathSource ToProto(action::PathSource source) {
  switch (source) {
    case action::PathSource::kPlanned: return v1::PATH_SOURCE_PLANNED;
    case action::PathSource::kCacheHit: return v1::PATH_SOURCE_CACHE_HIT;
    case action::PathSource::kCacheMiss: return v1::PATH_SOURCE_CACHE_MISS;
    case action::PathSource::kCacheFallback: return v1::PATH_SOURCE_CACHE_FALLBACK;
  }
  return v1::PATH_SOURCE_UNSPECIFIED;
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

}  // namespace tandem::server
