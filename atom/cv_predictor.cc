#include "atom/cv_predictor.h"

#include <chrono>

namespace atom {

Path2 ConstantVelocityPath(const AgentState& state, double dt, int horizon) {
  Path2 path(horizon + 1);
  for (int k = 0; k <= horizon; ++k) path[k] = state.position + (k * dt) * state.velocity;
  return path;
}

absl::StatusOr<std::unique_ptr<CvPredictor>> CvPredictor::Create(const SceneSpec& scene) {
  if (absl::Status s = ValidateScene(scene); !s.ok()) return s;
  return std::unique_ptr<CvPredictor>(new CvPredictor(scene));
}

absl::StatusOr<Prediction> CvPredictor::Observe(const JointObservation& obs) {
  const auto start = std::chrono::steady_clock::now();
  if (absl::Status s = ValidateObservation(scene_, obs); !s.ok()) return s;
  Prediction prediction;
  prediction.step = step_++;
  prediction.trajectories.reserve(obs.agents.size());
  for (const AgentState& agent : obs.agents) {
    prediction.trajectories.push_back(ConstantVelocityPath(agent, scene_.dt, scene_.horizon));
  }
  prediction.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return prediction;
}

}  // namespace atom
