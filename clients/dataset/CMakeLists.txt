# atom_pedestrian_data: recorded pedestrian data (ETH/UCY SGAN text, CSV) as value types; what
# atom-bridge reads its files with (no algorithms).
add_library(atom_pedestrian_data pedestrian_data.cc)
target_include_directories(atom_pedestrian_data PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(atom_pedestrian_data
  PUBLIC atom_api absl::status absl::statusor absl::strings absl::span
  PRIVATE atom_warnings absl::str_format)

# atom_dataset: the standard benchmark windows and the open-loop ADE/FDE evaluator over those
# data; used by atom-bench --dataset.
add_library(atom_dataset dataset_eval.cc)
target_include_directories(atom_dataset PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(atom_dataset
  PUBLIC atom_algorithms atom_pedestrian_data absl::status absl::statusor absl::strings absl::span
  PRIVATE atom_warnings absl::str_format Threads::Threads)
