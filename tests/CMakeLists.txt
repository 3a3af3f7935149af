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
option(ATOM_BUILD_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; preset asan-ci)" OFF)
set(ATOM_SHARED_DIR "${atom_shared_default}" CACHE PATH "Path to the shared reference folder")
if(NOT EXISTS "${ATOM_SHARED_DIR}/golden")
  message(WARNING "ATOM_SHARED_DIR=${ATOM_SHARED_DIR} has no golden/: oracle tests will fail")
endif()

add_library(atom_testing INTERFACE)
target_include_directories(atom_testing INTERFACE ${PROJECT_SOURCE_DIR})
target_compile_definitions(atom_testing INTERFACE
  ATOM_SHARED_DIR="${ATOM_SHARED_DIR}" ATOM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(atom_testing INTERFACE GTest::gtest GTest::gmock GTest::gtest_main nlohmann_json::nlohmann_json)

# ctest labels (ctest -L / -LE), which the sanitizer presets select by:
#   atom, env, server, clients   the folder of the test (every test has one)
#   grpc        the test runs a real in-process atomd (links atom_server): the server, its
#               registry and worker pool, and the C++ clients over loopback
#   python      the Python client's pytest files (atomd as a subprocess)
#   release     checks of the release build itself (deploy_check: the image's ldd rule)
#   fuzz        short libFuzzer runs over the seed corpus (tests/fuzz, ATOM_BUILD_FUZZ=ON)
#   asan-ci     what CI runs under AddressSanitizer+UBSan (preset asan-ci): env, server and
#               C++ client-library suites, the fuzz runs
#   tsan-ci     what CI runs under ThreadSanitizer (preset tsan-ci): the concurrency pieces
#               without gRPC (ATOM_TSAN_CI: worker pool, registry, request ids, log budget,
#               the thread pool, the vector env's threads). Debian's gRPC is not built with TSan, so TSan cannot
#               see the ordering of its hand-offs between our workers and its threads:
#               server_lifecycle_test alone gave 474 reports, 423 with gRPC's callback frames in
#               the stack. The RPC suites run under TSan only with an instrumented gRPC, which
#               Debian does not package (preset tsan runs them anyway, for inspection)
# The CI labels leave out, to fit the sanitizer builds into CI's time (the full sanitizer
# presets asan and tsan still run them):
#   ATOM_SANITIZER_CI_SKIP  tests needing atom-bench, atom-bridge or the atom-bench library
#                           (bench_server_test, bench_cli_test, bridge_test,
#                           closed_loop_client_test), Cairo
#                           drawing (render_test; server_render_test draws over RPC), and the
#                           allocation-count tests (env_alloc_test, vector_env_alloc_test: they
#                           count allocations, memory safety of the same steps is env_test's),
#                           and server_deadline_test (its bounds are wall time of one solver
#                           iteration, which a sanitizer build on a loaded machine stretches
#                           3–10×: 2.9 to 8 s against 2.6 s measured here)
set(ATOM_SANITIZER_CI_SKIP bench_server_test bench_cli_test bridge_test closed_loop_client_test render_test
    env_alloc_test vector_env_alloc_test server_deadline_test)
set(ATOM_TSAN_CI vector_env_test server_units_test worker_pool_test registry_test thread_pool_test)
# Build targets per label: `cmake --build --preset asan-ci --target tests-asan-ci` builds only
# the test binaries (and what they run) that `ctest -L asan-ci` runs.
foreach(label atom env server clients grpc asan-ci tsan-ci)
  add_custom_target(tests-${label})
endforeach()

# The fixture scenarios (tests/env/fixtures/*.textproto): every test binary of tests/env,
# tests/server and tests/clients has them in its built-in set beside env/scenarios (so what
# iterates over BuiltinScenarioNames, in-process servers' ListScenarios included, runs on them
# too). Processes the tests start (atomd, atom-bench) have only the real built-in set.
file(GLOB ATOM_FIXTURE_SCENARIOS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/env/fixtures/*.textproto)

# atom_add_test(NAME src... [LIBS lib...] [LABELS label...]): one GoogleTest executable, each
# TEST a ctest case, labelled as above (plus LABELS).
function(atom_add_test name)
  cmake_parse_arguments(ARG "" "" "LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  target_link_libraries(${name} PRIVATE atom_testing atom_warnings ${ARG_LIBS})
  get_filename_component(folder "${CMAKE_CURRENT_SOURCE_DIR}" NAME)
  if(folder STREQUAL "env" OR folder STREQUAL "server" OR folder STREQUAL "clients")
    target_link_libraries(${name} PRIVATE atom_env)
    atom_embed_scenarios(${name} ${ATOM_FIXTURE_SCENARIOS})
  endif()
  set(labels ${folder} ${ARG_LABELS})
  if("atom_server" IN_LIST ARG_LIBS)
    list(APPEND labels grpc)
  endif()
  if(NOT name IN_LIST ATOM_SANITIZER_CI_SKIP)
    if("grpc" IN_LIST labels OR folder STREQUAL "server" OR folder STREQUAL "env")
      list(APPEND labels asan-ci)
    endif()
    if(name IN_LIST ATOM_TSAN_CI)
      list(APPEND labels tsan-ci)
    endif()
  endif()
  list(REMOVE_DUPLICATES labels)
  foreach(label IN LISTS labels)
    if(TARGET tests-${label})
      add_dependencies(tests-${label} ${name})
    endif()
  endforeach()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
  # gtest_discover_tests(PROPERTIES) flattens a list value (LABELS a;b would set a property
  # "b"), so the labels go on through a ctest include file read after the discovered tests:
  # it labels every test of ${name}_TESTS, the list the discovery script defines.
  set(label_file "${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake")
  file(WRITE "${label_file}"
    "if(DEFINED ${name}_TESTS)\n  set_tests_properties(\${${name}_TESTS} PROPERTIES LABELS \"${labels}\")\nendif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${label_file}")
endfunction()

add_subdirectory(atom)
add_subdirectory(env)
add_subdirectory(server)
add_subdirectory(clients)
add_subdirectory(install)  # the installed package, used by a downstream project (label install)
if(ATOM_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()

# Every C++ source is clang-formatted (.clang-format; ./run format rewrites them).
add_test(NAME format_check COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/lint/format_check.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(format_check PROPERTIES LABELS lint)
# The layers of the README's Layout section, on the #include lines.
add_test(NAME layering_check COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/lint/layering_check.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(layering_check PROPERTIES LABELS lint)
