# atom-bridge: feeds observed trajectories (ETH/UCY/CSV files, a live tracker's JSON lines) into
# PredictorService and writes predictions as JSON lines. The library holds everything but main.
add_library(atom_bridge_lib
  bridge.cc
  frame_source.cc
  json_frame.cc
  log.cc
  observation_builder.cc
  output.cc
  reconnecting_predictor.cc
)
target_include_directories(atom_bridge_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(atom_bridge_lib
  PUBLIC atom_api atom_client atom_pedestrian_data absl::status absl::statusor absl::time
  PRIVATE atom_warnings nlohmann_json::nlohmann_json absl::strings absl::str_format)

add_executable(atom-bridge main.cc)
target_link_libraries(atom-bridge PRIVATE atom_bridge_lib atom_warnings CLI11::CLI11 absl::strings)
