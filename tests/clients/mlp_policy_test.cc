// atom-bench's mlp policy (clients/bench/mlp_policy.h): the forward pass against torch, the
// refusal of malformed weights, the closed loop with it, and its prediction-augmented input
// laid out exactly as the vector env lays out its observations.
#include "clients/bench/mlp_policy.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "atom/predictors.h"
#include "clients/bench/experiment.h"
#include "clients/bench/policies.h"
#include "env/scenario_loader.h"
#include "env/vector_env.h"

namespace atom::bench {
namespace {

// A 3 → 4 (tanh) → 3 (relu) → 2 network. Generated with torch 1.13 in float64:
//   torch.manual_seed(7); net = Sequential(Linear(3,4), Tanh(), Linear(4,3), ReLU(), Linear(3,2)).double()
//   every parameter rounded to 3 decimals; mean [0.5,-1,2], std [2,0.5,1.5], clip 3, scale 0.6;
//   y = 0.6·tanh(net(clamp((x − mean)/std, −3, 3)))
constexpr char kTinyNet[] = R"({"format": "atom-gym-mlp-policy", "version": 1, "scenario": "", "predictor": "",
 "prediction_horizon": 0, "base_observation_size": 3, "input_size": 3, "obs_mean": [0.5, -1.0, 2.0],
 "obs_std": [2.0, 0.5, 1.5], "obs_clip": 3.0, "layers": [
 {"weight": [[0.04, -0.348, 0.184], [0.181, -0.309, -0.087], [-0.338, 0.15, -0.156], [0.406, 0.41, 0.059]],
  "bias": [-0.246, -0.339, -0.063, -0.162], "activation": "tanh"},
 {"weight": [[0.22, -0.427, 0.47, -0.392], [0.383, -0.087, 0.257, 0.195], [0.021, 0.093, 0.38, 0.129]],
  "bias": [0.265, -0.387, 0.356], "activation": "relu"},
 {"weight": [[0.199, 0.146, 0.08], [0.281, 0.53, -0.128]], "bias": [-0.322, -0.145], "activation": "none"}],
 "action_scale": 0.6})";

struct Case {
  std::vector<float> x;
  double vx, vy;
};
// torch's outputs for these inputs (the last one saturates the clip on two inputs).
const Case kTorchCases[] = {
    {{0.0f, 0.0f, 0.0f}, -0.1147389850856679, -0.052431039861294736},
    {{1.25f, -0.75f, 3.5f}, -0.15464187076932498, -0.071828981152570109},
    {{-4.0f, 2.0f, 1.0f}, -0.067454197798683321, 0.005092503786285423},
    {{100.0f, -100.0f, 2.0f}, -0.18337070470925129, -0.09230487608579438},
};

TEST(MlpForward, MatchesTorch) {
  const MlpWeights w = ParseMlpWeights(kTinyNet).value();
  ASSERT_EQ(w.layers.size(), 3u);
  for (const Case& c : kTorchCases) {
    const Vec2 y = MlpForward(w, c.x).value();
    EXPECT_NEAR(y.x(), c.vx, 1e-12);
    EXPECT_NEAR(y.y(), c.vy, 1e-12);
  }
  EXPECT_FALSE(MlpForward(w, std::vector<float>{1.0f, 2.0f}).ok());
  EXPECT_FALSE(MlpForward(w, std::vector<float>{1.0f, NAN, 2.0f}).ok());
}

// The tiny net with one edit applied; the error must name the field.
void ExpectRefused(const std::function<void(nlohmann::json&)>& edit, const std::string& message) {
  nlohmann::json doc = nlohmann::json::parse(kTinyNet);
  edit(doc);
  absl::StatusOr<MlpWeights> w = ParseMlpWeights(doc.dump());
  ASSERT_FALSE(w.ok()) << message;
  EXPECT_EQ(w.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(w.status().message().find(message), std::string::npos) << w.status().message();
}

TEST(MlpWeights, MalformedFilesAreRefusedWithAClearError) {
  EXPECT_NE(ParseMlpWeights("{\"format\": ").status().message().find("not valid JSON"), std::string::npos);
  EXPECT_NE(ParseMlpWeights("[1, 2]").status().message().find("expected an object"), std::string::npos);
  ExpectRefused([](auto& d) { d["format"] = "onnx"; }, "format: 'onnx', need 'atom-gym-mlp-policy'");
  ExpectRefused([](auto& d) { d["version"] = 2; }, "version: 2 is outside 1..1");
  ExpectRefused([](auto& d) { d.erase("obs_std"); }, "obs_std: missing");
  ExpectRefused([](auto& d) { d["obs_mean"].push_back(1.0); }, "obs_mean: 4 values, need 3");
  ExpectRefused([](auto& d) { d["obs_std"][1] = 0.0; }, "obs_std[1]: must be > 0");
  ExpectRefused([](auto& d) { d["obs_mean"][2] = nullptr; }, "obs_mean[2]: expected a number, got null");
  ExpectRefused([](auto& d) { d["layers"][1]["weight"][2].push_back(0.5); },
                "layers[1].weight[2]: 5 columns, need 4 (the previous layer's outputs)");
  ExpectRefused(
      [](auto& d) {
        d["layers"][0]["weight"][0] = {1.0, 2.0};
      },
      "layers[0].weight[0]: 2 columns, need 3 (input_size)");
  ExpectRefused([](auto& d) { d["layers"][2]["bias"] = {0.0}; }, "layers[2].bias: 1 values, need 2");
  ExpectRefused([](auto& d) { d["layers"][0]["activation"] = "gelu"; }, "layers[0].activation: 'gelu'");
  ExpectRefused([](auto& d) { d["layers"].erase(2); }, "the last layer has 3 outputs, need 2");
  ExpectRefused([](auto& d) { d["layers"] = nlohmann::json::array(); }, "layers: need an array of 1..16");
  ExpectRefused([](auto& d) { d["prediction_horizon"] = 5; }, "prediction_horizon: 5 with predictor ''");
  ExpectRefused([](auto& d) { d["input_size"] = 7; }, "input_size: 7 does not fit");
  ExpectRefused([](auto& d) { d["action_scale"] = -1.0; }, "action_scale: must be > 0");
  // Python's json.dumps writes NaN as a bare NaN, which is not JSON.
  std::string with_nan = kTinyNet;
  with_nan.replace(with_nan.find("-0.246"), 6, "NaN");
  EXPECT_NE(ParseMlpWeights(with_nan).status().message().find("not valid JSON"), std::string::npos);

  absl::StatusOr<MlpWeights> missing = LoadMlpWeights("/nonexistent/policy.json");
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(missing.status().message().find("/nonexistent/policy.json"), std::string::npos);
  // Through atom-bench's planner names.
  const env::ScenarioSpec exchange = env::LoadScenario("exchange").value();
  const SceneSpec scene = env::Env::Create(exchange)->MakeScene(10);
  EXPECT_EQ(MakePolicy("mlp:/nonexistent/policy.json", exchange, scene).status().code(), absl::StatusCode::kNotFound);
}

std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::filesystem::path path = std::filesystem::path(::testing::TempDir()) / name;
  std::ofstream(path) << text;
  return path.string();
}

// One linear layer with zero weights: the action is scale·tanh(bias), whatever the input.
nlohmann::json ConstantPolicy(const std::string& scenario, int base, const std::string& predictor, int horizon,
                              int input, double bx, double by) {
  nlohmann::json doc{{"format", "atom-gym-mlp-policy"},
                     {"version", 1},
                     {"scenario", scenario},
                     {"predictor", predictor},
                     {"prediction_horizon", horizon},
                     {"base_observation_size", base},
                     {"input_size", input},
                     {"obs_mean", std::vector<double>(input, 0.0)},
                     {"obs_std", std::vector<double>(input, 1.0)},
                     {"obs_clip", 10.0},
                     {"action_scale", 1.0}};
  doc["layers"] =
      nlohmann::json::array({{{"weight", std::vector<std::vector<double>>(2, std::vector<double>(input, 0.0))},
                              {"bias", {bx, by}},
                              {"activation", "none"}}});
  return doc;
}

TEST(MlpPolicy, RunsEveryRoundOfTheClosedLoopWithoutAPredictor) {
  // exchange: 2 agents, observation 3 + 16. Straight at −x at 1 m/s (tanh(20) = 1 in double).
  const std::string path = WriteTemp("west.json", ConstantPolicy("exchange", 19, "", 0, 19, -20.0, 0.0).dump());
  ExperimentConfig config;
  config.scenarios = {"exchange"};
  config.predictors = {"none"};
  config.planner = "mlp:" + path;
  const std::vector<RunResult> runs = RunExperiment(config, {}).value();
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].labels.planner, "mlp");
  ASSERT_EQ(runs[0].rounds.size(), 8u);
  for (const RoundResult& r : runs[0].rounds) {
    ASSERT_FALSE(r.commands.empty());
    for (const Vec2& c : r.commands) {
      EXPECT_NEAR(c.x(), -1.0, 1e-12);
      EXPECT_NEAR(c.y(), 0.0, 1e-12);
    }
    EXPECT_TRUE(r.metrics.time_to_goal.reached) << "round " << r.round + 1;
  }
  // sampling_mpc still insists on a predictor.
  config.planner = "sampling_mpc";
  EXPECT_EQ(RunExperiment(config, {}).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(MlpPolicy, RefusesAnEnvItWasNotTrainedFor) {
  env::Env env = env::Env::Create(env::LoadScenario("exchange").value()).value();
  MlpPolicy other(ParseMlpWeights(ConstantPolicy("doorway", 19, "", 0, 19, 0, 0).dump()).value());
  absl::StatusOr<RoundResult> r = RunRound(env, 0, 1, nullptr, other);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(r.status().message().find("trained on scenario 'doorway', not 'exchange'"), std::string::npos)
      << r.status().message();

  MlpPolicy wider(ParseMlpWeights(ConstantPolicy("", 27, "", 0, 27, 0, 0).dump()).value());
  r = RunRound(env, 0, 1, nullptr, wider);
  EXPECT_NE(r.status().message().find("the env's observation has 19 values, the weights expect 27"), std::string::npos)
      << r.status().message();

  // Trained with cv predictions over 3 knots (2·3·1 more inputs): needs the predictor.
  MlpPolicy predictive(ParseMlpWeights(ConstantPolicy("exchange", 19, "cv", 3, 25, 0, 0).dump()).value());
  r = RunRound(env, 0, 1, nullptr, predictive);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(r.status().message().find("trained with 'cv' predictions over 3 knots"), std::string::npos)
      << r.status().message();
}

// Records every input the policy assembles.
class RecordingMlp : public MlpPolicy {
 public:
  using MlpPolicy::MlpPolicy;
  absl::StatusOr<Vec2> Act(const env::EnvSpec& spec, const env::Observation& observation,
                           const Prediction* prediction) override {
    std::vector<float> input;
    if (absl::Status s = AssembleInput(spec, observation, prediction, &input); !s.ok()) return s;
    inputs.push_back(input);
    return MlpPolicy::Act(spec, observation, prediction);
  }
  std::vector<std::vector<float>> inputs;
};

TEST(MlpPolicy, PredictionBlockIsTheVectorEnvsObservationLayout) {
  const int horizon = 4;
  const env::ScenarioSpec scenario = env::LoadScenario("doorway").value();  // walls: sf/cv differ from trivial
  for (const std::string kind : {"cv", "sf"}) {
    SCOPED_TRACE(kind);
    env::Env env = env::Env::Create(scenario).value();
    std::unique_ptr<Predictor> predictor = MakePredictor(kind, env.MakeScene(horizon), {}).value();
    const int base = env.Spec().observation_size, input = base + 2 * horizon;
    RecordingMlp policy(
        ParseMlpWeights(ConstantPolicy("doorway", base, kind, horizon, input, 0.3, 0.1).dump()).value());
    const std::uint64_t seed = 5;
    const RoundResult round = RunRound(env, 0, seed, predictor.get(), policy).value();
    ASSERT_EQ(policy.inputs.size(), round.commands.size());

    env::VectorEnvOptions options;
    options.num_envs = 1;
    options.predictor = kind;
    options.prediction_horizon = horizon;
    env::VectorEnv vector = env::VectorEnv::Create(scenario, options).value();
    const env::VectorBatch* batch = vector.Reset(seed).value();
    ASSERT_EQ(batch->observation_size, input);
    for (size_t k = 0; k < policy.inputs.size(); ++k) {
      const std::vector<float> row(batch->observations.begin(), batch->observations.begin() + input);
      ASSERT_EQ(row, policy.inputs[k]) << "knot " << k;
      const std::vector<double> action{std::tanh(0.3), std::tanh(0.1)};  // the policy's, before any safety stop
      batch = vector.Step(action).value();
    }
  }
}

}  // namespace
}  // namespace atom::bench
