# Two libraries, both pure C++ + Eigen (+ absl for Status); neither knows Box2D or gRPC.
#
# atom_api: the value types and interfaces every layer shares, and what a client
# needs to talk to atomd: types, obstacle geometry, the Predictor interface and scene/observation
# validation, the Planner interface with its problem and parameter types. No predictor, planner
# or solver code. The headers of PredictorConfig (predictors.h) still declare the algorithms'
# parameter structs (AtomPredictorParams holds IlqSolverParams, ...): declarations only.
add_library(atom_api
  types.cc
  geometry.cc
  predictor.cc
  planner_api.cc
)
target_include_directories(atom_api PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(atom_api
  PUBLIC Eigen3::Eigen absl::status absl::statusor absl::strings absl::str_format absl::span absl::function_ref
  PRIVATE atom_warnings)

# atom: the predictors (AToM and its game solver, the static game, CV,
# SF), the UKF, the sampling MPC planner, navigation, metrics and the cost model.
add_library(atom
  metrics.cc
  dynamics.cc
  navigation.cc
  game_costs.cc
  lq_game.cc
  ilq_game_solver.cc
  thread_pool.cc
  atom_predictor.cc
  predictors.cc
  ukf.cc
  social_force.cc
  cv_predictor.cc
  sf_predictor.cc
  planner.cc
  cost_model.cc
)
target_include_directories(atom PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(atom
  PUBLIC atom_api Eigen3::Eigen absl::status absl::statusor absl::strings absl::str_format absl::span
         absl::function_ref
  PRIVATE atom_warnings Threads::Threads)
