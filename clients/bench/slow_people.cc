#include "clients/bench/slow_people.h"

#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"
#include "atom/cv_predictor.h"

namespace atom::bench {

absl::StatusOr<std::unique_ptr<ConstantVelocityBelow>> ConstantVelocityBelow::Create(std::unique_ptr<Predictor> inner,
                                                                                     double below_speed) {
  if (inner == nullptr) return absl::InvalidArgumentError("ConstantVelocityBelow: no predictor to wrap");
  if (!(below_speed >= 0.0 && std::isfinite(below_speed))) {
    return absl::InvalidArgumentError(
        absl::StrCat("ConstantVelocityBelow: below_speed must be finite and >= 0 m/s, got ", below_speed));
  }
  return std::unique_ptr<ConstantVelocityBelow>(new ConstantVelocityBelow(std::move(inner), below_speed));
}

absl::StatusOr<Prediction> ConstantVelocityBelow::Observe(const JointObservation& obs) {
  return Extrapolate(obs, inner_->Observe(obs));
}

absl::StatusOr<Prediction> ConstantVelocityBelow::ObserveInterruptible(const JointObservation& obs,
                                                                       const Interrupt& interrupt) {
  return Extrapolate(obs, inner_->ObserveInterruptible(obs, interrupt));
}

absl::StatusOr<Prediction> ConstantVelocityBelow::Extrapolate(const JointObservation& obs,
                                                              absl::StatusOr<Prediction> prediction) const {
  if (!prediction.ok()) return prediction;
  const SceneSpec& scene = inner_->Scene();
  // The wrapped predictor accepted obs, so it holds one agent per trajectory.
  for (size_t i = 0; i < obs.agents.size() && i < prediction->trajectories.size(); ++i) {
    if (obs.agents[i].velocity.norm() < below_speed_) {
      prediction->trajectories[i] = ConstantVelocityPath(obs.agents[i], scene.dt, scene.horizon);
    }
  }
  return prediction;
}

}  // namespace atom::bench
