// ShortestPathField (atom/navigation.h) against hand-computed geometry: the way around a block,
// through a door in a wall of segments, an unreachable goal, and ∇D against finite differences.
// Corners are offset by the clearance c (times 1 + 1e-6, plus 1e-9), hence the 1e-5 tolerances.
#include "atom/navigation.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "atom/geometry.h"

namespace atom {
namespace {

constexpr double kTol = 1e-5;

double Norm(double x, double y) { return std::hypot(x, y); }

TEST(NavigationTest, WithoutObstaclesTheFieldIsTheEuclideanDistance) {
  const ShortestPathField field(ObstacleMap{}, Vec2(1, 2), 0.3);
  EXPECT_TRUE(field.waypoints().empty());
  const ShortestPathField::Query q = field.At(Vec2(4, 6));
  EXPECT_DOUBLE_EQ(q.distance, 5.0);
  EXPECT_DOUBLE_EQ(q.leg, 5.0);
  EXPECT_TRUE(q.direct);
  EXPECT_TRUE(q.gradient.isApprox(Vec2(0.6, 0.8)));
  const ShortestPathField::Query at_goal = field.At(Vec2(1, 2));
  EXPECT_EQ(at_goal.distance, 0.0);
  EXPECT_TRUE(at_goal.gradient.isZero());
}

// A block [-1, 1]² between p = (-3, 0.2) and g = (3, 0), clearance 0.5: the mitred corners
// are (±1.5, ±1.5). p sees (-1.5, 1.5) but not (1.5, 1.5) (the line to it enters the block at
// x = -1, y ≈ 0.8), and (1.5, 1.5) sees g (x + y = 3 passes above the block), so the path is
// p → (-1.5, 1.5) → (1.5, 1.5) → g; the way below is longer since p is above the axis.
TEST(NavigationTest, AroundABlockOverItsNearerCorners) {
  ObstacleMap map;
  map.polygons.push_back(Rectangle(-1, -1, 1, 1));
  const Vec2 goal(3, 0);
  const ShortestPathField field(map, goal, 0.5);
  ASSERT_EQ(field.waypoints().size(), 4u);
  for (const Vec2& w : field.waypoints()) {
    EXPECT_NEAR(std::abs(w.x()), 1.5, kTol);
    EXPECT_NEAR(std::abs(w.y()), 1.5, kTol);
  }
  const double corner_to_goal = Norm(1.5, 1.5);
  for (size_t i = 0; i < field.waypoints().size(); ++i) {
    const Vec2& w = field.waypoints()[i];
    const double expected = w.x() > 0 ? corner_to_goal : 3.0 + corner_to_goal;  // far corners go round
    EXPECT_NEAR(field.waypoint_distances()[i], expected, kTol) << w.transpose();
  }

  const Vec2 p(-3, 0.2);
  const ShortestPathField::Query q = field.At(p);
  const double leg = Norm(1.5, 1.3);
  EXPECT_FALSE(q.direct);
  EXPECT_NEAR(q.leg, leg, kTol);
  EXPECT_NEAR(q.distance, leg + 3.0 + corner_to_goal, kTol);
  EXPECT_LT(q.distance, Norm(1.5, 1.7) + 3.0 + corner_to_goal);  // the way below
  EXPECT_GT(q.distance, (p - goal).norm());
  EXPECT_NEAR(q.gradient.x(), -1.5 / leg, kTol);
  EXPECT_NEAR(q.gradient.y(), -1.3 / leg, kTol);

  // Beside the block with the goal in sight: straight to it.
  const ShortestPathField::Query beside = field.At(Vec2(3, 4));
  EXPECT_TRUE(beside.direct);
  EXPECT_DOUBLE_EQ(beside.distance, 4.0);
}

// A wall along x = 0 of two segments with a door y ∈ (-0.5, 0.5), clearance 0.1: each segment
// gives the corners of its box inflated by 0.1, so the door's corners are (±0.1, ±0.4).
// From p = (-2, 3) to g = (2, 3) the path is p → (-0.1, 0.4) → (0.1, 0.4) → g: the line from
// (-0.1, 0.4) to g crosses x = 0 at y ≈ 0.524, on the upper segment, so it cannot cut across.
TEST(NavigationTest, ThroughTheDoorOfASegmentWall) {
  ObstacleMap map;
  map.segments.push_back({Vec2(0, -20), Vec2(0, -0.5)});
  map.segments.push_back({Vec2(0, 0.5), Vec2(0, 20)});
  const Vec2 goal(2, 3);
  const ShortestPathField field(map, goal, 0.1);
  EXPECT_EQ(field.waypoints().size(), 8u);
  const Vec2 p(-2, 3);
  const ShortestPathField::Query q = field.At(p);
  const double leg = Norm(1.9, 2.6);
  EXPECT_FALSE(q.direct);
  EXPECT_NEAR(q.leg, leg, kTol);
  EXPECT_NEAR(q.distance, leg + 0.2 + leg, kTol);
  EXPECT_NEAR(q.gradient.x(), -1.9 / leg, kTol);
  EXPECT_NEAR(q.gradient.y(), 2.6 / leg, kTol);  // −∇D points down towards the door

  // Just left of the door, the goal is in sight: the line crosses x = 0 at y = 1/3.
  const ShortestPathField::Query door = field.At(Vec2(-0.1, 0.2));
  EXPECT_TRUE(door.direct);
  EXPECT_NEAR(door.distance, 3.5, 1e-12);
  // From (-1, 0) the far door corner (0.1, 0.4) is in sight (the line crosses x = 0 at
  // y = 4/11), and going through it is shorter than over the near corner (-0.1, 0.4) as well.
  const ShortestPathField::Query below = field.At(Vec2(-1, 0));
  const double first = Norm(1.1, 0.4);
  EXPECT_FALSE(below.direct);
  EXPECT_NEAR(below.leg, first, kTol);
  EXPECT_NEAR(below.distance, first + leg, kTol);
  EXPECT_LT(below.distance, Norm(0.9, 0.4) + 0.2 + leg);
}

TEST(NavigationTest, TheGradientIsTheFiniteDifferenceOfTheDistance) {
  ObstacleMap map;
  map.polygons.push_back(Rectangle(-1, -1, 1, 1));
  map.segments.push_back({Vec2(3, -5), Vec2(3, -0.5)});
  map.segments.push_back({Vec2(3, 0.5), Vec2(3, 5)});
  const ShortestPathField field(map, Vec2(5, 2), 0.25);
  const double h = 1e-6;
  for (const Vec2& p : {Vec2(-3, 0.3), Vec2(-2, -2.5), Vec2(0.2, 2), Vec2(2, 1.7), Vec2(1.5, -3)}) {
    const ShortestPathField::Query q = field.At(p);
    const double dx = (field.At(p + Vec2(h, 0)).distance - field.At(p - Vec2(h, 0)).distance) / (2 * h);
    const double dy = (field.At(p + Vec2(0, h)).distance - field.At(p - Vec2(0, h)).distance) / (2 * h);
    EXPECT_NEAR(q.gradient.x(), dx, 1e-6) << p.transpose();
    EXPECT_NEAR(q.gradient.y(), dy, 1e-6) << p.transpose();
    EXPECT_NEAR(q.gradient.norm(), 1.0, 1e-12);
    EXPECT_GE(q.distance, (p - Vec2(5, 2)).norm() - 1e-12);  // never shorter than the straight line
  }
}

// A closed room of four segments around the goal: no corner can reach it, so every waypoint
// distance is +inf and a point outside falls back to the Euclidean distance.
TEST(NavigationTest, AnUnreachableGoalFallsBackToTheStraightLine) {
  ObstacleMap map;
  map.segments.push_back({Vec2(0, 0), Vec2(4, 0)});
  map.segments.push_back({Vec2(4, 0), Vec2(4, 4)});
  map.segments.push_back({Vec2(4, 4), Vec2(0, 4)});
  map.segments.push_back({Vec2(0, 4), Vec2(0, 0)});
  const Vec2 goal(2, 1.5);
  const ShortestPathField field(map, goal, 0.1);
  for (double d : field.waypoint_distances()) EXPECT_EQ(d, std::numeric_limits<double>::infinity());
  const ShortestPathField::Query q = field.At(Vec2(-2, 1.5));
  EXPECT_TRUE(q.direct);
  EXPECT_DOUBLE_EQ(q.distance, 4.0);
}

// Walls of segments that share an end point leave no gap there: a line through the shared
// corner of the room (here the outside corner node (−0.1, −0.1), the corner (0, 0) and the goal
// (2, 2) are collinear) does not get in.
TEST(NavigationTest, SegmentsMeetingAtACornerLeaveNoGap) {
  ObstacleMap map;
  map.segments.push_back({Vec2(0, 0), Vec2(4, 0)});
  map.segments.push_back({Vec2(4, 0), Vec2(4, 4)});
  map.segments.push_back({Vec2(4, 4), Vec2(0, 4)});
  map.segments.push_back({Vec2(0, 4), Vec2(0, 0)});
  const ShortestPathField field(map, Vec2(2, 2), 0.1);
  for (size_t i = 0; i < field.waypoints().size(); ++i) {
    EXPECT_EQ(field.waypoint_distances()[i], std::numeric_limits<double>::infinity())
        << field.waypoints()[i].transpose();
  }
  // Unreachable, so the straight-line fallback (not a route through the corner node).
  const ShortestPathField::Query q = field.At(Vec2(-1, 0.5));
  EXPECT_TRUE(q.direct);
  EXPECT_DOUBLE_EQ(q.distance, Norm(3, 1.5));
}

}  // namespace
}  // namespace atom
