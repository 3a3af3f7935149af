// The JSON-lines schema of a live tracker feeding atom-bridge on stdin: one frame per line,
//
//   {"t": 12.4, "agents": [{"id": 3, "x": 1.25, "y": -0.5, "vx": 0.9, "vy": 0.0}, ...]}
//
//   t        seconds (any origin), a finite number, strictly greater than the previous frame's t
//   agents   array (may be empty) of objects:
//     id     integer (an integral number: 3 or 3.0), unique within the line
//     x, y   metres, world frame, finite
//     vx, vy m/s, optional, both or neither (without them the bridge estimates the velocity)
// Other keys are ignored. Blank lines are skipped silently.
#pragma once

#include <optional>
#include <string_view>

#include "absl/status/statusor.h"
#include "clients/bridge/frame.h"

namespace atom::bridge {

// Parses one line; InvalidArgument naming the field and the reason. `previous_time` is the t
// of the last accepted frame (t must be greater).
absl::StatusOr<SourceFrame> ParseJsonFrame(std::string_view line, std::optional<double> previous_time);

}  // namespace atom::bridge
