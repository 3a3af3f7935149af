// An atom-bench experiment: every (scenario, predictor, seed) is one *run* — a fresh world and
// a fresh predictor that play all the scenario's rounds in order, so what the predictor learns
// (θ̂) carries from round to round, as in the paper's long-term interaction. Every predictor
// sees an identical world: the same scenario, the same seed, hence the same human scripts.
// Runs are independent and may execute in parallel; results come back in a fixed order
// (scenario, then predictor, then seed), so the output does not depend on `jobs`.
//
// Noisy humans (ExperimentConfig::human_noise, atom-bench --human-noise σ): every scripted
// human (scripted_path and doorway models) of every round gets the scenario field noise_std = σ,
// i.e. independent N(0, σ²) offsets per axis of each scripted point, drawn from the Env's seeded
// generator (env/behavior.h); social-force humans keep theirs. The seed of a run then picks the
// humans' noise, so K seeds are K different worlds and the summaries' intervals are over them.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "atom/predictors.h"
#include "clients/bench/closed_loop.h"
#include "clients/bench/output.h"
#include "clients/bench/policies.h"
#include "env/env.h"
#include "env/scenario.h"

namespace atom::bench {

// What a run needs to know of a predictor kind besides its name. From the in-process registry
// (atom/predictors.h) for predictors built here, from the server's ListPredictors (PredictorInfo)
// for remote ones (RemotePredictorCatalog, clients/bench/remote_parts.h).
struct PredictorTraits {
  std::string kind;
  bool has_theta = false;        // reports θ̂ and its covariance
  bool robot_is_belief = false;  // its robot trajectory is the human's belief: belief_ade is reported
};

// The kinds an experiment may name, and where they come from (for messages).
struct PredictorCatalog {
  std::string source;  // e.g. "the in-process registry", "the server at HOST:PORT"
  std::vector<PredictorTraits> kinds;

  const PredictorTraits* Find(std::string_view kind) const;
  std::string Names() const;  // "a, b, c"
};

// The registry's kinds (Predictors()).
PredictorCatalog RegistryCatalog();

// The pieces one run plays with. In-process by default (LocalRunParts); atom-bench --server
// builds them behind atomd's services instead (clients/bench/remote_parts.h).
struct RunParts {
  std::unique_ptr<env::EnvInterface> env;
  std::unique_ptr<Predictor> predictor;  // null for the predictor "none"
  std::unique_ptr<RobotPolicy> policy;
};

struct RunPartsRequest {
  std::string scenario_source;                  // as in ExperimentConfig::scenarios (name or path)
  const env::ScenarioSpec* scenario = nullptr;  // its loaded spec
  std::string predictor;                        // a kind of the experiment's catalog or "none"
  PredictorConfig predictor_config;             // with the scenario's belief priors filled in
  std::string planner;
  int horizon = 10;
  std::optional<double> human_noise;  // as ExperimentConfig::human_noise (`scenario` has it applied)
};

using RunPartsFactory = std::function<absl::StatusOr<RunParts>(const RunPartsRequest&)>;

absl::StatusOr<RunParts> LocalRunParts(const RunPartsRequest& request);

struct ExperimentConfig {
  std::vector<std::string> scenarios;   // built-in names or .textproto paths
  std::vector<std::string> predictors;  // kinds of `catalog` or "none"
  std::string planner = "sampling_mpc";
  int seeds = 1;  // runs per (scenario, predictor): seeds first_seed, first_seed+1, …
  std::uint64_t first_seed = 0;
  int rounds = 0;                     // 0 = all of the scenario's rounds
  int horizon = 10;                   // predicted steps
  int jobs = 1;                       // runs in parallel
  std::optional<double> human_noise;  // σ (m) for every scripted human; unset: the scenario's own
  PredictorConfig predictor_config;   // the scenario's belief priors are filled in per run
  RunPartsFactory make_parts;         // null: LocalRunParts
  // The kinds `predictors` may name. Unset: the registry's, and each predictor is built once in
  // process before the runs to check its config. Set (predictors behind a server: make_parts
  // builds them there): names are checked against it, the rest by the server's CreateSession.
  std::optional<PredictorCatalog> catalog;
};

struct RunResult {
  RunLabels labels;
  env::EnvSpec spec;
  std::vector<RoundResult> rounds;
  double wall_time_s = 0.0;
};

// Called after every finished round (from any thread, serialised).
using ProgressFn =
    std::function<void(const RunLabels& labels, const RoundResult& round, int rounds_done, int rounds_total)>;

// Loads the scenarios and validates the config (unknown names → InvalidArgument) before
// anything runs.
absl::StatusOr<std::vector<RunResult>> RunExperiment(const ExperimentConfig& config, const ProgressFn& progress);

// The largest --human-noise accepted (m per axis): beyond it a scripted point jumps by metres.
inline constexpr double kMaxHumanNoise = 1.0;

// Sets noise_std = sigma on every scripted_path and doorway human of every round of `scenario`.
void SetScriptedHumanNoise(env::ScenarioSpec& scenario, double sigma);

// The predictor config of one scenario: `base` with the scenario's belief priors as the AToM
// prior (when every agent has one).
PredictorConfig PredictorConfigFor(const env::ScenarioSpec& scenario, const PredictorConfig& base);

}  // namespace atom::bench
