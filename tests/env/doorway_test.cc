// The doorway human's automatic yield rule (env/behavior.h), per style: first the rule's
// pieces on a hand-built context, then whole episodes in the `doorway` scenario.
#include <algorithm>
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "env/behavior.h"
#include "env/env.h"
#include "env/scenario_loader.h"

namespace atom::env {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

class DoorwayRuleTest : public ::testing::Test {
 protected:
  void SetUp() override {
    absl::StatusOr<ScenarioSpec> s = LoadScenario("doorway");
    ASSERT_TRUE(s.ok()) << s.status();
    spec_ = *s;
    agents_.resize(2);
    radii_ = {0.25, 0.25};
  }

  DoorwayParams Params(int round) const { return std::get<DoorwayParams>(spec_.rounds[round].humans[0].model); }

  DoorwayHuman Human(DoorwayStyle style, int max_wait_steps = 0) const {
    DoorwayParams p = Params(0);
    p.style = style;
    p.max_wait_steps = max_wait_steps;
    return DoorwayHuman(spec_.agents[0], p, 0.0, 1.0);
  }

  BehaviorContext Context(const Vec2& robot_position, const Vec2& robot_velocity) {
    agents_[1].position = robot_position;
    agents_[1].velocity = robot_velocity;
    BehaviorContext ctx;
    ctx.agents = agents_;
    ctx.radii = radii_;
    ctx.robot = 1;
    ctx.self = 0;
    ctx.dt = 1.0;
    return ctx;
  }

  // Steps until the human's next point approaches the door (the decision point).
  static int StepsToDecision(const DoorwayParams& p, const Path2& script) {
    for (size_t k = 0; k + 1 < script.size(); ++k) {
      if (p.door.Distance(script[k + 1]) < p.wait_distance) return static_cast<int>(k);
    }
    return -1;
  }

  ScenarioSpec spec_;
  std::vector<AgentState> agents_;
  std::vector<double> radii_;
};

TEST_F(DoorwayRuleTest, RobotPassedAndEtas) {
  DoorwayHuman h = Human(DoorwayStyle::kCooperative);
  // Door x ∈ [2, 3]; human travels +x; passed = x_r − 2.5 > 0.5 + r_r.
  EXPECT_TRUE(h.RobotHasPassed({3.26, 2.5}, 0.25));
  EXPECT_FALSE(h.RobotHasPassed({3.24, 2.5}, 0.25));
  EXPECT_FALSE(h.RobotHasPassed({0.0, 1.0}, 0.25));
  EXPECT_DOUBLE_EQ(h.RobotEta({1.0, 2.5}, {0.5, 0.0}), 2.0);  // 1 m at 0.5 m/s
  EXPECT_DOUBLE_EQ(h.RobotEta({1.0, 2.5}, {0.5, 0.5}), 2.0);  // only the closing component counts
  EXPECT_EQ(h.RobotEta({1.0, 2.5}, {-0.5, 0.0}), kInf);       // moving away
  EXPECT_EQ(h.RobotEta({1.0, 2.5}, {0.0, 0.0}), kInf);        // standing
  EXPECT_DOUBLE_EQ(h.RobotEta({2.5, 2.5}, {0.0, 0.0}), 0.0);  // in the door
  const double eta = h.HumanEta(0.25);
  EXPECT_GT(eta, 0.0);
  EXPECT_LT(eta, 10.0);
  const Path2& script = h.script();
  const int steps = static_cast<int>(eta);
  EXPECT_LE(Params(0).door.Distance(script[steps]), 0.25);
  EXPECT_GT(Params(0).door.Distance(script[steps - 1]), 0.25);
}

TEST_F(DoorwayRuleTest, ConservativeYieldsUntilTheRobotHasPassed) {
  DoorwayHuman h = Human(DoorwayStyle::kConservative);
  const int decision = StepsToDecision(Params(0), h.script());
  ASSERT_GT(decision, 0);
  // Far, standing robot: the human still walks up to the decision point, then holds.
  for (int k = 0; k < decision; ++k) {
    EXPECT_EQ(h.PlanStep(Context({0, 1}, {0, 0})), h.script()[k + 1]);
    EXPECT_FALSE(h.waiting());
  }
  for (int k = 0; k < 20; ++k) {
    EXPECT_EQ(h.PlanStep(Context({0, 1}, {0, 0})), h.script()[decision]);
    EXPECT_TRUE(h.waiting());
    EXPECT_EQ(h.script_index(), decision);
  }
  EXPECT_EQ(h.steps_waited(), 20);
  // The hold point keeps wait_distance from the door.
  EXPECT_GE(Params(0).door.Distance(h.script()[decision]), Params(0).wait_distance);
  // Robot in the door: still waiting. Robot past the door: resumes and commits.
  h.PlanStep(Context({2.5, 2.5}, {0.6, 0}));
  EXPECT_TRUE(h.waiting());
  EXPECT_EQ(h.PlanStep(Context({3.3, 2.5}, {0.6, 0})), h.script()[decision + 1]);
  EXPECT_FALSE(h.waiting());
  EXPECT_TRUE(h.committed());
  // Committed: it never yields again, even if the robot came back.
  for (int k = 0; k < 3; ++k) {
    h.PlanStep(Context({1.5, 2.5}, {0.6, 0}));
    EXPECT_FALSE(h.waiting());
  }
}

TEST_F(DoorwayRuleTest, CooperativeYieldsOnlyToARobotThatWouldBeFirst) {
  const DoorwayParams p = Params(5);
  ASSERT_EQ(p.style, DoorwayStyle::kCooperative);
  auto at_decision = [&]() {
    DoorwayHuman h(spec_.agents[0], p, 0.0, 1.0);
    const int decision = StepsToDecision(p, h.script());
    for (int k = 0; k < decision; ++k) h.PlanStep(Context({0, 1}, {0, 0}));
    return h;
  };
  {
    DoorwayHuman h = at_decision();
    const double human_eta = h.HumanEta(0.25);
    ASSERT_GE(human_eta, 1.0);
    // A robot 0.3 m from the door closing at 0.6 m/s (ETA 0.5 s) is first: yield.
    EXPECT_TRUE(h.ShouldYield(Context({1.7, 2.5}, {0.6, 0})));
    const int index = h.script_index();
    h.PlanStep(Context({1.7, 2.5}, {0.6, 0}));
    EXPECT_TRUE(h.waiting());
    EXPECT_EQ(h.script_index(), index);
    // The robot stops: it would never arrive, so the human goes.
    h.PlanStep(Context({1.7, 2.5}, {0, 0}));
    EXPECT_FALSE(h.waiting());
    EXPECT_EQ(h.script_index(), index + 1);
  }
  {
    DoorwayHuman h = at_decision();
    const double human_eta = h.HumanEta(0.25);
    // A robot whose ETA is longer than the human's: no yield.
    const double far = 0.6 * (human_eta + 2.0);
    EXPECT_FALSE(h.ShouldYield(Context({2.0 - far, 2.5}, {0.6, 0})));
    EXPECT_FALSE(h.ShouldYield(Context({0, 1}, {0, 0})));         // standing robot
    EXPECT_FALSE(h.ShouldYield(Context({1.0, 2.5}, {-0.6, 0})));  // leaving
    EXPECT_FALSE(h.ShouldYield(Context({3.5, 2.5}, {-0.6, 0})));  // already through
    EXPECT_TRUE(h.ShouldYield(Context({2.5, 2.5}, {0.0, 0})));    // standing in the door
  }
}

TEST_F(DoorwayRuleTest, AggressiveNeverYields) {
  DoorwayHuman h = Human(DoorwayStyle::kAggressive);
  EXPECT_FALSE(h.ShouldYield(Context({2.5, 2.5}, {0.6, 0})));
  for (size_t k = 1; k < h.script().size(); ++k) {
    EXPECT_EQ(h.PlanStep(Context({2.5, 2.5}, {0, 0})), h.script()[k]);
    EXPECT_FALSE(h.waiting());
  }
  EXPECT_TRUE(h.finished());
}

TEST_F(DoorwayRuleTest, MaxWaitStepsBoundsTheWait) {
  DoorwayHuman h = Human(DoorwayStyle::kConservative, 3);
  const int decision = StepsToDecision(Params(0), h.script());
  for (int k = 0; k < decision + 3; ++k) h.PlanStep(Context({0, 1}, {0, 0}));
  EXPECT_EQ(h.steps_waited(), 3);
  EXPECT_EQ(h.PlanStep(Context({0, 1}, {0, 0})), h.script()[decision + 1]);
  EXPECT_TRUE(h.committed());
}

// Whole episodes: a waypoint robot that goes up to the door's height, through it, then down.
Vec2 ThroughTheDoor(const Observation& obs, double vmax) {
  const Vec2 p = obs.agents[1].position;
  Vec2 target;
  if (p.x() < 1.5 && p.y() < 2.45) {
    target = {p.x(), 2.5};
  } else if (p.x() < 3.6) {
    target = {3.7, 2.5};
  } else {
    target = {5, 1};
  }
  const Vec2 d = target - p;
  return d.norm() < 1e-9 ? Vec2::Zero() : Vec2(d.normalized() * std::min(vmax, d.norm()));
}

struct Trace {
  std::vector<bool> waiting;  // per step
  std::vector<Vec2> robot, human;
  bool done = false;
};

Trace RunEpisode(Env& env, int round, bool drive) {
  Trace t;
  EXPECT_TRUE(env.Reset(0, {.round = round}).ok());
  while (!env.episode_over()) {
    const Vec2 a = drive ? ThroughTheDoor(env.observation(), env.Spec().robot_max_speed) : Vec2::Zero();
    absl::StatusOr<StepResult> s = env.Step(a);
    EXPECT_TRUE(s.ok()) << s.status();
    t.waiting.push_back(s->info->humans[0].waiting);
    t.robot.push_back(s->observation->agents[1].position);
    t.human.push_back(s->observation->agents[0].position);
  }
  return t;
}

int Count(const std::vector<bool>& v) { return static_cast<int>(std::count(v.begin(), v.end(), true)); }

TEST(DoorwayEpisodeTest, ConservativeLetsTheRobotThroughFirst) {
  absl::StatusOr<Env> env = MakeEnv("doorway");
  ASSERT_TRUE(env.ok());
  // Robot standing at its start: the human waits until the step limit.
  Trace still = RunEpisode(*env, 0, false);
  EXPECT_EQ(still.waiting.size(), 50u);
  EXPECT_GT(Count(still.waiting), 30);
  EXPECT_TRUE(still.waiting.back());
  // Robot driving through: the human waits, then resumes right after the robot has passed
  // (x > 3.25 at the knot the decision is made from), and crosses the door after it.
  Trace through = RunEpisode(*env, 0, true);
  ASSERT_GT(Count(through.waiting), 0);
  size_t resumed = 0;
  for (size_t k = 1; k < through.waiting.size(); ++k) {
    if (through.waiting[k - 1] && !through.waiting[k]) resumed = k;
  }
  ASSERT_GT(resumed, 0u);
  EXPECT_GT(through.robot[resumed - 1].x(), 3.25);  // passed at the start of step `resumed`
  EXPECT_LE(through.robot[resumed - 2].x(), 3.25);  // and not a step earlier
  for (size_t k = 0; k < through.human.size(); ++k) {
    if (through.human[k].x() >= 2.0) {
      EXPECT_GT(through.robot[k].x(), 3.25) << "human entered the door before the robot passed, step " << k + 1;
      break;
    }
  }
}

TEST(DoorwayEpisodeTest, CooperativeDoesNotWaitForAStandingRobot) {
  absl::StatusOr<Env> env = MakeEnv("doorway");
  ASSERT_TRUE(env.ok());
  for (int round = 5; round < 10; ++round) {
    Trace still = RunEpisode(*env, round, false);
    EXPECT_EQ(Count(still.waiting), 0) << "round " << round + 1;
    // Its positions are then exactly its script (no delay).
    for (size_t k = 0; k < still.human.size(); ++k) EXPECT_EQ(still.human[k], env->ScriptOf(0)[k + 1]);
  }
}

TEST(DoorwayEpisodeTest, AggressiveNeverWaits) {
  absl::StatusOr<Env> env = MakeEnv("doorway");
  ASSERT_TRUE(env.ok());
  for (int round = 10; round < 15; ++round) {
    for (bool drive : {false, true}) {
      Trace t = RunEpisode(*env, round, drive);
      EXPECT_EQ(Count(t.waiting), 0) << "round " << round + 1;
      for (size_t k = 0; k < t.human.size(); ++k)
        EXPECT_EQ(t.human[k], env->ScriptOf(0)[std::min(k + 1, env->ScriptOf(0).size() - 1)]);
    }
  }
}

}  // namespace
}  // namespace atom::env
