include(GoogleTest)

# Where ../shared (golden oracles, datasets) lives; CI has it at the same relative path.
set(ATOM_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "Path to the shared reference folder")

add_library(atom_testing INTERFACE)
target_include_directories(atom_testing INTERFACE ${PROJECT_SOURCE_DIR})
target_compile_definitions(atom_testing INTERFACE
  ATOM_SHARED_DIR="${ATOM_SHARED_DIR}" ATOM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(atom_testing INTERFACE GTest::gtest GTest::gmock GTest::gtest_main nlohmann_json::nlohmann_json)

# atom_add_test(NAME src... [LIBS lib...]): one GoogleTest executable, each TEST a ctest case.
function(atom_add_test name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  target_link_libraries(${name} PRIVATE atom_testing atom_warnings ${ARG_LIBS})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(atom)
add_subdirectory(env)
add_subdirectory(server)
add_subdirectory(clients)
