// The 95% confidence half-widths of atom-bench's summary (clients/bench/summary.h): mean ± t_{0.975, K−1}·s/√K
// over the K seeds of a (scenario, predictor), against Student-t quantiles from published tables (the oracle;
// values to 3 decimals) and sample deviations computed here, and the rules around them: null for K = 1,
// non-finite values left out, the per-round curves over seeds.
#include <cmath>
#include <limits>
#include <map>
#include <vector>

#include <gtest/gtest.h>

#include "clients/bench/summary.h"

namespace atom::bench {
namespace {

// t_{0.975, dof} from standard tables.
const std::map<int, double> kT975 = {{1, 12.706}, {2, 4.303},  {3, 3.182},  {4, 2.776},  {5, 2.571},  {9, 2.262},
                                     {19, 2.093}, {29, 2.045}, {30, 2.042}, {40, 2.021}, {60, 2.000}, {120, 1.980}};

RunResult SeedRun(int seed, const std::vector<double>& detour_per_round, const std::string& predictor = "cv") {
  RunResult run;
  run.labels = {"exchange", predictor, "sampling_mpc", static_cast<std::uint64_t>(seed)};
  for (size_t r = 0; r < detour_per_round.size(); ++r) {
    RoundResult round;
    round.round = static_cast<int>(r);
    round.metrics.detour = detour_per_round[r];
    round.metrics.time_to_goal.seconds = 1.0 + r;
    run.rounds.push_back(round);
  }
  return run;
}

// One round per run: run k's detour is values[k].
std::vector<RunResult> Runs(const std::vector<double>& values) {
  std::vector<RunResult> runs;
  for (size_t k = 0; k < values.size(); ++k) runs.push_back(SeedRun(static_cast<int>(k), {values[k]}));
  return runs;
}

double SampleSd(const std::vector<double>& v) {
  double sum = 0.0, sum_sq = 0.0;
  for (double x : v) sum += x;
  const double mean = sum / v.size();
  for (double x : v) sum_sq += (x - mean) * (x - mean);
  return std::sqrt(sum_sq / (v.size() - 1));
}

// A sample of size k with some spread (deterministic, not symmetric).
std::vector<double> Sample(int k) {
  std::vector<double> v;
  for (int i = 0; i < k; ++i) v.push_back(0.3 + 0.1 * i + 0.05 * std::sin(1.7 * i * i));
  return v;
}

TEST(BenchSummary, HalfWidthIsTheStudentQuantileTimesTheStandardError) {
  for (const auto& [dof, t] : kT975) {
    const std::vector<double> v = Sample(dof + 1);
    const nlohmann::json detour = Summarize(Runs(v))["scenarios"]["exchange"]["cv"]["detour"];
    const double se = SampleSd(v) / std::sqrt(static_cast<double>(v.size()));
    ASSERT_TRUE(detour["ci95"].is_number()) << "K = " << v.size();
    EXPECT_EQ(detour["n"].get<int>(), dof + 1);
    // The table's 3 decimals: ±0.0005 in t, i.e. 2.5e-4 relative at the smallest t.
    EXPECT_NEAR(detour["ci95"].get<double>() / se, t, 6e-4) << "K = " << v.size() << ", dof " << dof;
  }
}

// Worked by hand (and with Python's statistics.stdev): {1, 2, 3, 4} has mean 2.5 and s = √(5/3);
// {2, 4} has s = √2; ten values 1..10 have s = √(55/6).
TEST(BenchSummary, HandComputedIntervals) {
  auto ci = [](const std::vector<double>& v) { return Summarize(Runs(v))["scenarios"]["exchange"]["cv"]["detour"]; };
  const nlohmann::json four = ci({1, 2, 3, 4});
  EXPECT_DOUBLE_EQ(four["mean"].get<double>(), 2.5);
  EXPECT_NEAR(four["ci95"].get<double>(), 3.182 * std::sqrt(5.0 / 3.0) / 2.0, 1e-3);  // 2.054
  EXPECT_NEAR(ci({2, 4})["ci95"].get<double>(), 12.706 * std::sqrt(2.0) / std::sqrt(2.0), 1e-3);
  const double ten = 2.262 * std::sqrt(55.0 / 6.0) / std::sqrt(10.0);  // 2.166
  EXPECT_NEAR(ci({1, 2, 3, 4, 5, 6, 7, 8, 9, 10})["ci95"].get<double>(), ten, 1e-3);
  EXPECT_EQ(ci({5, 5, 5})["ci95"].get<double>(), 0.0);
}

TEST(BenchSummary, OneSeedHasNoIntervalAndNonFiniteValuesAreLeftOut) {
  const nlohmann::json one = Summarize(Runs({0.7}))["scenarios"]["exchange"]["cv"]["detour"];
  EXPECT_DOUBLE_EQ(one["mean"].get<double>(), 0.7);
  EXPECT_TRUE(one["ci95"].is_null());

  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const nlohmann::json some = Summarize(Runs({1, nan, 3, inf}))["scenarios"]["exchange"]["cv"]["detour"];
  EXPECT_EQ(some["n"].get<int>(), 2);
  EXPECT_DOUBLE_EQ(some["mean"].get<double>(), 2.0);
  EXPECT_NEAR(some["ci95"].get<double>(), 12.706 * std::sqrt(2.0) / std::sqrt(2.0), 1e-3);

  const nlohmann::json none = Summarize(Runs({nan, nan}))["scenarios"]["exchange"]["cv"]["detour"];
  EXPECT_EQ(none["n"].get<int>(), 0);
  EXPECT_TRUE(none["mean"].is_null());
  EXPECT_TRUE(none["ci95"].is_null());
}

// A run's value is the mean over its rounds; the per-round curves take round r of every seed.
TEST(BenchSummary, RunMeansOverRoundsAndRoundCurvesOverSeeds) {
  const std::vector<RunResult> runs = {SeedRun(0, {1, 3}), SeedRun(1, {2, 6}), SeedRun(2, {3, 9})};
  const nlohmann::json p = Summarize(runs)["scenarios"]["exchange"]["cv"];
  EXPECT_EQ(p["seeds"].get<int>(), 3);
  // Run means 2, 4, 6: s = 2.
  EXPECT_DOUBLE_EQ(p["detour"]["mean"].get<double>(), 4.0);
  EXPECT_NEAR(p["detour"]["ci95"].get<double>(), 4.303 * 2.0 / std::sqrt(3.0), 1e-3);
  ASSERT_EQ(p["rounds"].size(), 2u);
  // Round 2: 3, 6, 9 (s = 3).
  EXPECT_EQ(p["rounds"][1]["round"].get<int>(), 2);
  EXPECT_DOUBLE_EQ(p["rounds"][1]["detour"]["mean"].get<double>(), 6.0);
  EXPECT_NEAR(p["rounds"][1]["detour"]["ci95"].get<double>(), 4.303 * 3.0 / std::sqrt(3.0), 1e-3);
  // Every seed's time to goal is the same in a round: zero width.
  EXPECT_EQ(p["rounds"][0]["time_to_goal"]["ci95"].get<double>(), 0.0);
}

}  // namespace
}  // namespace atom::bench
