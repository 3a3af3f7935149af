// VectorEnv against N separate Envs (the definition of its semantics), thread-count
// independence, both autoreset modes knot by knot, seeding, atomic errors, predictions.
#include "env/vector_env.h"

#include <cmath>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "env/scenario_loader.h"

namespace atom::env {
namespace {

ScenarioSpec Load(const char* name) {
  absl::StatusOr<ScenarioSpec> s = LoadScenario(name);
  EXPECT_TRUE(s.ok()) << s.status();
  return *s;
}

// exchange with Gaussian noise on the human's script: seeds then matter.
ScenarioSpec NoisyExchange() {
  ScenarioSpec s = Load("exchange");
  for (RoundSpec& r : s.rounds) {
    for (HumanBehaviorSpec& h : r.humans) h.noise_std = 0.05;
  }
  return s;
}

// A deterministic, env- and time-dependent action: towards the goal, perturbed.
void Actions(const VectorBatch& b, const EnvSpec& spec, int t, std::vector<double>* out) {
  out->resize(2 * b.num_envs);
  for (int i = 0; i < b.num_envs; ++i) {
    const float* row = b.observations.data() + i * b.observation_size;
    const int o = ObsAgentOffset(spec.robot);
    const double dx = row[o + 4] - row[o + 0], dy = row[o + 5] - row[o + 1];
    const double d = std::max(1e-9, std::hypot(dx, dy));
    (*out)[2 * i] = dx / d + 0.3 * std::sin(0.7 * t + i);
    (*out)[2 * i + 1] = dy / d + 0.3 * std::cos(0.4 * t + 2 * i);
  }
}

VectorEnv MakeVector(const ScenarioSpec& s, int n, int threads, AutoresetMode mode, std::string predictor = "",
                     int horizon = 0) {
  absl::StatusOr<VectorEnv> v = VectorEnv::Create(s, {.num_envs = n,
                                                      .threads = threads,
                                                      .autoreset_mode = mode,
                                                      .predictor = predictor,
                                                      .prediction_horizon = horizon});
  EXPECT_TRUE(v.ok()) << v.status();
  return *std::move(v);
}

bool SameFloats(const float* a, const float* b, int n) { return std::memcmp(a, b, sizeof(float) * n) == 0; }

// next_step: the vector env equals N Envs driven by Gymnasium's next-step rule by hand.
TEST(VectorEnvTest, NextStepEqualsSeparateEnvs) {
  for (const std::string& name : BuiltinScenarioNames()) {
    const ScenarioSpec s = name == "exchange" ? NoisyExchange() : Load(name.c_str());
    const int n = 5;
    VectorEnv vec = MakeVector(s, n, 2, AutoresetMode::kNextStep);
    std::vector<Env> envs;
    for (int i = 0; i < n; ++i) envs.push_back(*Env::Create(s));
    ASSERT_TRUE(vec.Reset(7).ok());
    std::vector<bool> ended(n, false);
    for (int i = 0; i < n; ++i) ASSERT_TRUE(envs[i].Reset(7 + i).ok());
    std::vector<double> actions;
    int resets = 0;
    for (int t = 0; t < 120; ++t) {
      Actions(vec.batch(), vec.single_spec(), t, &actions);
      absl::StatusOr<const VectorBatch*> b = vec.Step(actions);
      ASSERT_TRUE(b.ok()) << b.status();
      for (int i = 0; i < n; ++i) {
        const int d = vec.observation_size();
        if (ended[i]) {
          ASSERT_TRUE(envs[i].Reset().ok());
          ended[i] = false;
          ++resets;
          EXPECT_EQ((*b)->autoreset[i], 1) << name << " env " << i << " t " << t;
          EXPECT_EQ((*b)->rewards[i], 0.0);
          EXPECT_EQ((*b)->terminated[i] + (*b)->truncated[i], 0);
          EXPECT_EQ((*b)->step[i], 0);
          EXPECT_EQ((*b)->round[i], envs[i].round());
        } else {
          absl::StatusOr<StepResult> r = envs[i].Step(absl::MakeConstSpan(actions).subspan(2 * i, 2));
          ASSERT_TRUE(r.ok());
          EXPECT_EQ((*b)->autoreset[i], 0);
          EXPECT_EQ((*b)->rewards[i], r->reward) << name << " env " << i << " t " << t;
          EXPECT_EQ((*b)->terminated[i], r->terminated);
          EXPECT_EQ((*b)->truncated[i], r->truncated);
          EXPECT_EQ((*b)->step[i], r->info->step);
          EXPECT_EQ((*b)->round[i], r->info->round);
          EXPECT_EQ((*b)->collisions[i], r->info->robot_human_collisions);
          EXPECT_EQ((*b)->reached_goal[i], r->info->reached_goal);
          ended[i] = r->terminated || r->truncated;
        }
        ASSERT_TRUE(SameFloats((*b)->observations.data() + i * d, envs[i].observation().flat.data(), d))
            << name << " env " << i << " t " << t;
      }
    }
    EXPECT_GT(resets, n) << name << ": the run should cross several episodes";
  }
}

// same_step: the reset happens in the ending step; final_* carry the ended episode's last knot.
TEST(VectorEnvTest, SameStepEqualsSeparateEnvs) {
  const ScenarioSpec s = NoisyExchange();
  const int n = 4;
  VectorEnv vec = MakeVector(s, n, 1, AutoresetMode::kSameStep);
  std::vector<Env> envs;
  for (int i = 0; i < n; ++i) envs.push_back(*Env::Create(s));
  ASSERT_TRUE(vec.Reset(3).ok());
  for (int i = 0; i < n; ++i) ASSERT_TRUE(envs[i].Reset(3 + i).ok());
  std::vector<double> actions;
  int finals = 0;
  const int d = vec.observation_size();
  for (int t = 0; t < 80; ++t) {
    Actions(vec.batch(), vec.single_spec(), t, &actions);
    absl::StatusOr<const VectorBatch*> b = vec.Step(actions);
    ASSERT_TRUE(b.ok()) << b.status();
    for (int i = 0; i < n; ++i) {
      absl::StatusOr<StepResult> r = envs[i].Step(absl::MakeConstSpan(actions).subspan(2 * i, 2));
      ASSERT_TRUE(r.ok());
      EXPECT_EQ((*b)->rewards[i], r->reward);
      EXPECT_EQ((*b)->terminated[i], r->terminated);
      EXPECT_EQ((*b)->truncated[i], r->truncated);
      const bool ended = r->terminated || r->truncated;
      EXPECT_EQ((*b)->final_valid[i], ended);
      EXPECT_EQ((*b)->autoreset[i], ended);
      if (ended) {
        ++finals;
        EXPECT_TRUE(SameFloats((*b)->final_observations.data() + i * d, envs[i].observation().flat.data(), d));
        EXPECT_EQ((*b)->final_step[i], r->info->step);
        EXPECT_EQ((*b)->final_round[i], r->info->round);
        EXPECT_EQ((*b)->final_reached_goal[i], r->info->reached_goal);
        ASSERT_TRUE(envs[i].Reset().ok());
        EXPECT_EQ((*b)->step[i], 0);
        EXPECT_EQ((*b)->round[i], envs[i].round());
      }
      ASSERT_TRUE(SameFloats((*b)->observations.data() + i * d, envs[i].observation().flat.data(), d))
          << "env " << i << " t " << t;
    }
  }
  EXPECT_GE(finals, n);
}

// The knot-by-knot example of the header, on one env of exchange (round 0 ends by script).
TEST(VectorEnvTest, NextStepExampleKnotByKnot) {
  VectorEnv vec = MakeVector(Load("exchange"), 1, 1, AutoresetMode::kNextStep);
  ASSERT_TRUE(vec.Reset().ok());
  EXPECT_EQ(vec.batch().round[0], 0);
  const double still[2] = {0.0, 0.0};
  int steps = 0;
  while (true) {
    absl::StatusOr<const VectorBatch*> b = vec.Step(still);
    ASSERT_TRUE(b.ok());
    ++steps;
    ASSERT_EQ((*b)->step[0], steps);
    if ((*b)->terminated[0] || (*b)->truncated[0]) break;
    ASSERT_LT(steps, 200);
  }
  const double ignored[2] = {5.0, 5.0};
  absl::StatusOr<const VectorBatch*> b = vec.Step(ignored);
  ASSERT_TRUE(b.ok());
  EXPECT_EQ((*b)->autoreset[0], 1);
  EXPECT_EQ((*b)->round[0], 1);
  EXPECT_EQ((*b)->step[0], 0);
  EXPECT_EQ((*b)->rewards[0], 0.0);
  // The robot stands at its start: the ignored action did not move it.
  const ScenarioSpec s = Load("exchange");
  const int o = ObsAgentOffset(s.robot_index());
  EXPECT_EQ((*b)->observations[o], static_cast<float>(s.agents[s.robot_index()].start.x()));
  b = vec.Step(still);
  ASSERT_TRUE(b.ok());
  EXPECT_EQ((*b)->autoreset[0], 0);
  EXPECT_EQ((*b)->step[0], 1);
}

TEST(VectorEnvTest, BitIdenticalForAnyThreadCount) {
  const ScenarioSpec s = NoisyExchange();
  for (AutoresetMode mode : {AutoresetMode::kNextStep, AutoresetMode::kSameStep}) {
    std::vector<std::vector<float>> runs;
    for (int threads : {1, 2, 3}) {
      VectorEnv vec = MakeVector(s, 9, threads, mode);
      ASSERT_TRUE(vec.Reset(11).ok());
      std::vector<float> trace;
      std::vector<double> actions;
      for (int t = 0; t < 60; ++t) {
        Actions(vec.batch(), vec.single_spec(), t, &actions);
        ASSERT_TRUE(vec.Step(actions).ok());
        const VectorBatch& b = vec.batch();
        trace.insert(trace.end(), b.observations.begin(), b.observations.end());
        for (double r : b.rewards) trace.push_back(static_cast<float>(r));
        if (mode == AutoresetMode::kSameStep) {
          trace.insert(trace.end(), b.final_observations.begin(), b.final_observations.end());
        }
      }
      runs.push_back(std::move(trace));
    }
    ASSERT_EQ(runs[0].size(), runs[1].size());
    EXPECT_EQ(0, std::memcmp(runs[0].data(), runs[1].data(), runs[0].size() * sizeof(float)));
    EXPECT_EQ(0, std::memcmp(runs[0].data(), runs[2].data(), runs[0].size() * sizeof(float)));
  }
}

TEST(VectorEnvTest, SeedsFollowSeedPlusIndex) {
  const ScenarioSpec s = NoisyExchange();
  // A batch of 4 equals two batches of 2 at offsets 0 and 2 (a batch split over two servers).
  VectorEnv whole = MakeVector(s, 4, 1, AutoresetMode::kNextStep);
  VectorEnv first = MakeVector(s, 2, 1, AutoresetMode::kNextStep);
  VectorEnv second = MakeVector(s, 2, 1, AutoresetMode::kNextStep);
  ASSERT_TRUE(whole.Reset(100).ok());
  ASSERT_TRUE(first.Reset(100).ok());
  ASSERT_TRUE(second.Reset(102).ok());
  const double zero[8] = {};
  for (int t = 0; t < 5; ++t) {
    ASSERT_TRUE(whole.Step(zero).ok());
    ASSERT_TRUE(first.Step(absl::MakeConstSpan(zero, 4)).ok());
    ASSERT_TRUE(second.Step(absl::MakeConstSpan(zero, 4)).ok());
  }
  const int d = whole.observation_size();
  EXPECT_TRUE(SameFloats(whole.batch().observations.data(), first.batch().observations.data(), 2 * d));
  EXPECT_TRUE(SameFloats(whole.batch().observations.data() + 2 * d, second.batch().observations.data(), 2 * d));
  // Different seeds give different noisy humans.
  EXPECT_FALSE(SameFloats(whole.batch().observations.data(), whole.batch().observations.data() + d, d));
  // Reset without a seed the first time uses seed 0: env i as an Env reset with seed i.
  VectorEnv unseeded = MakeVector(s, 2, 1, AutoresetMode::kNextStep);
  ASSERT_TRUE(unseeded.Reset().ok());
  Env e1 = *Env::Create(s);
  ASSERT_TRUE(e1.Reset(1).ok());
  ASSERT_TRUE(unseeded.Step(absl::MakeConstSpan(zero, 4)).ok());
  ASSERT_TRUE(e1.Step(Vec2(0, 0)).ok());
  EXPECT_TRUE(SameFloats(unseeded.batch().observations.data() + d, e1.observation().flat.data(), d));
}

TEST(VectorEnvTest, ResetOptionsApplyToEveryEnv) {
  VectorEnv vec = MakeVector(Load("corridor"), 3, 2, AutoresetMode::kNextStep);
  absl::StatusOr<const VectorBatch*> b = vec.Reset(0, {.round = 4});
  ASSERT_TRUE(b.ok());
  for (int i = 0; i < 3; ++i) EXPECT_EQ((*b)->round[i], 4);
  b = vec.Reset();
  ASSERT_TRUE(b.ok());
  for (int i = 0; i < 3; ++i) EXPECT_EQ((*b)->round[i], 5);
  b = vec.Reset(std::nullopt, {.restart = true});
  ASSERT_TRUE(b.ok());
  for (int i = 0; i < 3; ++i) EXPECT_EQ((*b)->round[i], 0);
  absl::StatusOr<const VectorBatch*> bad = vec.Reset(0, {.round = 99});
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("round"), std::string::npos);
}

TEST(VectorEnvTest, BadBatchIsRefusedWholeAndNothingMoves) {
  VectorEnv vec = MakeVector(Load("exchange"), 4, 2, AutoresetMode::kNextStep);
  const double four[8] = {};
  EXPECT_EQ(vec.Step(four).status().code(), absl::StatusCode::kFailedPrecondition);
  ASSERT_TRUE(vec.Reset(0).ok());
  ASSERT_TRUE(vec.Step(four).ok());
  const std::vector<float> before = vec.batch().observations;
  std::vector<double> actions(8, 0.5);
  actions[7] = std::nan("");
  absl::StatusOr<const VectorBatch*> r = vec.Step(actions);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("env 3"), std::string::npos) << r.status();
  EXPECT_NE(r.status().message().find("vy"), std::string::npos) << r.status();
  actions[7] = 0.5;
  actions[0] = INFINITY;
  r = vec.Step(actions);
  EXPECT_NE(r.status().message().find("env 0"), std::string::npos) << r.status();
  r = vec.Step(absl::MakeConstSpan(actions).subspan(0, 6));
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("need 4 envs"), std::string::npos) << r.status();
  for (int i = 0; i < 4; ++i) EXPECT_EQ(vec.env(i).step(), 1) << "env " << i << " advanced";
  EXPECT_EQ(before, vec.batch().observations);
}

TEST(VectorEnvTest, CreateValidatesOptions) {
  const ScenarioSpec s = Load("exchange");
  EXPECT_FALSE(VectorEnv::Create(s, {.num_envs = 0}).ok());
  EXPECT_FALSE(VectorEnv::Create(s, {.num_envs = kMaxVectorEnvs + 1}).ok());
  EXPECT_FALSE(VectorEnv::Create(s, {.num_envs = 2, .threads = 0}).ok());
  EXPECT_FALSE(VectorEnv::Create(s, {.num_envs = 2, .predictor = "cv", .prediction_horizon = 0}).ok());
  EXPECT_FALSE(VectorEnv::Create(s, {.num_envs = 2, .prediction_horizon = 3}).ok());
  absl::StatusOr<VectorEnv> unknown =
      VectorEnv::Create(s, {.num_envs = 2, .predictor = "oracle", .prediction_horizon = 3});
  EXPECT_EQ(unknown.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(unknown.status().message().find("predictor"), std::string::npos);
}

// The prediction block: CV's prediction is p + k·dt·v, so it can be checked by hand.
TEST(VectorEnvTest, PredictionBlockCarriesEachHumansPredictedPositions) {
  const ScenarioSpec s = Load("corridor");  // 2 humans + robot
  const int horizon = 4;
  VectorEnv vec = MakeVector(s, 2, 2, AutoresetMode::kNextStep, "cv", horizon);
  const int humans = s.num_agents() - 1;
  ASSERT_EQ(vec.prediction_size(), 2 * horizon * humans);
  ASSERT_EQ(vec.observation_size(), vec.single_spec().observation_size + 2 * horizon * humans);
  ASSERT_TRUE(vec.Reset(0).ok());
  const double zero[4] = {};
  for (int t = 0; t < 3; ++t) ASSERT_TRUE(vec.Step(zero).ok());
  const VectorBatch& b = vec.batch();
  for (int i = 0; i < 2; ++i) {
    const Observation& obs = vec.env(i).observation();
    const float* block = b.observations.data() + i * b.observation_size + vec.single_spec().observation_size;
    int slot = 0;
    for (int h = 0; h < s.num_agents(); ++h) {
      if (h == s.robot_index()) continue;
      for (int k = 1; k <= horizon; ++k) {
        const Vec2 expect = obs.agents[h].position + k * s.dt * obs.agents[h].velocity;
        EXPECT_NEAR(block[2 * slot], expect.x(), 1e-5) << "human " << h << " k " << k;
        EXPECT_NEAR(block[2 * slot + 1], expect.y(), 1e-5);
        ++slot;
      }
    }
  }
  EXPECT_EQ(b.prediction_failures, 0);
}

// AToM attached: runs, and its θ̂ persists across autoresets (the block is finite throughout).
TEST(VectorEnvTest, AtomPredictionsAcrossRounds) {
  VectorEnv vec = MakeVector(Load("exchange"), 2, 2, AutoresetMode::kSameStep, "atom", 5);
  ASSERT_TRUE(vec.Reset(0).ok());
  std::vector<double> actions;
  int finals = 0;
  for (int t = 0; t < 40; ++t) {
    Actions(vec.batch(), vec.single_spec(), t, &actions);
    absl::StatusOr<const VectorBatch*> b = vec.Step(actions);
    ASSERT_TRUE(b.ok()) << b.status();
    for (int i = 0; i < 2; ++i) finals += (*b)->final_valid[i];
    for (float x : (*b)->observations) ASSERT_TRUE(std::isfinite(x));
  }
  EXPECT_GE(finals, 2);
}

// Game predictors start from the scenario's belief priors unless the config sets priors.
TEST(VectorEnvTest, GamePredictorsStartFromTheScenariosPriors) {
  const ScenarioSpec s = Load("doorway");  // priors unlike the library's defaults
  auto block_after_steps = [&](const PredictorConfig& config) {
    VectorEnvOptions options;
    options.num_envs = 1;
    options.predictor = "game_static";
    options.prediction_horizon = 4;
    options.predictor_config = config;
    absl::StatusOr<VectorEnv> vec = VectorEnv::Create(s, options);
    EXPECT_TRUE(vec.ok()) << vec.status();
    EXPECT_TRUE(vec->Reset(0).ok());
    const double still[2] = {0.0, 0.0};
    for (int t = 0; t < 3; ++t) EXPECT_TRUE(vec->Step(still).ok());
    const VectorBatch& b = vec->batch();
    return std::vector<float>(b.observations.begin() + vec->single_spec().observation_size, b.observations.end());
  };
  PredictorConfig scenario_priors;
  for (const AgentSpec& a : s.agents) {
    ASSERT_TRUE(a.belief_prior.has_value());
    scenario_priors.atom.priors.push_back({a.belief_prior->v_max, a.belief_prior->preferred_distance});
  }
  PredictorConfig other = scenario_priors;
  for (BehaviourParams& p : other.atom.priors) p = BehaviourParams{};  // the library's defaults
  const std::vector<float> by_default = block_after_steps({});
  EXPECT_EQ(by_default, block_after_steps(scenario_priors));
  EXPECT_NE(by_default, block_after_steps(other));
}

}  // namespace
}  // namespace atom::env
