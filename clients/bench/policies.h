// Robot policies of atom-bench: the paper's sampling MPC on the predictor's output, and the
// go-to-goal baseline (closed_loop.h).
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "atom/planner.h"
#include "atom/predictor.h"
#include "clients/bench/closed_loop.h"
#include "env/scenario.h"

namespace atom::bench {

// Plans every step on the predicted humans (every non-robot agent of the prediction) with a
// Planner; the robot's own entry of the prediction (the human-predicted robot) is ignored.
class PlannerPolicy : public RobotPolicy {
 public:
  PlannerPolicy(std::unique_ptr<Planner> planner, SceneSpec scene)
      : planner_(std::move(planner)), scene_(std::move(scene)) {}
  std::string_view Name() const override { return planner_->Kind(); }
  absl::StatusOr<Vec2> Act(const env::EnvSpec& spec, const env::Observation& observation,
                           const Prediction* prediction) override;
  const Plan& last_plan() const { return plan_; }

 private:
  std::unique_ptr<Planner> planner_;
  SceneSpec scene_;
  PlanningProblem problem_;
  Plan plan_;
};

// The sampling MPC's parameters for a scenario: its own (ScenarioSpec::planner: the library
// defaults with the scenario file's `planner` overrides, whether built in or loaded from a path).
SamplingMpcParams BenchMpcParams(const env::ScenarioSpec& scenario);

// "go_to_goal" (no predictor needed), "sampling_mpc" (SamplingMpcPlanner with BenchMpcParams),
// or "mlp:FILE" (a trained MLP policy, clients/bench/mlp_policy.h; FILE is its JSON weights,
// loaded and validated here).
absl::StatusOr<std::unique_ptr<RobotPolicy>> MakePolicy(std::string_view kind, const env::ScenarioSpec& scenario,
                                                        const SceneSpec& scene);

// Whether the planner can only act on predictions (sampling_mpc); go_to_goal and mlp run with
// the predictor "none" (an mlp trained on prediction-augmented observations checks for its
// predictor when it acts).
bool PolicyNeedsPredictor(std::string_view kind);

}  // namespace atom::bench
