#include "clients/bench/experiment.h"

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <thread>
#include <variant>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "clients/bench/policies.h"
#include "env/scenario_loader.h"

namespace atom::bench {
namespace {

struct Job {
  int scenario = 0;
  std::string predictor;
  std::uint64_t seed = 0;
};

absl::StatusOr<std::unique_ptr<Predictor>> MakeRunPredictor(const std::string& kind, const env::Env& env,
                                                            const PredictorConfig& config, int horizon) {
  if (kind == "none") return std::unique_ptr<Predictor>();
  return MakePredictor(kind, env.MakeScene(horizon), config);
}

absl::StatusOr<RunResult> RunOne(const std::string& source, const env::ScenarioSpec& scenario, const Job& job,
                                 const ExperimentConfig& config, const PredictorCatalog& catalog,
                                 const std::function<void(const RunLabels&, const RoundResult&)>& on_round) {
  const auto start = std::chrono::steady_clock::now();
  const RunPartsRequest request{
      source,         &scenario,      job.predictor,     PredictorConfigFor(scenario, config.predictor_config),
      config.planner, config.horizon, config.human_noise};
  absl::StatusOr<RunParts> parts = config.make_parts ? config.make_parts(request) : LocalRunParts(request);
  if (!parts.ok()) return parts.status();
  env::EnvInterface& env = *parts->env;
  RobotPolicy& policy = *parts->policy;

  RunResult run;
  run.spec = env.Spec();
  const PredictorTraits* traits = catalog.Find(job.predictor);  // null for "none"
  run.labels = {run.spec.scenario, job.predictor, std::string(policy.Name()), job.seed,
                traits != nullptr && traits->robot_is_belief};
  const int rounds = config.rounds > 0 ? config.rounds : run.spec.num_rounds;
  for (int r = 0; r < rounds; ++r) {
    absl::StatusOr<RoundResult> result = RunRound(env, r, RoundSeed(job.seed, r), parts->predictor.get(), policy);
    if (!result.ok()) {
      return absl::Status(result.status().code(),
                          absl::StrCat(run.labels.scenario, " / ", job.predictor, " / seed ", job.seed, " round ",
                                       r + 1, ": ", result.status().message()));
    }
    run.rounds.push_back(*std::move(result));
    on_round(run.labels, run.rounds.back());
  }
  run.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return run;
}

}  // namespace

const PredictorTraits* PredictorCatalog::Find(std::string_view kind) const {
  for (const PredictorTraits& t : kinds) {
    if (t.kind == kind) return &t;
  }
  return nullptr;
}

std::string PredictorCatalog::Names() const {
  std::vector<std::string> names;
  for (const PredictorTraits& t : kinds) names.push_back(t.kind);
  return absl::StrJoin(names, ", ");
}

PredictorCatalog RegistryCatalog() {
  PredictorCatalog catalog{.source = "the in-process registry", .kinds = {}};
  for (const PredictorEntry& e : Predictors()) {
    catalog.kinds.push_back({.kind = e.kind, .has_theta = e.has_theta, .robot_is_belief = e.robot_is_belief});
  }
  return catalog;
}

absl::StatusOr<RunParts> LocalRunParts(const RunPartsRequest& request) {
  absl::StatusOr<env::Env> env = env::Env::Create(*request.scenario);
  if (!env.ok()) return env.status();
  RunParts parts;
  absl::StatusOr<std::unique_ptr<Predictor>> predictor =
      MakeRunPredictor(request.predictor, *env, request.predictor_config, request.horizon);
  if (!predictor.ok()) return predictor.status();
  parts.predictor = *std::move(predictor);
  absl::StatusOr<std::unique_ptr<RobotPolicy>> policy =
      MakePolicy(request.planner, *request.scenario, env->MakeScene(request.horizon));
  if (!policy.ok()) return policy.status();
  parts.policy = *std::move(policy);
  parts.env = std::make_unique<env::Env>(*std::move(env));
  return parts;
}

void SetScriptedHumanNoise(env::ScenarioSpec& scenario, double sigma) {
  for (env::RoundSpec& round : scenario.rounds) {
    for (env::HumanBehaviorSpec& h : round.humans) {
      if (!std::holds_alternative<env::SocialForceBehaviorParams>(h.model)) h.noise_std = sigma;
    }
  }
}

PredictorConfig PredictorConfigFor(const env::ScenarioSpec& scenario, const PredictorConfig& base) {
  PredictorConfig config = base;
  std::vector<BehaviourParams> priors;
  for (const env::AgentSpec& a : scenario.agents) {
    if (!a.belief_prior) return config;
    priors.push_back({a.belief_prior->v_max, a.belief_prior->preferred_distance});
  }
  config.atom.priors = std::move(priors);
  return config;
}

absl::StatusOr<std::vector<RunResult>> RunExperiment(const ExperimentConfig& config, const ProgressFn& progress) {
  if (config.seeds < 1) return absl::InvalidArgumentError("--seeds must be >= 1");
  if (config.jobs < 1) return absl::InvalidArgumentError("--jobs must be >= 1");
  if (config.human_noise && !(*config.human_noise >= 0.0 && *config.human_noise <= kMaxHumanNoise)) {
    return absl::InvalidArgumentError(
        absl::StrCat("--human-noise ", *config.human_noise, ": must be in [0, ", kMaxHumanNoise, "] m"));
  }
  if (config.predictors.empty()) return absl::InvalidArgumentError("--predictors: none given");
  const PredictorCatalog catalog = config.catalog.value_or(RegistryCatalog());
  for (const std::string& p : config.predictors) {
    if (p != "none" && catalog.Find(p) == nullptr) {
      return absl::InvalidArgumentError(absl::StrCat("--predictors: unknown predictor '", p, "' (", catalog.source,
                                                     " offers ", catalog.Names(), "; or none)"));
    }
    if (p == "none" && PolicyNeedsPredictor(config.planner)) {
      return absl::InvalidArgumentError(
          "--predictors none: the planner plans on predictions; use --planner go_to_goal");
    }
  }
  std::vector<env::ScenarioSpec> scenarios;
  int rounds_total = 0;
  for (const std::string& name : config.scenarios) {
    absl::StatusOr<env::ScenarioSpec> s = env::LoadScenario(name);
    if (!s.ok()) return s.status();
    if (config.human_noise) SetScriptedHumanNoise(*s, *config.human_noise);
    const int available = static_cast<int>(s->rounds.size());
    if (config.rounds > available) {
      return absl::InvalidArgumentError(
          absl::StrCat("--rounds ", config.rounds, ": scenario '", s->name, "' has only ", available, " rounds"));
    }
    rounds_total +=
        (config.rounds > 0 ? config.rounds : available) * config.seeds * static_cast<int>(config.predictors.size());
    scenarios.push_back(*std::move(s));
  }
  // A config error (unknown planner, bad priors) should surface before hours of running.
  for (size_t s = 0; s < scenarios.size(); ++s) {
    absl::StatusOr<env::Env> env = env::Env::Create(scenarios[s]);
    if (!env.ok()) return env.status();
    for (const std::string& p : config.catalog ? std::vector<std::string>{} : config.predictors) {
      absl::StatusOr<std::unique_ptr<Predictor>> predictor =
          MakeRunPredictor(p, *env, PredictorConfigFor(scenarios[s], config.predictor_config), config.horizon);
      if (!predictor.ok()) return predictor.status();
    }
    if (absl::StatusOr<std::unique_ptr<RobotPolicy>> policy =
            MakePolicy(config.planner, scenarios[s], env->MakeScene(config.horizon));
        !policy.ok()) {
      return policy.status();
    }
  }

  std::vector<Job> jobs;
  for (size_t s = 0; s < scenarios.size(); ++s) {
    for (const std::string& p : config.predictors) {
      for (int k = 0; k < config.seeds; ++k) jobs.push_back({static_cast<int>(s), p, config.first_seed + k});
    }
  }
  std::vector<absl::StatusOr<RunResult>> results(jobs.size(), absl::UnknownError("not run"));
  std::mutex progress_mutex;
  int rounds_done = 0;
  auto on_round = [&](const RunLabels& labels, const RoundResult& round) {
    std::lock_guard<std::mutex> lock(progress_mutex);
    ++rounds_done;
    if (progress) progress(labels, round, rounds_done, rounds_total);
  };
  std::atomic<size_t> next{0};
  std::atomic<bool> failed{false};
  auto worker = [&] {
    for (size_t j; !failed && (j = next.fetch_add(1)) < jobs.size();) {
      results[j] =
          RunOne(config.scenarios[jobs[j].scenario], scenarios[jobs[j].scenario], jobs[j], config, catalog, on_round);
      if (!results[j].ok()) failed = true;
    }
  };
  const int threads = std::min<int>(config.jobs, static_cast<int>(jobs.size()));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();

  std::vector<RunResult> runs;
  for (absl::StatusOr<RunResult>& r : results) {
    if (!r.ok() && r.status().code() != absl::StatusCode::kUnknown) return r.status();
    if (r.ok()) runs.push_back(*std::move(r));
  }
  if (runs.size() != jobs.size()) return absl::InternalError("a run did not finish");
  return runs;
}

}  // namespace atom::bench
