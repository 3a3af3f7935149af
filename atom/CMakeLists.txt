# Two libraries, both pure C++ + Eigen (+ absl for Status); neither knows Box2D or gRPC.
#
# atom_api (AtomGym::api): the value types and interfaces every layer shares, and what a client
# needs to talk to atomd: types, obstacle geometry, the Predictor interface and scene/observation
# validation, the Planner interface with its problem and parameter types. No predictor, planner
# or solver code. The headers of PredictorConfig (predictors.h) still declare the algorithms'
# parameter structs (AtomPredictorParams holds IlqSolverParams, ...): declarations only.
add_library(atom_api
  types.cc
  geometry.cc
  predictor.cc
  planner_api.cc
  solve_status.cc
)
target_include_directories(atom_api PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(atom_api
  PUBLIC Eigen3::Eigen absl::status absl::statusor absl::strings absl::str_format absl::span absl::function_ref
  PRIVATE $<BUILD_INTERFACE:atom_warnings>)

# atom_algorithms (AtomGym::algorithms): the predictors (AToM and its game solver, the static game, CV,
# SF), the UKF, the sampling MPC planner, navigation, metrics and the cost model.
add_library(atom_algorithms
  metrics.cc
  dynamics.cc
  navigation.cc
  game_costs.cc
  lq_game.cc
  ilq_game_solver.cc
  thread_pool.cc
  atom_predictor.cc
  local_games.cc
  predictors.cc
  ukf.cc
  social_force.cc
  cv_predictor.cc
  sf_predictor.cc
  planner.cc
  cost_model.cc
)
target_include_directories(atom_algorithms PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(atom_algorithms
  PUBLIC atom_api Eigen3::Eigen absl::status absl::statusor absl::strings absl::str_format absl::span
         absl::function_ref
  PRIVATE $<BUILD_INTERFACE:atom_warnings> Threads::Threads)

set_target_properties(atom_api PROPERTIES EXPORT_NAME api)
set_target_properties(atom_algorithms PROPERTIES EXPORT_NAME algorithms)
add_library(AtomGym::api ALIAS atom_api)
add_library(AtomGym::algorithms ALIAS atom_algorithms)
