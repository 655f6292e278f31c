# FCL collision world: robot links posed by forward kinematics, the static scene in a broad phase, the
# human's capsules, a carried object, the allowed-collision matrix and a joint-space motion validator.
# FCL stays private: no public header exposes its types.
add_library(tandem_collision
  allowed_collision_matrix.cc
  allowed_collision_sampling.cc
  collision_checker.cc
  collision_types.cc
  collision_world.cc
  internal/fcl_geometry.cc
  motion_validator.cc)
tandem_own_headers(tandem_collision)
target_link_libraries(tandem_collision
  PUBLIC tandem_robot tandem_model Eigen3::Eigen absl::status absl::statusor
  PRIVATE fcl)
tandem_warnings(tandem_collision)
