// RemotePredictor against the in-process predictor: the same scene, config and observations
// (whole rounds of each built-in scenario, two rounds so that θ̂ carries over) give bitwise-equal
// trajectories (the human-predicted robot included), θ̂ mean and covariance, and solver
// summaries, for every predictor kind, over ObserveStream and over unary Observe.
#include <string>

#include <gtest/gtest.h>

#include "atom/predictors.h"
#include "clients/cpp/env_client.h"
#include "clients/cpp/predictor_client.h"
#include "env/env.h"
#include "env/scenario_loader.h"
#include "tests/server/episode_trace.h"
#include "tests/server/test_server.h"

namespace atom {
namespace {

class PredictorClientTest : public testing::SharedServerTest<> {
 protected:
  // Runs `rounds` of `scenario` in-process with a local predictor and, on an identical local
  // env, with the remote one; compares every prediction.
  void Compare(const std::string& scenario, const std::string& kind, const PredictorConfig& config,
               std::vector<int> rounds, bool stream, int horizon = 10) {
    SCOPED_TRACE(scenario + "/" + kind + (stream ? "/stream" : "/unary"));
    absl::StatusOr<env::Env> env_a = env::MakeEnv(scenario);
    absl::StatusOr<env::Env> env_b = env::MakeEnv(scenario);
    ASSERT_TRUE(env_a.ok() && env_b.ok());
    auto local = MakePredictor(kind, env_a->MakeScene(horizon), config);
    ASSERT_TRUE(local.ok()) << local.status();
    auto remote = client::RemotePredictor::Create(server_->Connect(), kind, env_b->MakeScene(horizon), config,
                                                  {.stream = stream});
    ASSERT_TRUE(remote.ok()) << remote.status();
    EXPECT_EQ((*remote)->Kind(), kind);
    for (int round : rounds) {
      absl::StatusOr<testing::EpisodeTrace> a = testing::RunEpisode(*env_a, local->get(), round, 5);
      absl::StatusOr<testing::EpisodeTrace> b = testing::RunEpisode(*env_b, remote->get(), round, 5);
      ASSERT_TRUE(a.ok()) << a.status();
      ASSERT_TRUE(b.ok()) << b.status();
      ASSERT_FALSE(a->predictions.empty());
      testing::ExpectSameTrace(*a, *b);
    }
  }
};

TEST_F(PredictorClientTest, AtomOnExchangeOverTwoRoundsStream) { Compare("exchange", "atom", {}, {0, 1}, true); }
TEST_F(PredictorClientTest, AtomOnExchangeUnary) { Compare("exchange", "atom", {}, {3}, false); }
TEST_F(PredictorClientTest, AtomOnCorridor) { Compare("corridor", "atom", {}, {0}, true); }
TEST_F(PredictorClientTest, AtomOnDoorway) { Compare("doorway", "atom", {}, {10}, true); }
TEST_F(PredictorClientTest, GameStaticOnDoorway) { Compare("doorway", "game_static", {}, {0}, false); }
TEST_F(PredictorClientTest, ConstantVelocityEverywhere) {
  for (const std::string& s : env::BuiltinScenarioNames()) Compare(s, "cv", {}, {0, 1}, true);
}
TEST_F(PredictorClientTest, SocialForceEverywhere) {
  for (const std::string& s : env::BuiltinScenarioNames()) Compare(s, "sf", {}, {2}, false);
}

TEST_F(PredictorClientTest, NonDefaultConfigsTravelExactly) {
  PredictorConfig config;
  config.atom.dynamics = DynamicsKind::kDoubleIntegrator;
  config.atom.costs = AuthorsGameCostParams();
  config.atom.costs.weights.proximity = 450.0;
  config.atom.solver.max_iterations = 60;
  config.atom.solver.nash = NashKind::kOpenLoop;
  config.atom.priors = {{0.7, 0.8}, {0.4, 2.0}};
  config.atom.prior_sd = {0.25, 0.4};
  config.atom.process_sd = {0.02, 0.04};
  config.atom.position_noise_sd = 0.15;
  config.atom.ukf = {0.7, 2.0, 0.5};
  config.atom.reset_covariance_each_step = true;
  config.atom.threads = 2;
  config.atom.sigma_tolerance = 2e-3;
  config.atom.sigma_max_iterations = 30;
  Compare("doorway", "atom", config, {0}, true, 8);
  config.sf.model.v0 = 3.0;
  config.sf.substeps = 5;
  config.sf.preferred_speeds = {1.2, 0.9};
  Compare("doorway", "sf", config, {0}, true, 8);
}

TEST_F(PredictorClientTest, ErrorsCarryTheMethodAndLeaveBeginRoundPending) {
  auto env = env::MakeEnv("exchange");
  auto remote = client::RemotePredictor::Create(server_->Connect(), "cv", env->MakeScene(10));
  ASSERT_TRUE(remote.ok());
  JointObservation bad;
  bad.agents.resize(3);
  (*remote)->BeginRound();
  const absl::Status status = (*remote)->Observe(bad).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StartsWith(status.message(), "PredictorService/ObserveStream: observation.agents")) << status;
  JointObservation good;
  good.agents.resize(2);
  absl::StatusOr<Prediction> p = (*remote)->Observe(good);
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_EQ(p->step, 0);
  EXPECT_EQ((*remote)->last_response().sequence(), 0u);
  EXPECT_EQ(client::RemotePredictor::Create(server_->Connect(), "nope", env->MakeScene(10)).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace atom
