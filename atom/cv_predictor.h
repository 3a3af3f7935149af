// Constant-velocity baseline: every agent keeps its observed velocity.
//
//   trajectories[i][k] = p_i(t) + k·dt·v_i(t),  k = 0..horizon  (knot 0 = the observed position)
//
// v_i(t) is the velocity in the observation (docs/authors-code.md §1.8: p_{n−1} + i·v_{n−1}).
// Stateless apart from the observation counter; deterministic.
#pragma once

#include <memory>
#include <string_view>

#include "absl/status/statusor.h"
#include "atom/predictor.h"
#include "atom/types.h"

namespace atom {

// p + k·dt·v for k = 0..horizon.
Path2 ConstantVelocityPath(const AgentState& state, double dt, int horizon);

class CvPredictor final : public Predictor {
 public:
  // InvalidArgument if the scene does not pass ValidateScene.
  static absl::StatusOr<std::unique_ptr<CvPredictor>> Create(const SceneSpec& scene);

  std::string_view Kind() const override { return "cv"; }
  const SceneSpec& Scene() const override { return scene_; }
  void BeginRound() override { step_ = 0; }
  // InvalidArgument if obs fails ValidateObservation.
  absl::StatusOr<Prediction> Observe(const JointObservation& obs) override;

 private:
  explicit CvPredictor(const SceneSpec& scene) : scene_(scene) {}

  SceneSpec scene_;
  int step_ = 0;  // observations since BeginRound
};

}  // namespace atom
