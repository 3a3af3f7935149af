// What every atom-bridge source produces: one frame of tracked agents at a time t (seconds),
// in the order of the source. A frame's velocity is given only when the source has one (CSV
// `vx,vy`, JSON `vx`/`vy`); otherwise the observation builder estimates it.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "atom/types.h"

namespace atom::bridge {

struct TrackedAgent {
  std::int64_t id = 0;
  Vec2 position = Vec2::Zero();
  std::optional<Vec2> velocity;
};

struct SourceFrame {
  double time = 0.0;                 // seconds, strictly increasing over a source
  int line = 0;                      // 1-based line of the source where the frame starts (for messages)
  std::vector<TrackedAgent> agents;  // an id at most once
};

}  // namespace atom::bridge
