# STN/STNU: incremental all-pairs propagation, consistency with explained conflicts, checkpoint and rollback,
# pseudo- and dynamic controllability. Plain C++ on Abseil's Status.
add_library(tandem_temporal
  controllability.cc
  temporal_network.cc)
target_include_directories(tandem_temporal PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tandem_temporal PUBLIC absl::status absl::statusor)
tandem_warnings(tandem_temporal)
