// EnvSpec over a real loopback server (issue 12, item 15): a predictor session created from
// EnvSpec.scene alone starts from the scenario's belief priors, and the spec carries the reward
// weights and collision_terminates.
#include <string>
#include <vector>

#include <google/protobuf/text_format.h>
#include <gtest/gtest.h>

#include "absl/strings/match.h"

#include "clients/cpp/env_client.h"
#include "clients/cpp/predictor_client.h"
#include "env/scenario_loader.h"
#include "tests/server/test_server.h"

namespace atom {
namespace {

using client::EnvClient;
using client::PredictorClient;

class ServerEnvSpecTest : public testing::SharedServerTest<> {
 protected:
  void SetUp() override {
    ASSERT_NE(server_, nullptr);
    connection_ = server_->Connect();
  }

  v1::CreateEnvResponse CreateEnv(const v1::CreateEnvRequest& request) {
    EnvClient envs(connection_);
    absl::StatusOr<v1::CreateEnvResponse> r = envs.CreateEnv(request);
    EXPECT_TRUE(r.ok()) << r.status();
    return r.ok() ? *r : v1::CreateEnvResponse();
  }

  // θ̂ of the first Observe of a `kind` session made from `scene` with the default config: the
  // prior (nothing has been learnt yet; game_static never learns).
  std::vector<double> FirstTheta(const std::string& kind, const v1::Scene& scene, const v1::Observation& first) {
    PredictorClient predictors(connection_);
    v1::CreateSessionRequest create;
    create.set_predictor(kind);
    *create.mutable_scene() = scene;
    absl::StatusOr<v1::CreateSessionResponse> session = predictors.CreateSession(create);
    EXPECT_TRUE(session.ok()) << session.status();
    if (!session.ok()) return {};
    v1::ObserveRequest observe;
    observe.set_session_id(session->session_id());
    observe.mutable_observation()->set_time(first.time());
    for (const v1::AgentObservation& a : first.agents()) {
      v1::AgentState* s = observe.mutable_observation()->add_agents();
      *s->mutable_position() = a.position();
      *s->mutable_velocity() = a.velocity();
    }
    v1::ObserveResponse response;
    const absl::Status status = predictors.Observe(observe, &response);
    EXPECT_TRUE(status.ok()) << status;
    EXPECT_TRUE(predictors.CloseSession(session->session_id()).ok());
    return {response.prediction().theta_mean().begin(), response.prediction().theta_mean().end()};
  }

  std::shared_ptr<client::Connection> connection_;
};

// Doorway's priors (human 0.7 m/s, 0.8 m; robot 0.4 m/s, 2.0 m) differ from the library's
// default prior, so a session that ignored them would start elsewhere.
TEST_F(ServerEnvSpecTest, ASessionFromEnvSpecSceneStartsAtTheScenariosPriors) {
  v1::CreateEnvRequest request;
  request.set_name("doorway");
  request.set_seed(0);
  const v1::CreateEnvResponse env = CreateEnv(request);
  const v1::EnvSpec& spec = env.spec();
  const env::ScenarioSpec scenario = *env::LoadScenario("doorway");
  std::vector<double> expected;
  for (const env::AgentSpec& a : scenario.agents) {
    ASSERT_TRUE(a.belief_prior.has_value());
    expected.push_back(a.belief_prior->v_max);
    expected.push_back(a.belief_prior->preferred_distance);
  }
  ASSERT_NE(expected, (std::vector<double>{0.8, 2.0, 0.8, 2.0}));  // not the default prior
  EnvClient envs(connection_);
  v1::ResetRequest reset;
  reset.set_env_id(env.env_id());
  absl::StatusOr<v1::ResetResponse> first = envs.Reset(reset);
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_EQ(FirstTheta("game_static", spec.scene(), first->observation()), expected);
  EXPECT_EQ(FirstTheta("atom", spec.scene(), first->observation()), expected);
  // An explicit per-agent prior in the config still wins over the scene's.
  PredictorClient predictors(connection_);
  v1::CreateSessionRequest create;
  create.set_predictor("game_static");
  *create.mutable_scene() = spec.scene();
  for (int i = 0; i < spec.scene().agents_size(); ++i)
    create.mutable_config()->mutable_atom()->add_priors()->set_v_max(1.1);
  absl::StatusOr<v1::CreateSessionResponse> session = predictors.CreateSession(create);
  ASSERT_TRUE(session.ok()) << session.status();
  v1::ObserveRequest observe;
  observe.set_session_id(session->session_id());
  for (const v1::AgentObservation& a : first->observation().agents()) {
    v1::AgentState* s = observe.mutable_observation()->add_agents();
    *s->mutable_position() = a.position();
  }
  v1::ObserveResponse response;
  ASSERT_TRUE(predictors.Observe(observe, &response).ok());
  ASSERT_EQ(response.prediction().theta_mean_size(), 4);
  EXPECT_EQ(response.prediction().theta_mean(0), 1.1);
  EXPECT_EQ(response.prediction().theta_mean(1), 2.0);  // the kind prior's distance
}

TEST_F(ServerEnvSpecTest, BadScenePriorsNameTheirField) {
  v1::CreateEnvRequest request;
  request.set_name("doorway");
  v1::Scene scene = CreateEnv(request).spec().scene();
  scene.mutable_agents(1)->mutable_belief_prior()->set_v_max(-1.0);
  PredictorClient predictors(connection_);
  v1::CreateSessionRequest create;
  create.set_predictor("atom");
  *create.mutable_scene() = scene;
  absl::StatusOr<v1::CreateSessionResponse> session = predictors.CreateSession(create);
  EXPECT_EQ(session.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(
      absl::EndsWith(session.status().message(), "scene.agents[1].belief_prior.v_max: must be finite and > 0 (got -1)"))
      << session.status();
}

TEST_F(ServerEnvSpecTest, TheSpecCarriesRewardWeightsAndCollisionTerminates) {
  v1::CreateEnvRequest request;
  ASSERT_TRUE(google::protobuf::TextFormat::ParseFromString(std::string(*env::BuiltinScenarioText("exchange")),
                                                            request.mutable_scenario_message()));
  request.mutable_scenario_message()->set_collision_terminates(true);
  request.mutable_scenario_message()->clear_reward();
  request.mutable_scenario_message()->mutable_reward()->set_progress(2.0);
  request.mutable_scenario_message()->mutable_reward()->set_collision(7.5);
  const v1::EnvSpec spec = CreateEnv(request).spec();
  EXPECT_TRUE(spec.collision_terminates());
  // Every weight is set, the absent ones with their defaults.
  ASSERT_TRUE(spec.reward().has_progress() && spec.reward().has_time() && spec.reward().has_collision() &&
              spec.reward().has_goal());
  const env::RewardSpec defaults;
  EXPECT_EQ(spec.reward().progress(), 2.0);
  EXPECT_EQ(spec.reward().time(), defaults.time);
  EXPECT_EQ(spec.reward().collision(), 7.5);
  EXPECT_EQ(spec.reward().goal(), defaults.goal);
}

}  // namespace
}  // namespace atom
