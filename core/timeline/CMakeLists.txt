# The timeline-based planner: a domain-independent engine (state variables, synchronization rules, partial
# plans, flaws and resolvers, search strategies, objectives) on the temporal network.
add_library(tandem_timeline
  partial_plan.cc
  planner.cc)
tandem_own_headers(tandem_timeline)
target_link_libraries(tandem_timeline PUBLIC tandem_model tandem_temporal absl::status absl::statusor)
tandem_warnings(tandem_timeline)
