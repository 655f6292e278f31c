tandem_test(action_test
  SOURCES action_model_test.cc action_planner_test.cc clearance_test.cc cost_to_go_test.cc goal_generation_test.cc human_posture_test.cc
    offline_paths_test.cc single_goal_test.cc tool_path_test.cc two_sided_cell_test.cc
  LIBS tandem_action tandem_convert Threads::Threads)
