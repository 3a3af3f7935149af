// atom-bench with noisy humans (ExperimentConfig::human_noise, --human-noise): the noise reaches
// the scripted humans only, every seed is another world while one seed is reproducible, the
// summary's intervals are over seeds, and the claims are read on those intervals.
#include <cmath>
#include <string>
#include <variant>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "absl/strings/match.h"
#include "clients/bench/experiment.h"
#include "clients/bench/output.h"
#include "clients/bench/summary.h"
#include "env/scenario_loader.h"

namespace atom::bench {
namespace {

// Cheap runs: constant velocity, the first rounds of exchange.
ExperimentConfig NoisyExchange(int seeds, int rounds, double sigma) {
  ExperimentConfig config;
  config.scenarios = {"exchange"};
  config.predictors = {"cv"};
  config.seeds = seeds;
  config.rounds = rounds;
  config.human_noise = sigma;
  return config;
}

// Every human position of every knot of every round of `run`.
std::vector<Vec2> HumanPositions(const RunResult& run) {
  std::vector<Vec2> out;
  for (const RoundResult& r : run.rounds) {
    for (const env::Observation& o : r.observations) {
      for (const env::AgentObservation& a : o.agents) {
        if (a.kind == AgentKind::kHuman) out.push_back(a.position);
      }
    }
  }
  return out;
}

double MaxGap(const std::vector<Vec2>& a, const std::vector<Vec2>& b) {
  double gap = 0.0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) gap = std::max(gap, (a[i] - b[i]).norm());
  return gap;
}

TEST(HumanNoise, ReachesEveryScriptedAndDoorwayHumanButNoSocialForceOne) {
  env::ScenarioSpec corridor = env::LoadScenario("corridor").value();
  ASSERT_GE(corridor.rounds.size(), 2u);
  ASSERT_EQ(corridor.rounds[1].humans.size(), 2u);
  corridor.rounds[1].humans[1].model = env::SocialForceBehaviorParams{};
  corridor.rounds[1].humans[1].noise_std = 0.02;
  SetScriptedHumanNoise(corridor, 0.05);
  for (size_t r = 0; r < corridor.rounds.size(); ++r) {
    for (size_t h = 0; h < corridor.rounds[r].humans.size(); ++h) {
      const env::HumanBehaviorSpec& human = corridor.rounds[r].humans[h];
      EXPECT_EQ(human.noise_std, r == 1 && h == 1 ? 0.02 : 0.05) << "round " << r << " human " << h;
    }
  }
  env::ScenarioSpec doorway = env::LoadScenario("doorway").value();
  SetScriptedHumanNoise(doorway, 0.05);
  for (const env::RoundSpec& round : doorway.rounds) {
    for (const env::HumanBehaviorSpec& human : round.humans) {
      EXPECT_TRUE(std::holds_alternative<env::DoorwayParams>(human.model));
      EXPECT_EQ(human.noise_std, 0.05);
    }
  }
}

TEST(HumanNoise, EverySeedIsAnotherWorldAndOneSeedIsReproducible) {
  const std::vector<RunResult> runs = RunExperiment(NoisyExchange(2, 2, 0.05), {}).value();
  ASSERT_EQ(runs.size(), 2u);
  ASSERT_NE(runs[0].labels.seed, runs[1].labels.seed);
  const std::vector<Vec2> seed0 = HumanPositions(runs[0]), seed1 = HumanPositions(runs[1]);
  ASSERT_FALSE(seed0.empty());
  EXPECT_GT(MaxGap(seed0, seed1), 0.01) << "two seeds, two noise draws";
  EXPECT_GT(std::abs(runs[0].rounds[0].metrics.human_error.ade - runs[1].rounds[0].metrics.human_error.ade), 0.0);

  const std::vector<RunResult> again = RunExperiment(NoisyExchange(2, 2, 0.05), {}).value();
  ASSERT_EQ(again.size(), 2u);
  for (size_t i = 0; i < runs.size(); ++i) {
    EXPECT_EQ(MaxGap(HumanPositions(runs[i]), HumanPositions(again[i])), 0.0) << "seed " << runs[i].labels.seed;
    for (size_t r = 0; r < runs[i].rounds.size(); ++r) {
      EXPECT_EQ(MetricsCsvRow(runs[i].labels, runs[i].rounds[r]), MetricsCsvRow(again[i].labels, again[i].rounds[r]));
    }
  }

  // Without noise the seeds are the same world: what differs above is the noise.
  const std::vector<RunResult> quiet = RunExperiment(NoisyExchange(2, 2, 0.0), {}).value();
  EXPECT_EQ(MaxGap(HumanPositions(quiet[0]), HumanPositions(quiet[1])), 0.0);
  // σ = 0 is today's deterministic scenario.
  ExperimentConfig plain = NoisyExchange(1, 2, 0.0);
  plain.human_noise.reset();
  const std::vector<RunResult> deterministic = RunExperiment(plain, {}).value();
  EXPECT_EQ(MaxGap(HumanPositions(quiet[0]), HumanPositions(deterministic[0])), 0.0);
  // A noisy world stays near the script (offsets of σ per axis, not a random walk).
  EXPECT_LT(MaxGap(seed0, HumanPositions(quiet[0])), 10 * 0.05);
}

TEST(HumanNoise, TheSummaryIntervalsAreOverSeeds) {
  constexpr int kSeeds = 3;
  const std::vector<RunResult> runs = RunExperiment(NoisyExchange(kSeeds, 2, 0.05), {}).value();
  ASSERT_EQ(runs.size(), static_cast<size_t>(kSeeds));
  // Per run: the mean ADE over its rounds; over runs: the mean and t_{0.975,2}·s/√3.
  std::vector<double> per_run;
  for (const RunResult& run : runs) {
    double sum = 0.0;
    for (const RoundResult& r : run.rounds) sum += r.metrics.human_error.ade;
    per_run.push_back(sum / run.rounds.size());
  }
  double mean = 0.0;
  for (double x : per_run) mean += x / kSeeds;
  double ss = 0.0;
  for (double x : per_run) ss += (x - mean) * (x - mean);
  const double ci = 4.303 * std::sqrt(ss / (kSeeds - 1)) / std::sqrt(static_cast<double>(kSeeds));
  ASSERT_GT(ci, 1e-4) << "the seeds must differ for the interval to mean anything";

  const nlohmann::json p = Summarize(runs)["scenarios"]["exchange"]["cv"];
  EXPECT_EQ(p["seeds"].get<int>(), kSeeds);
  EXPECT_EQ(p["ade"]["n"].get<int>(), kSeeds);
  EXPECT_NEAR(p["ade"]["mean"].get<double>(), mean, 1e-12);
  EXPECT_NEAR(p["ade"]["ci95"].get<double>(), ci, 1e-12);
  // Per round, over seeds; and the worst minimum distance of a round is its smallest over seeds.
  for (int r = 0; r < 2; ++r) {
    const nlohmann::json& round = p["rounds"][r];
    EXPECT_EQ(round["ade"]["n"].get<int>(), kSeeds);
    EXPECT_GT(round["ade"]["ci95"].get<double>(), 0.0);
    double low = runs[0].rounds[r].metrics.min_distance_any;
    for (const RunResult& run : runs) low = std::min(low, run.rounds[r].metrics.min_distance_any);
    EXPECT_EQ(round["min_dist"]["min"].get<double>(), low);
  }
}

// A summary of exchange with AToM and SF over `seeds` seeds (intervals null for one seed).
nlohmann::json Summary(double atom, double atom_ci, double sf, double sf_ci, int seeds, double worst_min_dist) {
  auto stat = [&](double mean, double ci) {
    return nlohmann::json{{"mean", mean}, {"ci95", seeds > 1 ? nlohmann::json(ci) : nlohmann::json()}};
  };
  auto predictor = [&](double ade, double ci) {
    return nlohmann::json{{"seeds", seeds},
                          {"ade", stat(ade, ci)},
                          {"ade_first3", stat(0.4, 0.01)},
                          {"ade_last3", stat(0.3, 0.01)},
                          {"rounds", {{{"min_dist", {{"mean", 0.8}, {"min", worst_min_dist}}}}}}};
  };
  nlohmann::json s;
  s["scenarios"]["exchange"]["atom"] = predictor(atom, atom_ci);
  s["scenarios"]["exchange"]["sf"] = predictor(sf, sf_ci);
  return s;
}

TEST(HumanNoise, TheClaimsAreReadOnTheIntervals) {
  const std::string apart = ClaimsReport(Summary(0.22, 0.01, 0.32, 0.01, 10, 0.7));
  EXPECT_TRUE(absl::StrContains(apart, "AToM mean ADE 0.220±0.010 < sf 0.320±0.010: holds (95% intervals apart)"))
      << apart;
  EXPECT_TRUE(absl::StrContains(apart, "last 3 rounds 0.300±0.010 < first 3 0.400±0.010: holds (95% intervals apart)"))
      << apart;
  EXPECT_TRUE(absl::StrContains(apart, "in every round and seed (worst 0.700): holds")) << apart;
  const std::string overlap = ClaimsReport(Summary(0.22, 0.03, 0.25, 0.03, 10, 0.7));
  EXPECT_TRUE(absl::StrContains(overlap, "< sf 0.250±0.030: holds on the means only (95% intervals overlap)"))
      << overlap;
  const std::string worse = ClaimsReport(Summary(0.30, 0.01, 0.25, 0.01, 10, 0.4));
  EXPECT_TRUE(absl::StrContains(worse, "< sf 0.250±0.010: DOES NOT HOLD")) << worse;
  EXPECT_TRUE(absl::StrContains(worse, "(worst 0.400): DOES NOT HOLD")) << "the worst seed, not the mean";
  // One seed: no interval, the deterministic report.
  const std::string single = ClaimsReport(Summary(0.22, 0.0, 0.32, 0.0, 1, 0.7));
  EXPECT_TRUE(absl::StrContains(single, "AToM mean ADE 0.220 < sf 0.320: holds\n")) << single;
  EXPECT_TRUE(absl::StrContains(single, "in every round (worst 0.700): holds")) << single;
}

TEST(HumanNoise, AnOutOfRangeSigmaIsRefusedBeforeRunning) {
  for (double sigma : {-0.01, std::nan(""), static_cast<double>(INFINITY), kMaxHumanNoise * 1.01}) {
    const absl::StatusOr<std::vector<RunResult>> runs = RunExperiment(NoisyExchange(1, 1, sigma), {});
    ASSERT_FALSE(runs.ok()) << sigma;
    EXPECT_EQ(runs.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_TRUE(absl::StrContains(runs.status().message(), "--human-noise")) << runs.status();
  }
  EXPECT_TRUE(RunExperiment(NoisyExchange(1, 1, kMaxHumanNoise), {}).ok());
}

}  // namespace
}  // namespace atom::bench
