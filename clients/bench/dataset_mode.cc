#include "clients/bench/dataset_mode.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "atom/predictors.h"
#include "clients/bench/output_dir.h"
#include "clients/bench/slow_people.h"
#include "clients/dataset/dataset_eval.h"
#include "clients/dataset/pedestrian_data.h"

namespace atom::bench {
namespace {

constexpr int kGameAgents = 4;  // the target person and its 3 nearest neighbours

PredictorConfig RealDataConfig(const DatasetPrior& prior) {
  PredictorConfig config;
  config.atom.human_prior = {prior.v_max, prior.preferred_distance};
  config.atom.prior_sd = {0.5, 0.4};
  config.atom.local_game_neighbours = prior.local_game_neighbours;
  if (prior.process_sd_vmax) config.atom.process_sd.v_max = *prior.process_sd_vmax;
  if (prior.process_sd_distance) config.atom.process_sd.preferred_distance = *prior.process_sd_distance;
  config.sf.default_preferred_speed = 0.0;  // standing people keep standing
  return config;
}

}  // namespace

int RunDatasetMode(const std::string& data_dir, const std::string& predictors_arg, const std::string& goals_arg,
                   int max_windows, int jobs, const DatasetPrior& prior, bool train_scenes, const std::string& out_dir,
                   const std::vector<std::string>& command) {
  std::vector<std::string> predictors;
  for (absl::string_view p : absl::StrSplit(predictors_arg, ',', absl::SkipEmpty())) predictors.emplace_back(p);
  std::vector<dataset::GoalSource> goals;
  for (absl::string_view g : absl::StrSplit(goals_arg, ',', absl::SkipEmpty())) {
    absl::StatusOr<dataset::GoalSource> goal = dataset::ParseGoalSource(std::string(g));
    if (!goal.ok() || *goal == dataset::GoalSource::kNone) {
      std::cerr << "atom-bench: --goals: '" << g << "' is not a goal source (heading, track_end)\n";
      return 2;
    }
    goals.push_back(*goal);
  }
  const PredictorConfig config = RealDataConfig(prior);
  for (const std::string& p : predictors) {
    SceneSpec probe;
    probe.kinds = {AgentKind::kHuman};
    probe.goals = {Vec2::Zero()};
    probe.radii = {0.25};
    if (absl::StatusOr<std::unique_ptr<Predictor>> ok = MakePredictor(p, probe, config); !ok.ok()) {
      std::cerr << "atom-bench: --predictors: " << ok.status().message() << "\n";
      return 2;
    }
  }

  // The output folder is checked (and locked) before the evaluation, not after it.
  absl::StatusOr<std::unique_ptr<OutputDir>> out = OutputDir::Open(out_dir, "dataset", command);
  if (!out.ok()) {
    std::cerr << "atom-bench: " << out.status().message() << "\n";
    return 2;
  }
  for (const std::string& name : (*out)->removed_leftovers()) {
    std::cerr << "atom-bench: removed " << name << " (left by an interrupted run) from " << out_dir << "\n";
  }
  absl::StatusOr<std::vector<dataset::SceneWindows>> scenes = dataset::LoadEthUcyBenchmark(data_dir);
  if (!scenes.ok()) {
    std::cerr << "atom-bench: " << scenes.status().message() << "\n";
    return 2;
  }
  std::cout << "ETH/UCY test sets (windows / person-samples), found vs the published protocol's:\n";
  for (size_t i = 0; i < scenes->size(); ++i) {
    const dataset::BenchmarkScene& expected = dataset::EthUcyBenchmark()[i];
    const dataset::SceneWindows& s = (*scenes)[i];
    std::cout << absl::StrFormat(
        "  %-6s %5d / %6d   expected %5d / %6d  %s\n", s.name, s.windows.size(), s.num_samples(),
        expected.expected_windows, expected.expected_samples,
        static_cast<int>(s.windows.size()) == expected.expected_windows && s.num_samples() == expected.expected_samples
            ? "ok"
            : "MISMATCH");
  }
  std::vector<dataset::SceneWindows> train;
  if (train_scenes) {
    absl::StatusOr<std::vector<dataset::SceneWindows>> loaded = dataset::LoadEthUcyTrainOnly(data_dir);
    if (!loaded.ok()) {
      std::cerr << "atom-bench: " << loaded.status().message() << "\n";
      return 2;
    }
    train = *std::move(loaded);
    std::cout << "Train-only recordings (windows / person-samples; not in the mean rows):\n";
    for (const dataset::SceneWindows& s : train) {
      std::cout << absl::StrFormat("  %-22s %5d / %6d\n", s.name, s.windows.size(), s.num_samples());
    }
  }
  if (max_windows > 0)
    std::cout << "  evaluating " << max_windows << " evenly spaced windows per scene (--max-windows)\n";
  std::cout << "Goal `track_end` is an oracle (the person's last position in the file, where they leave the "
               "scene), like the true goals the paper gave MemoNet; `heading` uses observed data only.\n";

  std::vector<dataset::SceneMetrics> rows;
  for (const std::string& p : predictors) {
    const PredictorEntry& entry = **FindPredictor(p);  // a known kind: MakePredictor accepted it above
    const bool goal_driven = entry.goal_driven;
    const std::vector<dataset::GoalSource> sources = goal_driven ? goals : std::vector{dataset::GoalSource::kNone};
    for (dataset::GoalSource goal : sources) {
      dataset::EvalOptions options;
      options.goal = goal;
      options.predictor = p;
      options.max_windows_per_scene = max_windows;
      options.num_threads = jobs;
      if (entry.observe_cost != nullptr) {
        options.max_agents = prior.local_game_neighbours > 0 ? kMaxSceneAgents : kGameAgents;
      }
      std::string scene_name;
      options.progress = [&](std::int64_t done, std::int64_t total) {
        if (done == total || done % 500 == 0) {
          std::cerr << absl::StrFormat("\r%s/%s: %lld/%lld samples", p, dataset::GoalSourceName(goal), done, total)
                    << (done == total ? "\n" : "") << std::flush;
        }
      };
      const auto make = [&](const SceneSpec& scene, const dataset::TaskObservation& seen) {
        if (!prior.noise_from_tracks || !(*prior.noise_from_tracks > 0.0) || !std::isfinite(seen.track_roughness)) {
          return MakePredictor(p, scene, config);
        }
        PredictorConfig noisy = config;
        noisy.atom.position_noise_sd = std::max(*prior.noise_from_tracks * seen.track_roughness, kMinPositionNoise);
        noisy.atom.velocity_noise_sd = std::sqrt(2.0) * noisy.atom.position_noise_sd / scene.dt;
        return MakePredictor(p, scene, noisy);
      };
      const dataset::PredictorFactory factory =
          [&](const SceneSpec& scene,
              const dataset::TaskObservation& seen) -> absl::StatusOr<std::unique_ptr<Predictor>> {
        absl::StatusOr<std::unique_ptr<Predictor>> predictor = make(scene, seen);
        if (!predictor.ok() || !goal_driven || !(prior.extrapolate_below > 0.0)) return predictor;
        return ConstantVelocityBelow::Create(*std::move(predictor), prior.extrapolate_below);
      };
      absl::StatusOr<std::vector<dataset::SceneMetrics>> result = dataset::EvaluateWindows(*scenes, factory, options);
      if (!result.ok()) {
        std::cerr << "atom-bench: " << p << ": " << result.status().message() << "\n";
        return 1;
      }
      rows.insert(rows.end(), result->begin(), result->end());
      if (train.empty()) continue;
      result = dataset::EvaluateWindows(train, factory, options);
      if (!result.ok()) {
        std::cerr << "atom-bench: " << p << ": " << result.status().message() << "\n";
        return 1;
      }
      for (const dataset::SceneMetrics& r : *result) {
        if (r.scene != "mean") rows.push_back(r);
      }
    }
  }

  std::cout << absl::StrFormat("\n%-12s %-10s %-6s %8s %8s %8s %8s\n", "predictor", "goal", "scene", "windows",
                               "samples", "ADE [m]", "FDE [m]");
  for (const dataset::SceneMetrics& r : rows) {
    std::cout << absl::StrFormat("%-12s %-10s %-6s %8d %8d %8.3f %8.3f\n", r.predictor, r.goal, r.scene, r.windows,
                                 r.samples, r.ade, r.fde);
  }
  constexpr char kFile[] = "dataset_metrics.csv";
  if (absl::Status s = (*out)->Write(kFile, dataset::DatasetMetricsCsv(rows)); !s.ok()) {
    std::cerr << "atom-bench: " << s.message() << "\n";
    return 1;
  }
  if (absl::StatusOr<std::vector<std::string>> committed = (*out)->Commit(); !committed.ok()) {
    std::cerr << "atom-bench: " << committed.status().message() << "\n";
    return 1;
  }
  std::cout << "wrote " << (std::filesystem::path(out_dir) / kFile).string() << "\n";
  return 0;
}

}  // namespace atom::bench
