// The crowd scenario env/crowds/crowd_crossing.textproto (issue 11 §2): 15 humans in three streams
// (12 social-force, 3 scripted) that change over 6 rounds, and AToM's local interaction games
// running it in atom-bench's closed loop.
#include <set>
#include <variant>

#include <gtest/gtest.h>

#include "atom/atom_predictor.h"
#include "clients/bench/experiment.h"
#include "clients/bench/summary.h"
#include "env/scenario_loader.h"

namespace atom {
namespace {

const std::string kCrossing = std::string(ATOM_SOURCE_DIR) + "/env/crowds/crowd_crossing.textproto";

TEST(CrossingScenario, IsACrowdThatEvolves) {
  const env::ScenarioSpec s = env::LoadScenario(kCrossing).value();
  EXPECT_EQ(s.name, "crowd_crossing");
  ASSERT_EQ(s.num_agents(), 16);
  EXPECT_GT(s.num_agents(), kDefaultLocalGameNeighbours + 1);  // atom-bench runs it as local games
  ASSERT_EQ(s.num_rounds(), 6);
  int social = 0, scripted = 0;
  for (const env::HumanBehaviorSpec& h : s.rounds[0].humans) {
    social += std::holds_alternative<env::SocialForceBehaviorParams>(h.model);
    scripted += std::holds_alternative<env::ScriptedPathParams>(h.model);
  }
  EXPECT_EQ(social, 12);
  EXPECT_EQ(scripted, 3);
  std::set<double> speeds;
  for (const env::RoundSpec& r : s.rounds) {
    for (const env::HumanBehaviorSpec& h : r.humans) {
      if (const auto* sf = std::get_if<env::SocialForceBehaviorParams>(&h.model)) speeds.insert(sf->preferred_speed);
    }
  }
  EXPECT_EQ(speeds.size(), 6u);  // a new crowd speed every round
}

// The closed loop with the MPC over the 6 rounds: AToM (local games) predicts the crowd better
// than constant velocity (in round 1, where the crowd walks slowly and straight, they tie).
TEST(CrossingScenario, LocalGamesRunTheClosedLoop) {
  bench::ExperimentConfig config;
  config.scenarios = {kCrossing};
  config.predictors = {"atom", "cv"};
  config.predictor_config.atom.local_game_neighbours = kDefaultLocalGameNeighbours;
  const std::vector<bench::RunResult> runs = bench::RunExperiment(config, {}).value();
  ASSERT_EQ(runs.size(), 2u);
  const nlohmann::json s = bench::Summarize(runs)["scenarios"]["crowd_crossing"];
  EXPECT_LT(s["atom"]["ade"]["mean"].get<double>(), s["cv"]["ade"]["mean"].get<double>());
  for (const bench::RunResult& run : runs) {
    ASSERT_EQ(run.rounds.size(), 6u);
    EXPECT_GE(run.rounds[0].commands.size(), 10u) << run.labels.predictor;
  }
}

}  // namespace
}  // namespace atom
