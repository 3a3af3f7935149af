include(GoogleTest)

# Where the shared reference folder (golden oracles, datasets) lives: $ATOM_SHARED_DIR, else
# ../shared beside the checkout (CI's layout), else /work/shared (a clone made elsewhere).
if(DEFINED ENV{ATOM_SHARED_DIR})
  set(atom_shared_default "$ENV{ATOM_SHARED_DIR}")
elseif(EXISTS "${PROJECT_SOURCE_DIR}/../shared/golden")
  get_filename_component(atom_shared_default "${PROJECT_SOURCE_DIR}/../shared" ABSOLUTE)
else()
  set(atom_shared_default "/work/shared")
endif()
set(ATOM_SHARED_DIR "${atom_shared_default}" CACHE PATH "Path to the shared reference folder")
if(NOT EXISTS "${ATOM_SHARED_DIR}/golden")
  message(WARNING "ATOM_SHARED_DIR=${ATOM_SHARED_DIR} has no golden/: oracle tests will fail")
endif()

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
