# tests for server/: integration tests over a real loopback server on port 0 (in-process via
# server/atom_server.h, and the real atomd binary as a subprocess), plus the conversions.
atom_add_test(server_rpc_test server_rpc_test.cc LIBS atom_server atom_client)
atom_add_test(server_bad_input_test server_bad_input_test.cc LIBS atom_server atom_client)
atom_add_test(server_render_test server_render_test.cc LIBS atom_server atom_client)
atom_add_test(server_concurrency_test server_concurrency_test.cc LIBS atom_server atom_client)
atom_add_test(server_lifecycle_test server_lifecycle_test.cc LIBS atom_server atom_client)
atom_add_test(server_security_test server_security_test.cc LIBS atom_server atom_client)
atom_add_test(atomd_binary_test atomd_binary_test.cc LIBS atom_client)
target_compile_definitions(atomd_binary_test PRIVATE
  ATOMD_PATH="$<TARGET_FILE:atomd>" ATOM_HEALTH_PATH="$<TARGET_FILE:atom-health>")
add_dependencies(atomd_binary_test atomd atom-health)
atom_add_test(server_convert_test server_convert_test.cc LIBS atom_server atom_client)
atom_add_test(server_env_spec_test server_env_spec_test.cc LIBS atom_server atom_client)
atom_add_test(server_vector_test server_vector_test.cc LIBS atom_server atom_client)
# deploy/: what can be checked without Docker or a cluster (Dockerfile vs ./run, runtime
# libraries vs ldd, compose and Kubernetes manifests).
add_test(NAME deploy_check
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/deploy_check.py --root ${PROJECT_SOURCE_DIR}
          --binaries $<TARGET_FILE:atomd> $<TARGET_FILE:atom-health> $<TARGET_FILE:atom-bench>)
# Mutation fuzzing of every request type (seeded: the same requests every run).
atom_add_test(server_fuzz_test server_fuzz_test.cc LIBS atom_server atom_client)
atom_add_test(server_hardening_test server_hardening_test.cc LIBS atom_server atom_client)
# Labels (tests/CMakeLists.txt): deploy_check checks the release build's binaries, so the
# sanitizer presets leave it out (-LE release).
set_tests_properties(deploy_check PROPERTIES LABELS "server;release")
atom_add_test(server_units_test server_units_test.cc LIBS atom_server)
# The worker pool and the registry on their own (no gRPC server): order, drain, capacity, expiry.
atom_add_test(worker_pool_test worker_pool_test.cc LIBS atom_server)
atom_add_test(registry_test registry_test.cc LIBS atom_server)
# Budgets are deadlines: the Observe budget, client deadlines and shutdown reach the solver.
atom_add_test(server_deadline_test server_deadline_test.cc LIBS atom_server atom_client)
target_compile_definitions(server_deadline_test PRIVATE ATOMD_PATH="$<TARGET_FILE:atomd>")
add_dependencies(server_deadline_test atomd)
