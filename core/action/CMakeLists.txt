# Action level: action models as data, goal generation from the scene, the action planner (Algorithm 1),
# the human mannequin's posture, the look-ahead's cost to go, the pre-computed baseline's path cache, and
# the pick-and-place request its callers share.
add_library(tandem_action
  action_model.cc
  action_planner.cc
  cost_to_go.cc
  goal_generation.cc
  human_posture.cc
  offline_paths.cc
  path_cache.cc
  pick_and_place.cc
  tool_path.cc)
tandem_own_headers(tandem_action)
target_link_libraries(tandem_action
  PUBLIC tandem_motion tandem_collision tandem_robot tandem_model Eigen3::Eigen absl::status absl::statusor)
tandem_warnings(tandem_action)
