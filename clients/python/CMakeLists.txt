# The Python client atom_gym runs from the source tree (clients/python on PYTHONPATH); only its
# gRPC stubs are generated, at build time, into ${CMAKE_BINARY_DIR}/python:
#
#   python/atom/v1/{scenario,env,predictor,planner}_pb2.py, *_pb2_grpc.py   (import atom.v1.*)
#   python/atom_gym_health/v1/health_pb2.py, health_pb2_grpc.py            (grpc.health.v1)
#
# The health protocol is generated under the module path atom_gym_health (protoc's
# virtual=disk import mapping) because its own path, grpc/health/v1, would collide with the
# grpc package itself. atom_gym finds the directory through $ATOM_GYM_PROTO_DIR, else
# <source>/build/release/python (clients/python/atom_gym/_proto.py).
set(ATOM_PYTHON_STUB_DIR ${CMAKE_BINARY_DIR}/python CACHE INTERNAL "Generated Python stubs of atom_gym")

find_program(ATOM_PROTOC protoc PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
find_program(ATOM_GRPC_PYTHON_PLUGIN grpc_python_plugin PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)

set(proto_root ${PROJECT_SOURCE_DIR}/proto)
set(atom_protos scenario env predictor planner)
set(stub_outputs
  ${ATOM_PYTHON_STUB_DIR}/atom/__init__.py
  ${ATOM_PYTHON_STUB_DIR}/atom/v1/__init__.py
  ${ATOM_PYTHON_STUB_DIR}/atom_gym_health/__init__.py
  ${ATOM_PYTHON_STUB_DIR}/atom_gym_health/v1/__init__.py
  ${ATOM_PYTHON_STUB_DIR}/atom_gym_health/v1/health_pb2.py
  ${ATOM_PYTHON_STUB_DIR}/atom_gym_health/v1/health_pb2_grpc.py)
set(proto_inputs ${proto_root}/grpc/health/v1/health.proto)
set(proto_args)
foreach(name IN LISTS atom_protos)
  list(APPEND stub_outputs ${ATOM_PYTHON_STUB_DIR}/atom/v1/${name}_pb2.py
                           ${ATOM_PYTHON_STUB_DIR}/atom/v1/${name}_pb2_grpc.py)
  list(APPEND proto_inputs ${proto_root}/atom/v1/${name}.proto)
  list(APPEND proto_args atom/v1/${name}.proto)
endforeach()

set(plugin_args --plugin=protoc-gen-grpc_python=${ATOM_GRPC_PYTHON_PLUGIN}
                --python_out=${ATOM_PYTHON_STUB_DIR} --grpc_python_out=${ATOM_PYTHON_STUB_DIR})
add_custom_command(
  OUTPUT ${stub_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${ATOM_PYTHON_STUB_DIR}/atom/v1
          ${ATOM_PYTHON_STUB_DIR}/atom_gym_health/v1
  COMMAND ${ATOM_PROTOC} -I${proto_root} ${plugin_args} ${proto_args}
  COMMAND ${ATOM_PROTOC} -Iatom_gym_health/v1=${proto_root}/grpc/health/v1 ${plugin_args}
          atom_gym_health/v1/health.proto
  # Regular packages (not namespace packages): they win over the repository's C++ atom/ folder
  # when Python runs from the source root.
  COMMAND ${CMAKE_COMMAND} -E touch ${ATOM_PYTHON_STUB_DIR}/atom/__init__.py
          ${ATOM_PYTHON_STUB_DIR}/atom/v1/__init__.py ${ATOM_PYTHON_STUB_DIR}/atom_gym_health/__init__.py
          ${ATOM_PYTHON_STUB_DIR}/atom_gym_health/v1/__init__.py
  DEPENDS ${proto_inputs}
  COMMENT "Generating the Python gRPC stubs of atom_gym in ${ATOM_PYTHON_STUB_DIR}"
  VERBATIM)
add_custom_target(atom_python_stubs ALL DEPENDS ${stub_outputs})

# The built-in scenarios' names, one per line in listing order (${ATOM_PYTHON_STUB_DIR}/
# builtin_scenarios.txt), as atom-bench --list-scenarios prints them from env's registry: the
# Gymnasium ids of atom_gym.registration (its test checks them against atomd's ListScenarios).
set(scenario_list ${ATOM_PYTHON_STUB_DIR}/builtin_scenarios.txt)
add_custom_command(
  OUTPUT ${scenario_list}
  COMMAND ${CMAKE_COMMAND} -DBENCH=$<TARGET_FILE:atom-bench> -DOUTPUT=${scenario_list}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/list_scenarios.cmake
  DEPENDS atom-bench ${CMAKE_CURRENT_SOURCE_DIR}/list_scenarios.cmake
  COMMENT "Listing the built-in scenarios for atom_gym"
  VERBATIM)
add_custom_target(atom_python_scenarios ALL DEPENDS ${scenario_list})
