// RemotePlanner / PlannerClient against the in-process SamplingMpcPlanner: problems built from
// real predictions along rounds of each built-in scenario (walls, humans, doorway safety checks)
// give bitwise-equal plans, with explicit parameters and with the paper presets.
#include <string>

#include <gtest/gtest.h>

#include "atom/planner.h"
#include "atom/predictors.h"
#include "clients/cpp/planner_client.h"
#include "env/env.h"
#include "env/scenario_loader.h"
#include "tests/server/episode_trace.h"
#include "tests/server/test_server.h"

namespace atom {
namespace {

class PlannerClientTest : public testing::SharedServerTest<::testing::TestWithParam<std::string>> {};

TEST_P(PlannerClientTest, PlansAlongARoundAreBitwiseEqual) {
  const std::string scenario = GetParam();
  absl::StatusOr<env::Env> env = env::MakeEnv(scenario);
  const SceneSpec scene = env->MakeScene(10);
  auto predictor = MakePredictor("cv", scene);
  absl::StatusOr<testing::EpisodeTrace> trace = testing::RunEpisode(*env, predictor->get(), 0, 0);
  ASSERT_TRUE(trace.ok()) << trace.status();
  SamplingMpcParams straight_only = *env::BuiltinPlannerParams(scenario);
  straight_only.turn_after = 0;
  straight_only.rollout_steps = 8;
  int feasible = 0;
  for (const SamplingMpcParams& params : {*env::BuiltinPlannerParams(scenario), straight_only}) {
    auto local = *SamplingMpcPlanner::Create(params);
    client::RemotePlanner explicit_params(server_->Connect(), {.preset = "", .params = params});
    client::RemotePlanner preset(server_->Connect(), {.preset = scenario, .params = std::nullopt});
    const bool is_preset = params.turn_after == env::BuiltinPlannerParams(scenario)->turn_after;
    const int robot = env->Spec().robot;
    for (size_t k = 0; k < trace->predictions.size(); ++k) {
      const env::AgentObservation& r = trace->observations[k].agents[robot];
      absl::StatusOr<PlanningProblem> problem = MakePlanningProblem(
          scene, trace->predictions[k], robot, {r.position, r.velocity}, env->Spec().robot_max_speed);
      ASSERT_TRUE(problem.ok()) << problem.status();
      absl::StatusOr<Plan> a = local->PlanStep(*problem);
      absl::StatusOr<Plan> b = explicit_params.PlanStep(*problem);
      ASSERT_TRUE(a.ok() && b.ok()) << b.status();
      EXPECT_TRUE(*a == *b);
      if (is_preset) {
        absl::StatusOr<Plan> c = preset.PlanStep(*problem);
        ASSERT_TRUE(c.ok()) << c.status();
        EXPECT_TRUE(*a == *c);
      }
      feasible += a->status == PlanStatus::kOk;
    }
  }
  EXPECT_GT(feasible, 0);
}

INSTANTIATE_TEST_SUITE_P(AllBuiltIns, PlannerClientTest, ::testing::ValuesIn(env::BuiltinScenarioNames()));

TEST_F(PlannerClientTest, AnInfeasibleProblemIsAPlanNotAnError) {
  PlanningProblem p;
  p.robot.position = Vec2(0, 0);
  p.goal = Vec2(5, 0);
  p.robot_radius = 0.25;
  p.max_speed = 1.0;
  // Humans on every side, closer than the collision distance after one step whatever we do.
  for (int h = 0; h < 8; ++h) {
    const double a = 2 * M_PI * h / 8;
    p.humans.push_back(
        {{Vec2(0.9 * std::cos(a), 0.9 * std::sin(a)), Vec2(0.45 * std::cos(a), 0.45 * std::sin(a))}, 0.25, h});
  }
  auto local = *SamplingMpcPlanner::Create({});
  client::PlannerClient remote(server_->Connect());
  absl::StatusOr<Plan> a = local->PlanStep(p);
  absl::StatusOr<Plan> b = remote.Plan(p);
  ASSERT_TRUE(a.ok() && b.ok()) << b.status();
  EXPECT_TRUE(*a == *b);
}

}  // namespace
}  // namespace atom
