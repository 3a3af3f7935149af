#include "atom/predictors.h"

#include <algorithm>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "atom/cv_predictor.h"
#include "atom/dynamics.h"

namespace atom {
namespace {

template <typename T>
absl::StatusOr<std::unique_ptr<Predictor>> Upcast(absl::StatusOr<std::unique_ptr<T>> p) {
  if (!p.ok()) return p.status();
  return std::unique_ptr<Predictor>(*std::move(p));
}

AtomPredictorParams GameParams(const PredictorConfig& config, bool adapt) {
  AtomPredictorParams params = config.atom;
  params.adapt = adapt;
  return params;
}

std::int64_t GameSessionBytes(const SceneSpec& scene, const PredictorConfig& config, bool adapt) {
  return EstimateAtomSessionBytes(scene, GameParams(config, adapt));
}

// cv and sf: a few vectors per agent and knot.
std::int64_t LightSessionBytes(const SceneSpec& scene, const PredictorConfig&) {
  const std::int64_t n = scene.num_agents();
  return (64 << 10) + 64 * n * n * (scene.horizon + 1);
}

// atom and game_static: the same game, with θ filtered online (kAdapt) or frozen at its prior.
template <bool kAdapt>
PredictorEntry GameEntry(std::string kind, std::string summary) {
  return {
      .kind = std::move(kind),
      .summary = std::move(summary),
      .has_theta = true,
      .adapts_theta = kAdapt,
      .robot_is_belief = true,
      .goal_driven = true,
      .make = [](const SceneSpec& s,
                 const PredictorConfig& c) { return Upcast(AtomPredictor::Create(s, GameParams(c, kAdapt))); },
      .session_bytes = [](const SceneSpec& s, const PredictorConfig& c) { return GameSessionBytes(s, c, kAdapt); },
      .observe_cost = [](const SceneSpec& s,
                         const PredictorConfig& c) { return EstimateAtomObserveCost(s, GameParams(c, kAdapt)); },
  };
}

std::vector<PredictorEntry> MakeRegistry() {
  std::vector<PredictorEntry> r;
  r.push_back(
      GameEntry<true>("atom", "AToM: the human's game with theta = [max speed, preferred distance] filtered by a UKF"));
  r.push_back(GameEntry<false>("game_static", "the same game with theta frozen at its prior (the ablation)"));
  r.push_back({
      .kind = "cv",
      .summary = "constant velocity",
      .make = [](const SceneSpec& s, const PredictorConfig&) { return Upcast(CvPredictor::Create(s)); },
      .session_bytes = LightSessionBytes,
  });
  r.push_back({
      .kind = "sf",
      .summary = "Helbing-Molnar social force towards the known goals",
      .goal_driven = true,
      .make = [](const SceneSpec& s, const PredictorConfig& c) { return Upcast(SfPredictor::Create(s, c.sf)); },
      .session_bytes = LightSessionBytes,
  });
  return r;
}

}  // namespace

const std::vector<PredictorEntry>& Predictors() {
  static const std::vector<PredictorEntry> registry = MakeRegistry();
  return registry;
}

absl::StatusOr<const PredictorEntry*> FindPredictor(std::string_view kind) {
  for (const PredictorEntry& e : Predictors()) {
    if (e.kind == kind) return &e;
  }
  return absl::InvalidArgumentError(
      absl::StrCat("unknown predictor '", std::string(kind), "' (", absl::StrJoin(PredictorKinds(), ", "), ")"));
}

const std::vector<std::string>& PredictorKinds() {
  static const std::vector<std::string> kinds = [] {
    std::vector<std::string> k;
    for (const PredictorEntry& e : Predictors()) k.push_back(e.kind);
    return k;
  }();
  return kinds;
}

absl::StatusOr<std::unique_ptr<Predictor>> MakePredictor(std::string_view kind, const SceneSpec& scene,
                                                         const PredictorConfig& config) {
  absl::StatusOr<const PredictorEntry*> entry = FindPredictor(kind);
  if (!entry.ok()) return entry.status();
  return (*entry)->make(scene, config);
}

}  // namespace atom
