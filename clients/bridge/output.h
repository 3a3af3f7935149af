// atom-bridge's output: exactly one JSON object per line per source frame ("step"), flushed at
// once (a consumer can read it live). Three shapes, told apart by their keys:
//
//  prediction {"step": k, "t": t, "session": n, "predictor": "cv",
//              "agents": [{"id": 3, "kind": "human", "x":.., "y":.., "vx":.., "vy":..,
//                          "trajectory": [[x, y], ...],   // horizon points: t + dt, ..., t + H·dt
//                          "theta": [v_max, d]},          // game predictors only
//                         ...],                           // ascending id
//              "theta_cov": [[..], ..],                    // 2N×2N, agent-major; game predictors only
//              "solver": {"status": "converged", "iterations": 7, "residual": .., "message": ""}
//                        // null for predictors without a game solve (cv, sf)
//              "wall_time_s": ..}
//  skipped    {"step": k, "t": t, "skipped": "why this frame gives no prediction"}
//  error      {"step": k, "t": t, "error": "the server's error for this observation"}
//
// k counts source frames from 0; "session" numbers the predictor sessions from 1 — a new number
// means the predictor's state (AToM's θ̂) restarted: the agent set changed or the bridge
// reconnected after a server failure. x, y, vx, vy are what the predictor was given.
#pragma once

#include <cstdint>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "atom/predictor.h"

namespace atom::bridge {

class OutputWriter {
 public:
  OutputWriter(std::ostream* out, std::string predictor) : out_(out), predictor_(std::move(predictor)) {}

  void Prediction(std::int64_t step, int session, const std::vector<std::int64_t>& ids,
                  const std::vector<AgentKind>& kinds, const JointObservation& observation,
                  const atom::Prediction& prediction, int horizon);
  void Skipped(std::int64_t step, double time, std::string_view reason);
  void Error(std::int64_t step, double time, std::string_view message);
  // false once a write failed (e.g. a closed pipe).
  bool ok() const { return out_->good(); }

 private:
  void Write(const std::string& line);

  std::ostream* out_;
  std::string predictor_;
  std::string line_;
};

}  // namespace atom::bridge
