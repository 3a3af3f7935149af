#include "atom/geometry.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

namespace atom {
namespace {

TEST(GeometryTest, SegmentDistanceAndGradient) {
  const Segment s{Vec2(0, 0), Vec2(2, 0)};
  const ObstacleDistance mid = DistanceToSegment(s, Vec2(1, 0.5));
  EXPECT_DOUBLE_EQ(mid.distance, 0.5);
  EXPECT_TRUE(mid.gradient.isApprox(Vec2(0, 1)));
  const ObstacleDistance end = DistanceToSegment(s, Vec2(3, 0));
  EXPECT_DOUBLE_EQ(end.distance, 1.0);
  EXPECT_TRUE(end.closest.isApprox(Vec2(2, 0)));
}

TEST(GeometryTest, PolygonSignedDistanceIsNegativeInside) {
  const Polygon box = Rectangle(2, 0, 3, 1.75);
  ASSERT_TRUE(IsConvexCcw(box));
  const ObstacleDistance inside = SignedDistanceToPolygon(box, Vec2(2.5, 1.5));
  EXPECT_NEAR(inside.distance, -0.25, 1e-12);
  EXPECT_TRUE(inside.gradient.isApprox(Vec2(0, 1)));  // points out of the block
  const ObstacleDistance outside = SignedDistanceToPolygon(box, Vec2(1.0, 1.0));
  EXPECT_NEAR(outside.distance, 1.0, 1e-12);
  EXPECT_TRUE(outside.gradient.isApprox(Vec2(-1, 0)));
}

TEST(GeometryTest, ClockwisePolygonIsNotConvexCcw) {
  Polygon cw = Rectangle(0, 0, 1, 1);
  std::reverse(cw.vertices.begin(), cw.vertices.end());
  EXPECT_FALSE(IsConvexCcw(cw));
}

TEST(GeometryTest, SignedDistanceGradientMatchesFiniteDifference) {
  const Polygon box = Rectangle(2, 3.25, 3, 5);
  for (const Vec2 p : {Vec2(1.2, 4.0), Vec2(2.4, 2.0), Vec2(3.6, 5.7), Vec2(2.6, 4.9)}) {
    const ObstacleDistance d = SignedDistanceToPolygon(box, p);
    const double h = 1e-6;
    Vec2 fd;
    for (int i = 0; i < 2; ++i) {
      Vec2 e = Vec2::Zero();
      e[i] = h;
      fd[i] = (SignedDistanceToPolygon(box, p + e).distance - SignedDistanceToPolygon(box, p - e).distance) / (2 * h);
    }
    EXPECT_TRUE(fd.isApprox(d.gradient, 1e-6)) << p.transpose();
  }
}

TEST(GeometryTest, SweptClearanceDetectsCrossingAWall) {
  ObstacleMap map;
  map.polygons.push_back(Rectangle(2, 0, 3, 1.75));
  EXPECT_LE(SweptClearance(map, Vec2(1.5, 1.0), Vec2(3.5, 1.0)), 0.0);            // straight through the block
  EXPECT_NEAR(SweptClearance(map, Vec2(1.5, 2.5), Vec2(3.5, 2.5)), 0.75, 1e-12);  // through the door
  EXPECT_TRUE(std::isinf(SweptClearance(ObstacleMap{}, Vec2(0, 0), Vec2(1, 1))));
}

TEST(GeometryTest, SegmentSegmentDistance) {
  EXPECT_DOUBLE_EQ(SegmentSegmentDistance(Vec2(0, 0), Vec2(2, 2), Vec2(0, 2), Vec2(2, 0)), 0.0);
  EXPECT_DOUBLE_EQ(SegmentSegmentDistance(Vec2(0, 0), Vec2(1, 0), Vec2(0, 1), Vec2(1, 1)), 1.0);
}

}  // namespace
}  // namespace atom
