# cmake -DBENCH=<atom-bench> -DOUTPUT=<file> -P list_scenarios.cmake
# Writes `atom-bench --list-scenarios` into OUTPUT (only if it changed, so nothing rebuilds).
execute_process(COMMAND ${BENCH} --list-scenarios OUTPUT_VARIABLE names RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR names STREQUAL "")
  message(FATAL_ERROR "${BENCH} --list-scenarios failed (${rc})")
endif()
get_filename_component(dir "${OUTPUT}" DIRECTORY)
file(MAKE_DIRECTORY "${dir}")
file(WRITE "${OUTPUT}.tmp" "${names}")
file(COPY_FILE "${OUTPUT}.tmp" "${OUTPUT}" ONLY_IF_DIFFERENT)
file(REMOVE "${OUTPUT}.tmp")
