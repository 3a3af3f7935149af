// A trained MLP policy in atom-bench's closed loop: the deterministic mean action of a PPO
// policy exported by clients/python/examples/train_ppo.py as JSON.
//
// The weights file (format "atom-gym-mlp-policy", version 1):
//   {
//     "format": "atom-gym-mlp-policy", "version": 1,
//     "scenario": "exchange",            // the scenario it was trained on ("" = any)
//     "predictor": "",                   // "" or the vector env's predictor kind ("atom", "cv", ...)
//     "prediction_horizon": 0,           // H (0 without a predictor)
//     "base_observation_size": 19,       // 3 + 8·M, the env's flat observation (env/env.h)
//     "input_size": 19,                  // base + 2·H·(M−1)
//     "obs_mean": [...], "obs_std": [...],   // input_size each, std > 0
//     "obs_clip": 10.0,                  // normalised inputs are clamped to ±obs_clip
//     "layers": [ {"weight": [[...] × out], "bias": [... out], "activation": "tanh"|"relu"|"none"}, ... ],
//     "action_scale": 1.0                // the last layer has 2 outputs: action = scale·tanh(out)
//   }
// Forward pass (in double): z = clamp((x − mean) / std, ±clip); for each layer
// z = act(W z + b); action = action_scale · tanh(z). The env then clips the command to the
// robot's speed disc, exactly as during training.
//
// The input is the env's flat observation (Observation::flat, float) followed, when the policy
// was trained with prediction-augmented observations, by the closed loop's prediction laid out
// as the vector env lays it out (env/vector_env.h): for every human h in scenario order (the
// robot skipped), for k = 1..H, the predicted px, py at knot k, as float. The closed loop must
// then run with the same predictor and horizon (atom-bench picks them from the file).
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "clients/bench/closed_loop.h"

namespace atom::bench {

inline constexpr std::string_view kMlpFormat = "atom-gym-mlp-policy";

struct MlpLayer {
  enum class Activation { kNone, kTanh, kRelu };
  int inputs = 0, outputs = 0;
  std::vector<double> weight;  // [outputs × inputs], row-major (torch's Linear.weight)
  std::vector<double> bias;    // [outputs]
  Activation activation = Activation::kNone;
};

struct MlpWeights {
  std::string scenario;
  std::string predictor;
  int prediction_horizon = 0;
  int base_observation_size = 0;
  int input_size = 0;
  std::vector<double> obs_mean, obs_std;
  double obs_clip = 10.0;
  std::vector<MlpLayer> layers;
  double action_scale = 1.0;
};

// Parses and validates a weights document; errors say which field is wrong and why
// (InvalidArgument), e.g. "mlp weights: layers[1].weight: 3 columns, need 64 (the previous
// layer's outputs)".
absl::StatusOr<MlpWeights> ParseMlpWeights(std::string_view json_text);
// Reads and parses a file; NotFound if it cannot be read. Errors name the path.
absl::StatusOr<MlpWeights> LoadMlpWeights(const std::string& path);

// The deterministic action for one input row (size input_size).
absl::StatusOr<Vec2> MlpForward(const MlpWeights& weights, absl::Span<const float> input);

class MlpPolicy : public RobotPolicy {
 public:
  explicit MlpPolicy(MlpWeights weights) : weights_(std::move(weights)) {}
  std::string_view Name() const override { return "mlp"; }
  const MlpWeights& weights() const { return weights_; }
  // Refuses an env whose observation does not fit the network (size, scenario name).
  void BeginRound(const env::EnvSpec& spec, const env::Observation& first) override;
  absl::StatusOr<Vec2> Act(const env::EnvSpec& spec, const env::Observation& observation,
                           const Prediction* prediction) override;
  // The network's input at this knot: the flat observation, then the prediction block.
  absl::Status AssembleInput(const env::EnvSpec& spec, const env::Observation& observation,
                             const Prediction* prediction, std::vector<float>* input) const;

 private:
  MlpWeights weights_;
  std::vector<float> input_;
  absl::Status mismatch_;  // set by BeginRound when the env does not fit
};

// "mlp:FILE" → FILE, for the planner names of atom-bench (policies.h); "" if not an mlp name.
std::string_view MlpWeightsPath(std::string_view planner);

}  // namespace atom::bench
