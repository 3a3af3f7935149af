// ReconnectingPredictor: one PredictorService session at a time (clients/cpp RemotePredictor,
// every call with the connection's deadline) that survives server restarts.
//
//  - A session is opened for an agent set (ids + kinds + goals) on the first observation and
//    reopened whenever the set changes (observation_builder.h).
//  - Transient failures — UNAVAILABLE, DEADLINE_EXCEEDED, CANCELLED, ABORTED and NOT_FOUND (the
//    server lost the session: it restarted or reaped it as idle) — drop the connection and the session, wait, and retry
//    the SAME observation on a new connection and a new session: backoff 0.1 s, doubling, capped at 5 s, reset after a
//    success; retried forever (stop the bridge to give up). The new session starts from scratch: AToM's UKF θ̂ is back
//    at its prior. The caller keeps the later observations buffered and sends them in order afterwards, so none is
//    lost.
//  - A fresh Connection (channel) per attempt, so gRPC's own reconnect backoff (up to minutes)
//    never delays the retry.
//  - Other errors are returned: UNAUTHENTICATED, PERMISSION_DENIED and UNIMPLEMENTED are fatal
//    for the caller (IsFatal); anything else (INVALID_ARGUMENT, RESOURCE_EXHAUSTED: a server
//    limit that waiting may not lift, ...) concerns that one observation, and the next
//    observation tries again.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "atom/predictor.h"
#include "atom/predictors.h"
#include "clients/cpp/connection.h"
#include "clients/cpp/predictor_client.h"

namespace atom::bridge {

struct SessionSpec {
  client::ClientOptions client;
  std::string kind = "atom";
  PredictorConfig config;
  double dt = 0.4;
  int horizon = 12;
  double radius = 0.25;  // m, every agent
  absl::Duration backoff_initial = absl::Milliseconds(100);
  absl::Duration backoff_max = absl::Seconds(5);
};

// What happened during one Observe besides the prediction.
struct ObserveInfo {
  int session = 0;  // 1-based number of the session that answered (increases on reopen)
  bool new_session = false;
  bool reconnected = false;  // a transient failure happened and was recovered from
  int failed_attempts = 0;
};

bool IsTransient(const absl::Status& status);
bool IsFatal(const absl::Status& status);

class ReconnectingPredictor {
 public:
  explicit ReconnectingPredictor(SessionSpec spec);
  ~ReconnectingPredictor();

  // The prediction for `observation` of agents `ids` (kinds, goals as for the scene); blocks
  // through transient failures (see above).
  absl::StatusOr<Prediction> Observe(const std::vector<std::int64_t>& ids, const std::vector<AgentKind>& kinds,
                                     const std::vector<Vec2>& goals, const JointObservation& observation,
                                     ObserveInfo* info);

 private:
  absl::Status Open(const std::vector<std::int64_t>& ids, const std::vector<AgentKind>& kinds,
                    const std::vector<Vec2>& goals);
  void Drop();

  SessionSpec spec_;
  std::shared_ptr<client::Connection> connection_;
  std::unique_ptr<client::RemotePredictor> predictor_;
  std::vector<std::int64_t> session_ids_;
  std::vector<AgentKind> session_kinds_;
  int sessions_opened_ = 0;
};

}  // namespace atom::bridge
