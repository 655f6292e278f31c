cmake_minimum_required(VERSION 3.25)
project(tandem VERSION 0.1.0 LANGUAGES CXX)

# Tandem: a gRPC planning service for human-robot collaborative work cells.
# Modules, each its own target: proto (API contract), core/* (planning library: no gRPC, no SQL),
# db (SQLite scene store), server, client (CLI), tests, bench.

option(TANDEM_BUILD_TESTS "Build the test suite" ON)
option(TANDEM_BUILD_BENCH "Build the benchmarks" ON)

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

find_package(Threads REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(absl CONFIG REQUIRED)
find_package(SQLiteCpp CONFIG REQUIRED)
find_package(spdlog CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# Warnings for our own code only (generated protobuf code is compiled without -Werror).
set(TANDEM_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wconversion -Wno-sign-conversion -Werror)
function(tandem_warnings target)
  target_compile_options(${target} PRIVATE ${TANDEM_WARNINGS})
endfunction()

include(GNUInstallDirs)
# The build tree mirrors the installed layout for the server's data (see server/CMakeLists.txt): the
# binaries in build/<dir>/ find build/share/tandem as they would find PREFIX/share/tandem.
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/share)
file(CREATE_LINK ${PROJECT_SOURCE_DIR}/data ${CMAKE_BINARY_DIR}/share/tandem SYMBOLIC)

add_subdirectory(proto)
add_subdirectory(core)
add_subdirectory(db)
add_subdirectory(server)
add_subdirectory(client)

if(TANDEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TANDEM_BUILD_BENCH)
  add_subdirectory(bench)
endif()

install(DIRECTORY data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/tandem
        PATTERN "*.py" EXCLUDE PATTERN "README.md" EXCLUDE)
