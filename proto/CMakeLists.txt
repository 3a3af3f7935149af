# proto: the public contract, package atom.v1.
#
# Generated code lands in ${CMAKE_CURRENT_BINARY_DIR} mirroring the import path, so a message
# defined in proto/atom/v1/foo.proto is included as "atom/v1/foo.pb.h" and imported by other
# protos as "atom/v1/foo.proto".
#
# atom_proto_library(NAME PROTOS file... [DEPS target...]): one static library of generated
# message code. The gRPC stubs are a separate target (atom_services_proto, below) over the
# message library, so that code which only converts messages does not link gRPC.
#
# Installed (root CMakeLists.txt), the generated headers keep these paths under the package's
# include directory.
function(atom_proto_library name)
  cmake_parse_arguments(ARG "" "" "PROTOS;DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_PROTOS})
  protobuf_generate(TARGET ${name} LANGUAGE cpp
    IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
    PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
  target_include_directories(${name} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}>)
  target_link_libraries(${name} PUBLIC protobuf::libprotobuf ${ARG_DEPS})
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# Scenario schema only (no gRPC): used by env/ and by the server's EnvService.
atom_proto_library(atom_scenario_proto PROTOS atom/v1/scenario.proto)

# Messages of the services (EnvService, PredictorService, PlannerService) and of the standard
# grpc.health.v1 protocol, without gRPC: what the conversion library (convert/) needs.
atom_proto_library(atom_messages_proto
  PROTOS atom/v1/predictor.proto atom/v1/env.proto atom/v1/planner.proto grpc/health/v1/health.proto
  DEPS atom_scenario_proto)
# The generated headers include scenario.pb.h: generate it first.
add_dependencies(atom_messages_proto atom_scenario_proto)

# The gRPC stubs (*.grpc.pb.h/.cc) of those services (client stubs for atom-health and the
# tests; the server side of health is gRPC's built-in service), over atom_messages_proto.
add_library(atom_services_proto STATIC
  atom/v1/predictor.proto
  atom/v1/env.proto
  atom/v1/planner.proto
  grpc/health/v1/health.proto)
protobuf_generate(TARGET atom_services_proto LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(atom_services_proto PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}>)
target_link_libraries(atom_services_proto PUBLIC atom_messages_proto protobuf::libprotobuf gRPC::grpc++)
# The stubs include the messages' *.pb.h: generate them first.
add_dependencies(atom_services_proto atom_messages_proto)
set_target_properties(atom_services_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)
set_target_properties(atom_scenario_proto PROPERTIES EXPORT_NAME scenario_proto)
set_target_properties(atom_messages_proto PROPERTIES EXPORT_NAME messages_proto)
set_target_properties(atom_services_proto PROPERTIES EXPORT_NAME services_proto)
add_library(AtomGym::scenario_proto ALIAS atom_scenario_proto)
add_library(AtomGym::messages_proto ALIAS atom_messages_proto)
add_library(AtomGym::services_proto ALIAS atom_services_proto)

# The one conversion library between these messages and the value types of atom/ and env/.
add_subdirectory(convert)
