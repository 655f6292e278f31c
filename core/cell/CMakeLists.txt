# The cell's behaviour as the planner and the simulated cell both model it: speed-and-separation
# monitoring, the playback of a timed action, the human's motion through a task, and the robot's task
# durations and interference estimated from these by planning.
add_library(tandem_cell
  duration_estimate.cc
  human_motion.cc
  plan_playback.cc
  separation_monitor.cc
  trajectory_playback.cc)
tandem_own_headers(tandem_cell)
target_link_libraries(tandem_cell
  PUBLIC tandem_action tandem_collision tandem_process tandem_robot tandem_model Eigen3::Eigen absl::status absl::statusor)
tandem_warnings(tandem_cell)
