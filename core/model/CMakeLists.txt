# Plain domain types (scene, poses, process models), their validation and bounds.
add_library(tandem_model
  process_bounds.cc
  process_model.cc
  process_validation.cc
  scene.cc
  scene_validation.cc)
tandem_own_headers(tandem_model)
target_link_libraries(tandem_model PUBLIC tandem_common Eigen3::Eigen absl::status absl::statusor absl::strings)
tandem_warnings(tandem_model)
