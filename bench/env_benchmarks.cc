// BM_EnvStep/<scenario>: one Env::Step (one control period: physics substeps, behaviours,
// collision checks, observation) with a go-to-goal robot, in-process. When the round ends the
// next round is reset inside the timed loop (amortised over the round's steps), as an RL
// client's loop would; items_per_second is the sustained step rate.
//
// BM_VectorEnvStep/<scenario>/envs:N/threads:T: one VectorEnv::Step of N envs on T threads
// (next-step autoreset, go-to-goal robots); items_per_second counts env-steps (N per batch).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "env/env.h"
#include "env/scenario_loader.h"
#include "bench/vector_actions.h"
#include "env/vector_env.h"

namespace {

void BM_EnvStep(benchmark::State& state, const char* scenario) {
  absl::StatusOr<atom::env::Env> env = atom::env::MakeEnv(scenario);
  if (!env.ok()) {
    state.SkipWithError(std::string(env.status().message()).c_str());
    return;
  }
  const int robot = env->Spec().robot;
  const double vmax = env->Spec().robot_max_speed;
  if (!env->Reset(0).ok()) std::abort();
  std::int64_t resets = 0;
  for (auto _ : state) {
    const atom::env::AgentObservation& r = env->observation().agents[robot];
    const atom::Vec2 d = r.goal - r.position;
    const double n = d.norm();
    const atom::Vec2 action = n > 1e-9 ? atom::Vec2(d * (std::min(vmax, n) / n)) : atom::Vec2::Zero();
    absl::StatusOr<atom::env::StepResult> s = env->Step(action);
    benchmark::DoNotOptimize(s);
    if (s->terminated || s->truncated) {
      if (!env->Reset().ok()) std::abort();
      ++resets;
    }
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["resets"] = benchmark::Counter(static_cast<double>(resets));
}

BENCHMARK_CAPTURE(BM_EnvStep, exchange, "exchange");
BENCHMARK_CAPTURE(BM_EnvStep, corridor, "corridor");
BENCHMARK_CAPTURE(BM_EnvStep, doorway, "doorway");

void BM_VectorEnvStep(benchmark::State& state, const char* scenario) {
  absl::StatusOr<atom::env::ScenarioSpec> spec = atom::env::LoadScenario(scenario);
  if (!spec.ok()) {
    state.SkipWithError(std::string(spec.status().message()).c_str());
    return;
  }
  const int n = static_cast<int>(state.range(0));
  atom::env::VectorEnvOptions options;
  options.num_envs = n;
  options.threads = static_cast<int>(state.range(1));
  absl::StatusOr<atom::env::VectorEnv> vec = atom::env::VectorEnv::Create(*spec, options);
  if (!vec.ok() || !vec->Reset(0).ok()) std::abort();
  const int robot = vec->single_spec().robot;
  const double vmax = vec->single_spec().robot_max_speed;
  std::vector<double> actions;
  for (auto _ : state) {
    atom::bench::GoToGoalActions(vec->batch(), robot, vmax, &actions);
    absl::StatusOr<const atom::env::VectorBatch*> r = vec->Step(actions);
    if (!r.ok()) std::abort();
    benchmark::DoNotOptimize(r);
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK_CAPTURE(BM_VectorEnvStep, exchange, "exchange")
    ->ArgNames({"envs", "threads"})
    ->ArgsProduct({{1, 16, 64}, {1, 2}})
    ->UseRealTime();

}  // namespace
