# atom_dataset: recorded pedestrian data (ETH/UCY SGAN text, CSV), the standard benchmark
# windows and the open-loop ADE/FDE evaluator; used by atom-bench --dataset and atom-bridge.
add_library(atom_dataset
  pedestrian_data.cc
  dataset_eval.cc
)
target_include_directories(atom_dataset PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(atom_dataset
  PUBLIC atom absl::status absl::statusor absl::strings absl::span
  PRIVATE atom_warnings absl::str_format Threads::Threads)
