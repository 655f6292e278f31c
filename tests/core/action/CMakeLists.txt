# nlohmann-json reads the repository's scene files without the protobuf runtime (tests only).
find_package(nlohmann_json 3 REQUIRED)
tandem_test(action_test
  SOURCES action_model_test.cc action_planner_test.cc cost_to_go_test.cc goal_generation_test.cc human_posture_test.cc
  LIBS tandem_action nlohmann_json::nlohmann_json Threads::Threads)
