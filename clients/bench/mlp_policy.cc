#include "clients/bench/mlp_policy.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"

namespace atom::bench {
namespace {

using nlohmann::json;

absl::Status Bad(const std::string& field, const std::string& why) {
  return absl::InvalidArgumentError(absl::StrCat("mlp weights: ", field, ": ", why));
}

// A finite number.
absl::Status ReadNumber(const json& j, const std::string& field, double* out) {
  if (!j.is_number()) return Bad(field, absl::StrCat("expected a number, got ", j.type_name()));
  *out = j.get<double>();
  if (!std::isfinite(*out)) return Bad(field, "not finite");
  return absl::OkStatus();
}

absl::Status ReadVector(const json& j, const std::string& field, size_t size, std::vector<double>* out) {
  if (!j.is_array()) return Bad(field, absl::StrCat("expected an array, got ", j.type_name()));
  if (j.size() != size) return Bad(field, absl::StrCat(j.size(), " values, need ", size));
  out->resize(size);
  for (size_t i = 0; i < size; ++i) {
    // nlohmann stores NaN/Inf written by Python's json (NaN, Infinity) as a parse error, and
    // null for what other writers emit: both refused here.
    if (absl::Status s = ReadNumber(j[i], absl::StrCat(field, "[", i, "]"), &(*out)[i]); !s.ok()) return s;
  }
  return absl::OkStatus();
}

absl::Status ReadInt(const json& object, const char* key, int min, int max, int* out) {
  if (!object.contains(key)) return Bad(key, "missing");
  const json& j = object[key];
  if (!j.is_number_integer()) return Bad(key, absl::StrCat("expected an integer, got ", j.type_name()));
  const std::int64_t v = j.get<std::int64_t>();
  if (v < min || v > max) return Bad(key, absl::StrCat(v, " is outside ", min, "..", max));
  *out = static_cast<int>(v);
  return absl::OkStatus();
}

absl::Status ReadString(const json& object, const char* key, std::string* out) {
  if (!object.contains(key)) return Bad(key, "missing");
  if (!object[key].is_string()) return Bad(key, absl::StrCat("expected a string, got ", object[key].type_name()));
  *out = object[key].get<std::string>();
  return absl::OkStatus();
}

constexpr int kMaxWidth = 4096;
constexpr int kMaxLayers = 16;

double Activate(MlpLayer::Activation a, double x) {
  switch (a) {
    case MlpLayer::Activation::kTanh:
      return std::tanh(x);
    case MlpLayer::Activation::kRelu:
      return x > 0.0 ? x : 0.0;
    case MlpLayer::Activation::kNone:
      break;
  }
  return x;
}

}  // namespace

absl::StatusOr<MlpWeights> ParseMlpWeights(std::string_view json_text) {
  json doc;
  try {
    doc = json::parse(json_text.begin(), json_text.end());
  } catch (const json::parse_error& e) {
    return absl::InvalidArgumentError(absl::StrCat("mlp weights: not valid JSON (", e.what(), ")"));
  }
  if (!doc.is_object()) return Bad("document", absl::StrCat("expected an object, got ", doc.type_name()));
  MlpWeights w;
  std::string format;
  if (absl::Status s = ReadString(doc, "format", &format); !s.ok()) return s;
  if (format != kMlpFormat) return Bad("format", absl::StrCat("'", format, "', need '", std::string(kMlpFormat), "'"));
  int version = 0;
  if (absl::Status s = ReadInt(doc, "version", 1, 1, &version); !s.ok()) return s;
  if (absl::Status s = ReadString(doc, "scenario", &w.scenario); !s.ok()) return s;
  if (absl::Status s = ReadString(doc, "predictor", &w.predictor); !s.ok()) return s;
  if (absl::Status s = ReadInt(doc, "prediction_horizon", 0, kMaxHorizon, &w.prediction_horizon); !s.ok()) return s;
  if (w.predictor.empty() != (w.prediction_horizon == 0)) {
    return Bad("prediction_horizon", absl::StrCat(w.prediction_horizon, " with predictor '", w.predictor,
                                                  "': need 0 without a predictor, 1.. with one"));
  }
  if (absl::Status s = ReadInt(doc, "base_observation_size", 1, 1 << 20, &w.base_observation_size); !s.ok()) return s;
  if (absl::Status s = ReadInt(doc, "input_size", 1, 1 << 20, &w.input_size); !s.ok()) return s;
  if (w.input_size < w.base_observation_size || (w.predictor.empty() && w.input_size != w.base_observation_size)) {
    return Bad("input_size", absl::StrCat(w.input_size, " does not fit base_observation_size ", w.base_observation_size,
                                          " and predictor '", w.predictor, "'"));
  }
  if (!doc.contains("obs_mean")) return Bad("obs_mean", "missing");
  if (absl::Status s = ReadVector(doc["obs_mean"], "obs_mean", w.input_size, &w.obs_mean); !s.ok()) return s;
  if (!doc.contains("obs_std")) return Bad("obs_std", "missing");
  if (absl::Status s = ReadVector(doc["obs_std"], "obs_std", w.input_size, &w.obs_std); !s.ok()) return s;
  for (size_t i = 0; i < w.obs_std.size(); ++i) {
    if (!(w.obs_std[i] > 0.0)) return Bad(absl::StrCat("obs_std[", i, "]"), "must be > 0");
  }
  if (!doc.contains("obs_clip")) return Bad("obs_clip", "missing");
  if (absl::Status s = ReadNumber(doc["obs_clip"], "obs_clip", &w.obs_clip); !s.ok()) return s;
  if (!(w.obs_clip > 0.0)) return Bad("obs_clip", "must be > 0");
  if (!doc.contains("action_scale")) return Bad("action_scale", "missing");
  if (absl::Status s = ReadNumber(doc["action_scale"], "action_scale", &w.action_scale); !s.ok()) return s;
  if (!(w.action_scale > 0.0)) return Bad("action_scale", "must be > 0");

  if (!doc.contains("layers")) return Bad("layers", "missing");
  const json& layers = doc["layers"];
  if (!layers.is_array() || layers.empty() || layers.size() > kMaxLayers) {
    return Bad("layers", absl::StrCat("need an array of 1..", kMaxLayers, " layers"));
  }
  int inputs = w.input_size;
  for (size_t l = 0; l < layers.size(); ++l) {
    const std::string f = absl::StrCat("layers[", l, "]");
    const json& layer = layers[l];
    if (!layer.is_object()) return Bad(f, "expected an object");
    if (!layer.contains("weight") || !layer["weight"].is_array() || layer["weight"].empty()) {
      return Bad(f + ".weight", "need a non-empty array of rows");
    }
    const json& rows = layer["weight"];
    if (rows.size() > kMaxWidth) return Bad(f + ".weight", absl::StrCat(rows.size(), " rows, at most ", kMaxWidth));
    MlpLayer out;
    out.inputs = inputs;
    out.outputs = static_cast<int>(rows.size());
    out.weight.reserve(static_cast<size_t>(out.inputs) * out.outputs);
    std::vector<double> row;
    for (size_t r = 0; r < rows.size(); ++r) {
      const std::string rf = absl::StrCat(f, ".weight[", r, "]");
      if (!rows[r].is_array()) return Bad(rf, "expected an array");
      if (static_cast<int>(rows[r].size()) != inputs) {
        return Bad(rf, absl::StrCat(rows[r].size(), " columns, need ", inputs,
                                    l == 0 ? " (input_size)" : " (the previous layer's outputs)"));
      }
      if (absl::Status s = ReadVector(rows[r], rf, inputs, &row); !s.ok()) return s;
      out.weight.insert(out.weight.end(), row.begin(), row.end());
    }
    if (!layer.contains("bias")) return Bad(f + ".bias", "missing");
    if (absl::Status s = ReadVector(layer["bias"], f + ".bias", out.outputs, &out.bias); !s.ok()) return s;
    std::string activation;
    if (!layer.contains("activation") || !layer["activation"].is_string()) {
      return Bad(f + ".activation", "need \"tanh\", \"relu\" or \"none\"");
    }
    activation = layer["activation"].get<std::string>();
    if (activation == "tanh") {
      out.activation = MlpLayer::Activation::kTanh;
    } else if (activation == "relu") {
      out.activation = MlpLayer::Activation::kRelu;
    } else if (activation == "none") {
      out.activation = MlpLayer::Activation::kNone;
    } else {
      return Bad(f + ".activation", absl::StrCat("'", activation, "', need tanh, relu or none"));
    }
    inputs = out.outputs;
    w.layers.push_back(std::move(out));
  }
  if (inputs != 2) return Bad("layers", absl::StrCat("the last layer has ", inputs, " outputs, need 2 (vx, vy)"));
  return w;
}

absl::StatusOr<MlpWeights> LoadMlpWeights(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("mlp weights: cannot read '", path, "'"));
  std::ostringstream text;
  text << in.rdbuf();
  absl::StatusOr<MlpWeights> w = ParseMlpWeights(text.str());
  if (!w.ok()) return absl::Status(w.status().code(), absl::StrCat(path, ": ", w.status().message()));
  return w;
}

absl::StatusOr<Vec2> MlpForward(const MlpWeights& weights, absl::Span<const float> input) {
  if (static_cast<int>(input.size()) != weights.input_size) {
    return absl::InvalidArgumentError(
        absl::StrCat("mlp: input of ", input.size(), " values, the network takes ", weights.input_size));
  }
  std::vector<double> z(input.size()), next;
  for (size_t i = 0; i < input.size(); ++i) {
    const double x = input[i];
    if (!std::isfinite(x)) return absl::InvalidArgumentError(absl::StrCat("mlp: input[", i, "] is not finite"));
    z[i] = std::clamp((x - weights.obs_mean[i]) / weights.obs_std[i], -weights.obs_clip, weights.obs_clip);
  }
  for (const MlpLayer& layer : weights.layers) {
    next.assign(layer.outputs, 0.0);
    for (int o = 0; o < layer.outputs; ++o) {
      const double* row = layer.weight.data() + static_cast<size_t>(o) * layer.inputs;
      double sum = layer.bias[o];
      for (int i = 0; i < layer.inputs; ++i) sum += row[i] * z[i];
      next[o] = Activate(layer.activation, sum);
    }
    z.swap(next);
  }
  return Vec2(weights.action_scale * std::tanh(z[0]), weights.action_scale * std::tanh(z[1]));
}

void MlpPolicy::BeginRound(const env::EnvSpec& spec, const env::Observation& first) {
  mismatch_ = absl::OkStatus();
  if (!weights_.scenario.empty() && weights_.scenario != spec.scenario) {
    mismatch_ = absl::FailedPreconditionError(
        absl::StrCat("mlp: the weights were trained on scenario '", weights_.scenario, "', not '", spec.scenario, "'"));
  } else if (spec.observation_size != weights_.base_observation_size) {
    mismatch_ =
        absl::FailedPreconditionError(absl::StrCat("mlp: the env's observation has ", spec.observation_size,
                                                   " values, the weights expect ", weights_.base_observation_size));
  }
}

absl::Status MlpPolicy::AssembleInput(const env::EnvSpec& spec, const env::Observation& observation,
                                      const Prediction* prediction, std::vector<float>* input) const {
  if (static_cast<int>(observation.flat.size()) != weights_.base_observation_size) {
    return absl::FailedPreconditionError(absl::StrCat("mlp: the observation has ", observation.flat.size(),
                                                      " values, the weights expect ", weights_.base_observation_size));
  }
  input->assign(observation.flat.begin(), observation.flat.end());
  const int horizon = weights_.prediction_horizon;
  if (horizon == 0) return absl::OkStatus();
  if (prediction == nullptr) {
    return absl::FailedPreconditionError(
        absl::StrCat("mlp: the policy was trained with '", weights_.predictor, "' predictions over ", horizon,
                     " knots: run it with that predictor (--predictors ", weights_.predictor, ")"));
  }
  const int agents = static_cast<int>(spec.agents.size());
  if (static_cast<int>(prediction->trajectories.size()) != agents) {
    return absl::FailedPreconditionError(
        absl::StrCat("mlp: the prediction has ", prediction->trajectories.size(), " agents, the env ", agents));
  }
  for (int h = 0; h < agents; ++h) {
    if (h == spec.robot) continue;
    const Path2& path = prediction->trajectories[h];
    if (static_cast<int>(path.size()) < horizon + 1) {
      return absl::FailedPreconditionError(
          absl::StrCat("mlp: the prediction covers ", static_cast<int>(path.size()) - 1,
                       " knots, the policy was trained on ", horizon, " (set --horizon ", horizon, ")"));
    }
    for (int k = 1; k <= horizon; ++k) {
      input->push_back(static_cast<float>(path[k].x()));
      input->push_back(static_cast<float>(path[k].y()));
    }
  }
  if (static_cast<int>(input->size()) != weights_.input_size) {
    return absl::FailedPreconditionError(absl::StrCat("mlp: the assembled input has ", input->size(),
                                                      " values, the weights expect ", weights_.input_size));
  }
  return absl::OkStatus();
}

absl::StatusOr<Vec2> MlpPolicy::Act(const env::EnvSpec& spec, const env::Observation& observation,
                                    const Prediction* prediction) {
  if (!mismatch_.ok()) return mismatch_;
  if (absl::Status s = AssembleInput(spec, observation, prediction, &input_); !s.ok()) return s;
  return MlpForward(weights_, input_);
}

std::string_view MlpWeightsPath(std::string_view planner) {
  constexpr std::string_view kPrefix = "mlp:";
  return planner.substr(0, kPrefix.size()) == kPrefix ? planner.substr(kPrefix.size()) : std::string_view();
}

}  // namespace atom::bench
