# atom-bench: the benchmark driver (closed loop, metrics, summaries, the dataset mode).
add_library(atom_bench_lib
  closed_loop.cc
  experiment.cc
  output.cc
  output_dir.cc
  policies.cc
  mlp_policy.cc
  summary.cc
  dataset_mode.cc
  slow_people.cc
)
target_include_directories(atom_bench_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(atom_bench_lib
  PUBLIC atom_algorithms atom_env atom_dataset absl::status absl::statusor nlohmann_json::nlohmann_json
  PRIVATE atom_warnings absl::strings absl::str_format Threads::Threads)

# --server (atomd's services through clients/cpp) and --render (Cairo frames).
add_library(atom_bench_remote remote_parts.cc render_frames.cc)
target_link_libraries(atom_bench_remote PUBLIC atom_bench_lib atom_client atom_render PRIVATE atom_warnings absl::strings
  absl::str_format)

add_executable(atom-bench main.cc)
target_compile_definitions(atom-bench PRIVATE ATOM_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/plots.py")
target_link_libraries(atom-bench PRIVATE atom_bench_lib atom_bench_remote atom_warnings CLI11::CLI11 absl::strings absl::str_format)
