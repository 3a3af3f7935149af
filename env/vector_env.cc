#include "env/vector_env.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "atom/thread_pool.h"

namespace atom::env {

std::string_view AutoresetModeName(AutoresetMode mode) {
  return mode == AutoresetMode::kSameStep ? "same_step" : "next_step";
}

struct VectorEnv::State {
  VectorEnvOptions options;
  std::vector<Env> envs;
  std::vector<std::unique_ptr<Predictor>> predictors;  // empty without a predictor
  std::vector<JointObservation> joint;                 // per env: the predictor's input
  std::vector<int> humans;                             // agent indices of the humans
  std::vector<std::uint8_t> needs_reset;               // kNextStep: ended, reset at the next Step
  std::vector<std::int64_t> failures;                  // per env: failed predictions
  std::vector<absl::Status> errors;                    // per env: the last call's outcome
  absl::Span<const double> actions;                    // the batch being stepped
  ThreadPool pool;
  VectorBatch batch;
  int base_size = 0;
  bool reset_once = false;

  explicit State(int threads) : pool(threads) {}

  float* Row(int i) { return batch.observations.data() + static_cast<std::ptrdiff_t>(i) * batch.observation_size; }

  // Writes env i's current observation (and prediction block) into `row`.
  void WriteObservation(int i, float* row) {
    const Observation& obs = envs[i].observation();
    std::memcpy(row, obs.flat.data(), sizeof(float) * static_cast<size_t>(base_size));
    if (predictors.empty()) return;
    JointObservation& j = joint[i];
    j.time = obs.time;
    for (size_t a = 0; a < obs.agents.size(); ++a) {
      j.agents[a].position = obs.agents[a].position;
      j.agents[a].velocity = obs.agents[a].velocity;
    }
    float* out = row + base_size;
    const int horizon = options.prediction_horizon;
    absl::StatusOr<Prediction> p = predictors[i]->Observe(j);
    const bool ok = p.ok();
    if (!ok) ++failures[i];
    for (int h : humans) {
      const Vec2 now = obs.agents[h].position;
      for (int k = 1; k <= horizon; ++k) {
        const Vec2 q = ok && k < static_cast<int>(p->trajectories[h].size()) ? p->trajectories[h][k] : now;
        *out++ = static_cast<float>(q.x());
        *out++ = static_cast<float>(q.y());
      }
    }
  }

  absl::Status ResetOne(int i, std::optional<std::uint64_t> seed, const ResetOptions& reset_options) {
    absl::StatusOr<ResetResult> r = envs[i].Reset(seed, reset_options);
    if (!r.ok()) return r.status();
    if (!predictors.empty()) predictors[i]->BeginRound();
    needs_reset[i] = 0;
    return absl::OkStatus();
  }

  // Env i's part of a Step: its reset step (kNextStep), or its step and, if it ended in
  // kSameStep, its reset.
  absl::Status StepOne(int i) {
    VectorBatch& b = batch;
    b.autoreset[i] = 0;
    b.final_valid[i] = 0;
    if (needs_reset[i]) {
      if (absl::Status st = ResetOne(i, std::nullopt, {}); !st.ok()) return st;
      ClearInfo(i);
      b.autoreset[i] = 1;
      WriteObservation(i, Row(i));
      return absl::OkStatus();
    }
    absl::StatusOr<StepResult> r = envs[i].Step(actions.subspan(static_cast<size_t>(i) * kActionSize, kActionSize));
    if (!r.ok()) return r.status();
    b.rewards[i] = r->reward;
    b.terminated[i] = r->terminated;
    b.truncated[i] = r->truncated;
    b.round[i] = r->info->round;
    b.step[i] = r->info->step;
    b.collisions[i] = r->info->robot_human_collisions;
    b.reached_goal[i] = r->info->reached_goal;
    const bool ended = r->terminated || r->truncated;
    if (!ended || options.autoreset_mode == AutoresetMode::kNextStep) {
      WriteObservation(i, Row(i));
      needs_reset[i] = ended;
      return absl::OkStatus();
    }
    // kSameStep: keep the ended episode's last knot and info, then reset in place.
    WriteObservation(i, b.final_observations.data() + static_cast<std::ptrdiff_t>(i) * b.observation_size);
    b.final_valid[i] = 1;
    b.final_round[i] = b.round[i];
    b.final_step[i] = b.step[i];
    b.final_collisions[i] = b.collisions[i];
    b.final_reached_goal[i] = b.reached_goal[i];
    if (absl::Status st = ResetOne(i, std::nullopt, {}); !st.ok()) return st;
    b.autoreset[i] = 1;
    b.round[i] = envs[i].round();
    b.step[i] = 0;
    b.collisions[i] = 0;
    b.reached_goal[i] = 0;
    WriteObservation(i, Row(i));
    return absl::OkStatus();
  }

  void ClearInfo(int i) {
    batch.rewards[i] = 0.0;
    batch.terminated[i] = batch.truncated[i] = batch.reached_goal[i] = 0;
    batch.collisions[i] = 0;
    batch.round[i] = envs[i].round();
    batch.step[i] = envs[i].step();
  }
};

absl::StatusOr<VectorEnv> VectorEnv::Create(const ScenarioSpec& scenario, const VectorEnvOptions& options) {
  if (options.num_envs < 1 || options.num_envs > kMaxVectorEnvs) {
    return absl::InvalidArgumentError(
        absl::StrCat("num_envs: ", options.num_envs, " is out of range 1..", kMaxVectorEnvs));
  }
  if (options.threads < 1 || options.threads > 256) {
    return absl::InvalidArgumentError(absl::StrCat("threads: ", options.threads, " is out of range 1..256"));
  }
  if (options.predictor.empty() && options.prediction_horizon != 0) {
    return absl::InvalidArgumentError("prediction_horizon: set without a predictor");
  }
  if (!options.predictor.empty() && (options.prediction_horizon < 1 || options.prediction_horizon > kMaxHorizon)) {
    return absl::InvalidArgumentError(absl::StrCat("prediction_horizon: ", options.prediction_horizon,
                                                   " is out of range 1..", kMaxHorizon, " (with a predictor)"));
  }
  auto state = std::make_unique<State>(options.threads);
  state->options = options;
  const int n = options.num_envs;
  state->envs.reserve(n);
  for (int i = 0; i < n; ++i) {
    absl::StatusOr<Env> env = Env::Create(scenario);
    if (!env.ok()) return env.status();
    state->envs.push_back(*std::move(env));
  }
  const EnvSpec& spec = state->envs[0].Spec();
  const int agents = static_cast<int>(spec.agents.size());
  for (int a = 0; a < agents; ++a) {
    if (a != spec.robot) state->humans.push_back(a);
  }
  state->base_size = spec.observation_size;
  int prediction_size = 0;
  if (!options.predictor.empty()) {
    const SceneSpec scene = state->envs[0].MakeScene(options.prediction_horizon);
    PredictorConfig config = options.predictor_config;
    const auto has_prior = [](const AgentSpec& a) { return a.belief_prior.has_value(); };
    if (config.atom.priors.empty() && std::all_of(scenario.agents.begin(), scenario.agents.end(), has_prior)) {
      for (const AgentSpec& a : scenario.agents) {
        config.atom.priors.push_back({a.belief_prior->v_max, a.belief_prior->preferred_distance});
      }
    }
    for (int i = 0; i < n; ++i) {
      absl::StatusOr<std::unique_ptr<Predictor>> p = MakePredictor(options.predictor, scene, config);
      if (!p.ok()) return absl::InvalidArgumentError(absl::StrCat("predictor: ", p.status().message()));
      state->predictors.push_back(*std::move(p));
    }
    state->joint.assign(n, JointObservation{0.0, std::vector<AgentState>(agents)});
    prediction_size = 2 * options.prediction_horizon * static_cast<int>(state->humans.size());
  }
  VectorBatch& b = state->batch;
  b.num_envs = n;
  b.observation_size = state->base_size + prediction_size;
  b.observations.assign(static_cast<size_t>(n) * b.observation_size, 0.0f);
  b.rewards.assign(n, 0.0);
  for (auto* v : {&b.terminated, &b.truncated, &b.reached_goal, &b.autoreset, &b.final_valid, &b.final_reached_goal}) {
    v->assign(n, 0);
  }
  for (auto* v : {&b.round, &b.step, &b.collisions, &b.final_round, &b.final_step, &b.final_collisions}) {
    v->assign(n, 0);
  }
  if (options.autoreset_mode == AutoresetMode::kSameStep) b.final_observations.assign(b.observations.size(), 0.0f);
  state->needs_reset.assign(n, 0);
  state->failures.assign(n, 0);
  state->errors.assign(n, absl::OkStatus());
  return VectorEnv(std::move(state));
}

VectorEnv::VectorEnv(std::unique_ptr<State> state) : state_(std::move(state)) {}
VectorEnv::VectorEnv(VectorEnv&&) noexcept = default;
VectorEnv& VectorEnv::operator=(VectorEnv&&) noexcept = default;
VectorEnv::~VectorEnv() = default;

int VectorEnv::num_envs() const { return state_->batch.num_envs; }
const VectorEnvOptions& VectorEnv::options() const { return state_->options; }
const EnvSpec& VectorEnv::single_spec() const { return state_->envs[0].Spec(); }
int VectorEnv::observation_size() const { return state_->batch.observation_size; }
int VectorEnv::prediction_size() const { return state_->batch.observation_size - state_->base_size; }
const VectorBatch& VectorEnv::batch() const { return state_->batch; }
const Env& VectorEnv::env(int i) const { return state_->envs[i]; }

absl::StatusOr<const VectorBatch*> VectorEnv::Reset(std::optional<std::uint64_t> seed, const ResetOptions& options) {
  State& s = *state_;
  const int n = s.batch.num_envs;
  if (options.round.has_value() && (*options.round < 0 || *options.round >= single_spec().num_rounds)) {
    return absl::InvalidArgumentError(absl::StrCat("reset options.round: ", *options.round, " is not a round of '",
                                                   single_spec().scenario, "' (0..", single_spec().num_rounds - 1,
                                                   ")"));
  }
  if (!seed.has_value() && !s.reset_once) seed = 0;
  s.pool.ParallelFor(n, [&](int i, int) {
    std::optional<std::uint64_t> seed_i;
    if (seed.has_value()) seed_i = *seed + static_cast<std::uint64_t>(i);
    s.errors[i] = s.ResetOne(i, seed_i, options);
    if (!s.errors[i].ok()) return;
    s.ClearInfo(i);
    s.batch.autoreset[i] = 0;
    s.batch.final_valid[i] = 0;
    s.WriteObservation(i, s.Row(i));
  });
  for (int i = 0; i < n; ++i) {
    const absl::Status& e = s.errors[i];
    if (!e.ok()) return absl::Status(e.code(), absl::StrCat("env ", i, ": ", e.message()));
  }
  s.reset_once = true;
  s.batch.prediction_failures = 0;
  for (std::int64_t f : s.failures) s.batch.prediction_failures += f;
  return &s.batch;
}

absl::StatusOr<const VectorBatch*> VectorEnv::Step(absl::Span<const double> actions) {
  State& s = *state_;
  const int n = s.batch.num_envs;
  // Validate the whole batch before any env moves.
  if (actions.size() != static_cast<size_t>(n) * kActionSize) {
    return absl::InvalidArgumentError(absl::StrCat("actions: ", actions.size(), " values, need ", n, " envs × ",
                                                   kActionSize, " = ", n * kActionSize));
  }
  for (size_t k = 0; k < actions.size(); ++k) {
    if (!std::isfinite(actions[k])) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "actions[%d][%d] (env %d, %s) is %s; actions must be finite", k / 2, k % 2, k / 2, k % 2 == 0 ? "vx" : "vy",
          std::isnan(actions[k]) ? "NaN" : (actions[k] > 0 ? "+Inf" : "-Inf")));
    }
  }
  if (!s.reset_once) return absl::FailedPreconditionError("Step before the first Reset");

  s.actions = actions;
  // One captured pointer: the std::function stays in its small buffer (no allocation).
  s.pool.ParallelFor(n, [state = &s](int i, int) { state->errors[i] = state->StepOne(i); });
  for (int i = 0; i < n; ++i) {
    // Env::Step can only fail here on an internal inconsistency (the batch was validated).
    const absl::Status& e = s.errors[i];
    if (!e.ok()) return absl::InternalError(absl::StrCat("env ", i, ": ", e.message()));
  }
  std::int64_t failures = 0;
  for (std::int64_t f : s.failures) failures += f;
  s.batch.prediction_failures = failures;
  return &s.batch;
}

}  // namespace atom::env
