// The predictor registry: every entry builds its kind, and each capability it declares is what the
// predictor does (θ reported, θ filtered, goals followed), so code that reads an entry instead of
// a kind name gets the truth.
#include "atom/predictors.h"

#include <set>
#include <string>

#include <gtest/gtest.h>

#include "absl/strings/match.h"

namespace atom {
namespace {

// Human 0 walks +x at 1 m/s from (0, 0); the robot stands at (5, 3).
SceneSpec TwoAgentScene(const Vec2& human_goal) {
  SceneSpec scene;
  scene.kinds = {AgentKind::kHuman, AgentKind::kRobot};
  scene.goals = {human_goal, Vec2(5.0, 3.0)};
  scene.radii = {0.25, 0.25};
  scene.dt = 1.0;
  scene.horizon = 6;
  return scene;
}

JointObservation At(double t) {
  JointObservation obs;
  obs.time = t;
  obs.agents = {AgentState{Vec2(t, 0.0), Vec2(1.0, 0.0)}, AgentState{Vec2(5.0, 3.0), Vec2::Zero()}};
  return obs;
}

Prediction FirstPrediction(const PredictorEntry& entry, const SceneSpec& scene) {
  absl::StatusOr<std::unique_ptr<Predictor>> p = entry.make(scene, PredictorConfig{});
  EXPECT_TRUE(p.ok()) << entry.kind << ": " << p.status();
  absl::StatusOr<Prediction> prediction = (*p)->Observe(At(0.0));
  EXPECT_TRUE(prediction.ok()) << entry.kind << ": " << prediction.status();
  return *prediction;
}

TEST(PredictorRegistry, EveryEntryIsCompleteAndBuildsItsOwnKind) {
  std::set<std::string> kinds;
  ASSERT_EQ(PredictorKinds().size(), Predictors().size());
  for (size_t i = 0; i < Predictors().size(); ++i) {
    const PredictorEntry& e = Predictors()[i];
    EXPECT_EQ(PredictorKinds()[i], e.kind);
    EXPECT_TRUE(kinds.insert(e.kind).second) << e.kind << " twice";
    EXPECT_FALSE(e.summary.empty()) << e.kind;
    ASSERT_NE(e.make, nullptr) << e.kind;
    ASSERT_NE(e.session_bytes, nullptr) << e.kind;
    EXPECT_TRUE(!e.adapts_theta || e.has_theta) << e.kind << ": filters a θ it does not report";
    absl::StatusOr<std::unique_ptr<Predictor>> p = MakePredictor(e.kind, TwoAgentScene(Vec2(10.0, 0.0)));
    ASSERT_TRUE(p.ok()) << e.kind << ": " << p.status();
    EXPECT_EQ((*p)->Kind(), e.kind);
    absl::StatusOr<const PredictorEntry*> found = FindPredictor(e.kind);
    ASSERT_TRUE(found.ok());
    EXPECT_EQ(*found, &e);
  }
  EXPECT_TRUE(kinds.contains("atom") && kinds.contains("cv"));
}

TEST(PredictorRegistry, AnUnknownKindIsRefusedNamingTheKnownOnes) {
  absl::StatusOr<const PredictorEntry*> found = FindPredictor("trajectron");
  ASSERT_FALSE(found.ok());
  EXPECT_EQ(found.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(found.status().message(), "'trajectron'"));
  for (const std::string& kind : PredictorKinds()) EXPECT_TRUE(absl::StrContains(found.status().message(), kind));
  EXPECT_EQ(MakePredictor("trajectron", TwoAgentScene(Vec2(10.0, 0.0))).status(), found.status());
}

TEST(PredictorRegistry, HasThetaIsWhetherThePredictionCarriesOne) {
  for (const PredictorEntry& e : Predictors()) {
    const Prediction p = FirstPrediction(e, TwoAgentScene(Vec2(10.0, 0.0)));
    EXPECT_EQ(p.theta_mean.size(), e.has_theta ? 4 : 0) << e.kind;
  }
}

TEST(PredictorRegistry, RobotIsBeliefIsWhetherTheRobotsPathIsMoreThanItsVelocity) {
  for (const PredictorEntry& e : Predictors()) {
    // The robot stands still at (5, 3) with its goal at (0, 3): an extrapolation keeps it there,
    // the humans' belief of it walks it towards the goal.
    SceneSpec scene = TwoAgentScene(Vec2(10.0, 0.0));
    scene.goals[1] = Vec2(0.0, 3.0);
    const Prediction p = FirstPrediction(e, scene);
    const double moved = (p.trajectories[1].back() - Vec2(5.0, 3.0)).norm();
    EXPECT_EQ(moved > 1e-3, e.robot_is_belief) << e.kind << ": the robot moved " << moved << " m";
  }
}

TEST(PredictorRegistry, AdaptsThetaIsWhetherObservationsMoveIt) {
  for (const PredictorEntry& e : Predictors()) {
    if (!e.has_theta) continue;
    absl::StatusOr<std::unique_ptr<Predictor>> p = e.make(TwoAgentScene(Vec2(10.0, 0.0)), PredictorConfig{});
    ASSERT_TRUE(p.ok());
    const Eigen::VectorXd before = (*p)->Observe(At(0.0))->theta_mean;
    Eigen::VectorXd after;
    for (int k = 1; k <= 3; ++k) after = (*p)->Observe(At(k))->theta_mean;
    EXPECT_EQ((after - before).norm() > 1e-6, e.adapts_theta)
        << e.kind << ": θ " << before.transpose() << " → " << after.transpose();
  }
}

TEST(PredictorRegistry, GoalDrivenIsWhetherTheGoalChangesThePrediction) {
  for (const PredictorEntry& e : Predictors()) {
    const Prediction ahead = FirstPrediction(e, TwoAgentScene(Vec2(10.0, 0.0)));
    const Prediction aside = FirstPrediction(e, TwoAgentScene(Vec2(0.0, -10.0)));
    const double moved = (ahead.trajectories[0].back() - aside.trajectories[0].back()).norm();
    EXPECT_EQ(moved > 1e-3, e.goal_driven) << e.kind << ": the last point moved " << moved << " m";
  }
}

TEST(PredictorRegistry, SessionMemoryEstimatesGrowWithTheGame) {
  SceneSpec small, big;
  small.kinds = {AgentKind::kHuman, AgentKind::kRobot};
  small.horizon = 10;
  big.kinds.assign(16, AgentKind::kHuman);
  big.horizon = 200;
  const PredictorConfig config;
  const PredictorEntry& atom = **FindPredictor("atom");
  const PredictorEntry& game_static = **FindPredictor("game_static");
  const PredictorEntry& cv = **FindPredictor("cv");
  EXPECT_LT(atom.session_bytes(small, config), 1 << 20);
  EXPECT_GT(atom.session_bytes(big, config), 100 << 20);
  EXPECT_LT(game_static.session_bytes(big, config), atom.session_bytes(big, config));  // no sigma-point solvers
  EXPECT_LT(cv.session_bytes(big, config), 8 << 20);
}

TEST(PredictorRegistry, GameKindsHaveAnObserveCostAndTheFilterCostsMore) {
  const SceneSpec scene = TwoAgentScene(Vec2(10.0, 0.0));
  for (const PredictorEntry& e : Predictors()) {
    if (e.observe_cost == nullptr) continue;
    const ObserveCost cost = e.observe_cost(scene, PredictorConfig{});
    EXPECT_GT(cost.iteration_s, 0.0) << e.kind;
    EXPECT_EQ(cost.sigma_solves > 0, e.adapts_theta) << e.kind;
  }
  EXPECT_NE((*FindPredictor("atom"))->observe_cost, nullptr);
  EXPECT_EQ((*FindPredictor("cv"))->observe_cost, nullptr);
}

}  // namespace
}  // namespace atom
