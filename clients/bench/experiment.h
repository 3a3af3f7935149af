// An atom-bench experiment: every (scenario, predictor, seed) is one *run* — a fresh world and
// a fresh predictor that play all the scenario's rounds in order, so what the predictor learns
// (θ̂) carries from round to round, as in the paper's long-term interaction. Every predictor
// sees an identical world: the same scenario, the same seed, hence the same human scripts.
// Runs are independent and may execute in parallel; results come back in a fixed order
// (scenario, then predictor, then seed), so the output does not depend on `jobs`.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "atom/predictors.h"
#include "clients/bench/closed_loop.h"
#include "clients/bench/output.h"
#include "env/env.h"
#include "env/scenario.h"

namespace atom::bench {

struct ExperimentConfig {
  std::vector<std::string> scenarios;   // built-in names or .textproto paths
  std::vector<std::string> predictors;  // PredictorKinds() or "none"
  std::string planner = "sampling_mpc";
  int seeds = 1;                 // runs per (scenario, predictor): seeds first_seed, first_seed+1, …
  std::uint64_t first_seed = 0;
  int rounds = 0;                // 0 = all of the scenario's rounds
  int horizon = 10;              // predicted steps
  int jobs = 1;                  // runs in parallel
  PredictorConfig predictor_config;  // the scenario's belief priors are filled in per run
};

struct RunResult {
  RunLabels labels;
  env::EnvSpec spec;
  std::vector<RoundResult> rounds;
  double wall_time_s = 0.0;
};

// Called after every finished round (from any thread, serialised).
using ProgressFn = std::function<void(const RunLabels& labels, const RoundResult& round, int rounds_done,
                                      int rounds_total)>;

// Loads the scenarios and validates the config (unknown names → InvalidArgument) before
// anything runs.
absl::StatusOr<std::vector<RunResult>> RunExperiment(const ExperimentConfig& config, const ProgressFn& progress);

// The predictor config of one scenario: `base` with the scenario's belief priors as the AToM
// prior (when every agent has one).
PredictorConfig PredictorConfigFor(const env::ScenarioSpec& scenario, const PredictorConfig& base);

}  // namespace atom::bench
