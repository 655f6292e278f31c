# Motion level: multi-goal planning with OMPL's informed RRT* on the FCL collision checker, and time-optimal
# parametrization of joint-space paths. OMPL stays private: no public header exposes its types.

add_library(tandem_motion
  multi_goal_planner.cc
  time_parametrization.cc)
tandem_own_headers(tandem_motion)
# -isystem: our warnings apply to our code, not to OMPL's and Boost's headers.
target_include_directories(tandem_motion SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_link_libraries(tandem_motion
  PUBLIC tandem_collision tandem_robot Eigen3::Eigen absl::status absl::statusor
  PRIVATE ${OMPL_LIBRARIES})
tandem_warnings(tandem_motion)
