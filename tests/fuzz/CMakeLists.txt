# libFuzzer targets (clang; preset asan-ci, which compiles the whole tree with
# -fsanitize=address,undefined,fuzzer-no-link). Each target links -fsanitize=fuzzer and gets a
# short ctest run over its seed corpus (labels fuzz, asan-ci); long runs: ./run fuzz SECONDS.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "ATOM_BUILD_FUZZ needs clang (libFuzzer): use the asan-ci preset")
endif()

# Seconds of each fuzz target's ctest run (CI); the corpus is copied to a scratch folder so
# that the run never writes into the repository.
set(ATOM_FUZZ_CI_SECONDS 45 CACHE STRING "Seconds per fuzz target in the ctest run")

# The seed corpus generator (not a fuzz target: a normal program).
add_executable(fuzz_make_seeds make_seeds.cc)
set_target_properties(fuzz_make_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
target_link_libraries(fuzz_make_seeds PRIVATE atom_server atom_client atom_warnings)

foreach(target scenario requests)
  set(name fuzz_${target})
  add_executable(${name} ${name}.cc)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE atom_server atom_warnings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(tests-asan-ci ${name})
  add_test(NAME ${name}_ci
    COMMAND ${CMAKE_COMMAND} -E env
            ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
            ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh $<TARGET_FILE:${name}> ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target}
            ${CMAKE_CURRENT_BINARY_DIR}/${target} ${ATOM_FUZZ_CI_SECONDS})
  set_tests_properties(${name}_ci PROPERTIES LABELS "fuzz;asan-ci" TIMEOUT 300)
endforeach()

# Reproducers of crashes the fuzzers found (tests/fuzz/crashes/<target>-<what>): each is
# replayed by its target, so a fixed crash stays fixed. They are not seeds: the fuzz runs
# above never read them.
foreach(target scenario requests)
  file(GLOB crashes CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/crashes/${target}-*)
  if(crashes)
    add_test(NAME fuzz_${target}_crashes COMMAND fuzz_${target} ${crashes})
    set_tests_properties(fuzz_${target}_crashes PROPERTIES LABELS "fuzz;asan-ci" TIMEOUT 120
      ENVIRONMENT "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
  endif()
endforeach()
