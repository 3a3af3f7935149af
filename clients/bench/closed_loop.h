// The closed loop of atom-bench (Algorithm 1 of the paper, with the pieces pluggable):
//
//   Reset(round) → predictor.BeginRound()
//   for every knot k = 0, 1, …, K:
//     prediction_k = predictor.Observe(x_k)        (optional; learns x_{k-1} → x_k, predicts)
//     if k = K: stop                               (the episode terminated or was truncated)
//     u_k = policy.Act(observation_k, prediction_k)
//     x_{k+1} = env.Step(u_k)
//
// The predictor also observes the last knot so that whatever it learns from the round's last
// transition carries over to the next round (that prediction has no ground truth and is
// skipped by the metrics). The policy is the robot's planner (PlannerPolicy, or a trained
// MlpPolicy); GoToGoalPolicy is the straight-to-the-goal baseline (`--planner go_to_goal`).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "atom/metrics.h"
#include "atom/predictor.h"
#include "env/env.h"

namespace atom::bench {

class RobotPolicy {
 public:
  virtual ~RobotPolicy() = default;
  // The `planner` column of metrics.csv.
  virtual std::string_view Name() const = 0;
  virtual void BeginRound(const env::EnvSpec& spec, const env::Observation& first) {}
  // The robot's velocity command (m/s) at this knot; `prediction` is null without a predictor.
  virtual absl::StatusOr<Vec2> Act(const env::EnvSpec& spec, const env::Observation& observation,
                                   const Prediction* prediction) = 0;
};

// Straight at the goal at the speed cap (slower on the last step so as not to overshoot).
class GoToGoalPolicy : public RobotPolicy {
 public:
  std::string_view Name() const override { return "go_to_goal"; }
  absl::StatusOr<Vec2> Act(const env::EnvSpec& spec, const env::Observation& observation,
                           const Prediction* prediction) override;
};

// Everything one round produced.
struct RoundResult {
  int round = 0;  // 0-based
  std::uint64_t seed = 0;
  std::string label;
  std::vector<env::Observation> observations;                // knots 0..K
  std::vector<Vec2> commands;                                // [k] = command applied in step k → k+1
  std::vector<double> rewards;                               // [k] = reward of step k → k+1
  std::vector<std::vector<env::CollisionEvent>> collisions;  // [k] = events begun in step k → k+1
  bool terminated = false;
  bool truncated = false;
  int env_collisions = 0;  // robot–human events recorded by the Env (substep resolution)
  RoundRecord record;      // positions and predictions, for the metrics
  // metrics.collisions = env_collisions; metrics.min_distance* also over the Env's physics
  // substeps (StepInfo::min_robot_distance), the resolution the collisions are counted at.
  RoundMetrics metrics;
  double wall_time_s = 0.0;
};

struct LoopOptions {
  // Safety net against a policy that never ends an episode in a scenario without a step limit.
  int max_steps = 100000;
};

// Runs round `round` (0-based) with Reset(seed). predictor may be null.
absl::StatusOr<RoundResult> RunRound(env::EnvInterface& env, int round, std::uint64_t seed, Predictor* predictor,
                                     RobotPolicy& policy, const LoopOptions& options = {});

// The seed of round r of a run with seed s (splitmix64 of the pair), so that every round has
// its own reproducible noise stream.
std::uint64_t RoundSeed(std::uint64_t run_seed, int round);

}  // namespace atom::bench
