cmake_minimum_required(VERSION 3.25)
project(tandem VERSION 0.1.0 LANGUAGES CXX)

# Tandem: a gRPC planning service for human-robot collaborative work cells.
# Modules, each its own target: proto (API contract), core/* (planning library: no gRPC, no SQL),
# db (SQLite scene store), server, client (CLI), tests, bench.

option(TANDEM_BUILD_SERVICE "Build the service (db, server, clients); OFF builds and tests core alone, without gRPC, SQLite, spdlog or CLI11" ON)
option(TANDEM_BUILD_TESTS "Build the test suite" ON)
option(TANDEM_BUILD_BENCH "Build the benchmarks (needs the service)" ON)
option(TANDEM_WERROR "Treat warnings in Tandem's own code as errors (CI turns it on)" OFF)
set(TANDEM_SANITIZE "" CACHE STRING "Build with sanitizers: address (ASan + UBSan) or thread (TSan); empty for none")
set_property(CACHE TANDEM_SANITIZE PROPERTY STRINGS "" address thread)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

if(TANDEM_SANITIZE STREQUAL "address")
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
elseif(TANDEM_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
elseif(NOT TANDEM_SANITIZE STREQUAL "")
  message(FATAL_ERROR "TANDEM_SANITIZE=${TANDEM_SANITIZE}: use address, thread or leave it empty")
endif()
# libFuzzer (clang only): every target instrumented for coverage, with ASan and UBSan; tests/fuzz adds
# json_fuzzer and a run of TANDEM_FUZZ_RUNS inputs.
option(TANDEM_FUZZ "Build the libFuzzer target (clang; instruments everything with ASan and UBSan)" OFF)
set(TANDEM_FUZZ_RUNS 20000 CACHE STRING "Inputs the json_fuzzer test runs")
if(TANDEM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TANDEM_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Every package, here only. Core: Eigen, urdfdom, FCL, OMPL, Abseil, and Protobuf for the API's messages
# (the conversions and the scene files); the service adds gRPC, SQLiteCpp, spdlog and CLI11.
find_package(Threads REQUIRED)
find_package(absl CONFIG REQUIRED)
find_package(Protobuf REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)
find_package(fcl 0.7 CONFIG REQUIRED)
find_package(ompl REQUIRED)  # OMPL_INCLUDE_DIRS / OMPL_LIBRARIES (no imported target)
if(TANDEM_BUILD_SERVICE)
  find_package(gRPC CONFIG REQUIRED)
  find_package(OpenSSL REQUIRED)  # SHA-256 of callers' tokens
  find_package(SQLiteCpp CONFIG REQUIRED)
  find_package(spdlog CONFIG REQUIRED)
  find_package(CLI11 CONFIG REQUIRED)
  # The metrics' HTTP server (Debian's libcpp-httplib-dev: a shared library, no CMake config).
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
elseif(TANDEM_BUILD_BENCH)
  message(STATUS "TANDEM_BUILD_SERVICE=OFF: no benchmarks (they drive the service's conversions and store)")
  set(TANDEM_BUILD_BENCH OFF)
endif()
if(TANDEM_BUILD_TESTS)
  find_package(GTest CONFIG REQUIRED)
endif()
if(TANDEM_BUILD_BENCH)
  find_package(benchmark CONFIG REQUIRED)
endif()

# Warnings for our own code only (generated protobuf code is compiled without them).
set(TANDEM_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wconversion -Wno-sign-conversion)
if(TANDEM_WERROR)
  list(APPEND TANDEM_WARNINGS -Werror)
endif()
function(tandem_warnings target)
  target_compile_options(${target} PRIVATE ${TANDEM_WARNINGS})
endfunction()

# A library's headers (those of the directory it is declared in and of its subdirectories that declare no
# target of their own, e.g. core/collision/internal/) by their path from the source root
# ("core/model/scene.h"), and nothing else of the source tree: each is linked into a tree of the library's
# own, build/include/<target>/, the include directory it exports. So a target sees the headers of what it
# links and no others, and an include against the layering (scripts/check_layering) does not compile.
function(tandem_own_headers target)
  file(RELATIVE_PATH relative ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  set(root ${PROJECT_BINARY_DIR}/include/${target})
  file(REMOVE_RECURSE ${root})
  file(GLOB_RECURSE headers CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
  foreach(header IN LISTS headers)
    get_filename_component(directory ${header} DIRECTORY)
    string(REGEX REPLACE "/.*" "" top ${header})
    if(NOT directory STREQUAL "" AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${top}/CMakeLists.txt)
      continue()  # a target's own
    endif()
    file(MAKE_DIRECTORY ${root}/${relative}/${directory})
    file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/${header} ${root}/${relative}/${header} SYMBOLIC)
  endforeach()
  get_target_property(type ${target} TYPE)
  if(type STREQUAL INTERFACE_LIBRARY)
    target_include_directories(${target} INTERFACE ${root})
  else()
    target_include_directories(${target} PUBLIC ${root})
  endif()
endfunction()

include(GNUInstallDirs)
# The build tree mirrors the installed layout for the server's data (see server/CMakeLists.txt): the
# binaries in build/<dir>/ find build/share/tandem as they would find PREFIX/share/tandem.
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/share)
file(CREATE_LINK ${PROJECT_SOURCE_DIR}/data ${CMAKE_BINARY_DIR}/share/tandem SYMBOLIC)

add_subdirectory(proto)
add_subdirectory(core)
if(TANDEM_BUILD_SERVICE)
  add_subdirectory(db)
  add_subdirectory(server)
  add_subdirectory(client)
endif()

if(TANDEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TANDEM_BUILD_BENCH)
  add_subdirectory(bench)
endif()

install(DIRECTORY data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/tandem
        PATTERN "*.py" EXCLUDE PATTERN "README.md" EXCLUDE)
