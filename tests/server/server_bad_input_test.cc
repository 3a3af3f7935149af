// The bad-input matrix: one test per malformed or hostile request. Each asserts the status code
// (INVALID_ARGUMENT / NOT_FOUND / FAILED_PRECONDITION / RESOURCE_EXHAUSTED), that the message
// names the offending field, and that the server still serves afterwards.
#include <future>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <google/protobuf/text_format.h>
#include <grpcpp/generic/generic_stub.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "clients/cpp/client_convert.h"
#include "clients/cpp/env_client.h"
#include "clients/cpp/planner_client.h"
#include "clients/cpp/predictor_client.h"
#include "env/scenario_loader.h"
#include "tests/server/test_server.h"

namespace atom {
namespace {

using client::EnvClient;
using client::PlannerClient;
using client::PredictorClient;
using ::testing::HasSubstr;
using testing::TestServer;

void ExpectError(const absl::Status& status, absl::StatusCode code, std::string_view text) {
  EXPECT_EQ(status.code(), code) << status;
  EXPECT_THAT(std::string(status.message()), HasSubstr(std::string(text)));
}

// The server answers health checks and runs a fresh episode step.
void ExpectStillServes(const std::shared_ptr<client::Connection>& connection) {
  testing::ExpectServing(*connection);
  absl::StatusOr<std::unique_ptr<client::RemoteEnv>> env = client::RemoteEnv::Create(connection, "exchange");
  ASSERT_TRUE(env.ok()) << env.status();
  ASSERT_TRUE((*env)->Reset(0, {}).ok());
  absl::StatusOr<env::StepResult> step = (*env)->Step(Vec2(-1.0, 0.0));
  ASSERT_TRUE(step.ok()) << step.status();
  EXPECT_EQ(step->observation->step, 1);
}

class BadInputTest : public testing::SharedServerTest<> {
 protected:
  void SetUp() override {
    ASSERT_NE(server_, nullptr);
    connection_ = server_->Connect();
    envs_ = std::make_unique<EnvClient>(connection_);
    predictors_ = std::make_unique<PredictorClient>(connection_);
    planner_ = std::make_unique<PlannerClient>(connection_);
  }
  void TearDown() override { ExpectStillServes(connection_); }

  absl::Status CreateEnvText(const std::string& text) {
    v1::CreateEnvRequest request;
    request.set_scenario_text(text);
    return envs_->CreateEnv(request).status();
  }
  std::string NewEnv(bool reset = true) {
    v1::CreateEnvRequest request;
    request.set_name("exchange");
    absl::StatusOr<v1::CreateEnvResponse> r = envs_->CreateEnv(request);
    EXPECT_TRUE(r.ok()) << r.status();
    if (reset) {
      v1::ResetRequest reset_request;
      reset_request.set_env_id(r->env_id());
      EXPECT_TRUE(envs_->Reset(reset_request).ok());
    }
    return r->env_id();
  }
  absl::Status StepWith(const std::string& id, std::vector<double> action) {
    v1::StepRequest request;
    request.set_env_id(id);
    for (double a : action) request.add_action(a);
    v1::StepResponse response;
    return envs_->Step(request, &response);
  }
  static v1::CreateSessionRequest GoodSession(const std::string& kind = "cv") {
    v1::CreateSessionRequest request;
    request.set_predictor(kind);
    client::SceneToProto(env::MakeEnv("doorway")->MakeScene(10), request.mutable_scene());
    return request;
  }
  absl::Status CreateSession(const v1::CreateSessionRequest& request) {
    return predictors_->CreateSession(request).status();
  }
  std::string NewSession() {
    absl::StatusOr<v1::CreateSessionResponse> r = predictors_->CreateSession(GoodSession());
    EXPECT_TRUE(r.ok()) << r.status();
    return r->session_id();
  }
  static v1::ObserveRequest GoodObserve(const std::string& session) {
    v1::ObserveRequest request;
    request.set_session_id(session);
    request.mutable_observation()->set_time(0.0);
    for (int i = 0; i < 2; ++i) {
      v1::AgentState* a = request.mutable_observation()->add_agents();
      a->mutable_position()->set_x(0.5);
      a->mutable_position()->set_y(1.0 + 3.0 * i);
    }
    return request;
  }
  absl::Status Observe(const v1::ObserveRequest& request) {
    v1::ObserveResponse response;
    return predictors_->Observe(request, &response);
  }
  static v1::PlanRequest GoodPlan() {
    PlanningProblem p;
    p.robot.position = Vec2(10.0, 5.8);
    p.goal = Vec2(0.0, 5.8);
    p.robot_radius = 0.25;
    p.max_speed = 1.0;
    p.dt = 1.0;
    p.humans.push_back({{Vec2(0, 6), Vec2(1, 6)}, 0.25, 0});
    v1::PlanRequest request;
    client::PlanningProblemToProto(p, &request);
    return request;
  }
  absl::Status Plan(const v1::PlanRequest& request) {
    v1::PlanResponse response;
    return planner_->Call(request, &response);
  }

  std::shared_ptr<client::Connection> connection_;
  std::unique_ptr<EnvClient> envs_;
  std::unique_ptr<PredictorClient> predictors_;
  std::unique_ptr<PlannerClient> planner_;
};

// A valid scenario text with n agents (1 robot + n-1 scripted humans).
std::string ScenarioWithAgents(int n) {
  std::string text =
      "name: \"many\" dt: 1.0 physics_substeps: 4\n"
      "bounds { min { x: -100 y: -100 } max { x: 100 y: 100 } }\n"
      "agents { name: \"robot\" kind: AGENT_KIND_ROBOT start { x: 0 y: -20 } goal { x: 0 y: 20 }"
      " max_speed: 1.0 }\n";
  for (int i = 1; i < n; ++i) {
    absl::StrAppend(&text, "agents { name: \"h", i, "\" kind: AGENT_KIND_HUMAN start { x: ", 3 * i,
                    " y: 0 } goal { x: ", 3 * i, " y: 10 } default_behavior { scripted_path { v: 1.0 } } }\n");
  }
  absl::StrAppend(&text, "rounds { label: \"r\" }\n");
  return text;
}

// --- EnvService ----------------------------------------------------------------------------

TEST_F(BadInputTest, CreateEnvWithoutScenarioIsInvalid) {
  ExpectError(envs_->CreateEnv(v1::CreateEnvRequest()).status(), absl::StatusCode::kInvalidArgument, "scenario");
}

TEST_F(BadInputTest, CreateEnvUnknownScenarioIsNotFound) {
  v1::CreateEnvRequest request;
  request.set_name("nowhere");
  ExpectError(envs_->CreateEnv(request).status(), absl::StatusCode::kNotFound, "name: no built-in scenario 'nowhere'");
}

TEST_F(BadInputTest, CreateEnvNeverReadsServerFiles) {
  v1::CreateEnvRequest request;
  request.set_name(std::string(ATOM_SOURCE_DIR) + "/env/scenarios/exchange.textproto");
  ExpectError(envs_->CreateEnv(request).status(), absl::StatusCode::kNotFound, "name: no built-in scenario");
}

TEST_F(BadInputTest, CreateEnvTextSyntaxErrorNamesLineAndColumn) {
  ExpectError(CreateEnvText("name: \"x\"\ndt: {\n"), absl::StatusCode::kInvalidArgument, "scenario_text:2:");
}

TEST_F(BadInputTest, CreateEnvInvalidScenarioNamesTheField) {
  std::string text(*env::BuiltinScenarioText("exchange"));
  text += "\ndt: -1\n";
  ExpectError(CreateEnvText(text), absl::StatusCode::kInvalidArgument, "dt");
}

TEST_F(BadInputTest, CreateEnvNonFiniteTextIsInvalid) {
  std::string text(*env::BuiltinScenarioText("exchange"));
  text += "\ndt: nan\n";
  ExpectError(CreateEnvText(text), absl::StatusCode::kInvalidArgument, "dt");
}

TEST_F(BadInputTest, CreateEnvNonFiniteMessageNamesTheField) {
  v1::CreateEnvRequest request;
  ASSERT_TRUE(google::protobuf::TextFormat::ParseFromString(std::string(*env::BuiltinScenarioText("exchange")),
                                                            request.mutable_scenario_message()));
  request.mutable_scenario_message()->mutable_agents(1)->mutable_start()->set_x(std::nan(""));
  ExpectError(envs_->CreateEnv(request).status(), absl::StatusCode::kInvalidArgument,
              "scenario_message.agents[1].start.x: not finite (nan)");
}

TEST_F(BadInputTest, CreateEnvTooManyAgentsIsInvalid) {
  ASSERT_TRUE(CreateEnvText(ScenarioWithAgents(kMaxAgents)).ok());  // the limit itself is fine
  ExpectError(CreateEnvText(ScenarioWithAgents(kMaxAgents + 1)), absl::StatusCode::kInvalidArgument,
              "agents: 17 agents");
}

TEST_F(BadInputTest, CreateEnvOversizedScenarioIsResourceExhausted) {
  std::string text(*env::BuiltinScenarioText("exchange"));
  text += "\n# " + std::string(300 << 10, 'x') + "\n";
  ExpectError(CreateEnvText(text), absl::StatusCode::kResourceExhausted, "scenario_text: ");
}

TEST_F(BadInputTest, CreateEnvLongLabelIsInvalid) {
  v1::CreateEnvRequest request;
  request.set_name("exchange");
  request.set_client_label(std::string(1000, 'l'));
  ExpectError(envs_->CreateEnv(request).status(), absl::StatusCode::kInvalidArgument, "client_label");
}

TEST_F(BadInputTest, ResetUnknownEnvIsNotFound) {
  v1::ResetRequest request;
  request.set_env_id("env-00000000000000000000000000000000");
  ExpectError(envs_->Reset(request).status(), absl::StatusCode::kNotFound, "env_id");
}

TEST_F(BadInputTest, ResetEmptyEnvIdIsInvalid) {
  ExpectError(envs_->Reset(v1::ResetRequest()).status(), absl::StatusCode::kInvalidArgument, "env_id: empty");
}

TEST_F(BadInputTest, ResetRoundOutOfRangeIsInvalid) {
  v1::ResetRequest request;
  request.set_env_id(NewEnv(false));
  request.mutable_options()->set_round(8);
  ExpectError(envs_->Reset(request).status(), absl::StatusCode::kInvalidArgument, "round");
  request.mutable_options()->set_round(4000000000u);
  ExpectError(envs_->Reset(request).status(), absl::StatusCode::kInvalidArgument, "round");
}

TEST_F(BadInputTest, StepBeforeResetIsFailedPrecondition) {
  EXPECT_EQ(StepWith(NewEnv(false), {0.0, 0.0}).code(), absl::StatusCode::kFailedPrecondition);
}

TEST_F(BadInputTest, StepNaNActionIsInvalid) {
  ExpectError(StepWith(NewEnv(), {std::nan(""), 0.0}), absl::StatusCode::kInvalidArgument, "action[0]: not finite");
}

TEST_F(BadInputTest, StepInfActionIsInvalid) {
  ExpectError(StepWith(NewEnv(), {0.0, -INFINITY}), absl::StatusCode::kInvalidArgument, "action[1]: not finite");
}

TEST_F(BadInputTest, StepWrongActionSizeIsInvalid) {
  const std::string id = NewEnv();
  for (std::vector<double> action : {std::vector<double>{}, {1.0}, {1.0, 0.0, 0.0}}) {
    ExpectError(StepWith(id, action), absl::StatusCode::kInvalidArgument, "action: ");
  }
  EXPECT_TRUE(StepWith(id, {1.0, 0.0}).ok());  // the env was left unchanged and usable
}

TEST_F(BadInputTest, StepAfterTheEpisodeEndedIsFailedPrecondition) {
  const std::string id = NewEnv();
  v1::StepRequest request;
  request.set_env_id(id);
  request.add_action(-1.0);
  request.add_action(0.0);
  v1::StepResponse response;
  for (int k = 0; k < 100; ++k) {
    ASSERT_TRUE(envs_->Step(request, &response).ok());
    if (response.terminated() || response.truncated()) break;
  }
  ASSERT_TRUE(response.terminated() || response.truncated());
  EXPECT_EQ(envs_->Step(request, &response).code(), absl::StatusCode::kFailedPrecondition);
}

TEST_F(BadInputTest, StepStreamUnknownEnvEndsTheStreamWithNotFound) {
  std::unique_ptr<EnvClient::StepStream> stream = envs_->NewStepStream();
  v1::StepRequest request;
  request.set_env_id("env-nope");
  request.add_action(0.0);
  request.add_action(0.0);
  v1::StepResponse response;
  ExpectError(stream->RoundTrip(request, &response), absl::StatusCode::kNotFound, "env_id");
  EXPECT_FALSE(stream->open());
  request.set_env_id(NewEnv());
  EXPECT_TRUE(stream->RoundTrip(request, &response).ok());  // a new stream
}

TEST_F(BadInputTest, StepStreamBadActionEndsTheStreamWithInvalidArgument) {
  std::unique_ptr<EnvClient::StepStream> stream = envs_->NewStepStream();
  v1::StepRequest request;
  request.set_env_id(NewEnv());
  request.add_action(0.0);
  request.add_action(0.0);
  v1::StepResponse response;
  ASSERT_TRUE(stream->RoundTrip(request, &response).ok());
  request.add_action(0.0);
  ExpectError(stream->RoundTrip(request, &response), absl::StatusCode::kInvalidArgument, "action: 3 values");
}

TEST_F(BadInputTest, CloseEnvTwiceIsNotFound) {
  const std::string id = NewEnv();
  EXPECT_TRUE(envs_->CloseEnv(id).ok());
  ExpectError(envs_->CloseEnv(id).status(), absl::StatusCode::kNotFound, "env_id");
}

// --- PredictorService ----------------------------------------------------------------------

TEST_F(BadInputTest, CreateSessionUnknownPredictorIsInvalid) {
  v1::CreateSessionRequest request = GoodSession("trajectron");
  ExpectError(CreateSession(request), absl::StatusCode::kInvalidArgument, "predictor: unknown kind 'trajectron'");
}

TEST_F(BadInputTest, CreateSessionWithoutAgentsIsInvalid) {
  v1::CreateSessionRequest request = GoodSession();
  request.mutable_scene()->clear_agents();
  ExpectError(CreateSession(request), absl::StatusCode::kInvalidArgument, "scene.agents: 0 agents");
}

TEST_F(BadInputTest, CreateSessionTooManyAgentsIsInvalid) {
  v1::CreateSessionRequest request = GoodSession();
  while (request.scene().agents_size() <= kMaxSceneAgents)
    *request.mutable_scene()->add_agents() = request.scene().agents(0);
  ExpectError(CreateSession(request), absl::StatusCode::kInvalidArgument, "scene.agents: 65 agents, need 1..64");
  // A joint game takes kMaxAgents; local interaction games more.
  v1::CreateSessionRequest joint = GoodSession("atom");
  while (joint.scene().agents_size() <= kMaxAgents) *joint.mutable_scene()->add_agents() = joint.scene().agents(0);
  ExpectError(CreateSession(joint), absl::StatusCode::kInvalidArgument,
              "scene.agents: 17 agents, need 1..16 for the joint game");
  joint.mutable_config()->mutable_atom()->set_local_game_neighbours(4);
  EXPECT_TRUE(CreateSession(joint).ok());
  joint.mutable_config()->mutable_atom()->set_local_game_neighbours(kMaxSceneAgents);
  ExpectError(CreateSession(joint), absl::StatusCode::kInvalidArgument, "config.atom.local_game_neighbours: 64");
}

TEST_F(BadInputTest, CreateSessionZeroHorizonIsInvalid) {
  v1::CreateSessionRequest request = GoodSession();
  request.mutable_scene()->set_horizon(0);
  ExpectError(CreateSession(request), absl::StatusCode::kInvalidArgument, "scene.horizon: 0");
}

TEST_F(BadInputTest, CreateSessionTooLongHorizonIsInvalid) {
  v1::CreateSessionRequest request = GoodSession();
  request.mutable_scene()->set_horizon(kMaxHorizon + 1);
  ExpectError(CreateSession(request), absl::StatusCode::kInvalidArgument, "scene.horizon: 201, need 1..200");
}

TEST_F(BadInputTest, CreateSessionNaNGoalNamesTheField) {
  v1::CreateSessionRequest request = GoodSession();
  request.mutable_scene()->mutable_agents(1)->mutable_goal()->set_y(std::nan(""));
  ExpectError(CreateSession(request), absl::StatusCode::kInvalidArgument, "scene.agents[1].goal.y: not finite");
}

TEST_F(BadInputTest, CreateSessionUnspecifiedKindIsInvalid) {
  v1::CreateSessionRequest request = GoodSession();
  request.mutable_scene()->mutable_agents(0)->set_kind(v1::AGENT_KIND_UNSPECIFIED);
  ExpectError(CreateSession(request), absl::StatusCode::kInvalidArgument, "scene.agents[0].kind");
}

TEST_F(BadInputTest, CreateSessionWithoutHumansIsInvalid) {
  v1::CreateSessionRequest request = GoodSession();
  for (v1::SceneAgent& a : *request.mutable_scene()->mutable_agents()) a.set_kind(v1::AGENT_KIND_ROBOT);
  ExpectError(CreateSession(request), absl::StatusCode::kInvalidArgument, "no human");
}

TEST_F(BadInputTest, CreateSessionNegativeRadiusIsInvalid) {
  v1::CreateSessionRequest request = GoodSession();
  request.mutable_scene()->mutable_agents(0)->set_radius(-0.1);
  ExpectError(CreateSession(request), absl::StatusCode::kInvalidArgument, "scene.agents[0].radius");
}

TEST_F(BadInputTest, CreateSessionZeroDtIsInvalid) {
  v1::CreateSessionRequest request = GoodSession();
  request.mutable_scene()->set_dt(0.0);
  ExpectError(CreateSession(request), absl::StatusCode::kInvalidArgument, "scene.dt");
}

TEST_F(BadInputTest, CreateSessionNonConvexPolygonIsInvalid) {
  v1::CreateSessionRequest request = GoodSession();
  v1::Polygon* p = request.mutable_scene()->mutable_obstacles()->add_polygons();
  // A pentagram: every turn is a left turn, but it winds twice.
  for (int k = 0; k < 5; ++k) {
    v1::Vec2* v = p->add_vertices();
    v->set_x(20 + std::cos(4 * M_PI * k / 5));
    v->set_y(20 + std::sin(4 * M_PI * k / 5));
  }
  ExpectError(CreateSession(request), absl::StatusCode::kInvalidArgument, "scene.obstacles.polygons[");
  v1::CreateSessionRequest clockwise = GoodSession();
  v1::Polygon* q = clockwise.mutable_scene()->mutable_obstacles()->add_polygons();
  for (auto [x, y] : {std::pair{0.0, 0.0}, {0.0, 1.0}, {1.0, 1.0}, {1.0, 0.0}}) {
    v1::Vec2* v = q->add_vertices();
    v->set_x(x + 30);
    v->set_y(y);
  }
  ExpectError(CreateSession(clockwise), absl::StatusCode::kInvalidArgument, "counter-clockwise");
}

TEST_F(BadInputTest, CreateSessionTooManyObstacleCornersIsInvalid) {
  v1::CreateSessionRequest request = GoodSession();
  for (int i = 0; i < 200; ++i) {
    v1::Segment* s = request.mutable_scene()->mutable_obstacles()->add_segments();
    s->mutable_a()->set_x(50 + i);
    s->mutable_b()->set_x(50 + i);
    s->mutable_b()->set_y(1);
  }
  ExpectError(CreateSession(request), absl::StatusCode::kInvalidArgument, "scene.obstacles: ");
}

TEST_F(BadInputTest, CreateSessionBadConfigNamesTheField) {
  v1::CreateSessionRequest request = GoodSession("atom");
  request.mutable_config()->mutable_atom()->mutable_prior_sd()->set_v_max(-1.0);
  ExpectError(CreateSession(request), absl::StatusCode::kInvalidArgument, "config.atom.prior_sd.v_max");
  request = GoodSession("atom");
  request.mutable_config()->mutable_atom()->add_priors();
  ExpectError(CreateSession(request), absl::StatusCode::kInvalidArgument, "config.atom.priors: 1 entries");
  request = GoodSession("atom");
  request.mutable_config()->mutable_atom()->mutable_theta_min()->set_v_max(5.0);
  ExpectError(CreateSession(request), absl::StatusCode::kInvalidArgument, "config.atom.theta_max");
  request = GoodSession("atom");
  request.mutable_config()->mutable_atom()->mutable_solver()->set_max_iterations(0);
  ExpectError(CreateSession(request), absl::StatusCode::kInvalidArgument, "config.atom.solver.max_iterations");
  request = GoodSession("sf");
  request.mutable_config()->mutable_sf()->set_tau(0.0);
  ExpectError(CreateSession(request), absl::StatusCode::kInvalidArgument, "config.sf.tau");
  request = GoodSession("atom");
  request.mutable_config()->mutable_atom()->mutable_costs()->mutable_weights()->set_goal(INFINITY);
  ExpectError(CreateSession(request), absl::StatusCode::kInvalidArgument, "config.atom.costs.weights.goal: not finite");
}

TEST_F(BadInputTest, CreateSessionTooManyThreadsIsInvalid) {
  v1::CreateSessionRequest request = GoodSession("atom");
  request.mutable_config()->mutable_atom()->set_threads(1000);
  ExpectError(CreateSession(request), absl::StatusCode::kInvalidArgument, "config.atom.threads: 1000");
}

TEST_F(BadInputTest, ObserveUnknownSessionIsNotFound) {
  ExpectError(Observe(GoodObserve("session-unknown")), absl::StatusCode::kNotFound, "session_id");
}

TEST_F(BadInputTest, ObserveWrongAgentCountIsInvalid) {
  v1::ObserveRequest request = GoodObserve(NewSession());
  request.mutable_observation()->add_agents();
  ExpectError(Observe(request), absl::StatusCode::kInvalidArgument, "observation.agents: 3 entries");
}

TEST_F(BadInputTest, ObserveNaNPositionIsInvalid) {
  const std::string session = NewSession();
  v1::ObserveRequest request = GoodObserve(session);
  request.mutable_observation()->mutable_agents(1)->mutable_position()->set_x(std::nan(""));
  ExpectError(Observe(request), absl::StatusCode::kInvalidArgument,
              "observation.agents[1].position.x: not finite (nan)");
  EXPECT_TRUE(Observe(GoodObserve(session)).ok());  // the session is unharmed
}

TEST_F(BadInputTest, ObserveInfiniteTimeIsInvalid) {
  v1::ObserveRequest request = GoodObserve(NewSession());
  request.mutable_observation()->set_time(INFINITY);
  ExpectError(Observe(request), absl::StatusCode::kInvalidArgument, "observation.time: not finite (inf)");
}

TEST_F(BadInputTest, ObserveStreamUnknownSessionEndsTheStreamWithNotFound) {
  std::unique_ptr<PredictorClient::ObserveStream> stream = predictors_->NewObserveStream();
  v1::ObserveResponse response;
  ExpectError(stream->RoundTrip(GoodObserve("session-unknown"), &response), absl::StatusCode::kNotFound, "session_id");
}

TEST_F(BadInputTest, CloseSessionUnknownIsNotFound) {
  ExpectError(predictors_->CloseSession("session-unknown").status(), absl::StatusCode::kNotFound, "session_id");
}

// --- PlannerService ------------------------------------------------------------------------

TEST_F(BadInputTest, PlanNaNRobotStateIsInvalid) {
  v1::PlanRequest request = GoodPlan();
  request.mutable_robot()->mutable_velocity()->set_y(std::nan(""));
  ExpectError(Plan(request), absl::StatusCode::kInvalidArgument, "robot.velocity.y: not finite");
}

TEST_F(BadInputTest, PlanNegativeRadiusIsInvalid) {
  v1::PlanRequest request = GoodPlan();
  request.set_robot_radius(-1.0);
  ExpectError(Plan(request), absl::StatusCode::kInvalidArgument, "robot_radius");
}

TEST_F(BadInputTest, PlanZeroDtIsInvalid) {
  v1::PlanRequest request = GoodPlan();
  request.set_dt(0.0);
  ExpectError(Plan(request), absl::StatusCode::kInvalidArgument, "dt");
}

TEST_F(BadInputTest, PlanOddPathIsInvalid) {
  v1::PlanRequest request = GoodPlan();
  request.mutable_humans(0)->add_path_xy(1.0);
  ExpectError(Plan(request), absl::StatusCode::kInvalidArgument, "humans[0].path_xy: 5 values");
}

TEST_F(BadInputTest, PlanEmptyPathIsInvalid) {
  v1::PlanRequest request = GoodPlan();
  request.mutable_humans(0)->clear_path_xy();
  ExpectError(Plan(request), absl::StatusCode::kInvalidArgument, "humans[0].path_xy: 0 values");
}

TEST_F(BadInputTest, PlanUnknownPresetIsInvalid) {
  v1::PlanRequest request = GoodPlan();
  request.set_preset("moon");
  ExpectError(Plan(request), absl::StatusCode::kInvalidArgument, "preset: unknown preset 'moon'");
}

TEST_F(BadInputTest, PlanBadParamsNameTheField) {
  v1::PlanRequest request = GoodPlan();
  request.mutable_params()->set_num_headings(0);
  ExpectError(Plan(request), absl::StatusCode::kInvalidArgument, "params.num_headings: 0");
  request = GoodPlan();
  request.mutable_params()->add_speed_fractions(1.5);
  ExpectError(Plan(request), absl::StatusCode::kInvalidArgument, "speed_fractions");
}

TEST_F(BadInputTest, PlanTooMuchWorkIsResourceExhausted) {
  v1::PlanRequest request = GoodPlan();
  request.mutable_params()->set_num_headings(3600);
  for (int i = 0; i < 32; ++i) request.mutable_params()->add_speed_fractions(1.0 / (i + 1));
  request.mutable_params()->set_rollout_steps(200);
  for (int j = 0; j < 60; ++j) *request.add_humans() = request.humans(0);
  ExpectError(Plan(request), absl::StatusCode::kResourceExhausted, "params: the plan needs");
}

// --- limits of separately configured servers -----------------------------------------------

TEST(BadInputLimitsTest, TooManyEnvsIsResourceExhausted) {
  server::ServerOptions options = testing::TestServerOptions();
  options.max_envs = 2;
  auto server = TestServer::Start(options);
  auto connection = server->Connect();
  EnvClient envs(connection);
  v1::CreateEnvRequest request;
  request.set_name("exchange");
  std::vector<std::string> ids;
  for (int i = 0; i < 2; ++i) ids.push_back(envs.CreateEnv(request)->env_id());
  ExpectError(envs.CreateEnv(request).status(), absl::StatusCode::kResourceExhausted, "too many open envs");
  ASSERT_TRUE(envs.CloseEnv(ids[0]).ok());
  EXPECT_TRUE(envs.CreateEnv(request).ok());  // room again
  testing::ExpectServing(*connection);
}

TEST(BadInputLimitsTest, TooManySessionsIsResourceExhausted) {
  server::ServerOptions options = testing::TestServerOptions();
  options.max_sessions = 1;
  auto server = TestServer::Start(options);
  auto connection = server->Connect();
  PredictorClient predictors(connection);
  v1::CreateSessionRequest request;
  request.set_predictor("cv");
  client::SceneToProto(env::MakeEnv("exchange")->MakeScene(10), request.mutable_scene());
  ASSERT_TRUE(predictors.CreateSession(request).ok());
  ExpectError(predictors.CreateSession(request).status(), absl::StatusCode::kResourceExhausted,
              "too many open sessions");
  ExpectStillServes(connection);
}

TEST(BadInputLimitsTest, MaxAgentsBoundsSessions) {
  server::ServerOptions options = testing::TestServerOptions();
  v1::CreateSessionRequest request;
  request.set_predictor("cv");
  client::SceneToProto(env::MakeEnv("doorway")->MakeScene(10), request.mutable_scene());
  options.max_agents = request.scene().agents_size() - 1;
  auto server = TestServer::Start(options);
  auto connection = server->Connect();
  PredictorClient predictors(connection);
  ExpectError(predictors.CreateSession(request).status(), absl::StatusCode::kInvalidArgument, "(--max-agents)");
  request.mutable_scene()->mutable_agents()->RemoveLast();
  EXPECT_TRUE(predictors.CreateSession(request).ok());
}

TEST(BadInputLimitsTest, SessionMemoryBudgetIsResourceExhausted) {
  server::ServerOptions options = testing::TestServerOptions();
  options.max_session_bytes = 64 << 20;
  auto server = TestServer::Start(options);
  auto connection = server->Connect();
  PredictorClient predictors(connection);
  v1::CreateSessionRequest request;
  request.set_predictor("atom");
  SceneSpec scene;
  for (int i = 0; i < kMaxAgents; ++i) {
    scene.kinds.push_back(i == 0 ? AgentKind::kRobot : AgentKind::kHuman);
    scene.goals.push_back(Vec2(i, 10));
    scene.radii.push_back(0.25);
  }
  scene.horizon = kMaxHorizon;
  client::SceneToProto(scene, request.mutable_scene());
  ExpectError(predictors.CreateSession(request).status(), absl::StatusCode::kResourceExhausted,
              "the session would need about");
  EXPECT_EQ(server->server->stats().session_bytes, 0);
  ExpectStillServes(connection);
}

TEST(BadInputLimitsTest, OversizedMessageIsResourceExhausted) {
  server::ServerOptions options = testing::TestServerOptions();
  options.max_message_bytes = 4096;
  auto server = TestServer::Start(options);
  auto connection = server->Connect();
  EnvClient envs(connection);
  v1::CreateEnvRequest request;
  request.set_scenario_text(std::string(8192, '#'));
  EXPECT_EQ(envs.CreateEnv(request).status().code(), absl::StatusCode::kResourceExhausted);
  ExpectStillServes(connection);
}

// --- hostile bytes -------------------------------------------------------------------------

TEST_F(BadInputTest, GarbageBytesToEveryMethodNeverCrashTheServer) {
  const std::vector<std::string> methods = {
      "/atom.v1.EnvService/ListScenarios",
      "/atom.v1.EnvService/CreateEnv",
      "/atom.v1.EnvService/Reset",
      "/atom.v1.EnvService/Step",
      "/atom.v1.EnvService/StepStream",
      "/atom.v1.EnvService/CloseEnv",
      "/atom.v1.PredictorService/ListPredictors",
      "/atom.v1.PredictorService/CreateSession",
      "/atom.v1.PredictorService/Observe",
      "/atom.v1.PredictorService/ObserveStream",
      "/atom.v1.PredictorService/CloseSession",
      "/atom.v1.PlannerService/Plan",
  };
  std::mt19937_64 rng(7);
  grpc::GenericStub stub(connection_->channel());
  for (int trial = 0; trial < 8; ++trial) {
    for (const std::string& method : methods) {
      std::string bytes(static_cast<size_t>(rng() % 200), '\0');
      for (char& c : bytes) c = static_cast<char>(rng());
      grpc::Slice slice(bytes);
      grpc::ByteBuffer request(&slice, 1), response;
      auto context = connection_->NewContext();
      std::promise<grpc::Status> done;
      stub.UnaryCall(context.get(), method, grpc::StubOptions(), &request, &response,
                     [&done](grpc::Status s) { done.set_value(s); });
      done.get_future().get();  // any status; the server must survive
    }
  }
}

TEST_F(BadInputTest, RandomFieldValuesNeverCrashTheServer) {
  std::mt19937_64 rng(11);
  const double specials[] = {0.0, -0.0, 1e308, -1e308, 1e-308, 5e-324, std::nan(""), INFINITY, -INFINITY, -1.0, 1e9};
  auto value = [&]() { return rng() % 3 == 0 ? specials[rng() % std::size(specials)] : (rng() % 2001) / 100.0 - 10.0; };
  const std::string session = NewSession();
  const std::string env = NewEnv();
  for (int trial = 0; trial < 150; ++trial) {
    v1::CreateSessionRequest create = GoodSession(trial % 2 ? "atom" : "sf");
    create.mutable_scene()->set_horizon(static_cast<std::uint32_t>(rng() % 12));
    create.mutable_scene()->mutable_agents(static_cast<int>(rng() % 2))->mutable_goal()->set_x(value());
    create.mutable_scene()->set_dt(value());
    create.mutable_config()->mutable_atom()->mutable_human_prior()->set_v_max(value());
    create.mutable_config()->mutable_atom()->mutable_solver()->set_max_iterations(
        static_cast<std::uint32_t>(rng() % 5));
    create.mutable_config()->mutable_sf()->set_v0(value());
    absl::StatusOr<v1::CreateSessionResponse> created = predictors_->CreateSession(create);
    if (created.ok()) predictors_->CloseSession(created->session_id()).IgnoreError();

    v1::ObserveRequest observe = GoodObserve(session);
    observe.mutable_observation()->mutable_agents(static_cast<int>(rng() % 2))->mutable_velocity()->set_x(value());
    observe.mutable_observation()->mutable_agents(0)->mutable_position()->set_y(value());
    observe.set_begin_round(rng() % 2);
    Observe(observe).IgnoreError();

    v1::PlanRequest plan = GoodPlan();
    plan.set_max_speed(value());
    plan.mutable_goal()->set_x(value());
    plan.mutable_humans(0)->set_path_xy(static_cast<int>(rng() % 4), value());
    plan.mutable_params()->set_sigma_front(value());
    Plan(plan).IgnoreError();

    StepWith(env, {value(), value()}).IgnoreError();
  }
}

}  // namespace
}  // namespace atom
