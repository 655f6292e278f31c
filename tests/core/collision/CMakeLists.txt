tandem_test(collision_test
  SOURCES allowed_collision_matrix_test.cc collision_checker_test.cc motion_validator_test.cc safety_margin_test.cc
  LIBS tandem_collision tandem_convert Threads::Threads)
