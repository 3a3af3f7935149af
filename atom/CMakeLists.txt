# atom: the algorithms. Pure C++ + Eigen (+ absl for Status); knows nothing of Box2D or gRPC.
add_library(atom
  types.cc
  geometry.cc
  predictor.cc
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
  PUBLIC Eigen3::Eigen absl::status absl::statusor absl::strings absl::str_format absl::span absl::function_ref
  PRIVATE atom_warnings Threads::Threads)
