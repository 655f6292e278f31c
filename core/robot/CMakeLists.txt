# Robot model from URDF (urdfdom), forward kinematics (Eigen), analytic UR and numeric inverse kinematics.
add_library(tandem_robot
  inverse_kinematics.cc
  joint_vector.cc
  kinematics.cc
  robot_model.cc
  ur_ik.cc)
tandem_own_headers(tandem_robot)
# urdfdom stays private: no public header exposes its types.
target_link_libraries(tandem_robot
  PUBLIC tandem_model Eigen3::Eigen absl::status absl::statusor
  PRIVATE urdfdom::urdfdom_model)
tandem_warnings(tandem_robot)
