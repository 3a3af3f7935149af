// atom-bench: runs scenarios round by round in-process with a predictor and a planner, and
// writes the paper's per-round metrics.
//
//   atom-bench --scenario exchange|corridor|doorway|all|PATH [--rounds N] [--seed S] [--out DIR]
//              [--predictor none] [--planner go_to_goal]
//
// Progress goes to stderr (one line per round), the table to stdout, and DIR/metrics.csv,
// DIR/episodes.jsonl and DIR/rounds.jsonl are written atomically at the end (formats in
// clients/bench/output.h). Exit status: 0 on success, 1 on a run error, 2 on bad arguments.
#include <cstdint>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "clients/bench/closed_loop.h"
#include "clients/bench/output.h"
#include "env/env.h"
#include "env/scenario_loader.h"

namespace atom::bench {
namespace {

struct Args {
  std::string scenario = "all";
  int rounds = 0;  // 0 = all of the scenario's rounds
  std::uint64_t seed = 0;
  std::string out = "out/bench";
  std::string predictor = "none";
  std::string planner = "go_to_goal";
};

// Predictors and planners known to atom-bench; later ones are added here.
absl::StatusOr<std::unique_ptr<Predictor>> MakePredictor(const std::string& kind, const env::Env& env) {
  if (kind == "none") return std::unique_ptr<Predictor>();
  return absl::InvalidArgumentError(absl::StrCat("--predictor: unknown predictor '", kind, "' (available: none)"));
}

absl::StatusOr<std::unique_ptr<RobotPolicy>> MakePolicy(const std::string& kind, const env::Env& env) {
  if (kind == "go_to_goal") return std::unique_ptr<RobotPolicy>(std::make_unique<GoToGoalPolicy>());
  return absl::InvalidArgumentError(absl::StrCat("--planner: unknown planner '", kind, "' (available: go_to_goal)"));
}

int Run(const Args& args) {
  std::vector<std::string> scenarios;
  if (args.scenario == "all") {
    scenarios = env::BuiltinScenarioNames();
  } else {
    scenarios = {args.scenario};
  }
  std::string csv = MetricsCsvHeader();
  std::string episodes;
  std::string rounds_jsonl;
  std::string table = TableHeader();

  for (const std::string& name : scenarios) {
    absl::StatusOr<env::Env> env = env::MakeEnv(name);
    if (!env.ok()) {
      std::cerr << "atom-bench: " << env.status().message() << "\n";
      return 2;
    }
    absl::StatusOr<std::unique_ptr<Predictor>> predictor = MakePredictor(args.predictor, *env);
    absl::StatusOr<std::unique_ptr<RobotPolicy>> policy = MakePolicy(args.planner, *env);
    if (!predictor.ok() || !policy.ok()) {
      std::cerr << "atom-bench: " << (!predictor.ok() ? predictor.status() : policy.status()).message() << "\n";
      return 2;
    }
    const int available = env->Spec().num_rounds;
    if (args.rounds > available) {
      std::cerr << "atom-bench: --rounds " << args.rounds << ": scenario '" << env->Spec().scenario << "' has only "
                << available << " rounds\n";
      return 2;
    }
    const int rounds = args.rounds > 0 ? args.rounds : available;
    const RunLabels labels{env->Spec().scenario, args.predictor, std::string((*policy)->Name()), args.seed};
    for (int r = 0; r < rounds; ++r) {
      absl::StatusOr<RoundResult> result =
          RunRound(*env, r, RoundSeed(args.seed, r), predictor->get(), **policy);
      if (!result.ok()) {
        std::cerr << "atom-bench: " << labels.scenario << " round " << r + 1 << ": " << result.status() << "\n";
        return 1;
      }
      const RoundMetrics& m = result->metrics;
      std::cerr << absl::StrFormat(
          "[%s] round %d/%d (%s): %d steps, %s, detour %.3f m, min dist %.3f m, %d collision%s (%.1f ms)\n",
          labels.scenario, r + 1, rounds, result->label, m.steps,
          m.time_to_goal.reached ? absl::StrFormat("goal in %.1f s", m.time_to_goal.seconds)
                                 : absl::StrFormat("goal not reached (%s)", result->terminated ? "terminated" : "truncated"),
          m.detour, m.min_distance_any, m.collisions, m.collisions == 1 ? "" : "s", result->wall_time_s * 1e3);
      absl::StrAppend(&csv, MetricsCsvRow(labels, *result));
      absl::StrAppend(&episodes, EpisodeJsonLines(labels, env->Spec(), *result));
      absl::StrAppend(&rounds_jsonl, RoundJsonLine(labels, *result));
      absl::StrAppend(&table, TableRow(labels, *result));
    }
  }

  std::cout << table << "(* = goal not reached: time to goal is the round's duration)\n";
  const std::filesystem::path out(args.out);
  for (const auto& [file, contents] : {std::pair<std::string, const std::string*>{"metrics.csv", &csv},
                                       {"episodes.jsonl", &episodes},
                                       {"rounds.jsonl", &rounds_jsonl}}) {
    if (absl::Status s = WriteFileAtomically(out / file, *contents); !s.ok()) {
      std::cerr << "atom-bench: " << s.message() << "\n";
      return 1;
    }
  }
  std::cout << "wrote " << (out / "metrics.csv").string() << ", " << (out / "episodes.jsonl").string() << ", "
            << (out / "rounds.jsonl").string() << "\n";
  return 0;
}

}  // namespace
}  // namespace atom::bench

int main(int argc, char** argv) {
  atom::bench::Args args;
  CLI::App app{"atom-bench: run AToM Gym scenarios round by round and write per-round metrics"};
  app.add_option("--scenario", args.scenario, "exchange, corridor, doorway, all, or a .textproto path")
      ->capture_default_str();
  app.add_option("--rounds", args.rounds, "number of rounds to run from round 1 (default: all)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--seed", args.seed, "run seed (each round derives its own)")->capture_default_str();
  app.add_option("--out", args.out, "output directory")->capture_default_str();
  app.add_option("--predictor", args.predictor, "human-motion predictor: none")->capture_default_str();
  app.add_option("--planner", args.planner, "robot planner: go_to_goal")->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  return atom::bench::Run(args);
}
