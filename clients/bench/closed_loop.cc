#include "clients/bench/closed_loop.h"

#include <algorithm>
#include <chrono>
#include <limits>
#include <vector>

#include "absl/strings/str_cat.h"

namespace atom::bench {

absl::StatusOr<Vec2> GoToGoalPolicy::Act(const env::EnvSpec& spec, const env::Observation& observation,
                                         const Prediction* prediction) {
  const env::AgentObservation& robot = observation.agents[spec.robot];
  const Vec2 to_goal = robot.goal - robot.position;
  const double distance = to_goal.norm();
  if (distance < 1e-12) return Vec2(Vec2::Zero());
  const double speed = std::min(spec.robot_max_speed, distance / spec.dt);
  return Vec2(to_goal * (speed / distance));
}

std::uint64_t RoundSeed(std::uint64_t run_seed, int round) {
  std::uint64_t z = run_seed + 0x9E3779B97F4A7C15ull * (static_cast<std::uint64_t>(round) + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

namespace {

JointObservation ToJoint(const env::Observation& obs) {
  JointObservation joint;
  joint.time = obs.time;
  joint.agents.reserve(obs.agents.size());
  for (const env::AgentObservation& a : obs.agents) joint.agents.push_back({a.position, a.velocity});
  return joint;
}

}  // namespace

absl::StatusOr<RoundResult> RunRound(env::EnvInterface& env, int round, std::uint64_t seed, Predictor* predictor,
                                     RobotPolicy& policy, const LoopOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  absl::StatusOr<env::ResetResult> reset = env.Reset(seed, {.round = round});
  if (!reset.ok()) return reset.status();
  const env::EnvSpec& spec = env.Spec();
  const int n = static_cast<int>(spec.agents.size());

  RoundResult out;
  out.round = round;
  out.seed = seed;
  out.label = reset->info->label;
  out.observations.push_back(*reset->observation);
  out.record.kinds.resize(n);
  out.record.positions.resize(n);
  for (int i = 0; i < n; ++i) {
    out.record.kinds[i] = spec.agents[i].kind;
    out.record.positions[i].push_back(reset->observation->agents[i].position);
  }
  out.record.robot_goal = reset->observation->agents[spec.robot].goal;
  if (predictor != nullptr) predictor->BeginRound();
  policy.BeginRound(spec, *reset->observation);
  // Per agent: the Env's closest robot approach over the physics substeps (+inf until known).
  std::vector<double> closest(n, std::numeric_limits<double>::infinity());

  for (int k = 0;; ++k) {
    const env::Observation& obs = out.observations.back();
    const Prediction* prediction = nullptr;
    if (predictor != nullptr) {
      absl::StatusOr<Prediction> p = predictor->Observe(ToJoint(obs));
      if (!p.ok()) {
        return absl::Status(p.status().code(),
                            absl::StrCat("predictor '", std::string(predictor->Kind()), "' at round ", round, " step ",
                                         k, ": ", p.status().message()));
      }
      p->step = k;
      out.record.predictions.push_back(*std::move(p));
      prediction = &out.record.predictions.back();
    }
    if (out.terminated || out.truncated) break;
    if (k >= options.max_steps) {
      return absl::DeadlineExceededError(
          absl::StrCat("round ", round, " did not end within ", options.max_steps, " steps"));
    }
    absl::StatusOr<Vec2> action = policy.Act(spec, obs, prediction);
    if (!action.ok()) {
      return absl::Status(action.status().code(), absl::StrCat("planner '", std::string(policy.Name()), "' at round ",
                                                               round, " step ", k, ": ", action.status().message()));
    }
    absl::StatusOr<env::StepResult> step = env.Step(*action);
    if (!step.ok()) return step.status();
    out.commands.push_back(step->info->command);
    out.rewards.push_back(step->reward);
    out.collisions.push_back(step->info->collisions);
    out.env_collisions += step->info->robot_human_collisions;
    const std::vector<double>& step_closest = step->info->min_robot_distance;
    for (int i = 0; i < n && i < static_cast<int>(step_closest.size()); ++i) {
      closest[i] = std::min(closest[i], step_closest[i]);
    }
    out.terminated = step->terminated;
    out.truncated = step->truncated;
    out.observations.push_back(*step->observation);
    for (int i = 0; i < n; ++i) out.record.positions[i].push_back(step->observation->agents[i].position);
  }

  MetricsParams params;
  params.dt = spec.dt;
  params.goal_tolerance = spec.goal_tolerance;
  params.collision_distance = spec.collision_distance;
  absl::StatusOr<RoundMetrics> metrics = ComputeRoundMetrics(out.record, params);
  if (!metrics.ok()) return metrics.status();
  out.metrics = *std::move(metrics);
  out.metrics.collisions = out.env_collisions;
  // Min distance at the resolution of the collision count: the knots' minimum (knot 0
  // included) and the Env's substep minimum.
  out.metrics.min_distance_any = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    if (i == spec.robot) continue;
    out.metrics.min_distance[i] = std::min(out.metrics.min_distance[i], closest[i]);
    out.metrics.min_distance_any = std::min(out.metrics.min_distance_any, out.metrics.min_distance[i]);
  }
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace atom::bench
