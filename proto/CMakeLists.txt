# The API contract (package tandem.v1) and the standard health protocol, compiled to C++ messages
# (tandem_proto_messages: protobuf only, for the conversions, core tests and the scene files) and gRPC stubs
# (tandem_proto: the service build only).
set(TANDEM_PROTOS
  ${CMAKE_CURRENT_SOURCE_DIR}/tandem/v1/scene.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/tandem/v1/process.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/tandem/v1/planner.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/tandem/v1/execution.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/tandem/v1/robot.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/tandem/v1/access.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/grpc/health/v1/health.proto)
set(TANDEM_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${TANDEM_PROTO_OUT})

add_library(tandem_proto_messages STATIC ${TANDEM_PROTOS})
protobuf_generate(TARGET tandem_proto_messages LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR} PROTOC_OUT_DIR ${TANDEM_PROTO_OUT})
target_include_directories(tandem_proto_messages PUBLIC ${TANDEM_PROTO_OUT})
target_link_libraries(tandem_proto_messages PUBLIC protobuf::libprotobuf)
set_target_properties(tandem_proto_messages PROPERTIES POSITION_INDEPENDENT_CODE ON)

if(TANDEM_BUILD_SERVICE)
  add_library(tandem_proto STATIC ${TANDEM_PROTOS})
  protobuf_generate(TARGET tandem_proto LANGUAGE grpc
    GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
    PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
    IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR} PROTOC_OUT_DIR ${TANDEM_PROTO_OUT})
  target_link_libraries(tandem_proto PUBLIC tandem_proto_messages gRPC::grpc++)
  set_target_properties(tandem_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)
endif()
add_subdirectory(convert)
