#include "atom/metrics.h"

#include <cmath>

#include <gtest/gtest.h>

namespace atom {
namespace {

Path2 Line(const Vec2& from, const Vec2& step, int knots) {
  Path2 p;
  for (int k = 0; k < knots; ++k) p.push_back(from + k * step);
  return p;
}

TEST(MetricsTest, DetourIsMeanDistanceToTheStartGoalSegmentOverSteps) {
  // Start (0,0), goal (4,0); knots 1..4 at heights 1, 2, 1, 0.
  const Path2 robot = {{0, 0}, {1, 1}, {2, 2}, {3, 1}, {4, 0}};
  EXPECT_DOUBLE_EQ(Detour(robot, {0, 0}, {4, 0}), (1.0 + 2.0 + 1.0 + 0.0) / 4.0);
  // A point beyond the goal is measured to the goal end point, not the infinite line.
  EXPECT_DOUBLE_EQ(Detour({{0, 0}, {7, 4}}, {0, 0}, {4, 0}), 5.0);
  EXPECT_DOUBLE_EQ(Detour({{0, 0}}, {0, 0}, {4, 0}), 0.0);
  EXPECT_DOUBLE_EQ(Detour(Line({0, 0}, {1, 0}, 5), {0, 0}, {4, 0}), 0.0);
}

TEST(MetricsTest, MinDistanceAndCollisionsCountEntries) {
  // Robot along y = 0, human along y = d_k with d = 2, 0.4, 0.3, 1, 0.2, 2.
  const Path2 robot = Line({0, 0}, {1, 0}, 6);
  Path2 human = robot;
  const double d[] = {2.0, 0.4, 0.3, 1.0, 0.2, 2.0};
  for (int k = 0; k < 6; ++k) human[k].y() += d[k];
  EXPECT_DOUBLE_EQ(MinDistance(robot, human), 0.2);
  EXPECT_EQ(CountCollisions(robot, human, 0.5), 2);  // enters at k = 1 and at k = 4
  EXPECT_EQ(CountCollisions(robot, human, 0.1), 0);
  // Colliding at k = 0 counts.
  EXPECT_EQ(CountCollisions({{0, 0}}, {{0.1, 0}}, 0.5), 1);
  EXPECT_TRUE(std::isinf(MinDistance({}, {})));
}

TEST(MetricsTest, TimeToGoalAndTimeout) {
  const Path2 robot = Line({0, 0}, {1, 0}, 6);  // x = 0..5
  TimeToGoal t = ComputeTimeToGoal(robot, {4.2, 0}, 0.3, 0.5);
  EXPECT_TRUE(t.reached);
  EXPECT_EQ(t.step, 4);
  EXPECT_DOUBLE_EQ(t.seconds, 2.0);
  // Exactly at the tolerance counts as reached.
  EXPECT_TRUE(ComputeTimeToGoal(robot, {3.0, 0.25}, 0.25, 1.0).reached);
  t = ComputeTimeToGoal(robot, {10, 0}, 0.3, 1.0);
  EXPECT_FALSE(t.reached);
  EXPECT_EQ(t.step, 5);
  EXPECT_DOUBLE_EQ(t.seconds, 5.0);  // the round's duration
}

TEST(MetricsTest, AdeFdeUseOnlyKnotsWithGroundTruth) {
  const Path2 actual = Line({0, 0}, {1, 0}, 4);  // knots 0..3
  // Made at knot 1 with horizon 3: knots 1..3 predicted for 2, 3, 4; only 2 and 3 exist.
  PredictedPath p1{1, {{1, 0}, {2, 1}, {3, 2}, {4, 3}}};
  // Made at knot 3: no ground truth after it, skipped.
  PredictedPath p3{3, {{3, 0}, {4, 0}}};
  // Made at knot 0, perfect.
  PredictedPath p0{0, {{0, 0}, {1, 0}, {2, 0}}};
  const DisplacementError e = PredictionError(std::vector<PredictedPath>{p1, p3, p0}, actual);
  ASSERT_TRUE(e.valid());
  EXPECT_EQ(e.num_predictions, 2);
  EXPECT_EQ(e.num_points, 4);
  EXPECT_DOUBLE_EQ(e.ade, ((1.0 + 2.0) / 2.0 + 0.0) / 2.0);
  EXPECT_DOUBLE_EQ(e.fde, (2.0 + 0.0) / 2.0);
  const DisplacementError none = PredictionError(std::vector<PredictedPath>{p3}, actual);
  EXPECT_FALSE(none.valid());
  EXPECT_TRUE(std::isnan(none.ade));
}

TEST(MetricsTest, RoundMetricsFromARecord) {
  RoundRecord rec;
  rec.kinds = {AgentKind::kHuman, AgentKind::kRobot};
  // Robot (4,0) → (0,0) at 1 m/s; human (0,0.3) → (4,0.3): they meet at x = 2, k = 2.
  rec.positions = {Line({0, 0.3}, {1, 0}, 5), Line({4, 0}, {-1, 0}, 5)};
  rec.robot_goal = {0, 0};
  // Predictions: at knot 0, the human predicted 0.1 m too high; the robot's belief exact.
  Prediction p;
  p.step = 0;
  p.trajectories = {Line({0, 0.4}, {1, 0}, 3), Line({4, 0}, {-1, 0}, 3)};
  p.trajectories[0][0] = {0, 0.3};
  rec.predictions = {p};
  absl::StatusOr<RoundMetrics> m = ComputeRoundMetrics(rec, MetricsParams{1.0, 0.3, 0.5});
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->steps, 4);
  EXPECT_DOUBLE_EQ(m->detour, 0.0);
  EXPECT_NEAR(m->min_distance[0], 0.3, 1e-12);
  EXPECT_TRUE(std::isinf(m->min_distance[1]));
  EXPECT_NEAR(m->min_distance_any, 0.3, 1e-12);
  EXPECT_EQ(m->collisions, 1);
  EXPECT_TRUE(m->time_to_goal.reached);
  EXPECT_DOUBLE_EQ(m->time_to_goal.seconds, 4.0);
  EXPECT_NEAR(m->human_error.ade, 0.1, 1e-12);
  EXPECT_NEAR(m->human_error.fde, 0.1, 1e-12);
  EXPECT_DOUBLE_EQ(m->belief_error.ade, 0.0);
}

TEST(MetricsTest, RoundMetricsRejectsInconsistentRecords) {
  RoundRecord rec;
  rec.kinds = {AgentKind::kHuman, AgentKind::kRobot};
  rec.positions = {Line({0, 0}, {1, 0}, 3), Line({0, 1}, {1, 0}, 2)};
  EXPECT_EQ(ComputeRoundMetrics(rec, {}).status().code(), absl::StatusCode::kInvalidArgument);
  rec.positions[1] = Line({0, 1}, {1, 0}, 3);
  rec.kinds = {AgentKind::kHuman, AgentKind::kHuman};
  EXPECT_EQ(ComputeRoundMetrics(rec, {}).status().code(), absl::StatusCode::kInvalidArgument);
  rec.kinds = {AgentKind::kHuman, AgentKind::kRobot};
  EXPECT_TRUE(ComputeRoundMetrics(rec, {}).ok());
  EXPECT_EQ(ComputeRoundMetrics(rec, MetricsParams{0.0, 0.3, 0.5}).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace atom
