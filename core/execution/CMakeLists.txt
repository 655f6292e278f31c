# The executive: dispatches a process plan on a clock, takes the workers' feedback, plans robot actions
# online, replans. Plain C++: the service (server/) and the simulated cell drive it.
add_library(tandem_execution
  clock.cc
  executive.cc
  object_offers.cc
  offline_actions.cc
  scene_action_planner.cc
  planned_pick.cc
  resumption.cc
  used_object.cc)
tandem_own_headers(tandem_execution)
target_link_libraries(tandem_execution PUBLIC tandem_process tandem_action tandem_temporal tandem_model absl::status absl::statusor)
tandem_warnings(tandem_execution)
