// atom-bench's min_dist at the resolution of its collision count (issue 12, item 14): a noisy
// corridor (human noise_std 0.05, seed 0, predictor game_static) has rounds with a robot–human
// collision (a centre distance < 0.5 m at a physics substep) whose knots never come that
// close (rounds 3 and 7). Such a round's min_dist must be below the collision distance. (With
// atom the solver of issue 11 avoids the one such collision the earlier solver had, in round 8.)
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "absl/strings/str_replace.h"
#include "atom/metrics.h"
#include "clients/bench/experiment.h"
#include "env/scenario_loader.h"

namespace atom::bench {
namespace {

std::string NoisyCorridorFile() {
  const std::string text = absl::StrReplaceAll(std::string(*env::BuiltinScenarioText("corridor")),
                                               {{"default_behavior {\n", "default_behavior {\n    noise_std: 0.05\n"}});
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("noisy_corridor_" + std::to_string(::getpid()) + ".textproto");
  std::ofstream(path) << text;
  return path.string();
}

TEST(BenchMinDistTest, ARoundWithACollisionHasAMinDistBelowTheCollisionDistance) {
  const std::string path = NoisyCorridorFile();
  ASSERT_EQ(env::LoadScenario(path)->rounds[7].humans[0].noise_std, 0.05);
  ExperimentConfig config;
  config.scenarios = {path};
  config.predictors = {"game_static"};
  absl::StatusOr<std::vector<RunResult>> runs = RunExperiment(config, {});
  std::filesystem::remove(path);
  ASSERT_TRUE(runs.ok()) << runs.status();
  ASSERT_EQ(runs->size(), 1u);
  const RunResult& run = runs->front();
  int colliding = 0, hidden_by_knots = 0;
  for (const RoundResult& r : run.rounds) {
    SCOPED_TRACE(r.round + 1);
    double knot_min = std::numeric_limits<double>::infinity();  // what min_dist used to be
    for (int i = 0; i < static_cast<int>(r.record.kinds.size()); ++i) {
      if (i == run.spec.robot) continue;
      knot_min = std::min(knot_min, MinDistance(r.record.positions[run.spec.robot], r.record.positions[i]));
    }
    EXPECT_LE(r.metrics.min_distance_any, knot_min);
    std::printf("round %d: collisions %d, min_dist %.6f (knots only %.6f)\n", r.round + 1, r.metrics.collisions,
                r.metrics.min_distance_any, knot_min);
    if (r.metrics.collisions > 0) {
      ++colliding;
      EXPECT_LT(r.metrics.min_distance_any, run.spec.collision_distance);
      if (knot_min >= run.spec.collision_distance) ++hidden_by_knots;
    }
  }
  // The test needs the case of the issue: a collision that the knots do not show.
  EXPECT_GT(colliding, 0);
  EXPECT_GT(hidden_by_knots, 0);
}

}  // namespace
}  // namespace atom::bench
