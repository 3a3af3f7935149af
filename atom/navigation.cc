#include "atom/navigation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include "atom/geometry.h"

namespace atom {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double Cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

// Does the open segment (a, b) pass through the interior of convex CCW polygon P?
bool CrossesInterior(const Polygon& polygon, const Vec2& a, const Vec2& b) {
  const auto& v = polygon.vertices;
  const size_t n = v.size();
  double t0 = 0.0, t1 = 1.0;
  const Vec2 d = b - a;
  for (size_t i = 0; i < n; ++i) {
    const Vec2 edge = v[(i + 1) % n] - v[i];
    // Inside is Cross(edge, x − v_i) > 0: f(t) = num + t·den.
    const double num = Cross(edge, a - v[i]);
    const double den = Cross(edge, d);
    if (std::abs(den) < 1e-15) {
      if (num <= 0.0) return false;  // parallel and outside (or on) this edge
      continue;
    }
    const double t = -num / den;
    if (den > 0.0) {
      t0 = std::max(t0, t);
    } else {
      t1 = std::min(t1, t);
    }
    if (t0 >= t1) return false;
  }
  return t1 - t0 > 1e-9;
}

// Does the open segment (a, b) cross the wall [c, d]? a and b strictly on opposite sides of the
// wall's line, and c and d on opposite sides of (a, b) or one of them on it: a crossing exactly at
// an end point counts, so walls chained end to end leave no gap at their joints. Touching the
// wall without crossing its line does not block.
bool CrossesWall(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const double d1 = Cross(b - a, c - a), d2 = Cross(b - a, d - a);
  const double d3 = Cross(d - c, a - c), d4 = Cross(d - c, b - c);
  const bool ab_opposite = (d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0);
  return ab_opposite && ((d1 <= 0 && d2 >= 0) || (d1 >= 0 && d2 <= 0));
}

}  // namespace

ShortestPathField::ShortestPathField(const ObstacleMap& obstacles, const Vec2& goal, double clearance)
    : obstacles_(obstacles), goal_(goal) {
  const double c = clearance * (1.0 + 1e-6) + 1e-9;  // strictly outside the clearance band's corner
  for (const Polygon& polygon : obstacles_.polygons) {
    const auto& v = polygon.vertices;
    const size_t n = v.size();
    for (size_t i = 0; i < n; ++i) {
      const Vec2 e_in = v[i] - v[(i + n - 1) % n], e_out = v[(i + 1) % n] - v[i];
      const Vec2 n_in = Vec2(e_in.y(), -e_in.x()).normalized(), n_out = Vec2(e_out.y(), -e_out.x()).normalized();
      nodes_.push_back(v[i] + c * (n_in + n_out) / (1.0 + n_in.dot(n_out)));
    }
  }
  for (const Segment& s : obstacles_.segments) {
    const Vec2 t = (s.b - s.a).norm() > 0 ? Vec2((s.b - s.a).normalized()) : Vec2(1, 0);
    const Vec2 nrm(-t.y(), t.x());
    for (const Vec2& p : {Vec2(s.a - c * t + c * nrm), Vec2(s.a - c * t - c * nrm), Vec2(s.b + c * t + c * nrm),
                          Vec2(s.b + c * t - c * nrm)}) {
      nodes_.push_back(p);
    }
  }
  // Dijkstra from the goal over the visibility graph (dense: a handful of corners).
  const size_t m = nodes_.size();
  node_distance_.assign(m, kInf);
  std::vector<bool> done(m, false);
  for (size_t i = 0; i < m; ++i) {
    if (Visible(nodes_[i], goal_, nullptr)) node_distance_[i] = (nodes_[i] - goal_).norm();
  }
  for (size_t iter = 0; iter < m; ++iter) {
    size_t best = m;
    for (size_t i = 0; i < m; ++i) {
      if (!done[i] && node_distance_[i] < kInf && (best == m || node_distance_[i] < node_distance_[best])) best = i;
    }
    if (best == m) break;
    done[best] = true;
    for (size_t j = 0; j < m; ++j) {
      if (done[j]) continue;
      const double via = node_distance_[best] + (nodes_[best] - nodes_[j]).norm();
      if (via < node_distance_[j] && Visible(nodes_[best], nodes_[j], nullptr)) node_distance_[j] = via;
    }
  }
}

bool ShortestPathField::Visible(const Vec2& a, const Vec2& b, const Vec2* ignore_containing) const {
  for (const Polygon& polygon : obstacles_.polygons) {
    if (ignore_containing && ContainsPoint(polygon, *ignore_containing)) continue;
    if (CrossesInterior(polygon, a, b)) return false;
  }
  for (const Segment& s : obstacles_.segments) {
    if (CrossesWall(a, b, s.a, s.b)) return false;
  }
  return true;
}

ShortestPathField::Query ShortestPathField::At(const Vec2& p) const {
  auto toward = [&](const Vec2& w, double rest) {
    Query q;
    const Vec2 diff = p - w;
    q.leg = diff.norm();
    q.distance = q.leg + rest;
    q.direct = rest == 0.0;
    if (q.leg > 0.0) q.gradient = diff / q.leg;
    return q;
  };
  if (nodes_.empty() || Visible(p, goal_, &p)) return toward(goal_, 0.0);
  // The first visible corner in order of path length through it is the minimiser.
  double best = kInf;
  int best_node = -1;
  for (size_t i = 0; i < nodes_.size(); ++i) {
    const double through = (p - nodes_[i]).norm() + node_distance_[i];
    if (through < best && Visible(p, nodes_[i], &p)) {
      best = through;
      best_node = static_cast<int>(i);
    }
  }
  if (best_node < 0) return toward(goal_, 0.0);
  return toward(nodes_[best_node], node_distance_[best_node]);
}

}  // namespace atom
