// Shortest-path distance to a goal around static obstacles: the goal term of the game uses it
// so that an agent behind a wall is pulled towards the way around it (through the door), not
// into the wall. With straight-line attraction the signed-distance push of a wall face has no
// component towards a gap, and the game's equilibria park agents against the wall (measured on
// `doorway`: both agents stuck at x ≈ 1.65, a saddle the Nash check rejects). The authors
// avoided this with hand-placed per-agent half-plane walls (docs/authors-code.md §1.2).
//
// Visibility graph. Every convex polygon's corners are pushed out by the clearance c along the
// bisector of their edge normals (mitred offset corners); a wall segment contributes the four
// corners of its c-inflated box. Two points see each other if the segment between them crosses
// no obstacle's interior (polygons: Cyrus–Beck clipping; segments: a crossing, end points included).
// Dijkstra from the goal gives every corner its distance D(v) to the goal once, at construction.
//   D(p) = ‖p − g‖                          if g is visible from p,
//          min_{v visible} ‖p − v‖ + D(v)    otherwise,
// so ∇D = (p − w)/‖p − w‖ with w the first waypoint (g or the minimising v), and the curvature
// of D is that of ‖p − w‖: (I − ∇D∇Dᵀ)/‖p − w‖. D is continuous and C¹ across visibility
// switches (p, w and the next waypoint are collinear there). An obstacle that contains p is
// ignored for visibility from p; if nothing is visible the Euclidean distance is returned.
#pragma once

#include <vector>

#include "atom/types.h"

namespace atom {

class ShortestPathField {
 public:
  ShortestPathField(const ObstacleMap& obstacles, const Vec2& goal, double clearance);

  struct Query {
    double distance = 0.0;         // D(p)
    Vec2 gradient = Vec2::Zero();  // ∇D(p), unit length (zero at the goal)
    double leg = 0.0;              // ‖p − w‖: distance to the first waypoint
    bool direct = true;            // the first waypoint is the goal (D = leg)
  };
  Query At(const Vec2& p) const;

  const std::vector<Vec2>& waypoints() const { return nodes_; }
  // D(v) of every waypoint (+inf where the goal is unreachable).
  const std::vector<double>& waypoint_distances() const { return node_distance_; }

 private:
  bool Visible(const Vec2& a, const Vec2& b, const Vec2* ignore_containing) const;

  ObstacleMap obstacles_;
  Vec2 goal_;
  std::vector<Vec2> nodes_;
  std::vector<double> node_distance_;
};

}  // namespace atom
