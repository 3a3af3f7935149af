// The real-data benchmark's treatment of people who hardly move: a Predictor decorator that
// predicts everyone slower than a threshold at an observation by constant velocity, and
// everyone else as the wrapped predictor does:
//
//   trajectories[i] = ConstantVelocityPath(x_i(t), dt, horizon)   if ‖v_i(t)‖ < below_speed
//                     the wrapped predictor's trajectories[i]      otherwise
//
// Why (measured on ETH/UCY; README, "Leave-one-scene-out"): the goal-driven predictors take a
// person below the heading goal's standing speed as standing still (their goal is where they
// stand). In the UCY recordings such people keep drifting along their last step, and that alone
// is most of AToM's loss to CV there; in ETH and HOTEL they do stand. Whether to extrapolate
// them is one more choice for leave-one-scene-out.
//
// Only the returned paths of the slow people change: the wrapped predictor still sees, learns
// from and models every agent, and θ̂, its covariance and the solver summary are its own.
#pragma once

#include <memory>
#include <string_view>

#include "absl/status/statusor.h"
#include "atom/predictor.h"

namespace atom::bench {

class ConstantVelocityBelow final : public Predictor {
 public:
  // InvalidArgument if `inner` is null or below_speed is not finite and >= 0 (m/s).
  static absl::StatusOr<std::unique_ptr<ConstantVelocityBelow>> Create(std::unique_ptr<Predictor> inner,
                                                                       double below_speed);

  std::string_view Kind() const override { return inner_->Kind(); }
  const SceneSpec& Scene() const override { return inner_->Scene(); }
  void BeginRound() override { inner_->BeginRound(); }
  absl::StatusOr<Prediction> Observe(const JointObservation& obs) override;
  absl::StatusOr<Prediction> ObserveInterruptible(const JointObservation& obs, const Interrupt& interrupt) override;

 private:
  ConstantVelocityBelow(std::unique_ptr<Predictor> inner, double below_speed)
      : inner_(std::move(inner)), below_speed_(below_speed) {}
  absl::StatusOr<Prediction> Extrapolate(const JointObservation& obs, absl::StatusOr<Prediction> prediction) const;

  std::unique_ptr<Predictor> inner_;
  double below_speed_;
};

}  // namespace atom::bench
