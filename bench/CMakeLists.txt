# atom_benchmarks: Google Benchmark micro-benchmarks (release build; results in README.md).
add_executable(atom_benchmarks benchmarks_main.cc
  env_benchmarks.cc
  game_benchmarks.cc
  planner_benchmarks.cc)
target_link_libraries(atom_benchmarks PRIVATE atom_algorithms benchmark::benchmark atom_warnings)
target_link_libraries(atom_benchmarks PRIVATE atom_env atom_bench_lib)
# BM_RpcStep, BM_RpcObserve: atomd over loopback (server and client in-process).
target_sources(atom_benchmarks PRIVATE rpc_benchmarks.cc)
target_link_libraries(atom_benchmarks PRIVATE atom_server atom_client)
