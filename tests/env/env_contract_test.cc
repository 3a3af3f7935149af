// Contract details of the Env found by an independent client (issue 12): huge actions are
// clipped to the disc (not stopped), the action bounds sent as float never exceed the speed
// cap, the minimum distance is measured at the resolution collisions are, and the spec
// carries the reward weights and collision_terminates.
#include <cfloat>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "env/env.h"
#include "env/scenario_loader.h"

namespace atom::env {
namespace {

Env MakeFromText(const std::string& text) {
  absl::StatusOr<ScenarioSpec> spec = ParseScenarioText(text, "test");
  EXPECT_TRUE(spec.ok()) << spec.status();
  absl::StatusOr<Env> env = Env::Create(*std::move(spec));
  EXPECT_TRUE(env.ok()) << env.status();
  return *std::move(env);
}

TEST(EnvContractTest, HugeActionsAreClippedToTheDiscKeepingTheirDirection) {
  for (const std::string& name : BuiltinScenarioNames()) {
    absl::StatusOr<Env> env = MakeEnv(name);
    ASSERT_TRUE(env.ok()) << env.status();
    const double vmax = env->Spec().robot_max_speed;
    const struct {
      double x, y;
    } actions[] = {{1e308, 1e308},  {-1e308, -1e308},  {1e308, -1e308}, {-1e308, 1e308}, {1e200, 1e200},
                   {1e200, -3e199}, {1e155, 1e155},    {1e154, 0.0},    {0.0, -1e308},   {DBL_MAX, DBL_MAX},
                   {-DBL_MAX, 1.0}, {DBL_MAX, 1e-300}, {3e153, 4e153},  {1e-300, 1e308}};
    for (const auto& a : actions) {
      SCOPED_TRACE(absl::StrCat(name, ": action (", a.x, ", ", a.y, ")"));
      ASSERT_TRUE(env->Reset(0).ok());
      absl::StatusOr<StepResult> s = env->Step(Vec2(a.x, a.y));
      ASSERT_TRUE(s.ok()) << s.status();
      const Vec2 command = s->info->command;
      EXPECT_TRUE(s->info->action_clipped);
      if (s->info->safety_stop) continue;  // doorway's safety layer may hold the robot
      EXPECT_NEAR(command.norm(), vmax, 1e-12 * vmax);
      // The direction: the command is a positive multiple of the action.
      const double scale = std::max(std::abs(a.x), std::abs(a.y));
      const Vec2 direction = Vec2(a.x / scale, a.y / scale).normalized();
      EXPECT_NEAR(command.x(), vmax * direction.x(), 1e-12);
      EXPECT_NEAR(command.y(), vmax * direction.y(), 1e-12);
    }
  }
}

TEST(EnvContractTest, OrdinaryClippingIsUnchanged) {
  absl::StatusOr<Env> env = MakeEnv("exchange");
  ASSERT_TRUE(env.ok());
  ASSERT_TRUE(env->Reset(0).ok());
  absl::StatusOr<StepResult> s = env->Step(Vec2(-3, 4));
  ASSERT_TRUE(s.ok());
  const Vec2 action(-3, 4);
  EXPECT_EQ(s->info->command, Vec2(action * (1.0 / action.norm())));  // bit for bit: vmax = 1
  // At the cap (and below it) nothing is clipped.
  s = env->Step(Vec2(-0.6, 0.8));
  ASSERT_TRUE(s.ok());
  EXPECT_FALSE(s->info->action_clipped);
  EXPECT_EQ(s->info->command, Vec2(-0.6, 0.8));
}

TEST(EnvContractTest, NonFiniteActionsAreStillRefused) {
  absl::StatusOr<Env> env = MakeEnv("exchange");
  ASSERT_TRUE(env.ok());
  ASSERT_TRUE(env->Reset(0).ok());
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const Vec2& a : {Vec2(inf, 0), Vec2(0, -inf), Vec2(nan, 1), Vec2(inf, inf)}) {
    EXPECT_EQ(env->Step(a).status().code(), absl::StatusCode::kInvalidArgument);
  }
}

// Every built-in scenario's action box lies inside the speed cap, and is the largest float
// box that does (the bound is the float next to the cap, toward zero).
TEST(EnvContractTest, ActionBoundsNeverExceedTheSpeedCap) {
  for (const std::string& name : BuiltinScenarioNames()) {
    SCOPED_TRACE(name);
    absl::StatusOr<Env> env = MakeEnv(name);
    ASSERT_TRUE(env.ok());
    const EnvSpec& spec = env->Spec();
    ASSERT_EQ(spec.action_low.size(), 2u);
    ASSERT_EQ(spec.action_high.size(), 2u);
    for (int i = 0; i < 2; ++i) {
      const float high = spec.action_high[i];
      const float low = spec.action_low[i];
      EXPECT_LE(static_cast<double>(high), spec.robot_max_speed);
      EXPECT_GE(static_cast<double>(low), -spec.robot_max_speed);
      EXPECT_EQ(low, -high);
      EXPECT_GT(static_cast<double>(std::nextafter(high, INFINITY)), spec.robot_max_speed);
    }
  }
  // Doorway's 0.6 is not a float: the nearest float (0.6000000238) would exceed it.
  absl::StatusOr<Env> doorway = MakeEnv("doorway");
  ASSERT_TRUE(doorway.ok());
  EXPECT_GT(static_cast<double>(0.6f), 0.6);
  EXPECT_EQ(doorway->Spec().action_high[0], std::nextafter(0.6f, 0.0f));
}

// The observation bounds round to nearest like the observations themselves, so every
// observation of an episode lies in its box.
TEST(EnvContractTest, ObservationsLieInTheObservationBox) {
  for (const std::string& name : BuiltinScenarioNames()) {
    SCOPED_TRACE(name);
    absl::StatusOr<Env> env = MakeEnv(name);
    ASSERT_TRUE(env.ok());
    const EnvSpec& spec = env->Spec();
    for (int round = 0; round < spec.num_rounds; ++round) {
      absl::StatusOr<ResetResult> r = env->Reset(0, {.round = round});
      ASSERT_TRUE(r.ok());
      const Observation* obs = r->observation;
      for (int k = 0;; ++k) {
        for (int i = 0; i < spec.observation_size; ++i) {
          ASSERT_LE(spec.observation_low[i], obs->flat[i]) << "round " << round << " step " << k << " entry " << i;
          ASSERT_LE(obs->flat[i], spec.observation_high[i]) << "round " << round << " step " << k << " entry " << i;
        }
        if (env->episode_over()) break;
        const AgentObservation& robot = obs->agents[spec.robot];
        absl::StatusOr<StepResult> s = env->Step(Vec2((robot.goal - robot.position) * 10.0));
        ASSERT_TRUE(s.ok());
        obs = s->observation;
      }
    }
  }
}

// The human crosses the standing robot's path between two knots: no knot is closer than the
// collision distance, yet the substeps see the collision, and min_robot_distance with them.
constexpr char kCrossing[] = R"pb(name: "crossing"
dt: 1
physics_substeps: 8
bounds { min { x: -10 y: -10 } max { x: 10 y: 10 } }
agents { name: "h" kind: AGENT_KIND_HUMAN start { x: -5.5 y: 0 } goal { x: 5.5 y: 0 } }
agents { name: "r" kind: AGENT_KIND_ROBOT start { x: 0 y: 0.45 } goal { x: 0 y: 9 } max_speed: 1 }
rounds { humans { agent: "h" scripted_path { v: 1 wait_steps: 1 } } }
)pb";

TEST(EnvContractTest, MinRobotDistanceSeesWhatTheCollisionsSee) {
  Env env = MakeFromText(kCrossing);
  ASSERT_TRUE(env.Reset(0).ok());
  const int robot = env.Spec().robot;
  const double collision_distance = env.Spec().collision_distance;
  double knot_min = std::numeric_limits<double>::infinity();
  double substep_min = std::numeric_limits<double>::infinity();
  int collisions = 0;
  while (!env.episode_over()) {
    absl::StatusOr<StepResult> s = env.Step(Vec2(0, 0));
    ASSERT_TRUE(s.ok());
    const StepInfo& info = *s->info;
    ASSERT_EQ(info.min_robot_distance.size(), 2u);
    EXPECT_EQ(info.min_robot_distance[robot], std::numeric_limits<double>::infinity());
    const double knot = (s->observation->agents[0].position - s->observation->agents[robot].position).norm();
    // Knot k+1 is part of the step's minimum.
    EXPECT_LE(info.min_robot_distance[0], knot);
    if (info.robot_human_collisions > 0) {
      EXPECT_LT(info.min_robot_distance[0], collision_distance);
      for (const CollisionEvent& e : info.collisions) EXPECT_GE(e.distance, info.min_robot_distance[0]);
    }
    knot_min = std::min(knot_min, knot);
    substep_min = std::min(substep_min, info.min_robot_distance[0]);
    collisions += info.robot_human_collisions;
  }
  EXPECT_EQ(collisions, 1);
  EXPECT_GE(knot_min, collision_distance);  // what a knots-only minimum reported
  EXPECT_LT(substep_min, collision_distance);
  EXPECT_NEAR(substep_min, 0.45, 0.13);  // the passing centre distance, within a substep's travel
}

TEST(EnvContractTest, SpecCarriesRewardWeightsAndCollisionTerminates) {
  absl::StatusOr<Env> env = MakeEnv("exchange");
  ASSERT_TRUE(env.ok());
  EXPECT_FALSE(env->Spec().collision_terminates);
  EXPECT_EQ(env->Spec().reward.progress, env->Scenario().reward.progress);
  EXPECT_EQ(env->Spec().reward.goal, env->Scenario().reward.goal);
  Env custom = MakeFromText(std::string(kCrossing) +
                            "collision_terminates: true\nreward { progress: 2 time: 0.5 collision: 7 goal: 3 }\n");
  EXPECT_TRUE(custom.Spec().collision_terminates);
  EXPECT_EQ(custom.Spec().reward.progress, 2.0);
  EXPECT_EQ(custom.Spec().reward.time, 0.5);
  EXPECT_EQ(custom.Spec().reward.collision, 7.0);
  EXPECT_EQ(custom.Spec().reward.goal, 3.0);
}

}  // namespace
}  // namespace atom::env
