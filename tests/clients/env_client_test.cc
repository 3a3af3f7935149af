// RemoteEnv against the in-process env::Env: for every built-in scenario, whole rounds stepped
// both ways (over StepStream and over unary Step) give bitwise-equal observations, rewards,
// flags and step information; the spec and the predictor scene are the same too.
#include <string>

#include <gtest/gtest.h>

#include "clients/cpp/env_client.h"
#include "env/env.h"
#include "env/scenario_loader.h"
#include "tests/server/episode_trace.h"
#include "tests/server/test_server.h"

namespace atom {
namespace {

class EnvClientTest : public testing::SharedServerTest<::testing::TestWithParam<std::tuple<std::string, bool>>> {};

TEST_P(EnvClientTest, WholeRoundsAreBitwiseEqualToTheInProcessEnv) {
  const auto& [scenario, stream] = GetParam();
  absl::StatusOr<env::Env> local = env::MakeEnv(scenario);
  ASSERT_TRUE(local.ok());
  auto remote = client::RemoteEnv::Create(server_->Connect(), scenario, {.stream = stream});
  ASSERT_TRUE(remote.ok()) << remote.status();
  const int rounds = local->Spec().num_rounds;
  for (int round : {0, rounds / 2, rounds - 1}) {
    SCOPED_TRACE(scenario + " round " + std::to_string(round));
    for (double fraction : {1.0, 0.6}) {
      absl::StatusOr<testing::EpisodeTrace> a = testing::RunEpisode(*local, nullptr, round, 77, fraction);
      absl::StatusOr<testing::EpisodeTrace> b = testing::RunEpisode(**remote, nullptr, round, 77, fraction);
      ASSERT_TRUE(a.ok()) << a.status();
      ASSERT_TRUE(b.ok()) << b.status();
      EXPECT_GT(a->observations.size(), 3u);
      EXPECT_TRUE(a->terminated || a->truncated);
      testing::ExpectSameTrace(*a, *b);
    }
  }
}

TEST_P(EnvClientTest, SpecAndSceneMatchTheInProcessEnv) {
  const auto& [scenario, stream] = GetParam();
  absl::StatusOr<env::Env> local = env::MakeEnv(scenario);
  auto remote = client::RemoteEnv::Create(server_->Connect(), scenario, {.stream = stream});
  ASSERT_TRUE(remote.ok()) << remote.status();
  const env::EnvSpec& a = local->Spec();
  const env::EnvSpec& b = (*remote)->Spec();
  EXPECT_TRUE(a == b);
  for (int horizon : {1, 10, 25}) EXPECT_TRUE(local->MakeScene(horizon) == (*remote)->MakeScene(horizon)) << horizon;
  // The scenario's belief priors reach the client (the AToM prior θ of each agent).
  ASSERT_EQ((*remote)->belief_priors().size(), a.agents.size());
  for (size_t i = 0; i < a.agents.size(); ++i) {
    const auto& prior = local->Scenario().agents[i].belief_prior;
    const auto& got = (*remote)->belief_priors()[i];
    ASSERT_EQ(prior.has_value(), got.has_value());
    if (prior) {
      EXPECT_EQ(prior->v_max, got->v_max);
      EXPECT_EQ(prior->preferred_distance, got->preferred_distance);
    }
  }
}

TEST_P(EnvClientTest, ResetWithoutOptionsWalksTheRoundsLikeTheInProcessEnv) {
  const auto& [scenario, stream] = GetParam();
  absl::StatusOr<env::Env> local = env::MakeEnv(scenario);
  auto remote = client::RemoteEnv::Create(server_->Connect(), scenario, {.stream = stream});
  ASSERT_TRUE(remote.ok());
  for (int i = 0; i < local->Spec().num_rounds + 2; ++i) {
    absl::StatusOr<env::ResetResult> a = local->Reset(std::nullopt, {});
    absl::StatusOr<env::ResetResult> b = (*remote)->Reset(std::nullopt, {});
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(a->info->round, b->info->round);
    EXPECT_EQ(a->info->wrapped, b->info->wrapped);
    EXPECT_EQ(a->info->seed, b->info->seed);
    EXPECT_TRUE(*a->observation == *b->observation);
  }
}

INSTANTIATE_TEST_SUITE_P(AllBuiltIns, EnvClientTest,
                         ::testing::Combine(::testing::ValuesIn(env::BuiltinScenarioNames()), ::testing::Bool()),
                         [](const auto& info) {
                           return std::get<0>(info.param) + (std::get<1>(info.param) ? "_stream" : "_unary");
                         });

TEST(EnvClientErrorsTest, RemoteEnvReportsServerErrorsWithTheMethod) {
  auto server = testing::TestServer::Start();
  auto remote = client::RemoteEnv::Create(server->Connect(), "exchange");
  ASSERT_TRUE(remote.ok());
  const absl::Status before_reset = (*remote)->Step(Vec2(0, 0)).status();
  EXPECT_EQ(before_reset.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_TRUE(absl::StartsWith(before_reset.message(), "EnvService/StepStream: ")) << before_reset;
  ASSERT_TRUE((*remote)->Reset(0, {}).ok());
  EXPECT_TRUE((*remote)->Step(Vec2(-1, 0)).ok());  // the stream reopened after the error
  const absl::Status bad_round = (*remote)->Reset(0, {.round = 99}).status();
  EXPECT_EQ(bad_round.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StartsWith(bad_round.message(), "EnvService/Reset: ")) << bad_round;
  EXPECT_TRUE((*remote)->Close().ok());
  EXPECT_TRUE((*remote)->Close().ok());  // idempotent
  EXPECT_EQ(server->server->stats().envs, 0);
  EXPECT_EQ(client::RemoteEnv::Create(server->Connect(), "atlantis").status().code(), absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace atom
