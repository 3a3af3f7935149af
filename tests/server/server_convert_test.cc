// The server boundary's conversions without gRPC: generic finiteness checks with field paths,
// obstacles, and configurations that travel from the client library to the server unchanged
// (client ToProto → server FromProto gives back exactly the caller's structs).
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>

#include "atom/geometry.h"
#include "clients/cpp/client_convert.h"
#include "env/scenario_loader.h"
#include "proto/convert/convert.h"
#include "server/convert.h"

namespace atom {
namespace {

TEST(ServerConvertTest, CheckFieldValuesNamesNestedRepeatedFields) {
  v1::PlanRequest request;
  EXPECT_TRUE(server::CheckFieldValues(request).ok());
  request.add_humans()->add_path_xy(1.0);
  v1::PredictedHuman* h = request.add_humans();
  h->add_path_xy(0.0);
  h->add_path_xy(0.0);
  h->add_path_xy(-INFINITY);
  const absl::Status s = server::CheckFieldValues(request);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(), "humans[1].path_xy[2]: not finite (-inf)");
  v1::ObserveRequest observe;
  observe.mutable_observation()->add_agents();
  observe.mutable_observation()->add_agents()->mutable_velocity()->set_y(std::nan(""));
  EXPECT_EQ(server::CheckFieldValues(observe).message(), "observation.agents[1].velocity.y: not finite (nan)");
  v1::Observation floats;
  floats.add_flat(1.0f);
  floats.add_flat(std::numeric_limits<float>::infinity());
  EXPECT_EQ(server::CheckFieldValues(floats).message(), "flat[1]: not finite (inf)");
}

TEST(ServerConvertTest, AnEmptyConfigMeansTheLibraryDefaults) {
  SceneSpec scene;
  scene.kinds = {AgentKind::kHuman, AgentKind::kRobot};
  scene.goals = {Vec2(1, 1), Vec2(2, 2)};
  scene.radii = {0.25, 0.25};
  absl::StatusOr<PredictorConfig> config = server::PredictorConfigFromProto(v1::PredictorConfig(), scene, {});
  ASSERT_TRUE(config.ok()) << config.status();
  v1::PredictorConfig from_server, from_defaults;
  client::PredictorConfigToProto(*config, &from_server);
  client::PredictorConfigToProto(PredictorConfig(), &from_defaults);
  EXPECT_EQ(from_server.SerializeAsString(), from_defaults.SerializeAsString());
}

TEST(ServerConvertTest, EveryConfigFieldTravelsExactly) {
  SceneSpec scene;
  scene.kinds = {AgentKind::kHuman, AgentKind::kRobot, AgentKind::kHuman};
  scene.goals = {Vec2(1, 1), Vec2(2, 2), Vec2(3, 3)};
  scene.radii = {0.25, 0.3, 0.2};
  PredictorConfig c;
  c.atom.dynamics = DynamicsKind::kUnicycle;
  c.atom.costs.weights = {11.0, 12.0, 13.0, 14.0, 15.0};
  c.atom.costs.goal_shape = GoalCostShape::kQuadratic;
  c.atom.costs.goal_epsilon = 0.3;
  c.atom.costs.goal_time_weighted = false;
  c.atom.costs.obstacle_margin = 0.2;
  c.atom.costs.activation_smoothing = 0.0;
  c.atom.costs.route_around_obstacles = false;
  c.atom.costs.hessian = HessianMode::kExact;
  c.atom.solver.nash = NashKind::kOpenLoop;
  c.atom.solver.max_iterations = 17;
  c.atom.solver.max_time_s = 0.5;
  c.atom.solver.tolerance = 1e-5;
  c.atom.solver.trust_region = 0.5;
  c.atom.solver.min_trust_region = 1e-7;
  c.atom.sigma_tolerance = 2e-3;
  c.atom.sigma_max_iterations = 21;
  c.atom.local_game_neighbours = 3;
  c.atom.human_prior = {0.9, 1.9};
  c.atom.robot_prior = {0.7, 1.7};
  c.atom.priors = {{0.5, 1.0}, {0.6, 1.1}, {0.7, 1.2}};
  c.atom.prior_sd = {0.31, 0.51};
  c.atom.process_sd = {0.031, 0.051};
  c.atom.position_noise_sd = 0.11;
  c.atom.velocity_noise_sd = 0.21;
  c.atom.theta_min = {0.06, 0.01};
  c.atom.theta_max = {2.9, 5.9};
  c.atom.ukf = {0.6, 2.1, 0.1};
  c.atom.reset_covariance_each_step = true;
  c.atom.threads = 3;
  c.sf.model.v0 = 2.2;
  c.sf.model.sigma = 0.31;
  c.sf.model.lookahead_time = 0.41;
  c.sf.model.tau = 0.51;
  c.sf.model.field_of_view_deg = 190.0;
  c.sf.model.out_of_view_factor = 0.4;
  c.sf.model.max_speed_multiplier = 1.2;
  c.sf.model.obstacle_u0 = 9.0;
  c.sf.model.obstacle_r = 0.3;
  c.sf.model.arrival_radius = 0.6;
  c.sf.substeps = 7;
  c.sf.preferred_speeds = {1.1, 0.0, 0.9};
  c.sf.default_preferred_speed = 1.3;
  c.sf.min_observed_speed = 0.2;
  v1::PredictorConfig sent;
  client::PredictorConfigToProto(c, &sent);
  absl::StatusOr<PredictorConfig> received = server::PredictorConfigFromProto(sent, scene, {});
  ASSERT_TRUE(received.ok()) << received.status();
  v1::PredictorConfig again;
  client::PredictorConfigToProto(*received, &again);
  EXPECT_EQ(sent.SerializeAsString(), again.SerializeAsString());
  EXPECT_EQ(received->atom.priors.size(), 3u);
  EXPECT_EQ(received->atom.sigma_max_iterations, 21);
  EXPECT_EQ(received->atom.local_game_neighbours, 3);
  EXPECT_EQ(received->sf.preferred_speeds, c.sf.preferred_speeds);
}

TEST(ServerConvertTest, PlannerParamsTravelExactly) {
  SamplingMpcParams p = *env::BuiltinPlannerParams("doorway");
  p.speed_fractions = {1.0, 0.3};
  p.sigma_rear = 0.4;
  p.turn_after = 3;
  v1::PlanRequest request;
  client::SamplingMpcParamsToProto(p, request.mutable_params());
  absl::StatusOr<SamplingMpcParams> q = server::PlannerParamsFromProto(request);
  ASSERT_TRUE(q.ok()) << q.status();
  v1::SamplingMpcConfig a, b;
  client::SamplingMpcParamsToProto(p, &a);
  client::SamplingMpcParamsToProto(*q, &b);
  EXPECT_EQ(a.SerializeAsString(), b.SerializeAsString());
  // Without params, a preset is the paper's, and no preset is the library default.
  v1::PlanRequest preset;
  preset.set_preset("doorway");
  client::SamplingMpcParamsToProto(*server::PlannerParamsFromProto(preset), &a);
  client::SamplingMpcParamsToProto(*env::BuiltinPlannerParams("doorway"), &b);
  EXPECT_EQ(a.SerializeAsString(), b.SerializeAsString());
  client::SamplingMpcParamsToProto(*server::PlannerParamsFromProto(v1::PlanRequest()), &a);
  client::SamplingMpcParamsToProto(SamplingMpcParams(), &b);
  EXPECT_EQ(a.SerializeAsString(), b.SerializeAsString());
}

TEST(ServerConvertTest, ObstaclesRoundTripAndBadOnesNameTheirIndex) {
  ObstacleMap map;
  map.polygons.push_back(Rectangle(0, 0, 1, 2));
  map.segments.push_back({Vec2(3, 3), Vec2(4, 5)});
  v1::Obstacles proto;
  client::ObstaclesToProto(map, &proto);
  absl::StatusOr<ObstacleMap> back = server::ObstaclesFromProto(proto, "obstacles");
  ASSERT_TRUE(back.ok());
  EXPECT_TRUE(*back == map);
  proto.mutable_polygons(0)->mutable_vertices()->SwapElements(0, 2);
  proto.mutable_polygons(0)->mutable_vertices()->SwapElements(1, 3);
  EXPECT_TRUE(server::ObstaclesFromProto(proto, "obstacles").ok());  // still CCW after a rotation by two
  proto.mutable_polygons(0)->mutable_vertices()->SwapElements(0, 1);
  EXPECT_EQ(server::ObstaclesFromProto(proto, "x.obstacles").status().message(),
            "x.obstacles.polygons[0]: not a convex polygon with counter-clockwise vertices");
  proto.mutable_polygons(0)->mutable_vertices()->RemoveLast();
  proto.mutable_polygons(0)->mutable_vertices()->RemoveLast();
  EXPECT_EQ(server::ObstaclesFromProto(proto, "o").status().message(),
            "o.polygons[0].vertices: 2 vertices, need 3..64");
}

// EnvSpec: server EnvSpecToProto → client EnvSpecFromProto for every built-in scenario and one
// with non-default rewards: the reward weights, collision_terminates, the float action bounds
// (never beyond the speed cap) and the scene's belief priors arrive.
TEST(ServerConvertTest, EnvSpecRoundTripsRewardsTerminationBoundsAndPriors) {
  std::vector<env::ScenarioSpec> scenarios;
  for (const std::string& name : env::BuiltinScenarioNames()) scenarios.push_back(*env::LoadScenario(name));
  env::ScenarioSpec custom = *env::LoadScenario("corridor");
  custom.collision_terminates = true;
  custom.reward = {0.5, 0.25, 3.0, 20.0};
  scenarios.push_back(custom);
  for (const env::ScenarioSpec& scenario : scenarios) {
    SCOPED_TRACE(scenario.source);
    absl::StatusOr<env::Env> env = env::Env::Create(scenario);
    ASSERT_TRUE(env.ok()) << env.status();
    v1::EnvSpec proto;
    server::EnvSpecToProto(env->Spec(), scenario, &proto);
    EXPECT_EQ(proto.collision_terminates(), scenario.collision_terminates);
    EXPECT_EQ(proto.reward().progress(), scenario.reward.progress);
    EXPECT_EQ(proto.reward().time(), scenario.reward.time);
    EXPECT_EQ(proto.reward().collision(), scenario.reward.collision);
    EXPECT_EQ(proto.reward().goal(), scenario.reward.goal);
    for (int i = 0; i < 2; ++i) {
      EXPECT_LE(proto.action_space().high(i), proto.robot_max_speed());
      EXPECT_GE(proto.action_space().low(i), -proto.robot_max_speed());
    }
    ASSERT_EQ(proto.scene().agents_size(), scenario.num_agents());
    for (int i = 0; i < scenario.num_agents(); ++i) {
      const std::optional<BehaviourParams>& prior = scenario.agents[i].belief_prior;
      const v1::SceneAgent& a = proto.scene().agents(i);
      ASSERT_EQ(a.has_belief_prior(), prior.has_value());
      if (!prior) continue;
      EXPECT_EQ(a.belief_prior().v_max(), prior->v_max);
      EXPECT_EQ(a.belief_prior().preferred_distance(), prior->preferred_distance);
    }
    const env::EnvSpec back = client::EnvSpecFromProto(proto);
    EXPECT_TRUE(back.reward == scenario.reward);
    EXPECT_TRUE(back == env->Spec());
  }
}

// The scene's belief priors become the config's per-agent priors (unless the config has its
// own); the in-process loop gets the same from the scenario (clients/bench/experiment.cc).
TEST(ServerConvertTest, ScenePriorsBecomeTheConfigsPriors) {
  const env::ScenarioSpec scenario = *env::LoadScenario("doorway");
  absl::StatusOr<env::Env> env = env::Env::Create(scenario);
  ASSERT_TRUE(env.ok());
  v1::EnvSpec proto;
  server::EnvSpecToProto(env->Spec(), scenario, &proto);
  absl::StatusOr<SceneSpec> scene = server::SceneFromProto(proto.scene());
  ASSERT_TRUE(scene.ok()) << scene.status();
  absl::StatusOr<PredictorConfig> config =
      server::PredictorConfigFromProto(v1::PredictorConfig(), *scene, {}, &proto.scene());
  ASSERT_TRUE(config.ok()) << config.status();
  ASSERT_EQ(config->atom.priors.size(), scenario.agents.size());
  for (size_t i = 0; i < scenario.agents.size(); ++i) {
    EXPECT_EQ(config->atom.priors[i].v_max, scenario.agents[i].belief_prior->v_max);
    EXPECT_EQ(config->atom.priors[i].preferred_distance, scenario.agents[i].belief_prior->preferred_distance);
  }
  // Without the scene's message (or without any prior in it): the kind priors.
  EXPECT_TRUE(server::PredictorConfigFromProto(v1::PredictorConfig(), *scene, {})->atom.priors.empty());
  v1::Scene bare = proto.scene();
  for (v1::SceneAgent& a : *bare.mutable_agents()) a.clear_belief_prior();
  EXPECT_TRUE(server::PredictorConfigFromProto(v1::PredictorConfig(), *scene, {}, &bare)->atom.priors.empty());
  // One agent's prior: the others take their kind prior.
  bare.mutable_agents(0)->mutable_belief_prior()->set_v_max(0.5);
  absl::StatusOr<PredictorConfig> one = server::PredictorConfigFromProto(v1::PredictorConfig(), *scene, {}, &bare);
  ASSERT_TRUE(one.ok());
  ASSERT_EQ(one->atom.priors.size(), 2u);
  EXPECT_EQ(one->atom.priors[0].v_max, 0.5);
  EXPECT_EQ(one->atom.priors[0].preferred_distance, one->atom.human_prior.preferred_distance);
  EXPECT_EQ(one->atom.priors[1].v_max, one->atom.robot_prior.v_max);
  // A prior outside the θ box names the scene's field.
  bare.mutable_agents(0)->mutable_belief_prior()->set_v_max(1e6);
  EXPECT_EQ(server::PredictorConfigFromProto(v1::PredictorConfig(), *scene, {}, &bare).status().message(),
            "scene.agents[0].belief_prior: outside [theta_min, theta_max]");
}

// StepInfo.min_robot_distance travels bit for bit (the robot's +inf included).
TEST(ServerConvertTest, StepInfoCarriesTheSubstepMinimumDistance) {
  env::StepInfo info;
  info.humans.resize(2);
  info.min_robot_distance = {0.4321, std::numeric_limits<double>::infinity()};
  v1::StepInfo proto;
  server::StepInfoToProto(info, &proto);
  ASSERT_EQ(proto.min_robot_distance_size(), 2);
  env::StepInfo back;
  client::StepInfoFromProto(
      proto, [](const std::string&) { return std::string_view(); }, &back);
  EXPECT_EQ(back.min_robot_distance, info.min_robot_distance);
}

// SolverSummary's status travels as the enum and its name; a message with only the name (a
// server written before solve_status) still converts, and an unknown name means no solve.
TEST(ServerConvertTest, SolveStatusTravelsAsEnumAndName) {
  SceneSpec scene;
  for (SolveStatus status : kSolveStatuses) {
    EXPECT_EQ(SolveStatusFromName(SolveStatusName(status)), status);
    Prediction prediction;
    prediction.solver.status = status;
    v1::Prediction proto;
    convert::PredictionToProto(prediction, scene, &proto);
    EXPECT_NE(proto.solver().solve_status(), v1::SOLVE_STATUS_UNSPECIFIED);
    EXPECT_EQ(proto.solver().status(), SolveStatusName(status));
    Prediction back;
    convert::PredictionFromProto(proto, 0, &back);
    EXPECT_EQ(back.solver.status, status);
    proto.mutable_solver()->clear_solve_status();
    convert::PredictionFromProto(proto, 0, &back);
    EXPECT_EQ(back.solver.status, status) << "from the name alone";
  }
  v1::Prediction none;
  convert::PredictionToProto(Prediction(), scene, &none);
  EXPECT_EQ(none.solver().solve_status(), v1::SOLVE_STATUS_UNSPECIFIED);
  EXPECT_EQ(none.solver().status(), "");
  none.mutable_solver()->set_status("fine");
  Prediction back;
  back.solver.status = SolveStatus::kConverged;
  convert::PredictionFromProto(none, 0, &back);
  EXPECT_EQ(back.solver.status, std::nullopt);
  EXPECT_EQ(SolveStatusFromName(""), std::nullopt);
}

// Every field of SolverSummary travels exactly.
TEST(ServerConvertTest, SolverSummaryTravelsExactly) {
  Prediction prediction;
  prediction.solver.status = SolveStatus::kMaxIterations;
  prediction.solver.iterations = 17;
  prediction.solver.residual = 0.125;
  prediction.solver.step_norm = 3.5e-3;
  prediction.solver.unconverged_sigma_solves = 2;
  prediction.solver.total_iterations = 123;
  prediction.solver.message = "belief update skipped: x";
  v1::Prediction proto;
  convert::PredictionToProto(prediction, SceneSpec(), &proto);
  EXPECT_EQ(proto.solver().total_iterations(), 123u);
  Prediction back;
  convert::PredictionFromProto(proto, 0, &back);
  EXPECT_EQ(back.solver, prediction.solver);
}

// The deprecated BeliefPrior and BehaviourParams, the type that replaced it in Agent.belief_prior
// and AgentInfo.belief_prior, are wire-identical: bytes written with either parse as the other.
TEST(ServerConvertTest, TheOldBeliefPriorBytesParseAsBehaviourParams) {
  v1::BeliefPrior old_prior;
  old_prior.set_v_max(1.25);
  old_prior.set_preferred_distance(0.75);
  v1::BehaviourParams theta;
  ASSERT_TRUE(theta.ParseFromString(old_prior.SerializeAsString()));
  EXPECT_EQ(theta.v_max(), 1.25);
  EXPECT_EQ(theta.preferred_distance(), 0.75);
  v1::BeliefPrior back;
  ASSERT_TRUE(back.ParseFromString(theta.SerializeAsString()));
  EXPECT_EQ(back.SerializeAsString(), old_prior.SerializeAsString());
}

}  // namespace
}  // namespace atom
