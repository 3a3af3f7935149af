// Every RPC of atomd over a real loopback server (port 0): EnvService, PredictorService,
// PlannerService, grpc.health.v1.Health and server reflection.
#include <future>
#include <string>
#include <vector>

#include <google/protobuf/text_format.h>
#include <grpcpp/generic/generic_stub.h>
#include <gtest/gtest.h>

#include "atom/predictors.h"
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
using testing::TestServer;

class ServerRpcTest : public testing::SharedServerTest<> {
 protected:
  void SetUp() override {
    ASSERT_NE(server_, nullptr);
    connection_ = server_->Connect();
  }

  std::string NewEnv(const std::string& name, std::optional<std::uint64_t> seed = std::nullopt) {
    EnvClient envs(connection_);
    v1::CreateEnvRequest request;
    request.set_name(name);
    if (seed) request.set_seed(*seed);
    absl::StatusOr<v1::CreateEnvResponse> r = envs.CreateEnv(request);
    EXPECT_TRUE(r.ok()) << r.status();
    return r.ok() ? r->env_id() : "";
  }

  std::shared_ptr<client::Connection> connection_;
};

TEST_F(ServerRpcTest, ListScenariosNamesTheBuiltIns) {
  EnvClient envs(connection_);
  absl::StatusOr<v1::ListScenariosResponse> r = envs.ListScenarios();
  ASSERT_TRUE(r.ok()) << r.status();
  const std::vector<std::string> names = env::BuiltinScenarioNames();  // the fixture scenarios too
  ASSERT_EQ(r->scenarios_size(), static_cast<int>(names.size()));
  for (int i = 0; i < r->scenarios_size(); ++i) EXPECT_EQ(r->scenarios(i).name(), names[i]);
  ASSERT_GE(r->scenarios_size(), 3);
  EXPECT_EQ(r->scenarios(0).name(), "exchange");
  EXPECT_EQ(r->scenarios(0).num_rounds(), 8u);
  EXPECT_EQ(r->scenarios(0).num_agents(), 2u);
  EXPECT_EQ(r->scenarios(1).name(), "corridor");
  EXPECT_EQ(r->scenarios(1).num_agents(), 3u);
  EXPECT_EQ(r->scenarios(2).name(), "doorway");
  EXPECT_EQ(r->scenarios(2).num_rounds(), 15u);
}

TEST_F(ServerRpcTest, CreateEnvSpecCarriesShapesBoundsAndDtypes) {
  EnvClient envs(connection_);
  v1::CreateEnvRequest request;
  request.set_name("corridor");
  absl::StatusOr<v1::CreateEnvResponse> r = envs.CreateEnv(request);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(absl::StartsWith(r->env_id(), "env-"));
  const v1::EnvSpec& spec = r->spec();
  EXPECT_EQ(spec.scenario(), "corridor");
  EXPECT_EQ(spec.agents_size(), 3);
  EXPECT_EQ(spec.num_rounds(), 8u);
  EXPECT_EQ(spec.max_steps_size(), 8);
  EXPECT_GT(spec.dt(), 0.0);
  const int size = 3 + 8 * 3;
  ASSERT_EQ(spec.observation_space().shape_size(), 1);
  EXPECT_EQ(spec.observation_space().shape(0), size);
  EXPECT_EQ(spec.observation_space().dtype(), v1::DTYPE_FLOAT32);
  EXPECT_EQ(spec.observation_space().low_size(), size);
  EXPECT_EQ(spec.observation_space().high_size(), size);
  for (int i = 0; i < size; ++i) EXPECT_LE(spec.observation_space().low(i), spec.observation_space().high(i));
  EXPECT_EQ(spec.observation_layout().header_size(), 3u);
  EXPECT_EQ(spec.observation_layout().agent_stride(), 8u);
  EXPECT_EQ(spec.observation_layout().agent_fields_size(), 8);
  ASSERT_EQ(spec.action_space().shape_size(), 1);
  EXPECT_EQ(spec.action_space().shape(0), 2);
  EXPECT_EQ(spec.action_space().dtype(), v1::DTYPE_FLOAT32);
  ASSERT_EQ(spec.action_space().high_size(), 2);
  EXPECT_EQ(spec.action_space().high(0), static_cast<float>(spec.robot_max_speed()));
  EXPECT_EQ(spec.action_space().low(1), -static_cast<float>(spec.robot_max_speed()));
  EXPECT_EQ(spec.agents(static_cast<int>(spec.robot())).kind(), v1::AGENT_KIND_ROBOT);
  // The scene is ready for CreateSession: kinds, goals, radii, walls, dt.
  EXPECT_EQ(spec.scene().agents_size(), 3);
  EXPECT_EQ(spec.scene().horizon(), 10u);
  EXPECT_EQ(spec.scene().dt(), spec.dt());
  EXPECT_GT(spec.scene().obstacles().polygons_size() + spec.scene().obstacles().segments_size(), 0);
  EXPECT_TRUE(spec.agents(0).has_belief_prior());
  EXPECT_TRUE(envs.CloseEnv(r->env_id()).ok());
}

TEST_F(ServerRpcTest, CreateEnvFromInlineTextAndMessageMatchesTheBuiltIn) {
  EnvClient envs(connection_);
  absl::StatusOr<std::string_view> text = env::BuiltinScenarioText("doorway");
  ASSERT_TRUE(text.ok());
  v1::CreateEnvRequest by_name, by_text, by_message;
  by_name.set_name("doorway");
  by_text.set_scenario_text(std::string(*text));
  ASSERT_TRUE(google::protobuf::TextFormat::ParseFromString(std::string(*text), by_message.mutable_scenario_message()));
  absl::StatusOr<v1::CreateEnvResponse> a = envs.CreateEnv(by_name);
  absl::StatusOr<v1::CreateEnvResponse> b = envs.CreateEnv(by_text);
  absl::StatusOr<v1::CreateEnvResponse> c = envs.CreateEnv(by_message);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok()) << a.status() << b.status() << c.status();
  EXPECT_EQ(a->spec().SerializeAsString(), b->spec().SerializeAsString());
  EXPECT_EQ(a->spec().SerializeAsString(), c->spec().SerializeAsString());
  EXPECT_NE(a->env_id(), b->env_id());
  for (const auto* r : {&*a, &*b, &*c}) EXPECT_TRUE(envs.CloseEnv(r->env_id()).ok());
}

TEST_F(ServerRpcTest, ResetAndStepCarryTheEnvIdAndStepIndex) {
  EnvClient envs(connection_);
  const std::string id = NewEnv("exchange");
  v1::ResetRequest reset;
  reset.set_env_id(id);
  absl::StatusOr<v1::ResetResponse> r = envs.Reset(reset);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->env_id(), id);
  EXPECT_EQ(r->step(), 0u);
  EXPECT_EQ(r->observation().step(), 0u);
  EXPECT_EQ(r->observation().flat_size(), 3 + 8 * 2);
  EXPECT_EQ(r->observation().agents_size(), 2);
  EXPECT_EQ(r->info().round(), 0u);
  EXPECT_EQ(r->info().num_rounds(), 8u);
  for (int k = 1; k <= 3; ++k) {
    v1::StepRequest step;
    step.set_env_id(id);
    step.add_action(-1.0);
    step.add_action(0.0);
    v1::StepResponse response;
    ASSERT_TRUE(envs.Step(step, &response).ok());
    EXPECT_EQ(response.env_id(), id);
    EXPECT_EQ(response.step(), static_cast<std::uint32_t>(k));
    EXPECT_EQ(response.observation().step(), static_cast<std::uint32_t>(k));
    EXPECT_EQ(response.info().step(), static_cast<std::uint32_t>(k));
    EXPECT_FALSE(response.terminated());
    EXPECT_EQ(response.info().humans_size(), 2);
  }
  EXPECT_TRUE(envs.CloseEnv(id).ok());
}

TEST_F(ServerRpcTest, ResetWithoutOptionsStartsTheNextRound) {
  EnvClient envs(connection_);
  const std::string id = NewEnv("exchange");
  v1::ResetRequest reset;
  reset.set_env_id(id);
  std::vector<std::uint32_t> rounds;
  for (int i = 0; i < 3; ++i) rounds.push_back(envs.Reset(reset)->info().round());
  EXPECT_EQ(rounds, (std::vector<std::uint32_t>{0, 1, 2}));
  reset.mutable_options()->set_round(6);
  EXPECT_EQ(envs.Reset(reset)->info().round(), 6u);
  reset.clear_options();
  EXPECT_EQ(envs.Reset(reset)->info().round(), 7u);
  absl::StatusOr<v1::ResetResponse> wrapped = envs.Reset(reset);
  EXPECT_EQ(wrapped->info().round(), 0u);
  EXPECT_TRUE(wrapped->info().wrapped());
  envs.Reset(reset).IgnoreError();
  reset.mutable_options()->set_restart(true);
  EXPECT_EQ(envs.Reset(reset)->info().round(), 0u);
  EXPECT_TRUE(envs.CloseEnv(id).ok());
}

TEST_F(ServerRpcTest, ResetWithTheSameSeedReplaysBitIdentically) {
  EnvClient envs(connection_);
  const std::string id = NewEnv("exchange");
  auto run = [&]() {
    v1::ResetRequest reset;
    reset.set_env_id(id);
    reset.set_seed(1234);
    reset.mutable_options()->set_round(3);
    std::string bytes = envs.Reset(reset)->SerializeAsString();
    for (int k = 0; k < 12; ++k) {
      v1::StepRequest step;
      step.set_env_id(id);
      step.add_action(-0.7);
      step.add_action(0.1 * k);
      v1::StepResponse response;
      if (!envs.Step(step, &response).ok()) break;
      bytes += response.SerializeAsString();
      if (response.terminated() || response.truncated()) break;
    }
    return bytes;
  };
  const std::string first = run();
  const std::string second = run();
  EXPECT_FALSE(first.empty());
  EXPECT_EQ(first, second);
  EXPECT_TRUE(envs.CloseEnv(id).ok());
}

TEST_F(ServerRpcTest, CreateEnvSeedSeedsTheFirstReset) {
  EnvClient envs(connection_);
  const std::string id = NewEnv("exchange", 42);
  v1::ResetRequest reset;
  reset.set_env_id(id);
  EXPECT_EQ(envs.Reset(reset)->info().seed(), 42u);
  EXPECT_TRUE(envs.CloseEnv(id).ok());
}

TEST_F(ServerRpcTest, StepStreamAnswersInOrderAcrossEnvs) {
  EnvClient envs(connection_);
  const std::string a = NewEnv("exchange");
  const std::string b = NewEnv("corridor");
  for (const std::string& id : {a, b}) {
    v1::ResetRequest reset;
    reset.set_env_id(id);
    ASSERT_TRUE(envs.Reset(reset).ok());
  }
  std::unique_ptr<EnvClient::StepStream> stream = envs.NewStepStream();
  for (int k = 1; k <= 6; ++k) {
    for (const std::string& id : {a, b}) {
      v1::StepRequest step;
      step.set_env_id(id);
      step.add_action(0.0);
      step.add_action(0.0);
      v1::StepResponse response;
      ASSERT_TRUE(stream->RoundTrip(step, &response).ok());
      EXPECT_EQ(response.env_id(), id);
      EXPECT_EQ(response.step(), static_cast<std::uint32_t>(k));
    }
  }
  stream->Close();
  EXPECT_TRUE(envs.CloseEnv(a).ok());
  EXPECT_TRUE(envs.CloseEnv(b).ok());
}

TEST_F(ServerRpcTest, CloseEnvReportsStepsAndForgetsTheId) {
  EnvClient envs(connection_);
  const std::string id = NewEnv("exchange");
  v1::ResetRequest reset;
  reset.set_env_id(id);
  ASSERT_TRUE(envs.Reset(reset).ok());
  v1::StepRequest step;
  step.set_env_id(id);
  step.add_action(0.0);
  step.add_action(0.0);
  v1::StepResponse response;
  ASSERT_TRUE(envs.Step(step, &response).ok());
  absl::StatusOr<v1::CloseEnvResponse> closed = envs.CloseEnv(id);
  ASSERT_TRUE(closed.ok());
  EXPECT_EQ(closed->steps(), 1u);
  EXPECT_EQ(envs.Step(step, &response).code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(envs.CloseEnv(id).status().code(), absl::StatusCode::kNotFound);
}

v1::CreateSessionRequest ExchangeSession(const std::string& kind, int horizon = 10) {
  absl::StatusOr<env::Env> env = env::MakeEnv("exchange");
  v1::CreateSessionRequest request;
  request.set_predictor(kind);
  SceneSpec scene = env->MakeScene(horizon);
  client::SceneToProto(scene, request.mutable_scene());
  return request;
}

v1::JointObservation ExchangeObservation(double t) {
  v1::JointObservation obs;
  obs.set_time(t);
  v1::AgentState* human = obs.add_agents();
  human->mutable_position()->set_x(0.8 * t);
  human->mutable_position()->set_y(6.0);
  human->mutable_velocity()->set_x(0.8);
  v1::AgentState* robot = obs.add_agents();
  robot->mutable_position()->set_x(10.0 - t);
  robot->mutable_position()->set_y(5.8);
  robot->mutable_velocity()->set_x(-1.0);
  return obs;
}

TEST_F(ServerRpcTest, ListPredictorsNamesTheKinds) {
  PredictorClient predictors(connection_);
  absl::StatusOr<v1::ListPredictorsResponse> r = predictors.ListPredictors();
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(std::vector<std::string>(r->kinds().begin(), r->kinds().end()),
            (std::vector<std::string>{"atom", "game_static", "cv", "sf"}));
}

TEST_F(ServerRpcTest, ListPredictorsDescribesEveryKindFromTheRegistry) {
  PredictorClient predictors(connection_);
  absl::StatusOr<v1::ListPredictorsResponse> r = predictors.ListPredictors();
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->predictors_size(), r->kinds_size());
  ASSERT_EQ(r->predictors_size(), static_cast<int>(Predictors().size()));
  for (int i = 0; i < r->predictors_size(); ++i) {
    const v1::PredictorInfo& info = r->predictors(i);
    const PredictorEntry& entry = Predictors()[i];
    SCOPED_TRACE(entry.kind);
    EXPECT_EQ(info.kind(), r->kinds(i));
    EXPECT_EQ(info.kind(), entry.kind);
    EXPECT_EQ(info.summary(), entry.summary);
    EXPECT_EQ(info.has_theta(), entry.has_theta);
    EXPECT_EQ(info.adapts_theta(), entry.adapts_theta);
    EXPECT_EQ(info.robot_is_belief(), entry.robot_is_belief);
    EXPECT_EQ(info.goal_driven(), entry.goal_driven);
    EXPECT_EQ(info.max_agents(), static_cast<std::uint32_t>(kMaxSceneAgents));
    EXPECT_EQ(info.max_horizon(), static_cast<std::uint32_t>(kMaxHorizon));
  }
  EXPECT_TRUE(r->predictors(0).has_theta());  // atom: θ̂ filtered online, the robot as believed
  EXPECT_TRUE(r->predictors(0).adapts_theta());
  EXPECT_FALSE(r->predictors(2).has_theta());  // cv
}

TEST_F(ServerRpcTest, ObserveReturnsEveryAgentsTrajectoryWithIdsAndSteps) {
  PredictorClient predictors(connection_);
  absl::StatusOr<v1::CreateSessionResponse> s = predictors.CreateSession(ExchangeSession("cv", 8));
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_TRUE(absl::StartsWith(s->session_id(), "session-"));
  EXPECT_EQ(s->num_agents(), 2u);
  EXPECT_EQ(s->horizon(), 8u);
  EXPECT_EQ(s->theta_size(), 0u);
  for (int k = 0; k < 3; ++k) {
    v1::ObserveRequest request;
    request.set_session_id(s->session_id());
    *request.mutable_observation() = ExchangeObservation(k);
    v1::ObserveResponse response;
    ASSERT_TRUE(predictors.Observe(request, &response).ok());
    EXPECT_EQ(response.session_id(), s->session_id());
    EXPECT_EQ(response.step(), static_cast<std::uint32_t>(k));
    EXPECT_EQ(response.sequence(), static_cast<std::uint64_t>(k));
    ASSERT_EQ(response.prediction().trajectories_size(), 2);
    EXPECT_EQ(response.prediction().trajectories(0).xy_size(), 2 * 9);
    EXPECT_EQ(response.prediction().trajectories(1).kind(), v1::AGENT_KIND_ROBOT);
    EXPECT_DOUBLE_EQ(response.prediction().trajectories(0).xy(0), 0.8 * k);  // knot 0 = observed
    EXPECT_GE(response.server_time_s(), response.prediction().wall_time_s());
  }
  v1::ObserveRequest again;
  again.set_session_id(s->session_id());
  *again.mutable_observation() = ExchangeObservation(0);
  again.set_begin_round(true);
  v1::ObserveResponse response;
  ASSERT_TRUE(predictors.Observe(again, &response).ok());
  EXPECT_EQ(response.step(), 0u);
  EXPECT_EQ(response.sequence(), 3u);
  absl::StatusOr<v1::CloseSessionResponse> closed = predictors.CloseSession(s->session_id());
  ASSERT_TRUE(closed.ok());
  EXPECT_EQ(closed->observations(), 4u);
  EXPECT_EQ(predictors.Observe(again, &response).code(), absl::StatusCode::kNotFound);
}

TEST_F(ServerRpcTest, ObserveStreamRunsAtomWithThetaAndSolverSummary) {
  PredictorClient predictors(connection_);
  absl::StatusOr<v1::CreateSessionResponse> s = predictors.CreateSession(ExchangeSession("atom"));
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->theta_size(), 4u);
  std::unique_ptr<PredictorClient::ObserveStream> stream = predictors.NewObserveStream();
  for (int k = 0; k < 4; ++k) {
    v1::ObserveRequest request;
    request.set_session_id(s->session_id());
    *request.mutable_observation() = ExchangeObservation(k);
    v1::ObserveResponse response;
    ASSERT_TRUE(stream->RoundTrip(request, &response).ok());
    EXPECT_EQ(response.step(), static_cast<std::uint32_t>(k));
    EXPECT_EQ(response.prediction().theta_mean_size(), 4);
    EXPECT_EQ(response.prediction().theta_cov_size(), 16);
    EXPECT_FALSE(response.prediction().solver().status().empty());
    EXPECT_GT(response.prediction().solver().iterations(), 0u);
    EXPECT_GT(response.prediction().wall_time_s(), 0.0);
  }
  stream->Close();
  EXPECT_TRUE(predictors.CloseSession(s->session_id()).ok());
}

PlanningProblem OpenProblem() {
  PlanningProblem p;
  p.robot.position = Vec2(10.0, 5.8);
  p.robot.velocity = Vec2(-1.0, 0.0);
  p.goal = Vec2(0.0, 5.8);
  p.robot_radius = 0.25;
  p.max_speed = 1.0;
  p.dt = 1.0;
  PredictedHuman h;
  for (int k = 0; k <= 10; ++k) h.path.push_back(Vec2(0.8 * k, 6.0));
  h.radius = 0.25;
  h.agent = 0;
  p.humans.push_back(h);
  return p;
}

TEST_F(ServerRpcTest, PlanReturnsActionTrajectoryCostsAndFeasibility) {
  PlannerClient planner(connection_);
  v1::PlanRequest request;
  client::PlanningProblemToProto(OpenProblem(), &request);
  v1::PlanResponse response;
  ASSERT_TRUE(planner.Call(request, &response).ok());
  EXPECT_TRUE(response.feasible());
  EXPECT_EQ(response.status(), v1::PLAN_STATUS_OK);
  const SamplingMpcParams defaults;
  const auto candidates = [](const SamplingMpcParams& p) {
    return 1 + (p.turn_after > 0 ? 2 : 1) * p.num_headings * p.speed_fractions.size();
  };
  EXPECT_EQ(response.num_candidates(), candidates(defaults));
  EXPECT_EQ(response.trajectory_xy_size(), 2 * 7);
  EXPECT_LE(std::hypot(response.velocity().x(), response.velocity().y()), 1.0 + 1e-12);
  EXPECT_DOUBLE_EQ(response.cost().total(), response.cost().goal() + response.cost().social() + response.cost().wall());
  request.set_preset("doorway");
  ASSERT_TRUE(planner.Call(request, &response).ok());
  const SamplingMpcParams doorway = *env::BuiltinPlannerParams("doorway");
  EXPECT_EQ(response.num_candidates(), candidates(doorway));
}

TEST_F(ServerRpcTest, HealthServesTheServerAndEachService) {
  testing::ExpectServing(*connection_);
  for (const char* name : {"atom.v1.EnvService", "atom.v1.PredictorService", "atom.v1.PlannerService"}) {
    grpc::health::v1::HealthCheckResponse::ServingStatus status{};
    EXPECT_TRUE(testing::HealthCheck(*connection_, &status, name).ok()) << name;
    EXPECT_EQ(status, grpc::health::v1::HealthCheckResponse::SERVING) << name;
  }
  grpc::health::v1::HealthCheckResponse::ServingStatus status{};
  EXPECT_EQ(testing::HealthCheck(*connection_, &status, "no.such.Service").error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST_F(ServerRpcTest, ReflectionListsTheServices) {
  // grpc.reflection.v1alpha.ServerReflectionRequest{list_services: ""}: field 7, empty string.
  const std::string request_bytes("\x3a\x00", 2);
  grpc::Slice slice(request_bytes);
  grpc::ByteBuffer request(&slice, 1);
  grpc::ByteBuffer response;
  grpc::GenericStub stub(connection_->channel());
  auto context = connection_->NewContext();
  std::promise<grpc::Status> done;
  stub.UnaryCall(context.get(), "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", grpc::StubOptions(),
                 &request, &response, [&done](grpc::Status s) { done.set_value(s); });
  const grpc::Status status = done.get_future().get();
  ASSERT_TRUE(status.ok()) << status.error_message();
  std::vector<grpc::Slice> slices;
  ASSERT_TRUE(response.Dump(&slices).ok());
  std::string bytes;
  for (const grpc::Slice& s : slices) bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
  for (const char* name :
       {"atom.v1.EnvService", "atom.v1.PredictorService", "atom.v1.PlannerService", "grpc.health.v1.Health"}) {
    EXPECT_TRUE(absl::StrContains(bytes, name)) << name;
  }
}

TEST_F(ServerRpcTest, LifecycleEventsAreJsonLogLines) {
  EnvClient envs(connection_);
  const std::string id = NewEnv("exchange");
  ASSERT_TRUE(envs.CloseEnv(id).ok());
  bool created = false, closed = false;
  for (const nlohmann::json& e : server_->log.Events("env_created")) created |= e.value("env_id", "") == id;
  for (const nlohmann::json& e : server_->log.Events("env_closed")) closed |= e.value("env_id", "") == id;
  EXPECT_TRUE(created);
  EXPECT_TRUE(closed);
  for (const std::string& line : server_->log.Lines()) {
    EXPECT_FALSE(nlohmann::json::parse(line, nullptr, false).is_discarded()) << line;
  }
}

}  // namespace
}  // namespace atom
