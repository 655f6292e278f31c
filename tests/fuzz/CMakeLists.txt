# Seeded mutation fuzzing of the JSON the service reads; core and the conversions only (no server), a
# bounded number of mutants so that it runs in every scripts/test.
tandem_test(json_mutation_test SOURCES json_mutation_test.cc
  LIBS tandem_convert tandem_collision tandem_action tandem_process tandem_robot)
