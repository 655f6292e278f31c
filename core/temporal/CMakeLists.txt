# STN/STNU: incremental all-pairs propagation, consistency with explained conflicts, checkpoint and rollback,
# pseudo- and dynamic controllability. Plain C++ on Abseil's Status.
add_library(tandem_temporal
  controllability.cc
  temporal_network.cc)
tandem_own_headers(tandem_temporal)
target_link_libraries(tandem_temporal PUBLIC tandem_common absl::status absl::statusor)
tandem_warnings(tandem_temporal)
