// The constant-velocity and social-force baselines behind the Predictor interface.
#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "atom/cv_predictor.h"
#include "atom/geometry.h"
#include "atom/predictor.h"
#include "atom/sf_predictor.h"

namespace atom {
namespace {

// exchange-like: human 0 (0,6)→(10,6), robot 1 (10,5.8)→(0,5.8).
SceneSpec ExchangeScene() {
  SceneSpec scene;
  scene.kinds = {AgentKind::kHuman, AgentKind::kRobot};
  scene.goals = {Vec2(10.0, 6.0), Vec2(0.0, 5.8)};
  scene.radii = {0.25, 0.25};
  scene.dt = 1.0;
  scene.horizon = 10;
  return scene;
}

JointObservation Observation(std::vector<AgentState> agents, double time = 0.0) {
  JointObservation obs;
  obs.time = time;
  obs.agents = std::move(agents);
  return obs;
}

void ExpectShape(const Prediction& p, const SceneSpec& scene, const JointObservation& obs) {
  ASSERT_EQ(static_cast<int>(p.trajectories.size()), scene.num_agents());
  for (int i = 0; i < scene.num_agents(); ++i) {
    ASSERT_EQ(static_cast<int>(p.trajectories[i].size()), scene.horizon + 1) << "agent " << i;
    EXPECT_EQ(p.trajectories[i][0], obs.agents[i].position) << "agent " << i;
    for (const Vec2& q : p.trajectories[i]) EXPECT_TRUE(q.allFinite());
  }
  EXPECT_EQ(p.theta_mean.size(), 0);
  EXPECT_EQ(p.theta_cov.size(), 0);
}

double MaxDeviationFromCv(const Path2& path, const AgentState& s, double dt) {
  double e = 0.0;
  for (size_t k = 0; k < path.size(); ++k) e = std::max(e, (path[k] - (s.position + (k * dt) * s.velocity)).norm());
  return e;
}

void ExpectBadInputsRejected(Predictor& predictor) {
  const int n = predictor.Scene().num_agents();
  std::vector<AgentState> ok(n);
  EXPECT_EQ(predictor.Observe(Observation(std::vector<AgentState>(n + 1))).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(predictor.Observe(Observation({})).status().code(), absl::StatusCode::kInvalidArgument);
  std::vector<AgentState> nan_position = ok;
  nan_position[0].position.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(predictor.Observe(Observation(nan_position)).status().code(), absl::StatusCode::kInvalidArgument);
  std::vector<AgentState> inf_velocity = ok;
  inf_velocity[n - 1].velocity.y() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(predictor.Observe(Observation(inf_velocity)).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(predictor.Observe(Observation(ok, std::numeric_limits<double>::infinity())).status().code(),
            absl::StatusCode::kInvalidArgument);
  // Finite but absurd: refused by name before any arithmetic (a game solve fails on them).
  std::vector<AgentState> huge_velocity = ok;
  huge_velocity[n - 1].velocity.x() = -1e308;
  absl::Status huge = predictor.Observe(Observation(huge_velocity)).status();
  EXPECT_EQ(huge.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(huge.message().find(absl::StrCat("observation.agents[", n - 1, "].velocity")), std::string::npos) << huge;
  std::vector<AgentState> far_away = ok;
  far_away[0].position.y() = 2 * kMaxCoordinate;
  EXPECT_EQ(predictor.Observe(Observation(far_away)).status().code(), absl::StatusCode::kInvalidArgument);
  std::vector<AgentState> fast_but_sane = ok;
  fast_but_sane[0].velocity.x() = kMaxObservedSpeed;
  EXPECT_TRUE(predictor.Observe(Observation(fast_but_sane)).ok());
  EXPECT_TRUE(predictor.Observe(Observation(ok)).ok());
}

// ---------------------------------------------------------------- CV

TEST(CvPredictorTest, ExtrapolatesEveryAgentAtConstantVelocity) {
  SceneSpec scene = ExchangeScene();
  scene.dt = 0.4;
  scene.horizon = 12;
  absl::StatusOr<std::unique_ptr<CvPredictor>> cv = CvPredictor::Create(scene);
  ASSERT_TRUE(cv.ok()) << cv.status();
  EXPECT_EQ((*cv)->Kind(), "cv");
  const JointObservation obs = Observation({{Vec2(0.3, 6.1), Vec2(0.9, -0.05)}, {Vec2(9.0, 5.8), Vec2(-1.0, 0.2)}});
  absl::StatusOr<Prediction> p = (*cv)->Observe(obs);
  ASSERT_TRUE(p.ok()) << p.status();
  ExpectShape(*p, scene, obs);
  for (int i = 0; i < 2; ++i) {
    for (int k = 0; k <= scene.horizon; ++k) {
      const Vec2 expected = obs.agents[i].position + k * 0.4 * obs.agents[i].velocity;
      EXPECT_LE((p->trajectories[i][k] - expected).norm(), 1e-14) << "agent " << i << " k " << k;
    }
  }
  EXPECT_NEAR((p->trajectories[0][12] - Vec2(0.3 + 12 * 0.4 * 0.9, 6.1 - 12 * 0.4 * 0.05)).norm(), 0.0, 1e-13);
}

TEST(CvPredictorTest, CountsStepsWithinARound) {
  absl::StatusOr<std::unique_ptr<CvPredictor>> cv = CvPredictor::Create(ExchangeScene());
  ASSERT_TRUE(cv.ok());
  const JointObservation obs = Observation(std::vector<AgentState>(2));
  EXPECT_EQ((*cv)->Observe(obs)->step, 0);
  EXPECT_EQ((*cv)->Observe(obs)->step, 1);
  (*cv)->BeginRound();
  EXPECT_EQ((*cv)->Observe(obs)->step, 0);
}

TEST(CvPredictorTest, RejectsBadScenesAndObservations) {
  SceneSpec scene = ExchangeScene();
  scene.horizon = 0;
  EXPECT_EQ(CvPredictor::Create(scene).status().code(), absl::StatusCode::kInvalidArgument);
  scene = ExchangeScene();
  scene.dt = -1.0;
  EXPECT_EQ(CvPredictor::Create(scene).status().code(), absl::StatusCode::kInvalidArgument);
  scene = ExchangeScene();
  scene.goals.pop_back();
  EXPECT_EQ(CvPredictor::Create(scene).status().code(), absl::StatusCode::kInvalidArgument);
  absl::StatusOr<std::unique_ptr<CvPredictor>> cv = CvPredictor::Create(ExchangeScene());
  ASSERT_TRUE(cv.ok());
  ExpectBadInputsRejected(**cv);
}

// ---------------------------------------------------------------- SF

TEST(SfPredictorTest, ShapesRobotByConstantVelocityAndFreeWalkerExact) {
  const SceneSpec scene = ExchangeScene();
  absl::StatusOr<std::unique_ptr<SfPredictor>> sf = SfPredictor::Create(scene);
  ASSERT_TRUE(sf.ok()) << sf.status();
  EXPECT_EQ((*sf)->Kind(), "sf");
  // Robot far away (no interaction within 10 s), human walking straight at its goal at 0.8 m/s:
  // v = v0·e, so the relaxation force is zero and SF is exactly CV until the arrival radius.
  const JointObservation obs = Observation({{Vec2(0.0, 6.0), Vec2(0.8, 0.0)}, {Vec2(10.0, -30.0), Vec2(-0.5, 0.1)}});
  absl::StatusOr<Prediction> p = (*sf)->Observe(obs);
  ASSERT_TRUE(p.ok()) << p.status();
  ExpectShape(*p, scene, obs);
  EXPECT_LE(MaxDeviationFromCv(p->trajectories[1], obs.agents[1], scene.dt), 1e-14);  // robot: CV
  EXPECT_LE(MaxDeviationFromCv(p->trajectories[0], obs.agents[0], scene.dt), 1e-12);  // 8 m < 10 − 0.5
  EXPECT_NEAR(p->trajectories[0][10].x(), 8.0, 1e-12);
}

TEST(SfPredictorTest, StandingHumanStartsAtTheDefaultSpeedAndStopsAtItsGoal) {
  SceneSpec scene = ExchangeScene();
  scene.horizon = 20;
  absl::StatusOr<std::unique_ptr<SfPredictor>> sf = SfPredictor::Create(scene);
  ASSERT_TRUE(sf.ok());
  const JointObservation obs = Observation({{Vec2(0.0, 6.0), Vec2::Zero()}, {Vec2(10.0, -30.0), Vec2::Zero()}});
  absl::StatusOr<Prediction> p = (*sf)->Observe(obs);
  ASSERT_TRUE(p.ok());
  const Path2& human = p->trajectories[0];
  EXPECT_GT(human[5].x(), 3.5);  // ≈ 1 m/s after the relaxation
  // Approaches monotonically until the arrival radius (0.5 m), then settles at the goal.
  for (int k = 1; k <= scene.horizon && (human[k - 1] - scene.goals[0]).norm() > 0.5; ++k) {
    EXPECT_LT((human[k] - scene.goals[0]).norm(), (human[k - 1] - scene.goals[0]).norm()) << k;
  }
  EXPECT_LT((human.back() - scene.goals[0]).norm(), 0.05);
  EXPECT_NEAR(human.back().y(), 6.0, 1e-12);
}

TEST(SfPredictorTest, AvoidsAnObstacleThatCvWalksInto) {
  SceneSpec scene = ExchangeScene();
  // The human walks from (0,5) to its goal (10,6); the straight path cuts the block's lower corner.
  scene.obstacles.polygons.push_back(Rectangle(4.0, 5.5, 6.0, 8.0));
  absl::StatusOr<std::unique_ptr<SfPredictor>> sf = SfPredictor::Create(scene);
  absl::StatusOr<std::unique_ptr<CvPredictor>> cv = CvPredictor::Create(scene);
  ASSERT_TRUE(sf.ok() && cv.ok());
  const JointObservation obs =
      Observation({{Vec2(0.0, 5.0), Vec2(1.0, 0.1) / std::sqrt(1.01)}, {Vec2(10.0, -30.0), Vec2::Zero()}});
  absl::StatusOr<Prediction> p_sf = (*sf)->Observe(obs);
  absl::StatusOr<Prediction> p_cv = (*cv)->Observe(obs);
  ASSERT_TRUE(p_sf.ok() && p_cv.ok());
  auto clearance = [&](const Path2& path) {
    double c = std::numeric_limits<double>::infinity();
    for (size_t k = 0; k + 1 < path.size(); ++k) c = std::min(c, SweptClearance(scene.obstacles, path[k], path[k + 1]));
    return c;
  };
  EXPECT_LT(clearance(p_cv->trajectories[0]), 0.0);  // CV enters the block
  EXPECT_GT(clearance(p_sf->trajectories[0]), 0.0);  // SF goes round it
  EXPECT_GT(p_sf->trajectories[0].back().x(), 6.0);  // ... and gets past it
}

TEST(SfPredictorTest, HumansAvoidEachOtherAndTheRobot) {
  SceneSpec scene;
  scene.kinds = {AgentKind::kHuman, AgentKind::kHuman, AgentKind::kRobot};
  scene.goals = {Vec2(10.0, 0.0), Vec2(-2.0, 0.1), Vec2(5.0, 20.0)};
  scene.radii = {0.25, 0.25, 0.25};
  scene.dt = 0.5;
  scene.horizon = 16;
  absl::StatusOr<std::unique_ptr<SfPredictor>> sf = SfPredictor::Create(scene);
  ASSERT_TRUE(sf.ok());
  // Two humans head-on, 0.1 m lateral offset; the robot crosses far later.
  const JointObservation obs = Observation(
      {{Vec2(0.0, 0.0), Vec2(1.0, 0.0)}, {Vec2(8.0, 0.1), Vec2(-1.0, 0.0)}, {Vec2(5.0, -40.0), Vec2(0.0, 1.0)}});
  absl::StatusOr<Prediction> p = (*sf)->Observe(obs);
  ASSERT_TRUE(p.ok());
  double min_distance = std::numeric_limits<double>::infinity();
  for (int k = 0; k <= scene.horizon; ++k) {
    min_distance = std::min(min_distance, (p->trajectories[0][k] - p->trajectories[1][k]).norm());
  }
  // (H&M with socialforce's constants is a gentle repulsion: they slow down and sidestep a little.)
  EXPECT_GT(min_distance, 0.3);                 // CV: 0.1 m
  EXPECT_LT(p->trajectories[0][8].y(), -0.02);  // at the meeting time they are on opposite sides
  EXPECT_GT(p->trajectories[1][8].y(), 0.12);

  // A robot driving straight at a walking human: the human sidesteps, the robot does not.
  const SceneSpec exchange = ExchangeScene();
  absl::StatusOr<std::unique_ptr<SfPredictor>> sf2 = SfPredictor::Create(exchange);
  ASSERT_TRUE(sf2.ok());
  const JointObservation head_on = Observation({{Vec2(0.0, 6.0), Vec2(1.0, 0.0)}, {Vec2(8.0, 5.9), Vec2(-1.0, 0.0)}});
  absl::StatusOr<Prediction> q = (*sf2)->Observe(head_on);
  ASSERT_TRUE(q.ok());
  EXPECT_LE(MaxDeviationFromCv(q->trajectories[1], head_on.agents[1], exchange.dt), 1e-14);
  EXPECT_GT(MaxDeviationFromCv(q->trajectories[0], head_on.agents[0], exchange.dt), 0.2);
  EXPECT_GT(q->trajectories[0][4].y(), 6.05);  // the robot is below: the human moves up
}

TEST(SfPredictorTest, IsDeterministic) {
  SceneSpec scene = ExchangeScene();
  scene.obstacles.segments.push_back(Segment{Vec2(-1, 5.0), Vec2(11, 5.0)});
  absl::StatusOr<std::unique_ptr<SfPredictor>> a = SfPredictor::Create(scene);
  absl::StatusOr<std::unique_ptr<SfPredictor>> b = SfPredictor::Create(scene);
  ASSERT_TRUE(a.ok() && b.ok());
  const JointObservation obs = Observation({{Vec2(0.5, 5.6), Vec2(0.7, 0.2)}, {Vec2(7.0, 5.7), Vec2(-0.9, 0.0)}});
  absl::StatusOr<Prediction> p1 = (*a)->Observe(obs);
  absl::StatusOr<Prediction> p2 = (*a)->Observe(obs);
  absl::StatusOr<Prediction> p3 = (*b)->Observe(obs);
  ASSERT_TRUE(p1.ok() && p2.ok() && p3.ok());
  EXPECT_EQ(p1->trajectories, p2->trajectories);
  EXPECT_EQ(p1->trajectories, p3->trajectories);
  EXPECT_EQ(p1->step, 0);
  EXPECT_EQ(p2->step, 1);
}

TEST(SfPredictorTest, PreferredSpeedOverride) {
  SfPredictorParams params;
  params.preferred_speeds = {0.5, 0.0};
  absl::StatusOr<std::unique_ptr<SfPredictor>> sf = SfPredictor::Create(ExchangeScene(), params);
  ASSERT_TRUE(sf.ok());
  const JointObservation obs = Observation({{Vec2(0.0, 6.0), Vec2(0.5, 0.0)}, {Vec2(10.0, -30.0), Vec2::Zero()}});
  absl::StatusOr<Prediction> p = (*sf)->Observe(obs);
  ASSERT_TRUE(p.ok());
  EXPECT_NEAR(p->trajectories[0][10].x(), 5.0, 1e-12);
}

TEST(SfPredictorTest, RejectsBadParamsScenesAndObservations) {
  SfPredictorParams params;
  params.preferred_speeds = {1.0};  // the scene has 2 agents
  EXPECT_EQ(SfPredictor::Create(ExchangeScene(), params).status().code(), absl::StatusCode::kInvalidArgument);
  params = {};
  params.preferred_speeds = {1.0, -1.0};
  EXPECT_EQ(SfPredictor::Create(ExchangeScene(), params).status().code(), absl::StatusCode::kInvalidArgument);
  params = {};
  params.substeps = 0;
  EXPECT_EQ(SfPredictor::Create(ExchangeScene(), params).status().code(), absl::StatusCode::kInvalidArgument);
  params = {};
  params.model.sigma = 0.0;
  EXPECT_EQ(SfPredictor::Create(ExchangeScene(), params).status().code(), absl::StatusCode::kInvalidArgument);
  params = {};
  params.default_preferred_speed = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(SfPredictor::Create(ExchangeScene(), params).status().code(), absl::StatusCode::kInvalidArgument);
  SceneSpec scene = ExchangeScene();
  scene.kinds = {AgentKind::kRobot, AgentKind::kRobot};
  EXPECT_EQ(SfPredictor::Create(scene).status().code(), absl::StatusCode::kInvalidArgument);
  absl::StatusOr<std::unique_ptr<SfPredictor>> sf = SfPredictor::Create(ExchangeScene());
  ASSERT_TRUE(sf.ok());
  ExpectBadInputsRejected(**sf);
}

}  // namespace
}  // namespace atom
