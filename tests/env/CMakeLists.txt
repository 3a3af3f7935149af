# tests for env/
atom_add_test(scenario_test scenario_test.cc LIBS atom_env)
atom_add_test(scripted_path_test scripted_path_test.cc LIBS atom_env)
atom_add_test(env_test env_test.cc LIBS atom_env)
atom_add_test(doorway_test doorway_test.cc LIBS atom_env)
atom_add_test(env_alloc_test env_alloc_test.cc LIBS atom_env)
atom_add_test(render_test render_test.cc LIBS atom_render PkgConfig::CAIRO)
atom_add_test(vector_env_test vector_env_test.cc LIBS atom_env)
atom_add_test(vector_env_alloc_test vector_env_alloc_test.cc LIBS atom_env)
