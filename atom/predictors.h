// The predictor registry: one name per kind, one config struct for all of them.
//   atom         game + UKF over θ (atom_predictor.h)
//   game_static  the same game with θ frozen at its prior (the ablation)
//   cv           constant velocity
//   sf           Helbing–Molnár social force towards the known goals
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "atom/atom_predictor.h"
#include "atom/predictor.h"
#include "atom/sf_predictor.h"

namespace atom {

struct PredictorConfig {
  AtomPredictorParams atom;  // atom and game_static (adapt is set from the kind)
  SfPredictorParams sf;
};

const std::vector<std::string>& PredictorKinds();
absl::StatusOr<std::unique_ptr<Predictor>> MakePredictor(std::string_view kind, const SceneSpec& scene,
                                                         const PredictorConfig& config = {});

}  // namespace atom
