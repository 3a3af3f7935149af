cmake_minimum_required(VERSION 3.25)
project(atom_gym VERSION 0.1.0 DESCRIPTION "Adaptive Theory-of-Mind human motion prediction gym" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(ATOM_BUILD_TESTS "Build the GoogleTest suites" ON)
option(ATOM_BUILD_BENCHMARKS "Build the Google Benchmark binary" ON)

# Every dependency is a Debian 12 package (deploy/install-deps.sh).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(absl CONFIG REQUIRED)
find_package(box2d 2.4 CONFIG REQUIRED)
find_package(Protobuf REQUIRED)          # module mode: provides protobuf_generate
find_package(gRPC CONFIG REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(Threads REQUIRED)

# Shared warning set for our own targets.
add_library(atom_warnings INTERFACE)
target_compile_options(atom_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-unused-parameter)

add_subdirectory(proto)
add_subdirectory(atom)
add_subdirectory(env)
add_subdirectory(server)
add_subdirectory(clients)

if(ATOM_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ATOM_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
