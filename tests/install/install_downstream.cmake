# install_downstream_test (cmake -P): fails unless
#  1. `cmake --install BUILD_DIR --prefix WORK_DIR/prefix` succeeds and the installed package
#     files name no path of the source or build tree;
#  2. downstream/ configures with CMAKE_PREFIX_PATH = that prefix alone (find_package(AtomGym)),
#     builds, and its four programs run and report success (embedded_server serves on a free
#     loopback port);
#  3. AtomGym::client's declared link closure holds neither AtomGym::algorithms, AtomGym::env nor
#     box2d::box2d (downstream/CMakeLists.txt), and client_only, which links it alone, needs no
#     Box2D library and holds no symbol of the game solver, the predictors, the planner or the
#     simulator;
#  4. AtomGym::proto_convert's declared link closure holds no gRPC either, and convert_only, which
#     links it alone, needs no gRPC library.
foreach(var BUILD_DIR SOURCE_DIR DOWNSTREAM_DIR WORK_DIR GENERATOR CXX_COMPILER C_COMPILER)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "install_downstream.cmake: -D${var}=... missing")
  endif()
endforeach()

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
  set(run_output "${out}" PARENT_SCOPE)
endfunction()

set(prefix ${WORK_DIR}/prefix)
file(REMOVE_RECURSE ${WORK_DIR})
run("cmake --install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})

file(GLOB_RECURSE package_files ${prefix}/*/cmake/AtomGym/*.cmake)
if(NOT package_files)
  message(FATAL_ERROR "no AtomGym package files installed under ${prefix}")
endif()
foreach(file IN LISTS package_files)
  file(READ ${file} text)
  foreach(tree ${SOURCE_DIR} ${BUILD_DIR})
    string(FIND "${text}" "${tree}/" at)
    if(NOT at EQUAL -1)
      message(FATAL_ERROR "${file} names a path of ${tree}: the package would not work elsewhere")
    endif()
  endforeach()
endforeach()

run("configuring downstream" ${CMAKE_COMMAND} -S ${DOWNSTREAM_DIR} -B ${WORK_DIR}/build -G ${GENERATOR}
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=${CXX_COMPILER} -DCMAKE_C_COMPILER=${C_COMPILER}
    -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF)
string(REGEX MATCH "AtomGym::client links: [^\n]*" closure "${run_output}")
message(STATUS "${closure}")
run("building downstream" ${CMAKE_COMMAND} --build ${WORK_DIR}/build)
foreach(program downstream embedded_server client_only convert_only)
  run("running ${program}" ${WORK_DIR}/build/${program})
  if(NOT run_output MATCHES "${program}: ok")
    message(FATAL_ERROR "${program} did not report success:\n${run_output}")
  endif()
  message(STATUS "${run_output}")
endforeach()

run("readelf client_only" readelf -d ${WORK_DIR}/build/client_only)
if(run_output MATCHES "box2d")
  message(FATAL_ERROR "client_only (AtomGym::client alone) needs Box2D:\n${run_output}")
endif()
run("nm client_only" nm -C ${WORK_DIR}/build/client_only)
foreach(symbol "atom::IlqGameSolver::" "atom::AtomPredictor::" "atom::MakePredictor" "atom::SamplingMpcPlanner::"
               "atom::env::Env::" "b2World::")
  string(FIND "${run_output}" "${symbol}" at)
  if(NOT at EQUAL -1)
    message(FATAL_ERROR "client_only (AtomGym::client alone) holds ${symbol}: the client target is not light")
  endif()
endforeach()
run("readelf convert_only" readelf -d ${WORK_DIR}/build/convert_only)
if(run_output MATCHES "grpc|box2d")
  message(FATAL_ERROR "convert_only (AtomGym::proto_convert alone) needs gRPC or Box2D:\n${run_output}")
endif()
