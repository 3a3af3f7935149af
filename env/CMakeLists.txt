# env: the simulated world (Box2D), scenarios, behaviour models, the gym-style Env.
# Knows nothing of gRPC; the scenario proto is converted to plain structs in the loader.

# The built-in scenarios: every file of env/scenarios, embedded into the library (binaries work
# from any directory). A new file is picked up at the next build (CONFIGURE_DEPENDS); the
# listing order is the files' list_order field, not the glob's.
file(GLOB ATOM_SCENARIO_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/*.textproto)
set(ATOM_BUILTIN_SCENARIOS_CC ${CMAKE_CURRENT_BINARY_DIR}/builtin_scenarios.cc)
add_custom_command(
  OUTPUT ${ATOM_BUILTIN_SCENARIOS_CC}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${ATOM_BUILTIN_SCENARIOS_CC} "-DINPUTS=${ATOM_SCENARIO_FILES}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_files.cmake
  DEPENDS ${ATOM_SCENARIO_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_files.cmake
  COMMENT "Embedding the built-in scenarios"
  VERBATIM)

# atom_embed_scenarios(TARGET file.textproto...): the files join the built-in set of TARGET's
# process (named by their stems, listed by their list_order like the others), e.g. the tests'
# fixture scenarios (tests/CMakeLists.txt). TARGET must be an executable linking atom_env.
set(ATOM_EMBED_FILES_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/embed_files.cmake CACHE INTERNAL "")
function(atom_embed_scenarios target)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/${target}_scenarios.cc)
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DOUTPUT=${out} "-DINPUTS=${ARGN}" -DREGISTER=ON -P ${ATOM_EMBED_FILES_SCRIPT}
    DEPENDS ${ARGN} ${ATOM_EMBED_FILES_SCRIPT}
    COMMENT "Embedding extra scenarios into ${target}"
    VERBATIM)
  target_sources(${target} PRIVATE ${out})
endfunction()

# atom_env_api (AtomGym::env_api): header-only, the env's value types and interfaces that a client
# of EnvService needs without the simulator: EnvSpec, Observation, StepInfo, ResetInfo,
# EnvInterface (env.h), the scenario's value types (scenario.h), VectorBatch and
# VectorEnvOptions (vector_env.h). Those headers also declare Env and VectorEnv, whose code is
# atom_env's.
add_library(atom_env_api INTERFACE)
target_include_directories(atom_env_api INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(atom_env_api INTERFACE atom_api absl::status absl::statusor absl::span)

# atom_env (AtomGym::env): the simulator.
add_library(atom_env
  behavior.cc
  env.cc
  physics_world.cc
  scenario.cc
  scenario_loader.cc
  scripted_path.cc
  vector_env.cc
  ${ATOM_BUILTIN_SCENARIOS_CC}
)
target_include_directories(atom_env PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(atom_env
  PUBLIC atom_env_api atom_algorithms atom_scenario_proto box2d::box2d absl::status absl::statusor absl::span
  PRIVATE $<BUILD_INTERFACE:atom_warnings> absl::strings absl::str_format)
set_target_properties(atom_env_api PROPERTIES EXPORT_NAME env_api)
set_target_properties(atom_env PROPERTIES EXPORT_NAME env)
add_library(AtomGym::env_api ALIAS atom_env_api)
add_library(AtomGym::env ALIAS atom_env)

# Frames (env/render.h): Cairo via pkg-config, kept out of atom_env so the core env does not
# need it.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET GLOBAL cairo)  # GLOBAL: tests link it too
add_library(atom_render render.cc)
target_include_directories(atom_render PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(atom_render
  PUBLIC atom_env absl::status absl::statusor
  PRIVATE $<BUILD_INTERFACE:atom_warnings> PkgConfig::CAIRO absl::strings absl::str_format)
set_target_properties(atom_render PROPERTIES EXPORT_NAME render)
add_library(AtomGym::render ALIAS atom_render)
