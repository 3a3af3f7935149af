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

// Exact (bitwise for finite values) equality of everything a gym client or the closed loop reads.
inline void ExpectSameObservation(const env::Observation& a, const env::Observation& b) {
  EXPECT_EQ(a.round, b.round);
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.time, b.time);
  EXPECT_EQ(a.flat, b.flat);
  ASSERT_EQ(a.agents.size(), b.agents.size());
  for (size_t i = 0; i < a.agents.size(); ++i) {
    EXPECT_EQ(a.agents[i].position, b.agents[i].position) << "agent " << i << " step " << a.step;
    EXPECT_EQ(a.agents[i].velocity, b.agents[i].velocity) << "agent " << i << " step " << a.step;
    EXPECT_EQ(a.agents[i].goal, b.agents[i].goal);
    EXPECT_EQ(a.agents[i].radius, b.agents[i].radius);
    EXPECT_EQ(a.agents[i].kind, b.agents[i].kind);
  }
}

inline void ExpectSameStepInfo(const env::StepInfo& a, const env::StepInfo& b) {
  EXPECT_EQ(a.round, b.round);
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.command, b.command);
  EXPECT_EQ(a.action_clipped, b.action_clipped);
  EXPECT_EQ(a.safety_stop, b.safety_stop);
  EXPECT_EQ(a.robot_wall_contact, b.robot_wall_contact);
  ASSERT_EQ(a.collisions.size(), b.collisions.size());
  for (size_t i = 0; i < a.collisions.size(); ++i) {
    EXPECT_EQ(a.collisions[i].step, b.collisions[i].step);
    EXPECT_EQ(a.collisions[i].time, b.collisions[i].time);
    EXPECT_EQ(a.collisions[i].a, b.collisions[i].a);
    EXPECT_EQ(a.collisions[i].b, b.collisions[i].b);
    EXPECT_EQ(a.collisions[i].distance, b.collisions[i].distance);
    EXPECT_EQ(a.collisions[i].contact, b.collisions[i].contact);
  }
  EXPECT_EQ(a.robot_human_collisions, b.robot_human_collisions);
  EXPECT_EQ(a.round_collisions, b.round_collisions);
  EXPECT_EQ(a.goal_distance, b.goal_distance);
  EXPECT_EQ(a.reached_goal, b.reached_goal);
  EXPECT_EQ(a.step_limit, b.step_limit);
  EXPECT_EQ(a.scripts_done, b.scripts_done);
  ASSERT_EQ(a.humans.size(), b.humans.size());
  for (size_t i = 0; i < a.humans.size(); ++i) {
    EXPECT_EQ(a.humans[i].model, b.humans[i].model);
    EXPECT_EQ(a.humans[i].waiting, b.humans[i].waiting);
    EXPECT_EQ(a.humans[i].finished, b.humans[i].finished);
    EXPECT_EQ(a.humans[i].script_index, b.humans[i].script_index);
  }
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
  EXPECT_EQ(a.solver.status, b.solver.status);
  EXPECT_EQ(a.solver.iterations, b.solver.iterations);
  EXPECT_EQ(a.solver.residual, b.solver.residual);
  EXPECT_EQ(a.solver.unconverged_sigma_solves, b.solver.unconverged_sigma_solves);
  EXPECT_EQ(a.solver.message, b.solver.message);
  EXPECT_EQ(a.solver.step_norm, b.solver.step_norm);
}

inline void ExpectSameTrace(const EpisodeTrace& a, const EpisodeTrace& b) {
  EXPECT_EQ(a.reset_info.round, b.reset_info.round);
  EXPECT_EQ(a.reset_info.seed, b.reset_info.seed);
  EXPECT_EQ(a.reset_info.label, b.reset_info.label);
  EXPECT_EQ(a.reset_info.behaviors, b.reset_info.behaviors);
  EXPECT_EQ(a.reset_info.max_steps, b.reset_info.max_steps);
  EXPECT_EQ(a.terminated, b.terminated);
  EXPECT_EQ(a.truncated, b.truncated);
  ASSERT_EQ(a.observations.size(), b.observations.size());
  for (size_t k = 0; k < a.observations.size(); ++k) ExpectSameObservation(a.observations[k], b.observations[k]);
  EXPECT_EQ(a.rewards, b.rewards);
  ASSERT_EQ(a.infos.size(), b.infos.size());
  for (size_t k = 0; k < a.infos.size(); ++k) ExpectSameStepInfo(a.infos[k], b.infos[k]);
  ASSERT_EQ(a.predictions.size(), b.predictions.size());
  for (size_t k = 0; k < a.predictions.size(); ++k) ExpectSamePrediction(a.predictions[k], b.predictions[k]);
}

}  // namespace atom::testing
