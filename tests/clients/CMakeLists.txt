# tests for clients/
atom_add_test(dataset_test dataset_test.cc LIBS atom_dataset)
atom_add_test(bench_test bench_test.cc LIBS atom_bench_lib)
atom_add_test(bench_min_dist_test bench_min_dist_test.cc LIBS atom_bench_lib)
# The real-data benchmark's constant-velocity paths for people who hardly move (--extrapolate-below).
atom_add_test(slow_people_test slow_people_test.cc LIBS atom_bench_lib)
# atom-bench with noisy scripted humans (--human-noise): seeds, intervals, the claims on them.
atom_add_test(bench_noise_test bench_noise_test.cc LIBS atom_bench_lib)
# summary.json's Student-t intervals against tabulated quantiles.
atom_add_test(summary_test summary_test.cc LIBS atom_bench_lib)
# atom-bench's mlp policy (a PPO policy exported by clients/python/examples/train_ppo.py).
atom_add_test(mlp_policy_test mlp_policy_test.cc LIBS atom_bench_lib)
# The C++ client library against a real loopback server (in-process atomd on port 0).
atom_add_test(env_client_test env_client_test.cc LIBS atom_server atom_client)
atom_add_test(predictor_client_test predictor_client_test.cc LIBS atom_server atom_client)
atom_add_test(planner_client_test planner_client_test.cc LIBS atom_server atom_client)
atom_add_test(atom_client_errors_test atom_client_errors_test.cc LIBS atom_server atom_client)
atom_add_test(closed_loop_client_test closed_loop_client_test.cc LIBS atom_server atom_client atom_bench_lib)
# The Python client atom_gym (clients/python): pytest with Debian's /usr/bin/python3, one ctest
# per test file, each against a real atomd the tests start on a free port. atomd and the stubs
# (atom_python_stubs) are part of ALL.
foreach(suite env spaces predictor planner errors registration vector_env train_ppo wire retries)
  add_test(NAME python_${suite}_test
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider
            ${PROJECT_SOURCE_DIR}/clients/python/tests/test_${suite}.py)
  set_tests_properties(python_${suite}_test PROPERTIES TIMEOUT 300 ENVIRONMENT
    "ATOM_GYM_ATOMD=$<TARGET_FILE:atomd>;ATOM_GYM_PROTO_DIR=${ATOM_PYTHON_STUB_DIR};PYTHONPATH=${PROJECT_SOURCE_DIR}/clients/python;PYTHONDONTWRITEBYTECODE=1")
endforeach()
# The PredictorService compliance suite (clients/python/atom_gym/compliance) against atomd, every
# kind its ListPredictors offers; and the external-predictor path: the Python PredictorService of
# clients/python/examples/external_predictor.py passes the same suite and is driven by atom-bench
# (--predictor-server, atomd serving env and planner) and atom-bridge.
add_test(NAME python_compliance_atomd_test
  COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider
          ${PROJECT_SOURCE_DIR}/clients/python/tests/test_compliance_atomd.py)
add_test(NAME python_external_predictor_test
  COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider
          ${PROJECT_SOURCE_DIR}/clients/python/tests/test_external_predictor.py)
foreach(suite compliance_atomd external_predictor)
  set_tests_properties(python_${suite}_test PROPERTIES TIMEOUT 300 LABELS "clients;python" ENVIRONMENT
    "ATOM_GYM_ATOMD=$<TARGET_FILE:atomd>;ATOM_GYM_BENCH=$<TARGET_FILE:atom-bench>;ATOM_GYM_BRIDGE=$<TARGET_FILE:atom-bridge>;ATOM_GYM_PROTO_DIR=${ATOM_PYTHON_STUB_DIR};PYTHONPATH=${PROJECT_SOURCE_DIR}/clients/python;PYTHONDONTWRITEBYTECODE=1")
endforeach()
# clients/bench/loso.py (leave-one-scene-out choice on ETH/UCY) with the real atom-bench.
add_test(NAME loso_test COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/loso_test.py)
set_tests_properties(loso_test PROPERTIES TIMEOUT 600 LABELS clients ENVIRONMENT
  "ATOM_BENCH=$<TARGET_FILE:atom-bench>;ATOM_ETHUCY=${ATOM_SHARED_DIR}/data/ethucy;LOSO=${PROJECT_SOURCE_DIR}/clients/bench/loso.py;PYTHONDONTWRITEBYTECODE=1")
# atom-bridge (clients/bridge) as a subprocess against an in-process atomd on port 0.
atom_add_test(bridge_test bridge_test.cc LIBS atom_server atom_client)
target_compile_definitions(bridge_test PRIVATE ATOM_BRIDGE_PATH="$<TARGET_FILE:atom-bridge>")
add_dependencies(bridge_test atom-bridge)
# atom-bench --server (library path and the real binary against a loopback atomd) and --render.
atom_add_test(bench_server_test bench_server_test.cc LIBS atom_server atom_client atom_bench_remote)
target_compile_definitions(bench_server_test PRIVATE ATOM_BENCH_PATH="$<TARGET_FILE:atom-bench>")
add_dependencies(bench_server_test atom-bench)
# atom-bench's command line as a subprocess: the plot script without a shell, the output folder's
# set rule (manifest, staging, leftovers), stdout errors, flag ranges (issue 12 items 17–19).
atom_add_test(bench_cli_test bench_cli_test.cc LIBS absl::strings)
target_compile_definitions(bench_cli_test PRIVATE ATOM_BENCH_PATH="$<TARGET_FILE:atom-bench>")
add_dependencies(bench_cli_test atom-bench)
# atom-health's command line: --timeout's range, stdout errors (issue 12 item 19).
atom_add_test(health_cli_test health_cli_test.cc LIBS atom_server atom_client)
target_compile_definitions(health_cli_test PRIVATE ATOM_HEALTH_PATH="$<TARGET_FILE:atom-health>")
add_dependencies(health_cli_test atom-health)
# Labels (tests/CMakeLists.txt).
foreach(suite env spaces predictor planner errors registration vector_env train_ppo wire retries)
  set_tests_properties(python_${suite}_test PROPERTIES LABELS "clients;python")
endforeach()
