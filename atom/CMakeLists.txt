# atom: the algorithms. Pure C++ + Eigen (+ absl for Status); knows nothing of Box2D or gRPC.
add_library(atom
  types.cc
  geometry.cc
  predictor.cc
)
target_include_directories(atom PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(atom
  PUBLIC Eigen3::Eigen absl::status absl::statusor absl::strings absl::str_format absl::span
  PRIVATE atom_warnings Threads::Threads)
