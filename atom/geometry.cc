#include "atom/geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace atom {
namespace {

double Cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

bool SegmentsIntersect(const Vec2& a0, const Vec2& a1, const Vec2& b0, const Vec2& b1) {
  const double d1 = Cross(a1 - a0, b0 - a0);
  const double d2 = Cross(a1 - a0, b1 - a0);
  const double d3 = Cross(b1 - b0, a0 - b0);
  const double d4 = Cross(b1 - b0, a1 - b0);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0)) && d1 != 0 && d2 != 0 && d3 != 0 && d4 != 0;
}

}  // namespace

Vec2 ClosestPointOnSegment(const Segment& s, const Vec2& p) {
  const Vec2 ab = s.b - s.a;
  const double len2 = ab.squaredNorm();
  if (len2 <= 0.0) return s.a;
  const double t = std::clamp((p - s.a).dot(ab) / len2, 0.0, 1.0);
  return s.a + t * ab;
}

ObstacleDistance DistanceToSegment(const Segment& s, const Vec2& p) {
  ObstacleDistance out;
  out.closest = ClosestPointOnSegment(s, p);
  const Vec2 diff = p - out.closest;
  out.distance = diff.norm();
  if (out.distance > 0.0) {
    out.gradient = diff / out.distance;
  } else {  // on the segment: the normal is one valid sub-gradient
    const Vec2 ab = s.b - s.a;
    out.gradient = ab.norm() > 0.0 ? Vec2(-ab.y(), ab.x()).normalized() : Vec2(1.0, 0.0);
  }
  return out;
}

bool IsConvexCcw(const Polygon& polygon) {
  const auto& v = polygon.vertices;
  const size_t n = v.size();
  if (n < 3) return false;
  for (size_t i = 0; i < n; ++i) {
    const Vec2& a = v[i];
    const Vec2& b = v[(i + 1) % n];
    const Vec2& c = v[(i + 2) % n];
    if (Cross(b - a, c - b) <= 0.0) return false;
  }
  return true;
}

bool ContainsPoint(const Polygon& polygon, const Vec2& p) {
  const auto& v = polygon.vertices;
  const size_t n = v.size();
  for (size_t i = 0; i < n; ++i) {
    if (Cross(v[(i + 1) % n] - v[i], p - v[i]) < 0.0) return false;
  }
  return n >= 3;
}

ObstacleDistance SignedDistanceToPolygon(const Polygon& polygon, const Vec2& p) {
  const auto& v = polygon.vertices;
  const size_t n = v.size();
  ObstacleDistance best;
  best.distance = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < n; ++i) {
    const ObstacleDistance d = DistanceToSegment({v[i], v[(i + 1) % n]}, p);
    if (d.distance < best.distance) best = d;
  }
  if (ContainsPoint(polygon, p)) {
    best.distance = -best.distance;
    best.gradient = -best.gradient;
  }
  return best;
}

std::optional<ObstacleDistance> NearestObstacle(const ObstacleMap& map, const Vec2& p) {
  std::optional<ObstacleDistance> best;
  for (const Polygon& polygon : map.polygons) {
    const ObstacleDistance d = SignedDistanceToPolygon(polygon, p);
    if (!best || d.distance < best->distance) best = d;
  }
  for (const Segment& segment : map.segments) {
    const ObstacleDistance d = DistanceToSegment(segment, p);
    if (!best || d.distance < best->distance) best = d;
  }
  return best;
}

double SegmentSegmentDistance(const Vec2& a0, const Vec2& a1, const Vec2& b0, const Vec2& b1) {
  if (SegmentsIntersect(a0, a1, b0, b1)) return 0.0;
  return std::min({DistanceToSegment({b0, b1}, a0).distance, DistanceToSegment({b0, b1}, a1).distance,
                   DistanceToSegment({a0, a1}, b0).distance, DistanceToSegment({a0, a1}, b1).distance});
}

double SweptClearance(const ObstacleMap& map, const Vec2& p0, const Vec2& p1) {
  double clearance = std::numeric_limits<double>::infinity();
  for (const Polygon& polygon : map.polygons) {
    if (ContainsPoint(polygon, p0) || ContainsPoint(polygon, p1)) {
      clearance = std::min(
          {clearance, SignedDistanceToPolygon(polygon, p0).distance, SignedDistanceToPolygon(polygon, p1).distance});
      continue;
    }
    const auto& v = polygon.vertices;
    for (size_t i = 0; i < v.size(); ++i) {
      clearance = std::min(clearance, SegmentSegmentDistance(p0, p1, v[i], v[(i + 1) % v.size()]));
    }
  }
  for (const Segment& s : map.segments) {
    clearance = std::min(clearance, SegmentSegmentDistance(p0, p1, s.a, s.b));
  }
  return clearance;
}

Polygon Rectangle(double x0, double y0, double x1, double y1) {
  return Polygon{{Vec2(x0, y0), Vec2(x1, y0), Vec2(x1, y1), Vec2(x0, y1)}};
}

}  // namespace atom
