# Seeded mutation fuzzing of the JSON the service reads; core and the conversions only (no server), a
# bounded number of mutants so that it runs in every scripts/test.
# Not under TSan: the fuzzer is single-threaded (nothing for TSan to find), and its reflection on map
# fields crashes inside Debian's uninstrumented libprotobuf when the headers' inline code is instrumented
# (a SEGV in MapField::SyncRepeatedFieldWithMapNoLock that neither the plain nor the ASan build shows).
if(NOT TANDEM_SANITIZE STREQUAL "thread")
  tandem_test(json_mutation_test SOURCES json_mutation_test.cc
    LIBS tandem_convert tandem_collision tandem_action tandem_process tandem_robot)
endif()
