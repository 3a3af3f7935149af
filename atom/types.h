// Plain value types shared by every module of atom/ (and by env/, server/, clients/).
//
// Frames and units: one fixed 2-D world frame, metres, seconds, m/s. Agents are indexed
// 0..N-1 in the order of the scenario; index conventions for trajectories are stated where
// they are declared (knot 0 is always "now").
//
// The value types here and in env/ compare with a defaulted operator==: field by field and
// exact (doubles with ==), the equality the parity tests between in-process and remote runs ask.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace atom {

using Vec2 = Eigen::Vector2d;

enum class AgentKind : std::uint8_t { kRobot = 0, kHuman = 1 };

std::string_view AgentKindName(AgentKind kind);

// θ of one agent: what the game predictors estimate (AToM) or fix (game_static), and what a
// scenario states as the humans' prior belief (predictor.proto / scenario.proto BehaviourParams).
struct BehaviourParams {
  double v_max = 0.8;               // speed limit, m/s
  double preferred_distance = 2.0;  // preferred distance to every other agent, m

  bool operator==(const BehaviourParams&) const = default;
};

// Kinematic state of one agent as observed: position and velocity in the world frame.
struct AgentState {
  Vec2 position = Vec2::Zero();
  Vec2 velocity = Vec2::Zero();

  bool operator==(const AgentState&) const = default;
};

// A static line segment (a wall edge).
struct Segment {
  Vec2 a = Vec2::Zero();
  Vec2 b = Vec2::Zero();

  bool operator==(const Segment&) const = default;
};

// A static convex polygon, vertices counter-clockwise (a wall block or an obstacle).
struct Polygon {
  std::vector<Vec2> vertices;

  bool operator==(const Polygon&) const = default;
};

// Everything static in the world that agents must keep away from.
struct ObstacleMap {
  std::vector<Polygon> polygons;
  std::vector<Segment> segments;

  bool empty() const { return polygons.empty() && segments.empty(); }

  bool operator==(const ObstacleMap&) const = default;
};

// A 2-D polyline in time: point k is the position at time t0 + k*dt.
using Path2 = std::vector<Vec2>;

}  // namespace atom
