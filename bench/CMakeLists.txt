# Experiment drivers. Each benchmark NAME is an executable NAME_bench run by bench/run.sh NAME.

add_executable(scene_store_bench scene_store_bench.cc)
target_include_directories(scene_store_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(scene_store_bench PRIVATE tandem_db tandem_convert benchmark::benchmark)
target_compile_definitions(scene_store_bench PRIVATE TANDEM_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
tandem_warnings(scene_store_bench)

add_executable(robot_bench robot_bench.cc)
target_include_directories(robot_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(robot_bench PRIVATE tandem_collision tandem_process tandem_robot tandem_convert benchmark::benchmark)
target_compile_definitions(robot_bench PRIVATE TANDEM_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
tandem_warnings(robot_bench)

# A driver that writes its own JSON and markdown (run.sh passes --out/--markdown).
add_executable(task_planning_bench task_planning_bench.cc)
target_include_directories(task_planning_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(task_planning_bench PRIVATE tandem_process tandem_robot tandem_convert)
tandem_warnings(task_planning_bench)

# The paper's Experiment 2: a driver writing its own JSON and markdown.
add_executable(action_planning_bench action_planning_bench.cc)
target_include_directories(action_planning_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(action_planning_bench PRIVATE tandem_action tandem_process tandem_robot tandem_convert)
tandem_warnings(action_planning_bench)

# The executive: replanning after a late human, overhead per event, a whole mosaic-50 on the virtual clock.
add_executable(execution_bench execution_bench.cc)
target_include_directories(execution_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(execution_bench PRIVATE tandem_execution tandem_collision tandem_process tandem_robot tandem_convert)
tandem_warnings(execution_bench)
