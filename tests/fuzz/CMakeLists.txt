# Seeded mutation fuzzing of the JSON the service reads; core and the conversions only (no server), a
# bounded number of mutants so that it runs in every scripts/test.
# What the service does with a caller's JSON, shared by the mutation fuzzer and the libFuzzer target.
add_library(tandem_fuzz_consumers STATIC json_consumers.cc)
tandem_own_headers(tandem_fuzz_consumers)
target_include_directories(tandem_fuzz_consumers PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(tandem_fuzz_consumers PUBLIC tandem_convert tandem_collision tandem_action tandem_process tandem_robot)
tandem_warnings(tandem_fuzz_consumers)

# Not under TSan: the fuzzer is single-threaded (nothing for TSan to find), and its reflection on map
# fields crashes inside Debian's uninstrumented libprotobuf when the headers' inline code is instrumented
# (a SEGV in MapField::SyncRepeatedFieldWithMapNoLock that neither the plain nor the ASan build shows).
if(NOT TANDEM_SANITIZE STREQUAL "thread")
  tandem_test(json_mutation_test SOURCES json_mutation_test.cc
    LIBS tandem_fuzz_consumers)
endif()

# The libFuzzer target, in a clang build with -DTANDEM_FUZZ=ON (scripts/test makes one in build-fuzz/ where
# clang's libFuzzer is installed) and a bounded run of it as a test.
if(TANDEM_FUZZ)
  add_executable(json_fuzzer json_fuzzer.cc)
  target_link_libraries(json_fuzzer PRIVATE tandem_fuzz_consumers)
  target_compile_definitions(json_fuzzer PRIVATE TANDEM_SOURCE_DIR_OF_FUZZER="${PROJECT_SOURCE_DIR}")
  target_link_options(json_fuzzer PRIVATE -fsanitize=fuzzer)
  tandem_warnings(json_fuzzer)
  add_test(NAME json_fuzzer COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_json_fuzzer.sh $<TARGET_FILE:json_fuzzer>
                                    ${PROJECT_SOURCE_DIR} ${TANDEM_FUZZ_RUNS})
  set_tests_properties(json_fuzzer PROPERTIES TIMEOUT 900)
endif()
