// Planar geometry for obstacles: closest points and signed distances to segments and convex
// polygons, and segment-vs-obstacle tests.
//
// Signed distance d(p) to a convex polygon: +distance to the boundary outside, -distance to
// the boundary inside. gradient = ∂d/∂p, a unit vector (away from the obstacle) wherever d is
// differentiable; at the rare non-differentiable points one valid sub-gradient is returned.
#pragma once

#include <optional>

#include "atom/types.h"

namespace atom {

struct ObstacleDistance {
  double distance = 0.0;         // signed: negative inside a polygon
  Vec2 gradient = Vec2::Zero();  // ∂distance/∂p, unit length
  Vec2 closest = Vec2::Zero();   // closest boundary point
};

Vec2 ClosestPointOnSegment(const Segment& segment, const Vec2& p);
ObstacleDistance DistanceToSegment(const Segment& segment, const Vec2& p);

// Polygon must be convex with >= 3 counter-clockwise vertices (see IsConvexCcw).
ObstacleDistance SignedDistanceToPolygon(const Polygon& polygon, const Vec2& p);
bool IsConvexCcw(const Polygon& polygon);
bool ContainsPoint(const Polygon& polygon, const Vec2& p);

// Nearest obstacle of the map (smallest signed distance); nullopt if the map is empty.
std::optional<ObstacleDistance> NearestObstacle(const ObstacleMap& map, const Vec2& p);

// Shortest distance between segments [a0,a1] and [b0,b1] (0 if they intersect).
double SegmentSegmentDistance(const Vec2& a0, const Vec2& a1, const Vec2& b0, const Vec2& b1);

// Smallest clearance between the swept segment [p0,p1] and any obstacle of the map
// (negative if it enters a polygon; +inf for an empty map).
double SweptClearance(const ObstacleMap& map, const Vec2& p0, const Vec2& p1);

// Axis-aligned rectangle [x0,x1]×[y0,y1] as a CCW polygon.
Polygon Rectangle(double x0, double y0, double x1, double y1);

}  // namespace atom
