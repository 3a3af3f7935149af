// The gym-style Env: spec, reset/step semantics, rounds, determinism, bad actions, walls,
// collisions, the safety layer, social-force humans and noise.
#include "env/env.h"

#include <cmath>
#include <cstring>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "env/scenario_loader.h"

namespace atom::env {
namespace {

using ::testing::HasSubstr;

Env Make(std::string_view name_or_text, bool is_text = false) {
  absl::StatusOr<ScenarioSpec> spec = is_text ? ParseScenarioText(name_or_text, "test") : LoadScenario(name_or_text);
  EXPECT_TRUE(spec.ok()) << spec.status();
  absl::StatusOr<Env> env = Env::Create(*std::move(spec));
  EXPECT_TRUE(env.ok()) << env.status();
  return *std::move(env);
}

Vec2 GoToGoal(const Env& env) {
  const Observation& obs = env.observation();
  const AgentObservation& r = obs.agents[env.Spec().robot];
  const Vec2 d = r.goal - r.position;
  const double vmax = env.Spec().robot_max_speed;
  return d.norm() <= vmax * env.Spec().dt ? Vec2(d / env.Spec().dt) : Vec2(d.normalized() * vmax);
}

TEST(EnvTest, SpecDescribesShapesAndBounds) {
  Env env = Make("exchange");
  const EnvSpec& spec = env.Spec();
  EXPECT_EQ(spec.scenario, "exchange");
  EXPECT_EQ(spec.num_rounds, 8);
  EXPECT_DOUBLE_EQ(spec.dt, 1.0);
  ASSERT_EQ(spec.agents.size(), 2u);
  EXPECT_EQ(spec.agents[0].name, "human");
  EXPECT_EQ(spec.robot, 1);
  EXPECT_EQ(spec.observation_size, 3 + 8 * 2);
  EXPECT_EQ(spec.observation_low.size(), 19u);
  EXPECT_EQ(spec.observation_high.size(), 19u);
  EXPECT_EQ(spec.action_size, 2);
  EXPECT_EQ(spec.action_low, (std::vector<float>{-1.0f, -1.0f}));
  EXPECT_EQ(spec.action_high, (std::vector<float>{1.0f, 1.0f}));
  EXPECT_DOUBLE_EQ(spec.robot_max_speed, 1.0);
  EXPECT_EQ(spec.observation_high[0], 7.0f);  // last round index
  EXPECT_DOUBLE_EQ(Make("doorway").Spec().robot_max_speed, 0.6);
  // Predictors get the same scene.
  const SceneSpec scene = env.MakeScene();
  EXPECT_EQ(scene.num_agents(), 2);
  EXPECT_EQ(scene.kinds[1], AgentKind::kRobot);
  EXPECT_EQ(scene.goals[0], Vec2(10, 6));
  EXPECT_TRUE(ValidateScene(scene).ok());
  EXPECT_EQ(Make("corridor").MakeScene().obstacles.polygons.size(), 2u);
}

TEST(EnvTest, ResetObservationStructAndFlatLayoutAgree) {
  Env env = Make("exchange");
  absl::StatusOr<ResetResult> r = env.Reset(7);
  ASSERT_TRUE(r.ok()) << r.status();
  const Observation& obs = *r->observation;
  EXPECT_EQ(obs.round, 0);
  EXPECT_EQ(obs.step, 0);
  EXPECT_EQ(obs.time, 0.0);
  EXPECT_EQ(obs.agents[1].position, Vec2(10, 5.8));
  EXPECT_EQ(obs.agents[1].velocity, Vec2(-1, 0));  // the scenario's initial velocity
  EXPECT_EQ(obs.agents[0].position, Vec2(0, 6));
  // A scripted human reports its first scripted step, as the authors' human node does.
  EXPECT_NEAR(obs.agents[0].velocity.norm(), 0.8, 1e-12);
  EXPECT_EQ(obs.agents[0].velocity, env.ScriptOf(0)[1] - env.ScriptOf(0)[0]);
  ASSERT_EQ(obs.flat.size(), 19u);
  for (int i = 0; i < 2; ++i) {
    const float* f = obs.flat.data() + ObsAgentOffset(i);
    EXPECT_EQ(f[0], static_cast<float>(obs.agents[i].position.x()));
    EXPECT_EQ(f[1], static_cast<float>(obs.agents[i].position.y()));
    EXPECT_EQ(f[2], static_cast<float>(obs.agents[i].velocity.x()));
    EXPECT_EQ(f[3], static_cast<float>(obs.agents[i].velocity.y()));
    EXPECT_EQ(f[4], static_cast<float>(obs.agents[i].goal.x()));
    EXPECT_EQ(f[5], static_cast<float>(obs.agents[i].goal.y()));
    EXPECT_EQ(f[6], 0.25f);
    EXPECT_EQ(f[7], i == 1 ? 0.0f : 1.0f);
  }
  EXPECT_EQ(r->info->round, 0);
  EXPECT_EQ(r->info->seed, 7u);
  EXPECT_EQ(r->info->behaviors, (std::vector<std::string>{"scripted_path", ""}));
}

TEST(EnvTest, GoToGoalRobotTerminatesAtItsGoal) {
  Env env = Make("exchange");
  ASSERT_TRUE(env.Reset().ok());
  double total_reward = 0.0;
  StepResult last;
  for (int k = 0; k < 100; ++k) {
    absl::StatusOr<StepResult> s = env.Step(GoToGoal(env));
    ASSERT_TRUE(s.ok()) << s.status();
    total_reward += s->reward;
    last = *s;
    if (s->terminated || s->truncated) break;
  }
  EXPECT_TRUE(last.terminated);
  EXPECT_FALSE(last.truncated);
  EXPECT_TRUE(last.info->reached_goal);
  EXPECT_EQ(last.observation->step, 10);  // 10 m at 1 m/s
  EXPECT_DOUBLE_EQ(last.observation->time, 10.0);
  EXPECT_LE(last.info->goal_distance, 0.3);
  EXPECT_EQ(last.info->round_collisions, 0);
  // progress 10 m − 10 steps × 0.1 + goal bonus 10 (float positions: ~1e-5).
  EXPECT_NEAR(total_reward, 10.0 - 1.0 + 10.0, 1e-4);
  // Moving on fails until Reset.
  absl::StatusOr<StepResult> again = env.Step(Vec2(0, 0));
  EXPECT_EQ(again.status().code(), absl::StatusCode::kFailedPrecondition);
}

TEST(EnvTest, TruncatedWhenTheScriptAndItsWaitingStepsAreExhausted) {
  // The paper's rule: exchange round 1 has 13 moving + 10 waiting steps.
  Env env = Make("exchange");
  ASSERT_TRUE(env.Reset().ok());
  StepResult last;
  int steps = 0;
  while (true) {
    absl::StatusOr<StepResult> s = env.Step(Vec2(0, 1));  // walks away, never reaches its goal
    ASSERT_TRUE(s.ok()) << s.status();
    ++steps;
    last = *s;
    if (s->terminated || s->truncated) break;
  }
  EXPECT_EQ(steps, 23);
  EXPECT_TRUE(last.truncated);
  EXPECT_FALSE(last.terminated);
  EXPECT_TRUE(last.info->scripts_done);
  EXPECT_FALSE(last.info->step_limit);
}

TEST(EnvTest, ScriptedHumanFollowsItsScriptExactly) {
  Env env = Make("corridor");
  ASSERT_TRUE(env.Reset(0, {.round = 2}).ok());
  const Path2 h1 = env.ScriptOf(0);
  const Path2 h2 = env.ScriptOf(1);
  for (int k = 1; k <= 15; ++k) {
    absl::StatusOr<StepResult> s = env.Step(Vec2(0, 0));
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(s->observation->agents[0].position, h1[k]) << k;
    EXPECT_EQ(s->observation->agents[1].position, h2[k]) << k;
    EXPECT_EQ(s->observation->agents[0].velocity, h1[k] - h1[k - 1]) << k;
    if (s->terminated || s->truncated) break;
  }
}

TEST(EnvTest, RoundsAdvanceWrapAndCanBeChosen) {
  Env env = Make("exchange");
  EXPECT_EQ(env.round(), -1);
  for (int r = 0; r < 8; ++r) {
    absl::StatusOr<ResetResult> res = env.Reset();
    ASSERT_TRUE(res.ok());
    EXPECT_EQ(res->observation->round, r);
    EXPECT_EQ(res->info->round, r);
    EXPECT_FALSE(res->info->wrapped);
    EXPECT_EQ(res->observation->flat[0], static_cast<float>(r));
    // Each round runs its own schedule.
    const auto& p = std::get<ScriptedPathParams>(env.Scenario().rounds[r].humans[0].model);
    EXPECT_NEAR((env.ScriptOf(0)[1] - env.ScriptOf(0)[0]).norm(), p.v, 1e-12);
  }
  absl::StatusOr<ResetResult> res = env.Reset();
  ASSERT_TRUE(res.ok());
  EXPECT_EQ(res->info->round, 0);
  EXPECT_TRUE(res->info->wrapped);
  ASSERT_TRUE(env.Reset(std::nullopt, {.round = 5}).ok());
  EXPECT_EQ(env.round(), 5);
  ASSERT_TRUE(env.Reset().ok());
  EXPECT_EQ(env.round(), 6);
  ASSERT_TRUE(env.Reset(std::nullopt, {.round = std::nullopt, .restart = true}).ok());
  EXPECT_EQ(env.round(), 0);
  // The round persists across an episode's steps and a mid-episode reset.
  ASSERT_TRUE(env.Step(Vec2(-1, 0)).ok());
  ASSERT_TRUE(env.Reset().ok());
  EXPECT_EQ(env.round(), 1);
  EXPECT_EQ(env.step(), 0);
  absl::StatusOr<ResetResult> bad = env.Reset(std::nullopt, {.round = 8});
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(bad.status().message(), HasSubstr("reset options.round: 8 is not a round of 'exchange' (0..7)"));
  EXPECT_EQ(env.round(), 1);  // unchanged
}

// A scenario with noisy humans of both kinds, to make determinism non-trivial.
constexpr char kNoisy[] = R"pb(name: "noisy"
dt: 0.5
physics_substeps: 5
bounds { min { x: -6 y: -6 } max { x: 6 y: 6 } solid: true }
walls { box { min { x: -0.5 y: 2 } max { x: 0.5 y: 3 } } }
agents { name: "walker" kind: AGENT_KIND_HUMAN start { x: -5 y: 0.3 } goal { x: 5 y: 0.3 } }
agents { name: "pedestrian" kind: AGENT_KIND_HUMAN start { x: 0 y: 5 } goal { x: 0 y: -5 }
         initial_velocity { x: 0 y: -1 } }
agents { name: "r" kind: AGENT_KIND_ROBOT start { x: 5 y: 0 } goal { x: -5 y: 0 } max_speed: 1.2 }
rounds {
  humans { agent: "walker" scripted_path { v: 0.6 detour: 1.0 } noise_std: 0.05 }
  humans { agent: "pedestrian" social_force { preferred_speed: 1.0 arrival_radius: 0.5 } noise_std: 0.05 }
}
max_steps: 40
)pb";

std::vector<float> RunEpisode(Env& env, std::optional<std::uint64_t> seed, int round) {
  std::vector<float> trace;
  absl::StatusOr<ResetResult> r = env.Reset(seed, {.round = round});
  EXPECT_TRUE(r.ok()) << r.status();
  trace = r->observation->flat;
  for (int k = 0; k < 200; ++k) {
    absl::StatusOr<StepResult> s = env.Step(GoToGoal(env));
    EXPECT_TRUE(s.ok()) << s.status();
    trace.insert(trace.end(), s->observation->flat.begin(), s->observation->flat.end());
    trace.push_back(static_cast<float>(s->reward));
    trace.push_back(static_cast<float>(s->info->collisions.size()));
    if (s->terminated || s->truncated) break;
  }
  return trace;
}

bool BitIdentical(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

TEST(EnvTest, SameSeedGivesABitIdenticalEpisode) {
  Env a = Make(kNoisy, true);
  Env b = Make(kNoisy, true);
  const std::vector<float> first = RunEpisode(a, 42, 0);
  EXPECT_GT(first.size(), 100u);
  EXPECT_TRUE(BitIdentical(first, RunEpisode(b, 42, 0)));  // another instance
  EXPECT_TRUE(BitIdentical(first, RunEpisode(a, 42, 0)));  // the same instance, replayed
  EXPECT_FALSE(BitIdentical(first, RunEpisode(a, 43, 0)));
  // The built-in scenarios (no noise) are deterministic across instances too.
  for (const std::string& name : BuiltinScenarioNames()) {
    Env x = Make(name), y = Make(name);
    for (int r = 0; r < 3; ++r) EXPECT_TRUE(BitIdentical(RunEpisode(x, 1, r), RunEpisode(y, 1, r))) << name;
  }
}

TEST(EnvTest, NoiseMovesScriptedHumansOffTheirScript) {
  Env env = Make(kNoisy, true);
  ASSERT_TRUE(env.Reset(3).ok());
  const Path2 script = env.ScriptOf(0);
  absl::StatusOr<StepResult> s = env.Step(Vec2(0, 0));
  ASSERT_TRUE(s.ok());
  const double off = (s->observation->agents[0].position - script[1]).norm();
  EXPECT_GT(off, 0.0);
  EXPECT_LT(off, 0.5);  // 10 σ
}

TEST(EnvTest, BadActionsAreRefusedAndChangeNothing) {
  Env env = Make("exchange");
  EXPECT_EQ(env.Step(Vec2(0, 0)).status().code(), absl::StatusCode::kFailedPrecondition);
  ASSERT_TRUE(env.Reset().ok());
  ASSERT_TRUE(env.Step(Vec2(-1, 0)).ok());
  const Observation before = env.observation();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    std::vector<double> action;
    std::string message;
  };
  const Case cases[] = {
      {{nan, 0.0}, "action[0] (vx) is NaN; actions must be finite"},
      {{0.0, nan}, "action[1] (vy) is NaN; actions must be finite"},
      {{inf, 0.0}, "action[0] (vx) is +Inf; actions must be finite"},
      {{0.0, -inf}, "action[1] (vy) is -Inf; actions must be finite"},
      {{1.0}, "action: expected 2 values (vx, vy) in m/s, got 1"},
      {{1.0, 2.0, 3.0}, "action: expected 2 values (vx, vy) in m/s, got 3"},
      {{}, "action: expected 2 values (vx, vy) in m/s, got 0"},
  };
  for (const Case& c : cases) {
    absl::StatusOr<StepResult> s = env.Step(c.action);
    EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_EQ(s.status().message(), c.message);
  }
  const Observation& after = env.observation();
  EXPECT_EQ(after.step, before.step);
  EXPECT_EQ(after.flat, before.flat);
  // The world itself did not move: the next valid step continues from the same state.
  Env twin = Make("exchange");
  ASSERT_TRUE(twin.Reset().ok());
  ASSERT_TRUE(twin.Step(Vec2(-1, 0)).ok());
  absl::StatusOr<StepResult> s1 = env.Step(Vec2(-1, 0.2));
  absl::StatusOr<StepResult> s2 = twin.Step(Vec2(-1, 0.2));
  ASSERT_TRUE(s1.ok() && s2.ok());
  EXPECT_EQ(s1->observation->flat, s2->observation->flat);
}

TEST(EnvTest, ActionsAreClippedToTheSpeedCap) {
  Env env = Make("exchange");
  ASSERT_TRUE(env.Reset().ok());
  absl::StatusOr<StepResult> s = env.Step(Vec2(-3, 4));
  ASSERT_TRUE(s.ok());
  EXPECT_TRUE(s->info->action_clipped);
  EXPECT_NEAR(s->info->command.x(), -0.6, 1e-12);
  EXPECT_NEAR(s->info->command.y(), 0.8, 1e-12);
  EXPECT_NEAR(s->observation->agents[1].position.x(), 10 - 0.6, 1e-5);
  EXPECT_NEAR(s->observation->agents[1].position.y(), 5.8 + 0.8, 1e-5);
  EXPECT_NEAR(s->observation->agents[1].velocity.norm(), 1.0, 1e-5);
  s = env.Step(Vec2(-0.5, 0));
  ASSERT_TRUE(s.ok());
  EXPECT_FALSE(s->info->action_clipped);
}

TEST(EnvTest, CorridorWallsStopTheRobotAtMaxSpeed) {
  Env env = Make("corridor");
  for (const Vec2& dir : {Vec2(1, 0), Vec2(-1, 0), Vec2(1, 1).normalized(), Vec2(-1, 0.3).normalized()}) {
    ASSERT_TRUE(env.Reset(0, {.round = 0}).ok());
    bool touched = false;
    for (int k = 0; k < 200 && !env.episode_over(); ++k) {
      absl::StatusOr<StepResult> s = env.Step(dir);
      ASSERT_TRUE(s.ok());
      const Vec2 p = s->observation->agents[2].position;
      // Free space x ∈ [1, 3]; Box2D's polygon skin lets it sit ≤ 1 cm inside its radius.
      EXPECT_GE(p.x(), 1.0 + 0.25 - 0.015) << "step " << k;
      EXPECT_LE(p.x(), 3.0 - 0.25 + 0.015) << "step " << k;
      touched = touched || s->info->robot_wall_contact;
    }
    EXPECT_TRUE(touched);
  }
}

// A thin segment wall and a robot fast enough to cross 3.5 diameters per Box2D step: only
// continuous collision keeps it on its side.
constexpr char kThinWall[] = R"pb(name: "thin"
dt: 1
physics_substeps: 2
bounds { min { x: -20 y: -20 } max { x: 20 y: 20 } }
walls { name: "sheet" segment { a { x: 0 y: -15 } b { x: 0 y: 15 } } }
walls { name: "post" polygon { vertices { x: 5 y: -1 } vertices { x: 5.1 y: -1 } vertices { x: 5.1 y: 1 } vertices { x: 5 y: 1 } } }
agents { name: "h" kind: AGENT_KIND_HUMAN start { x: -10 y: 18 } goal { x: -10 y: 18.5 } }
agents { name: "r" kind: AGENT_KIND_ROBOT start { x: -3 y: 0 } goal { x: 10 y: 0 } max_speed: 3.5 radius: 0.25 }
rounds { humans { agent: "h" scripted_path { v: 0.1 } } }
max_steps: 1000
)pb";

TEST(EnvTest, FastRobotCannotTunnelThroughAThinWall) {
  Env env = Make(kThinWall, true);
  ASSERT_TRUE(env.Reset().ok());
  for (int k = 0; k < 300; ++k) {
    // Straight at the wall, and later sliding along it while pushing into it.
    const Vec2 v = k < 100 ? Vec2(3.5, 0) : k < 200 ? Vec2(3.0, 1.8) : Vec2(3.0, -1.8);
    absl::StatusOr<StepResult> s = env.Step(v);
    ASSERT_TRUE(s.ok());
    ASSERT_LT(s->observation->agents[1].position.x(), 0.0) << "crossed at step " << k;
    if (s->terminated || s->truncated) break;
  }
}

// A scripted human walks straight through the robot's start; the robot stands still.
constexpr char kHeadOn[] = R"pb(name: "head_on"
dt: 1
physics_substeps: 4
bounds { min { x: -10 y: -10 } max { x: 10 y: 10 } }
agents { name: "h" kind: AGENT_KIND_HUMAN start { x: -5 y: 0 } goal { x: 5 y: 0 } }
agents { name: "r" kind: AGENT_KIND_ROBOT start { x: 0 y: 0.1 } goal { x: 0 y: 9 } max_speed: 1 }
rounds { humans { agent: "h" scripted_path { v: 1 wait_steps: 2 } } }
reward { collision: 5 time: 0 progress: 0 }
)pb";

TEST(EnvTest, CollisionsAreRecordedWithWhoAndWhen) {
  Env env = Make(kHeadOn, true);
  ASSERT_TRUE(env.Reset().ok());
  std::vector<CollisionEvent> events;
  double reward = 0.0;
  while (!env.episode_over()) {
    absl::StatusOr<StepResult> s = env.Step(Vec2(0, 0));
    ASSERT_TRUE(s.ok());
    events.insert(events.end(), s->info->collisions.begin(), s->info->collisions.end());
    reward += s->reward;
    // The scripted human is the ground truth: it is never displaced.
    EXPECT_EQ(s->observation->agents[0].position, env.ScriptOf(0)[s->observation->step]);
  }
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].a, 0);
  EXPECT_EQ(events[0].b, 1);
  // Centres 0.5 m apart when the human is 0.49 m left of the robot: x = −0.49 at t = 4.51 s
  // (substeps of 0.25 s: first seen at t = 4.75 s, during step 5).
  EXPECT_EQ(events[0].step, 5);
  EXPECT_DOUBLE_EQ(events[0].time, 4.75);
  EXPECT_LT(events[0].distance, 0.5);
  EXPECT_DOUBLE_EQ(reward, -5.0);
  // The human (infinite mass) shoved the robot aside.
  EXPECT_GT(std::abs(env.observation().agents[1].position.y() - 0.1), 0.1);
}

TEST(EnvTest, CollisionCanTerminate) {
  absl::StatusOr<ScenarioSpec> spec = ParseScenarioText(std::string(kHeadOn) + "collision_terminates: true\n", "t");
  ASSERT_TRUE(spec.ok()) << spec.status();
  absl::StatusOr<Env> env = Env::Create(*spec);
  ASSERT_TRUE(env.ok());
  ASSERT_TRUE(env->Reset().ok());
  StepResult last;
  while (!env->episode_over()) {
    absl::StatusOr<StepResult> s = env->Step(Vec2(0, 0));
    ASSERT_TRUE(s.ok());
    last = *s;
  }
  EXPECT_TRUE(last.terminated);
  EXPECT_FALSE(last.info->reached_goal);
  EXPECT_EQ(last.observation->step, 5);
}

TEST(EnvTest, SafetyLayerHoldsTheRobotBeforeTheLowerWall) {
  Env env = Make("doorway");
  ASSERT_TRUE(env.Reset().ok());
  int stops = 0;
  for (int k = 0; k < 10; ++k) {
    // 0.55 m/s: from x = 1.65 the next point (2.2) is in the keep-out box x ∈ [1.8, 3].
    absl::StatusOr<StepResult> s = env.Step(Vec2(0.55, 0));
    ASSERT_TRUE(s.ok());
    stops += s->info->safety_stop;
    // Never enters the keep-out box x ∈ [1.8, 3], y ≤ 1.95 nor touches the wall.
    EXPECT_NEAR(s->observation->agents[1].position.x(), 0.55 * std::min(k + 1, 3), 1e-5);
    EXPECT_FALSE(s->info->robot_wall_contact);
  }
  EXPECT_EQ(stops, 7);
}

TEST(EnvTest, StepLimitTruncates) {
  Env env = Make("doorway");
  ASSERT_TRUE(env.Reset(0, {.round = 0}).ok());
  StepResult last;
  int steps = 0;
  while (!env.episode_over()) {
    absl::StatusOr<StepResult> s = env.Step(Vec2(0, 0));  // the conservative human waits for ever
    ASSERT_TRUE(s.ok());
    last = *s;
    ++steps;
  }
  EXPECT_EQ(steps, 50);
  EXPECT_TRUE(last.truncated);
  EXPECT_TRUE(last.info->step_limit);
  EXPECT_FALSE(last.info->scripts_done);
}

// Social-force pedestrians: one with a clear path to its goal, one walking straight at a
// wall (the model's equilibrium stops it in front of the wall, never inside).
constexpr char kSocial[] = R"pb(name: "social"
dt: 0.5
physics_substeps: 5
bounds { min { x: -6 y: -6 } max { x: 6 y: 6 } solid: true }
walls { name: "block" box { min { x: -1 y: -0.2 } max { x: 1 y: 0.2 } } }
agents { name: "free" kind: AGENT_KIND_HUMAN start { x: -4 y: 4 } goal { x: -4 y: -4 } }
agents { name: "blocked" kind: AGENT_KIND_HUMAN start { x: 0.3 y: 4 } goal { x: 0 y: -4 } }
agents { name: "r" kind: AGENT_KIND_ROBOT start { x: 5 y: 5 } goal { x: 5 y: -5 } max_speed: 1 }
rounds {
  humans { agent: "free" social_force { preferred_speed: 1.0 arrival_radius: 1.0 } }
  humans { agent: "blocked" social_force { preferred_speed: 1.0 obstacle_u0: 0.01 } }
}
max_steps: 60
)pb";

TEST(EnvTest, SocialForceHumansWalkToTheirGoalsAndNotThroughWalls) {
  Env env = Make(kSocial, true);
  absl::StatusOr<ResetResult> r = env.Reset();
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->info->behaviors[0], "social_force");
  double closest_to_goal = 1e9;
  bool touched = false;
  while (!env.episode_over()) {
    absl::StatusOr<StepResult> s = env.Step(Vec2(0, 0));
    ASSERT_TRUE(s.ok());
    const Vec2 free = s->observation->agents[0].position;
    const Vec2 blocked = s->observation->agents[1].position;
    closest_to_goal = std::min(closest_to_goal, (free - Vec2(-4, -4)).norm());
    EXPECT_LE(s->observation->agents[0].velocity.norm(), 1.3 + 1e-3);  // speed cap 1.3 × v0
    // The blocked pedestrian's circle never enters the block (Box2D skin: 1 cm).
    EXPECT_FALSE(std::abs(blocked.x()) < 1.0 && blocked.y() < 0.2 + 0.25 - 0.015) << blocked.transpose();
    touched = touched || blocked.y() < 0.2 + 0.25 + 0.02;
    EXPECT_TRUE(s->info->humans[0].finished);  // force models never hold a round open
  }
  EXPECT_LT(closest_to_goal, 1.0);
  EXPECT_TRUE(touched);  // with a weak wall potential it does walk up to the wall
}

}  // namespace
}  // namespace atom::env
