# atom-bench: the in-process benchmark driver (closed loop, metrics, output files).
add_library(atom_bench_lib
  closed_loop.cc
  output.cc
)
target_include_directories(atom_bench_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(atom_bench_lib
  PUBLIC atom atom_env absl::status absl::statusor
  PRIVATE atom_warnings absl::strings absl::str_format nlohmann_json::nlohmann_json)

add_executable(atom-bench main.cc)
target_link_libraries(atom-bench PRIVATE atom_bench_lib atom_warnings CLI11::CLI11 absl::strings absl::str_format)
