#include "clients/bench/policies.h"

#include "absl/strings/str_cat.h"
#include "clients/bench/mlp_policy.h"

namespace atom::bench {

absl::StatusOr<Vec2> PlannerPolicy::Act(const env::EnvSpec& spec, const env::Observation& observation,
                                        const Prediction* prediction) {
  if (prediction == nullptr) {
    return absl::FailedPreconditionError(
        absl::StrCat("planner '", std::string(planner_->Kind()), "' plans on predictions: choose a predictor"));
  }
  const env::AgentObservation& robot = observation.agents[spec.robot];
  if (absl::Status s = FillPlanningProblem(scene_, *prediction, spec.robot, {robot.position, robot.velocity},
                                           spec.robot_max_speed, &problem_);
      !s.ok()) {
    return s;
  }
  if (absl::Status s = planner_->PlanStepInto(problem_, &plan_); !s.ok()) return s;
  return plan_.velocity;
}

SamplingMpcParams BenchMpcParams(const env::ScenarioSpec& scenario) { return scenario.planner; }

absl::StatusOr<std::unique_ptr<RobotPolicy>> MakePolicy(std::string_view kind, const env::ScenarioSpec& scenario,
                                                        const SceneSpec& scene) {
  if (kind == "go_to_goal") return std::unique_ptr<RobotPolicy>(std::make_unique<GoToGoalPolicy>());
  if (kind == "sampling_mpc") {
    absl::StatusOr<std::unique_ptr<SamplingMpcPlanner>> planner = SamplingMpcPlanner::Create(BenchMpcParams(scenario));
    if (!planner.ok()) return planner.status();
    return std::unique_ptr<RobotPolicy>(std::make_unique<PlannerPolicy>(*std::move(planner), scene));
  }
  if (const std::string_view path = MlpWeightsPath(kind); !path.empty()) {
    absl::StatusOr<MlpWeights> weights = LoadMlpWeights(std::string(path));
    if (!weights.ok()) return weights.status();
    return std::unique_ptr<RobotPolicy>(std::make_unique<MlpPolicy>(*std::move(weights)));
  }
  return absl::InvalidArgumentError(absl::StrCat("--planner: unknown planner '", std::string(kind),
                                                 "' (available: sampling_mpc, go_to_goal, mlp with --mlp-weights)"));
}

bool PolicyNeedsPredictor(std::string_view kind) { return kind == "sampling_mpc"; }

}  // namespace atom::bench
