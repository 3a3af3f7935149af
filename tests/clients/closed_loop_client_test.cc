// atom-bench's closed loop (clients/bench) run through the three services — env stepped
// remotely (RemoteEnv), predictions from a remote AToM session (RemotePredictor), plans from the
// remote planner (RemotePlanner) — produces byte-identical metrics.csv rows and episodes.jsonl
// lines to the in-process run with the same arguments. This is what `atom-bench --server` needs.
#include <string>

#include <gtest/gtest.h>

#include "atom/planner.h"
#include "atom/predictors.h"
#include "clients/bench/closed_loop.h"
#include "clients/bench/output.h"
#include "clients/bench/policies.h"
#include "clients/cpp/env_client.h"
#include "clients/cpp/planner_client.h"
#include "clients/cpp/predictor_client.h"
#include "env/env.h"
#include "env/scenario_loader.h"
#include "tests/server/test_server.h"

namespace atom {
namespace {

class ClosedLoopClientTest : public testing::SharedServerTest<::testing::TestWithParam<std::string>> {};

TEST_P(ClosedLoopClientTest, RemoteRunWritesTheSameMetricsAndEpisodes) {
  const std::string scenario = GetParam();
  constexpr int kHorizon = 10;
  constexpr std::uint64_t kSeed = 3;

  // In-process: what atom-bench does today.
  absl::StatusOr<env::Env> local_env = env::MakeEnv(scenario);
  ASSERT_TRUE(local_env.ok());
  PredictorConfig local_config;
  for (const env::AgentSpec& a : local_env->Scenario().agents) {
    if (a.belief_prior) local_config.atom.priors.push_back({a.belief_prior->v_max, a.belief_prior->preferred_distance});
  }
  if (local_config.atom.priors.size() != local_env->Scenario().agents.size()) local_config.atom.priors.clear();
  auto local_predictor = MakePredictor("atom", local_env->MakeScene(kHorizon), local_config);
  ASSERT_TRUE(local_predictor.ok()) << local_predictor.status();
  const SamplingMpcParams params = *env::BuiltinPlannerParams(scenario);
  bench::PlannerPolicy local_policy(*SamplingMpcPlanner::Create(params), local_env->MakeScene(kHorizon));

  // Remote: the same pieces behind the three services.
  auto connection = server_->Connect();
  auto remote_env = client::RemoteEnv::Create(connection, scenario);
  ASSERT_TRUE(remote_env.ok()) << remote_env.status();
  PredictorConfig remote_config;
  for (const auto& prior : (*remote_env)->belief_priors()) {
    if (prior) remote_config.atom.priors.push_back(*prior);
  }
  if (remote_config.atom.priors.size() != (*remote_env)->Spec().agents.size()) remote_config.atom.priors.clear();
  auto remote_predictor =
      client::RemotePredictor::Create(connection, "atom", (*remote_env)->MakeScene(kHorizon), remote_config);
  ASSERT_TRUE(remote_predictor.ok()) << remote_predictor.status();
  bench::PlannerPolicy remote_policy(
      std::make_unique<client::RemotePlanner>(connection, client::PlannerChoice{.preset = "", .params = params}),
      (*remote_env)->MakeScene(kHorizon));

  const bench::RunLabels labels{scenario, "atom", "sampling_mpc", kSeed, /*models_belief=*/true};
  std::string local_csv, remote_csv, local_episodes, remote_episodes;
  for (int round = 0; round < 2; ++round) {
    absl::StatusOr<bench::RoundResult> a =
        bench::RunRound(*local_env, round, bench::RoundSeed(kSeed, round), local_predictor->get(), local_policy);
    absl::StatusOr<bench::RoundResult> b =
        bench::RunRound(**remote_env, round, bench::RoundSeed(kSeed, round), remote_predictor->get(), remote_policy);
    ASSERT_TRUE(a.ok()) << a.status();
    ASSERT_TRUE(b.ok()) << b.status();
    local_csv += bench::MetricsCsvRow(labels, *a);
    remote_csv += bench::MetricsCsvRow(labels, *b);
    local_episodes += bench::EpisodeJsonLines(labels, local_env->Spec(), *a);
    remote_episodes += bench::EpisodeJsonLines(labels, (*remote_env)->Spec(), *b);
  }
  EXPECT_FALSE(local_csv.empty());
  EXPECT_EQ(local_csv, remote_csv);
  EXPECT_EQ(local_episodes, remote_episodes);
}

INSTANTIATE_TEST_SUITE_P(AllBuiltIns, ClosedLoopClientTest, ::testing::ValuesIn(env::BuiltinScenarioNames()));

}  // namespace
}  // namespace atom
