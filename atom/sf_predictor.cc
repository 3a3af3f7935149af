#include "atom/sf_predictor.h"

#include <chrono>
#include <cmath>

#include "absl/strings/str_cat.h"

namespace atom {

absl::StatusOr<std::unique_ptr<SfPredictor>> SfPredictor::Create(const SceneSpec& scene,
                                                                 const SfPredictorParams& params) {
  if (absl::Status s = ValidateScene(scene); !s.ok()) return s;
  if (absl::Status s = ValidateSocialForceParams(params.model); !s.ok()) return s;
  if (params.substeps < 1 || params.substeps > 1000) {
    return absl::InvalidArgumentError(absl::StrCat("SfPredictorParams.substeps: ", params.substeps, ", need 1..1000"));
  }
  if (!params.preferred_speeds.empty() && static_cast<int>(params.preferred_speeds.size()) != scene.num_agents()) {
    return absl::InvalidArgumentError(
        absl::StrCat("SfPredictorParams.preferred_speeds: ", params.preferred_speeds.size(), " entries, the scene has ",
                     scene.num_agents(), " agents"));
  }
  for (size_t i = 0; i < params.preferred_speeds.size(); ++i) {
    if (!(params.preferred_speeds[i] >= 0.0 && std::isfinite(params.preferred_speeds[i]))) {
      return absl::InvalidArgumentError(
          absl::StrCat("SfPredictorParams.preferred_speeds[", i, "] must be finite and >= 0"));
    }
  }
  if (!(params.default_preferred_speed >= 0.0 && std::isfinite(params.default_preferred_speed))) {
    return absl::InvalidArgumentError("SfPredictorParams.default_preferred_speed must be finite and >= 0");
  }
  if (!(params.min_observed_speed >= 0.0 && std::isfinite(params.min_observed_speed))) {
    return absl::InvalidArgumentError("SfPredictorParams.min_observed_speed must be finite and >= 0");
  }
  return std::unique_ptr<SfPredictor>(new SfPredictor(scene, params));
}

SfPredictor::SfPredictor(const SceneSpec& scene, const SfPredictorParams& params)
    : scene_(scene), params_(params), model_(params.model), agents_(scene.num_agents()), scratch_(scene.num_agents()) {}

absl::StatusOr<Prediction> SfPredictor::Observe(const JointObservation& obs) {
  const auto start = std::chrono::steady_clock::now();
  if (absl::Status s = ValidateObservation(scene_, obs); !s.ok()) return s;
  const int n = scene_.num_agents();
  const int horizon = scene_.horizon;

  Prediction prediction;
  prediction.step = step_++;
  prediction.trajectories.assign(n, Path2(horizon + 1));
  for (int i = 0; i < n; ++i) {
    SocialForceAgent& agent = agents_[i];
    agent.position = obs.agents[i].position;
    agent.velocity = obs.agents[i].velocity;
    agent.goal = scene_.goals[i];
    agent.acceleration = Vec2::Zero();
    agent.reactive = scene_.kinds[i] == AgentKind::kHuman;
    const double observed_speed = agent.velocity.norm();
    if (!params_.preferred_speeds.empty()) {
      agent.preferred_speed = params_.preferred_speeds[i];
    } else {
      agent.preferred_speed =
          observed_speed >= params_.min_observed_speed ? observed_speed : params_.default_preferred_speed;
    }
    prediction.trajectories[i][0] = agent.position;
  }
  for (int k = 1; k <= horizon; ++k) {
    model_.Step(absl::MakeSpan(agents_), scene_.obstacles, scene_.dt, params_.substeps, absl::MakeSpan(scratch_));
    for (int i = 0; i < n; ++i) prediction.trajectories[i][k] = agents_[i].position;
  }
  // The robot moved at constant velocity in the simulation; write its knots exactly.
  for (int i = 0; i < n; ++i) {
    if (scene_.kinds[i] != AgentKind::kHuman) {
      for (int k = 0; k <= horizon; ++k) {
        prediction.trajectories[i][k] = obs.agents[i].position + (k * scene_.dt) * obs.agents[i].velocity;
      }
    }
  }
  prediction.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return prediction;
}

}  // namespace atom
