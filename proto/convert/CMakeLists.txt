# atom_proto_convert (AtomGym::proto_convert): the conversions between the atom.v1 messages and
# the value types of atom/ and env/, both directions (convert.h). Protobuf messages and the API
# targets only: no gRPC, no Box2D, no solver code. The server validates around it; the C++
# client uses it as it is.
add_library(atom_proto_convert
  common.cc
  env.cc
  planner.cc
  predictor.cc
)
target_include_directories(atom_proto_convert PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(atom_proto_convert
  PUBLIC atom_api atom_env_api atom_messages_proto
  PRIVATE $<BUILD_INTERFACE:atom_warnings>)
set_target_properties(atom_proto_convert PROPERTIES EXPORT_NAME proto_convert)
add_library(AtomGym::proto_convert ALIAS atom_proto_convert)
