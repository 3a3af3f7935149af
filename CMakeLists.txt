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

# Install and export: `cmake --install build/release --prefix P` gives a package that a
# downstream project finds with find_package(AtomGym) (deploy/cmake/AtomGymConfig.cmake.in lists
# the targets; tests/install builds such a project). Headers keep their include paths
# ("atom/types.h", "env/env.h", "clients/cpp/env_client.h", generated "atom/v1/env.pb.h")
# under P/include/atom_gym.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(ATOM_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/atom_gym)
set(ATOM_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/AtomGym)
set(ATOM_EXPORTED_LIBRARIES
  atom_api atom_env_api atom_algorithms atom_env atom_render atom_scenario_proto atom_messages_proto atom_services_proto
  atom_proto_convert atom_client atom_server)
foreach(target IN LISTS ATOM_EXPORTED_LIBRARIES)
  target_include_directories(${target} INTERFACE $<INSTALL_INTERFACE:${ATOM_INSTALL_INCLUDEDIR}>)
endforeach()
install(TARGETS ${ATOM_EXPORTED_LIBRARIES} EXPORT AtomGymTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT development)
install(TARGETS atomd atom-health atom-bridge RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
foreach(dir atom env server clients/cpp proto/convert)
  install(DIRECTORY ${dir}/ DESTINATION ${ATOM_INSTALL_INCLUDEDIR}/${dir} COMPONENT development
    FILES_MATCHING PATTERN "*.h" PATTERN "scenarios" EXCLUDE)
endforeach()
install(DIRECTORY proto/atom proto/grpc ${PROJECT_BINARY_DIR}/proto/atom ${PROJECT_BINARY_DIR}/proto/grpc
  DESTINATION ${ATOM_INSTALL_INCLUDEDIR} COMPONENT development
  FILES_MATCHING PATTERN "*.pb.h" PATTERN "*.proto")
install(EXPORT AtomGymTargets NAMESPACE AtomGym:: DESTINATION ${ATOM_INSTALL_CMAKEDIR} COMPONENT development)
configure_package_config_file(deploy/cmake/AtomGymConfig.cmake.in ${PROJECT_BINARY_DIR}/AtomGymConfig.cmake
  INSTALL_DESTINATION ${ATOM_INSTALL_CMAKEDIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/AtomGymConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)  # 0.x: a minor version may break the API
install(FILES ${PROJECT_BINARY_DIR}/AtomGymConfig.cmake ${PROJECT_BINARY_DIR}/AtomGymConfigVersion.cmake
  DESTINATION ${ATOM_INSTALL_CMAKEDIR} COMPONENT development)

if(ATOM_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ATOM_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
