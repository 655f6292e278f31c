# The action planner's movements and the executive's types as the API's: for the server's PlanAction and
# ExecutionService, and for the robot's driver that plays what they send. Apart from tandem_convert, which
# maps core/model alone, so that the scene store's callers and the file tools do not link the planners.
add_library(tandem_execution_convert
  action_convert.cc
  execution_convert.cc)
tandem_own_headers(tandem_execution_convert)
target_link_libraries(tandem_execution_convert PUBLIC tandem_convert tandem_execution tandem_action)
tandem_warnings(tandem_execution_convert)
