// Test helper: one round of a scenario driven by a deterministic robot (go-to-goal at a
// client-specific speed fraction) with an optional predictor observing every knot — run the
// same way against an in-process env::Env/atom::Predictor and against RemoteEnv/
// RemotePredictor, so the traces can be compared value by value.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <gtest/gtest.h>

#include "atom/predictor.h"
#include "env/env.h"

namespace atom::testing {

struct EpisodeTrace {
  env::ResetInfo reset_info;
  std::vector<env::Observation> observations;  // knots 0..K
  std::vector<double> rewards;
  std::vector<env::StepInfo> infos;
  std::vector<Prediction> predictions;  // one per knot when a predictor is given
  bool terminated = false;
  bool truncated = false;
};

inline Vec2 GoToGoalAction(const env::EnvSpec& spec, const env::Observation& obs, double fraction) {
  const env::AgentObservation& r = obs.agents[spec.robot];
  const Vec2 d = r.goal - r.position;
  const double n = d.norm();
  if (n < 1e-12) return Vec2::Zero();
  return d * (std::min(fraction * spec.robot_max_speed, n / spec.dt) / n);
}

inline absl::StatusOr<EpisodeTrace> RunEpisode(env::EnvInterface& env, Predictor* predictor, int round,
                                               std::optional<std::uint64_t> seed, double fraction = 1.0,
                                               int max_steps = 400) {
  EpisodeTrace trace;
  absl::StatusOr<env::ResetResult> reset = env.Reset(seed, {.round = round});
  if (!reset.ok()) return reset.status();
  trace.reset_info = *reset->info;
  trace.observations.push_back(*reset->observation);
  if (predictor != nullptr) predictor->BeginRound();
  for (int k = 0; k < max_steps; ++k) {
    const env::Observation& obs = trace.observations.back();
    if (predictor != nullptr) {
      JointObservation joint;
      joint.time = obs.time;
      for (const env::AgentObservation& a : obs.agents) joint.agents.push_back({a.position, a.velocity});
      absl::StatusOr<Prediction> p = predictor->Observe(joint);
      if (!p.ok()) return p.status();
      trace.predictions.push_back(*std::move(p));
    }
    if (trace.terminated || trace.truncated) break;
    absl::StatusOr<env::StepResult> step = env.Step(GoToGoalAction(env.Spec(), obs, fraction));
    if (!step.ok()) return step.status();
    trace.observations.push_back(*step->observation);
    trace.rewards.push_back(step->reward);
    trace.infos.push_back(*step->info);
    trace.terminated = step->terminated;
    trace.truncated = step->truncated;
  }
  return trace;
}

inline void ExpectSamePrediction(const Prediction& a, const Prediction& b) {
  EXPECT_EQ(a.step, b.step);
  ASSERT_EQ(a.trajectories.size(), b.trajectories.size());
  for (size_t i = 0; i < a.trajectories.size(); ++i) {
    EXPECT_EQ(a.trajectories[i], b.trajectories[i]) << "agent " << i << " step " << a.step;
  }
  ASSERT_EQ(a.theta_mean.size(), b.theta_mean.size());
  ASSERT_EQ(a.theta_cov.rows(), b.theta_cov.rows());
  ASSERT_EQ(a.theta_cov.cols(), b.theta_cov.cols());
  EXPECT_TRUE(a.theta_mean == b.theta_mean) << "step " << a.step << "\n"
                                            << a.theta_mean.transpose() << "\n"
                                            << b.theta_mean.transpose();
  EXPECT_TRUE(a.theta_cov == b.theta_cov) << "step " << a.step;
  EXPECT_TRUE(a.solver == b.solver) << "step " << a.step;
}

// Exact equality (the value types' operator==) of everything a gym client or the closed loop
// reads; a prediction's wall time is not compared.
inline void ExpectSameTrace(const EpisodeTrace& a, const EpisodeTrace& b) {
  EXPECT_TRUE(a.reset_info == b.reset_info);
  EXPECT_EQ(a.terminated, b.terminated);
  EXPECT_EQ(a.truncated, b.truncated);
  ASSERT_EQ(a.observations.size(), b.observations.size());
  for (size_t k = 0; k < a.observations.size(); ++k)
    EXPECT_TRUE(a.observations[k] == b.observations[k]) << "knot " << k;
  EXPECT_EQ(a.rewards, b.rewards);
  ASSERT_EQ(a.infos.size(), b.infos.size());
  for (size_t k = 0; k < a.infos.size(); ++k) EXPECT_TRUE(a.infos[k] == b.infos[k]) << "step " << k;
  ASSERT_EQ(a.predictions.size(), b.predictions.size());
  for (size_t k = 0; k < a.predictions.size(); ++k) ExpectSamePrediction(a.predictions[k], b.predictions[k]);
}

}  // namespace atom::testing
