// ConstantVelocityBelow (clients/bench/slow_people.h): people slower than the threshold get the
// constant-velocity path, everyone else the wrapped predictor's path bit for bit, and what the
// wrapped predictor learns and reports is untouched.
#include "clients/bench/slow_people.h"

#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "atom/cv_predictor.h"
#include "atom/predictors.h"

namespace atom::bench {
namespace {

SceneSpec ThreePeople() {
  SceneSpec scene;
  scene.kinds = {AgentKind::kHuman, AgentKind::kHuman, AgentKind::kHuman};
  scene.goals = {Vec2(10.0, 0.0), Vec2(0.0, 10.0), Vec2(-10.0, 5.0)};
  scene.radii = {0.25, 0.25, 0.25};
  scene.dt = 0.4;
  scene.horizon = 12;
  return scene;
}

// Agent 0 drifts at 0.05 m/s, agent 1 walks at 1 m/s, agent 2 moves at exactly 0.1 m/s.
JointObservation Observation(double time) {
  JointObservation obs;
  obs.time = time;
  obs.agents = {{Vec2(0.0, 0.0) + time * Vec2(0.03, 0.04), Vec2(0.03, 0.04)},
                {Vec2(3.0, 0.0) + time * Vec2(0.0, 1.0), Vec2(0.0, 1.0)},
                {Vec2(-3.0, 2.0) + time * Vec2(-0.1, 0.0), Vec2(-0.1, 0.0)}};
  return obs;
}

void ExpectSamePath(const Path2& a, const Path2& b, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (size_t k = 0; k < a.size(); ++k) EXPECT_EQ(a[k], b[k]) << what << ", knot " << k;
}

TEST(ConstantVelocityBelow, OnlyThePeopleBelowTheThresholdGetConstantVelocity) {
  for (const char* kind : {"sf", "atom"}) {
    SCOPED_TRACE(kind);
    const SceneSpec scene = ThreePeople();
    std::unique_ptr<Predictor> plain = MakePredictor(kind, scene, PredictorConfig{}).value();
    std::unique_ptr<ConstantVelocityBelow> wrapped =
        ConstantVelocityBelow::Create(MakePredictor(kind, scene, PredictorConfig{}).value(), 0.1).value();
    EXPECT_EQ(wrapped->Kind(), plain->Kind());
    EXPECT_EQ(wrapped->Scene(), scene);
    for (int step = 0; step < 3; ++step) {
      const JointObservation obs = Observation(step * scene.dt);
      const Prediction a = plain->Observe(obs).value();
      const Prediction b = wrapped->Observe(obs).value();
      ASSERT_EQ(b.trajectories.size(), 3u);
      ExpectSamePath(b.trajectories[0], ConstantVelocityPath(obs.agents[0], scene.dt, scene.horizon), "slow person");
      EXPECT_NE(a.trajectories[0].back(), b.trajectories[0].back()) << "the wrapped path was not replaced";
      ExpectSamePath(b.trajectories[1], a.trajectories[1], "walker");
      ExpectSamePath(b.trajectories[2], a.trajectories[2], "exactly at the threshold (not below it)");
      EXPECT_EQ(b.theta_mean, a.theta_mean);
      EXPECT_EQ(b.theta_cov, a.theta_cov);
      EXPECT_EQ(b.solver, a.solver);
      EXPECT_EQ(b.step, a.step);
    }
  }
}

TEST(ConstantVelocityBelow, ZeroChangesNothing) {
  const SceneSpec scene = ThreePeople();
  std::unique_ptr<Predictor> plain = MakePredictor("sf", scene, PredictorConfig{}).value();
  std::unique_ptr<ConstantVelocityBelow> wrapped =
      ConstantVelocityBelow::Create(MakePredictor("sf", scene, PredictorConfig{}).value(), 0.0).value();
  const Prediction a = plain->Observe(Observation(0.0)).value();
  const Prediction b = wrapped->Observe(Observation(0.0)).value();
  for (int i = 0; i < 3; ++i) ExpectSamePath(b.trajectories[i], a.trajectories[i], "threshold 0");
}

TEST(ConstantVelocityBelow, BadArgumentsAndTheWrappedPredictorsErrorsAreReported) {
  const SceneSpec scene = ThreePeople();
  EXPECT_EQ(ConstantVelocityBelow::Create(nullptr, 0.1).status().code(), absl::StatusCode::kInvalidArgument);
  for (double bad : {-0.1, std::nan(""), std::numeric_limits<double>::infinity()}) {
    const absl::Status s =
        ConstantVelocityBelow::Create(MakePredictor("cv", scene, PredictorConfig{}).value(), bad).status();
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << bad;
    EXPECT_NE(s.message().find("below_speed"), std::string::npos) << s.message();
  }
  std::unique_ptr<ConstantVelocityBelow> wrapped =
      ConstantVelocityBelow::Create(MakePredictor("sf", scene, PredictorConfig{}).value(), 0.1).value();
  JointObservation two = Observation(0.0);
  two.agents.pop_back();
  EXPECT_EQ(wrapped->Observe(two).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(wrapped->ObserveInterruptible(two, Interrupt{}).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace atom::bench
