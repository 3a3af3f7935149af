#include "env/scripted_path.h"

#include <cmath>
#include <limits>

namespace atom::env {

ScriptedTrajectory GenerateScriptedPath(const Vec2& start, const Vec2& goal, const ScriptedPathParams& params) {
  ScriptedTrajectory out;
  out.points.push_back(start);
  const Vec2 dir = goal - start;
  const double length = dir.norm();
  if (length > 0.0 && params.v > 0.0 && params.n_base_points >= 2) {
    const Vec2 left(-dir.y() / length, dir.x() / length);
    const Vec2 normal = params.side == DetourSide::kLeft ? left : Vec2(-left);
    const Vec2 mid = 0.5 * (start + goal);
    const int n = params.n_base_points;
    const double two_sigma2 = 2.0 * params.sigma * params.sigma;
    auto offset = [&](const Vec2& b) { return params.detour * std::exp(-(b - mid).squaredNorm() / two_sigma2); };
    const double o0 = offset(start);
    Vec2 q = start;
    for (int j = 0; j < n; ++j) {
      const double t = static_cast<double>(j) / (n - 1);
      const Vec2 b = start + t * dir;
      const Vec2 c = b + (offset(b) - o0) * normal;
      while (true) {
        const Vec2 d = c - q;
        const double dist = d.norm();
        if (dist < params.v) break;
        q = q + (params.v / dist) * d;
        out.points.push_back(q);
      }
    }
  }
  out.moving_steps = static_cast<int>(out.points.size()) - 1;
  const Vec2 last = out.points.back();
  out.points.insert(out.points.end(), params.wait_steps, last);
  return out;
}

double ScriptedPathLength(const Vec2& start, const Vec2& goal, const ScriptedPathParams& params) {
  const Vec2 dir = goal - start;
  const double length = dir.norm();
  if (length == 0.0 || params.n_base_points < 2) return 0.0;
  const Vec2 left(-dir.y() / length, dir.x() / length);
  const Vec2 normal = params.side == DetourSide::kLeft ? left : Vec2(-left);
  const Vec2 mid = 0.5 * (start + goal);
  const double two_sigma2 = 2.0 * params.sigma * params.sigma;
  auto offset = [&](const Vec2& b) { return params.detour * std::exp(-(b - mid).squaredNorm() / two_sigma2); };
  const double o0 = offset(start);
  const int n = params.n_base_points;
  double total = 0.0;
  Vec2 previous = start;
  for (int j = 1; j < n; ++j) {
    const Vec2 b = start + (static_cast<double>(j) / (n - 1)) * dir;
    const Vec2 c = b + (offset(b) - o0) * normal;
    total += (c - previous).norm();
    previous = c;
  }
  return std::isfinite(total) ? total : std::numeric_limits<double>::infinity();
}

}  // namespace atom::env
