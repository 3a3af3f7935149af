// The paper's scripted "evolving" human path (docs/authors-code.md §1.2), as a pure function.
//
//   base points  b_j = s + (j/(n−1))·(g − s),  j = 0..n−1
//   bump         o_j = detour·exp(−|b_j − m|²/(2σ²))·ν,  m = (s + g)/2,
//                ν = unit normal of g − s on `side` (left = +90°)
//   shift        c_j = b_j + o_j − o_0            (so c_0 = s)
//   re-sample    q_0 = s; for j = 0..n−1: while |c_j − q| ≥ v: q ← q + v·(c_j − q)/|c_j − q|, emit q
//   wait         append wait_steps copies of the last point
//
// Point k is the human's position after k control steps. Every moving step has length v
// exactly; the last moving point lies within v of the goal (the human never reaches it
// exactly). If start == goal the path is the start followed by the waiting copies.
#pragma once

#include "atom/types.h"
#include "env/scenario.h"

namespace atom::env {

struct ScriptedTrajectory {
  Path2 points;          // points[0] = start; points.size() = moving_steps + 1 + wait_steps
  int moving_steps = 0;  // number of steps of length v
};

ScriptedTrajectory GenerateScriptedPath(const Vec2& start, const Vec2& goal, const ScriptedPathParams& params);

// Length of the polyline c_0 … c_{n−1} (m; +inf if it overflows). The re-sampling emits at most
// length / v + n moving points, which validation bounds by kMaxScriptedPathSteps (a tiny v or a
// huge detour would otherwise make GenerateScriptedPath run for ever).
double ScriptedPathLength(const Vec2& start, const Vec2& goal, const ScriptedPathParams& params);
inline constexpr double kMaxScriptedPathSteps = 100000;

}  // namespace atom::env
