// The bridge loop: frames from the queue (filled by the reader thread) → observation builder →
// predictor session (reconnecting) → one output line per frame, strictly in source order.
// A frame is taken off the queue only after the previous one has its line, so frames that
// arrive while the server is down wait in the queue and are sent, in order, once a new session
// is up.
#pragma once

#include <cstdint>

#include "absl/status/status.h"
#include "clients/bridge/frame_queue.h"
#include "clients/bridge/observation_builder.h"
#include "clients/bridge/output.h"
#include "clients/bridge/reconnecting_predictor.h"

namespace atom::bridge {

struct BridgeOptions {
  SessionSpec session;
  SelectionSpec selection;
  std::int64_t max_steps = 0;  // frames to process at most; 0: all
};

// Runs until the queue is closed and drained (or max_steps frames are done). Returns a fatal
// error (authentication, a service the server lacks, unwritable output); everything else is
// reported per frame and the loop goes on.
absl::Status RunBridge(const BridgeOptions& options, FrameQueue* queue, OutputWriter* out);

}  // namespace atom::bridge
