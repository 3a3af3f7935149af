// Go-to-goal robot actions for a whole VectorEnv batch (the vector benchmarks' driver): each
// env's robot heads for its goal at min(vmax, distance) m/s, read from the flat observations.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "env/vector_env.h"

namespace atom::bench {

inline void GoToGoalActions(const env::VectorBatch& b, int robot, double vmax, std::vector<double>* actions) {
  const int o = env::ObsAgentOffset(robot);
  actions->resize(2 * static_cast<size_t>(b.num_envs));
  for (int i = 0; i < b.num_envs; ++i) {
    const float* row = b.observations.data() + static_cast<std::ptrdiff_t>(i) * b.observation_size;
    const double dx = row[o + 4] - row[o + 0], dy = row[o + 5] - row[o + 1];
    const double d = std::max(1e-9, std::hypot(dx, dy));
    (*actions)[2 * i] = dx / d * std::min(vmax, d);
    (*actions)[2 * i + 1] = dy / d * std::min(vmax, d);
  }
}

}  // namespace atom::bench
