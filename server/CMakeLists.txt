# server: gRPC adapters over env/ and atom/, sessions, limits, the atomd binary.
# The request checks around the conversion library (*_convert.cc, no gRPC) and the services are
# separate translation units so that the slow-to-compile gRPC code is split and rebuilt only
# when it changes.
add_library(atom_server
  atom_server.cc
  convert_common.cc
  env_convert.cc
  vector_convert.cc
  env_service.cc
  log.cc
  planner_convert.cc
  planner_service.cc
  predictor_convert.cc
  predictor_service.cc
  service_core.cc
  worker_pool.cc
)
target_include_directories(atom_server PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(atom_server
  PUBLIC atom_algorithms atom_env atom_render atom_proto_convert atom_services_proto gRPC::grpc++ absl::status absl::statusor
         absl::time
  PRIVATE $<BUILD_INTERFACE:atom_warnings> gRPC::grpc++_reflection nlohmann_json::nlohmann_json absl::strings
          absl::str_format absl::cleanup)
set_target_properties(atom_server PROPERTIES EXPORT_NAME server)
add_library(AtomGym::server ALIAS atom_server)

add_executable(atomd main.cc)
target_link_libraries(atomd PRIVATE atom_server atom_warnings CLI11::CLI11 absl::strings)
