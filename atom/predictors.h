// The predictor registry: one entry per kind, holding what the kind is, what it needs and how
// it is built. Everything that depends on the kind (the server's admission and memory estimate,
// the benchmark's metrics, the tools' flag checks) reads the entry, never the name.
//   atom         game + UKF over θ (atom_predictor.h)
//   game_static  the same game with θ frozen at its prior (the ablation)
//   cv           constant velocity
//   sf           Helbing–Molnár social force towards the known goals
// A fifth kind: its Predictor class, and one entry in Predictors() (predictors.cc).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "atom/atom_predictor.h"
#include "atom/cost_model.h"
#include "atom/predictor.h"
#include "atom/sf_predictor.h"

namespace atom {

struct PredictorConfig {
  AtomPredictorParams atom;  // atom and game_static (adapt is set from the kind)
  SfPredictorParams sf;
};

struct PredictorEntry {
  std::string kind;
  std::string summary;           // one line, for help texts
  bool has_theta = false;        // reports θ and its covariance (Prediction::theta_mean, theta_cov)
  bool adapts_theta = false;     // filters θ online from the observations
  bool robot_is_belief = false;  // the robot's predicted path is the humans' belief of it (belief ADE)
  bool goal_driven = false;      // its predictions head for the scene's goals
  // Builds a predictor for `scene` (validating both).
  absl::StatusOr<std::unique_ptr<Predictor>> (*make)(const SceneSpec& scene, const PredictorConfig& config) = nullptr;
  // Bytes a session of this kind holds: what the server reserves before it creates one.
  std::int64_t (*session_bytes)(const SceneSpec& scene, const PredictorConfig& config) = nullptr;
  // Kinds whose Observe solves dynamic games: the cost of one Observe (the server's admission,
  // lanes and deadline). Null for kinds whose Observe is cheap (well under a millisecond).
  ObserveCost (*observe_cost)(const SceneSpec& scene, const PredictorConfig& config) = nullptr;
};

// Every built-in kind, in the order help texts list them.
const std::vector<PredictorEntry>& Predictors();
// The entry of `kind`; InvalidArgument naming the known kinds if there is none.
absl::StatusOr<const PredictorEntry*> FindPredictor(std::string_view kind);
// The kinds of Predictors(), in order.
const std::vector<std::string>& PredictorKinds();

absl::StatusOr<std::unique_ptr<Predictor>> MakePredictor(std::string_view kind, const SceneSpec& scene,
                                                         const PredictorConfig& config = {});

}  // namespace atom
