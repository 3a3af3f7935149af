// atom-bench --dataset: prediction alone on real pedestrians (ETH/UCY, the standard 8 → 12
// protocol of clients/dataset), per scene and the 5-scene mean, written to dataset_metrics.csv.
//
// Goals. CV needs none. The goal-driven predictors (atom, game_static, sf) are run once per goal
// source: `heading` (no oracle: 10 m ahead along the last observed velocity) and `track_end` (an
// ORACLE: where the person leaves the scene — like the true goals the paper fed MemoNet).
//
// Real-data settings (the paper's priors describe a robot encounter, not a crowd): θ prior
// v_max 1.2 m/s, d 0.8 m by default (--prior-vmax, --prior-distance; σ 0.5, 0.4); a person standing still at the last
// observation is predicted to keep standing (SF: preferred speed 0 below 0.1 m/s; the game: θ's v_max still applies,
// the goal does not move a standing person's heading goal), unless --extrapolate-below gives them constant velocity.
// The game predictors see the target person and its 3 nearest neighbours (the UKF's cost grows with the square of the
// agent count); CV and SF see up to 16 people.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace atom::bench {

// Returns the process exit status (0 ok, 1 run error, 2 bad arguments).
struct DatasetPrior {
  double v_max = 1.2;               // m/s
  double preferred_distance = 0.8;  // m
  // --local-games K > 0: the game predictors see whole windows (up to 64 people) through local
  // games with K neighbours (AtomPredictorParams::local_game_neighbours) instead of sub-scenes.
  int local_game_neighbours = 0;
  // AToM's UKF process noise per observation (AtomPredictorParams::process_sd): how fast θ̂ may
  // follow a person whose pace or spacing changes within the observed steps. Unset: the
  // library's defaults.
  std::optional<double> process_sd_vmax;      // m/s
  std::optional<double> process_sd_distance;  // m
  // C > 0: AToM's measurement noise per window from its observed tracks instead of the library's
  // fixed σ_p, σ_v: σ_p = max(C·r, kMinPositionNoise) with r the window's (or sub-scene's)
  // dataset::TrackRoughness, and σ_v = √2·σ_p/dt (a velocity is the difference of two positions).
  // A window where nobody walks keeps the fixed values. Unset or 0: the fixed values.
  std::optional<double> noise_from_tracks;
  // S > 0: the goal-driven predictors' paths of people slower than S m/s at the last
  // observation are constant-velocity ones (ConstantVelocityBelow, slow_people.h). 0: theirs.
  double extrapolate_below = 0.0;
};

// The floor of σ_p under --noise-from-tracks (m): a perfectly smooth window must not make the
// filter trust its measurements without limit.
inline constexpr double kMinPositionNoise = 0.005;

// dataset_metrics.csv is written into out_dir by the rule of output_dir.h (mode "dataset";
// `command` goes into the manifest). train_scenes: also the rows of EthUcyTrainOnly()'s
// recordings, after each predictor's mean row and never part of it.
int RunDatasetMode(const std::string& data_dir, const std::string& predictors, const std::string& goals,
                   int max_windows, int jobs, const DatasetPrior& prior, bool train_scenes, const std::string& out_dir,
                   const std::vector<std::string>& command);

}  // namespace atom::bench
