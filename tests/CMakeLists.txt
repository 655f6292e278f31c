# Unit tests per module and integration tests over real gRPC with a real database file.
include(GoogleTest)

# Sanitized code runs several times slower (TSan up to ~10x): its tests get a longer timeout.
set(TANDEM_TEST_TIMEOUT 120)
if(TANDEM_SANITIZE)
  set(TANDEM_TEST_TIMEOUT 900)
endif()

# tandem_test(NAME SOURCES... LIBS ...): one GoogleTest executable, its tests registered with CTest, with the
# labels of TANDEM_TEST_LABELS (a directory sets it: grpc_transport for tests that call a server over gRPC).
function(tandem_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main GTest::gmock)
  tandem_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT ${TANDEM_TEST_TIMEOUT}
                       ENVIRONMENT "TANDEM_SOURCE_DIR=${PROJECT_SOURCE_DIR}" LABELS "${TANDEM_TEST_LABELS}")
endfunction()

# Dependencies point one way (DESIGN.md, "Layout"): an include against them fails here.
add_test(NAME layering COMMAND ${PROJECT_SOURCE_DIR}/scripts/check_layering ${PROJECT_SOURCE_DIR})
# ... and the check itself fails on includes planted against its rules (in a copy of the sources).
add_test(NAME layering_catches_planted_includes
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/layering/planted_include_test.sh ${PROJECT_SOURCE_DIR})
# The style (.clang-format) of what changed since .clang-format-base. Not in sanitizer builds: the check
# is of the source, and the plain build runs it.
if(NOT TANDEM_SANITIZE)
  add_test(NAME format COMMAND ${PROJECT_SOURCE_DIR}/scripts/check_format ${PROJECT_SOURCE_DIR})
endif()

add_subdirectory(core)
add_subdirectory(fuzz)
add_subdirectory(proto)
if(NOT TANDEM_BUILD_SERVICE)
  return()
endif()
add_subdirectory(db)
add_subdirectory(server)
add_subdirectory(integration)
add_subdirectory(reliability)
add_subdirectory(clients)

# The installed tree (cmake --install into a temporary prefix), run from outside the source and build trees.
add_test(NAME installed_tree COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/installed_tree_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(installed_tree PROPERTIES TIMEOUT 180 LABELS grpc_transport)

# The console and the worker screen in headless Chromium (Debian's), driven by playwright-core under node's
# test runner, against the real server, tandem-web and the simulated robot (tests/web).
find_program(TANDEM_CHROMIUM chromium)
add_test(NAME web_browser COMMAND ${TANDEM_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/web/browser.test.mjs)
set_tests_properties(web_browser PROPERTIES TIMEOUT 300 LABELS grpc_transport ENVIRONMENT
  "TANDEM_SERVER_BIN=$<TARGET_FILE:tandem-server>;TANDEM_WEB_BIN=$<TARGET_FILE:tandem-web>;TANDEM_CELL_BIN=$<TARGET_FILE:tandem-cell>;TANDEM_CLI_BIN=$<TARGET_FILE:tandem>;TANDEM_WEB_ASSETS=${CMAKE_BINARY_DIR}/share/tandem-web;TANDEM_DATA=${PROJECT_SOURCE_DIR}/data;TANDEM_ARTIFACTS=${CMAKE_BINARY_DIR}/web-artifacts;TANDEM_CHROMIUM=${TANDEM_CHROMIUM}")
# The page's own logic without a browser (SSE frames, reconnects, the scene model, words and windows).
add_test(NAME web_page_unit COMMAND ${TANDEM_NODE} test.mjs WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/client/web/page)
set_tests_properties(web_page_unit PROPERTIES TIMEOUT 60)
