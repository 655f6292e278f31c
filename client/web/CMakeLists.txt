# tandem-web: the browser console and worker screen behind an HTTP bridge to the public gRPC API (depends on
# proto and the CLI's connection options only). The page itself (page/, TypeScript) is built by esbuild
# into build/share/tandem-web, where the binary in build/client/ finds it as an installed one finds
# PREFIX/share/tandem-web.
add_library(tandem_web_lib
  api_bridge.cc
  event_relay.cc
  json_text.cc
  static_pages.cc
  status_mapping.cc)
tandem_own_headers(tandem_web_lib)
target_link_libraries(tandem_web_lib PUBLIC tandem_proto gRPC::grpc++ PkgConfig::HTTPLIB)
tandem_warnings(tandem_web_lib)

add_executable(tandem-web main.cc)
target_link_libraries(tandem-web PRIVATE tandem_web_lib tandem_client_common tandem_common CLI11::CLI11)
set_target_properties(tandem-web PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/client)
file(RELATIVE_PATH TANDEM_WEB_ASSETS_FROM_BINARY ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_DATADIR}/tandem-web)
target_compile_definitions(tandem-web PRIVATE TANDEM_WEB_ASSETS_FROM_BINARY="${TANDEM_WEB_ASSETS_FROM_BINARY}")
tandem_warnings(tandem-web)
install(TARGETS tandem-web RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The page: `npm ci` in page/ (scripts/setup) brings esbuild and TypeScript; the build type-checks too.
set(TANDEM_WEB_ASSETS ${CMAKE_BINARY_DIR}/share/tandem-web)
file(GLOB_RECURSE TANDEM_WEB_PAGE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/page/src/*.ts
     ${CMAKE_CURRENT_SOURCE_DIR}/page/static/*)
find_program(TANDEM_NODE node REQUIRED)
add_custom_command(
  OUTPUT ${TANDEM_WEB_ASSETS}/index.html ${TANDEM_WEB_ASSETS}/worker.html ${TANDEM_WEB_ASSETS}/assets/console.js
         ${TANDEM_WEB_ASSETS}/assets/worker.js
  COMMAND ${TANDEM_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/page/build.mjs --outdir ${TANDEM_WEB_ASSETS}
  DEPENDS ${TANDEM_WEB_PAGE_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/page/build.mjs ${CMAKE_CURRENT_SOURCE_DIR}/page/package.json
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/page
  COMMENT "Building the web page (esbuild, tsc) into ${TANDEM_WEB_ASSETS}"
  VERBATIM)
add_custom_target(tandem_web_page ALL DEPENDS ${TANDEM_WEB_ASSETS}/index.html)
add_dependencies(tandem-web tandem_web_page)
install(DIRECTORY ${TANDEM_WEB_ASSETS}/ DESTINATION ${CMAKE_INSTALL_DATADIR}/tandem-web)
