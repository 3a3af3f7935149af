# atom_client: the C++ client library of atomd (connection rules, EnvService / PredictorService /
# PlannerService clients, RemoteEnv, RemotePredictor, RemotePlanner), and the atom-health probe.
add_library(atom_client
  client_convert.cc
  connection.cc
  env_client.cc
  planner_client.cc
  predictor_client.cc
  vector_env_client.cc
)
# It links the API targets only: no Box2D, no predictor, planner or solver code (a program that
# also runs them in-process links AtomGym::algorithms / AtomGym::env itself).
target_include_directories(atom_client PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(atom_client
  PUBLIC atom_api atom_env_api atom_proto_convert atom_services_proto gRPC::grpc++ absl::status absl::statusor
         absl::time absl::strings
  PRIVATE $<BUILD_INTERFACE:atom_warnings> absl::str_format)
set_target_properties(atom_client PROPERTIES EXPORT_NAME client)
add_library(AtomGym::client ALIAS atom_client)

add_executable(atom-health atom_health_main.cc)
target_link_libraries(atom-health PRIVATE atom_client atom_warnings CLI11::CLI11)
