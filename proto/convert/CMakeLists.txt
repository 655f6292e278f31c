# The one mapping between the API's messages (and JSON files in its mapping) and core's plain types: used by
# the server, the simulated cell, tests and benchmarks. Protobuf only: the core-only build has it too.
add_library(tandem_convert
  json_files.cc
  process_convert.cc
  scene_convert.cc)
tandem_own_headers(tandem_convert)
target_link_libraries(tandem_convert PUBLIC tandem_proto_messages tandem_model)
tandem_warnings(tandem_convert)

add_subdirectory(execution)
