// atom-bench's closed loop end to end, in process: every scenario with every predictor, the
// determinism of its outputs, and the paper's claims as a regression test.
#include <set>

#include <gtest/gtest.h>

#include "clients/bench/experiment.h"
#include "clients/bench/output.h"
#include "clients/bench/summary.h"
#include "env/scenario_loader.h"

namespace atom::bench {
namespace {

ExperimentConfig AllPredictors(std::vector<std::string> scenarios) {
  ExperimentConfig config;
  config.scenarios = std::move(scenarios);
  config.predictors = {"atom", "game_static", "cv", "sf"};
  return config;
}

std::string Csv(const std::vector<RunResult>& runs) {
  std::string csv = MetricsCsvHeader();
  for (const RunResult& run : runs) {
    for (const RoundResult& round : run.rounds) csv += MetricsCsvRow(run.labels, round);
  }
  return csv;
}

class ClosedLoop : public ::testing::TestWithParam<std::string> {};

TEST_P(ClosedLoop, EveryPredictorDrivesTheMpcThroughEveryRound) {
  ExperimentConfig config = AllPredictors({GetParam()});
  const std::vector<RunResult> runs = RunExperiment(config, {}).value();
  ASSERT_EQ(runs.size(), 4u);
  const int rounds = static_cast<int>(env::LoadScenario(GetParam())->rounds.size());
  for (const RunResult& run : runs) {
    SCOPED_TRACE(run.labels.predictor);
    EXPECT_EQ(run.labels.planner, "sampling_mpc");
    ASSERT_EQ(static_cast<int>(run.rounds.size()), rounds);
    for (const RoundResult& r : run.rounds) {
      EXPECT_TRUE(r.metrics.human_error.valid());
      EXPECT_GT(r.metrics.steps, 0);
      // AToM's robot reaches its goal in every round (with weaker predictions the robot may be
      // slowed until the round ends: SF in `corridor` rounds 3, 4 and 6).
      if (run.labels.predictor == "atom") {
        EXPECT_TRUE(r.metrics.time_to_goal.reached) << "round " << r.round + 1 << " (" << r.label << ")";
      }
      EXPECT_EQ(r.record.predictions.size(), r.observations.size()) << "one prediction per knot";
    }
    // The game solves converge to 1e-4 at every step of `exchange`; in `corridor` and `doorway` a
    // few percent end in millimetre-to-decimetre limit cycles at the walls' non-smooth points
    // (README "Solver convergence"; measured 774 of 791 converged over the three scenarios, the
    // worst run game_static in `corridor` with 117 of 126).
    if (run.labels.predictor == "atom" || run.labels.predictor == "game_static") {
      int solves = 0, converged = 0;
      for (const RoundResult& r : run.rounds) {
        for (const Prediction& p : r.record.predictions) {
          ++solves;
          converged += p.solver.status == SolveStatus::kConverged;
          if (p.solver.status != SolveStatus::kConverged) {
            EXPECT_EQ(p.solver.status, SolveStatus::kMaxIterations);
          }
        }
      }
      if (GetParam() == "exchange") {
        EXPECT_EQ(converged, solves);
      } else {
        EXPECT_GE(converged, 0.90 * solves) << converged << " of " << solves;
      }
    }
  }
  // game_static keeps its prior; atom's belief moves.
  const Eigen::VectorXd& prior = runs[1].rounds.back().record.predictions.back().theta_mean;
  const Eigen::VectorXd& learned = runs[0].rounds.back().record.predictions.back().theta_mean;
  EXPECT_TRUE(runs[1].rounds.front().record.predictions.front().theta_mean.isApprox(prior));
  EXPECT_GT((learned - prior).norm(), 0.05);
}

INSTANTIATE_TEST_SUITE_P(PaperScenarios, ClosedLoop, ::testing::Values("exchange", "corridor", "doorway"));

TEST(Experiment, SameCommandSameBytesWhateverTheParallelism) {
  ExperimentConfig config = AllPredictors({"exchange", "doorway"});
  config.rounds = 3;
  config.seeds = 2;
  config.jobs = 1;
  const std::string sequential = Csv(RunExperiment(config, {}).value());
  config.jobs = 3;
  const std::string parallel = Csv(RunExperiment(config, {}).value());
  EXPECT_EQ(sequential, parallel);
  EXPECT_EQ(sequential, Csv(RunExperiment(config, {}).value()));
  EXPECT_EQ(std::count(sequential.begin(), sequential.end(), '\n'), 1 + 2 * 4 * 2 * 3);
}

TEST(Experiment, BadConfigurationsFailBeforeRunning) {
  ExperimentConfig config = AllPredictors({"exchange"});
  config.predictors = {"trajectron"};
  EXPECT_EQ(RunExperiment(config, {}).status().code(), absl::StatusCode::kInvalidArgument);
  config = AllPredictors({"no_such_scenario"});
  EXPECT_FALSE(RunExperiment(config, {}).ok());
  config = AllPredictors({"exchange"});
  config.rounds = 99;
  EXPECT_EQ(RunExperiment(config, {}).status().code(), absl::StatusCode::kInvalidArgument);
  config = AllPredictors({"exchange"});
  config.predictors = {"none"};  // the MPC needs predictions
  EXPECT_EQ(RunExperiment(config, {}).status().code(), absl::StatusCode::kInvalidArgument);
  config.planner = "go_to_goal";
  EXPECT_TRUE(RunExperiment(config, {}).ok());
}

// The paper's claims (issue "What must be shown"), as measured by `./run demo`.
TEST(PaperClaims, HoldInTheClosedLoop) {
  const nlohmann::json s =
      Summarize(RunExperiment(AllPredictors(env::BuiltinScenarioNames()), {}).value())["scenarios"];
  auto mean = [&](const char* scenario, const char* predictor, const char* metric) {
    return s[scenario][predictor][metric]["mean"].get<double>();
  };
  for (const char* scenario : {"exchange", "corridor"}) {
    SCOPED_TRACE(scenario);
    for (const char* other : {"cv", "sf", "game_static"}) {
      EXPECT_LT(mean(scenario, "atom", "ade"), mean(scenario, other, "ade")) << other;
    }
    EXPECT_LT(mean(scenario, "atom", "ade_last3"), mean(scenario, "atom", "ade_first3")) << "AToM learns";
    for (const nlohmann::json& round : s[scenario]["atom"]["rounds"]) {
      EXPECT_GE(round["min_dist"]["mean"].get<double>(), 0.5) << "round " << round["round"];
    }
  }
  EXPECT_EQ(mean("doorway", "atom", "collisions"), 0.0);
}

}  // namespace
}  // namespace atom::bench
