# Process planning on the timeline engine: compiling a process model into a timeline domain, decoding
# plans into per-worker flexible timelines, an independent plan checker, and the mosaic model builder.
add_library(tandem_process
  duration_history.cc
  model_families.cc
  mosaic_model.cc
  movement_level.cc
  plan_checker.cc
  plan_network.cc
  process_compiler.cc
  process_planner.cc
  robot_durations.cc)
tandem_own_headers(tandem_process)
target_link_libraries(tandem_process PUBLIC tandem_robot tandem_timeline tandem_temporal tandem_model absl::status absl::statusor)
tandem_warnings(tandem_process)
