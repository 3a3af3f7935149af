// Social-force baseline: the humans are simulated with the Helbing–Molnár model
// (atom/social_force.h) from the observed joint state towards their known goals
// (SceneSpec::goals), with the scene's obstacles; the robot is NOT modelled: it is
// extrapolated at constant velocity (predictor.h's convention for predictors that do not
// model the robot), but it takes part in the simulation as a non-reactive agent, so the
// simulated humans do avoid the robot's extrapolated path.
//
//   agents(0) = observation;  agents(k+1) = SocialForceModel::Step(agents(k), dt, substeps)
//   trajectories[i][k] = position of agent i in agents(k), k = 0..horizon (knot 0 = observed)
//
// Preferred speed v0_i (desired speed; the model caps speed at max_speed_multiplier·v0_i):
// params.preferred_speeds[i] if given, else the observed speed |v_i| (socialforce's
// convention: v0 = the speed at the start of the simulation) when it is at least
// min_observed_speed, else default_preferred_speed (an agent standing still at the start of a
// round would otherwise never move). The leapfrog memory starts at zero on every Observe.
//
// Differences from the authors' baseline (PySocialForce with per-scenario tomls, docs/authors-code.md §1.8):
// PySocialForce implements Moussaïd-style desired/social/obstacle forces with an agent radius,
// per-scenario social/obstacle factors and one Euler step per 1 s, without oversampling; this
// is the original H&M 1995 potential of svenkreiss/socialforce (golden-tested) with 10
// leapfrog substeps per step. Agent radii are ignored (point pedestrians, as in H&M).
// Deterministic: the same scene and observation give bit-identical predictions.
#pragma once

#include <memory>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "atom/predictor.h"
#include "atom/social_force.h"
#include "atom/types.h"

namespace atom {

struct SfPredictorParams {
  // socialforce's defaults, plus arrival_radius 0.5 m so that predicted humans stop at their
  // goals (the scripted humans of the scenarios wait at theirs) instead of oscillating there.
  SocialForceParams model = [] {
    SocialForceParams p;
    p.arrival_radius = 0.5;
    return p;
  }();
  int substeps = 10;                     // leapfrog substeps per scene.dt (socialforce: 10 per 0.4 s)
  std::vector<double> preferred_speeds;  // per agent (robot entry unused); empty: the rule above
  double default_preferred_speed = 1.0;  // m/s
  double min_observed_speed = 0.1;       // m/s
};

class SfPredictor final : public Predictor {
 public:
  // InvalidArgument if the scene fails ValidateScene or a parameter is out of range.
  static absl::StatusOr<std::unique_ptr<SfPredictor>> Create(const SceneSpec& scene,
                                                             const SfPredictorParams& params = {});

  std::string_view Kind() const override { return "sf"; }
  const SceneSpec& Scene() const override { return scene_; }
  const SfPredictorParams& params() const { return params_; }
  void BeginRound() override { step_ = 0; }
  // InvalidArgument if obs fails ValidateObservation.
  absl::StatusOr<Prediction> Observe(const JointObservation& obs) override;

 private:
  SfPredictor(const SceneSpec& scene, const SfPredictorParams& params);

  SceneSpec scene_;
  SfPredictorParams params_;
  SocialForceModel model_;
  std::vector<SocialForceAgent> agents_;  // simulation state, sized once
  std::vector<Vec2> scratch_;
  int step_ = 0;
};

}  // namespace atom
