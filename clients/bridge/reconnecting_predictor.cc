// ReconnectingPredictor: session (re)creation and the retry loop with exponential backoff.
#include "clients/bridge/reconnecting_predictor.h"

#include <algorithm>
#include <thread>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "clients/bridge/log.h"

namespace atom::bridge {

bool IsTransient(const absl::Status& status) {
  switch (status.code()) {
    case absl::StatusCode::kUnavailable:
    case absl::StatusCode::kDeadlineExceeded:
    case absl::StatusCode::kCancelled:
    case absl::StatusCode::kAborted:
    case absl::StatusCode::kNotFound:
      return true;
    default:
      return false;
  }
}

bool IsFatal(const absl::Status& status) {
  return status.code() == absl::StatusCode::kUnauthenticated || status.code() == absl::StatusCode::kPermissionDenied ||
         status.code() == absl::StatusCode::kUnimplemented;
}

ReconnectingPredictor::ReconnectingPredictor(SessionSpec spec) : spec_(std::move(spec)) {}

ReconnectingPredictor::~ReconnectingPredictor() = default;  // RemotePredictor closes its session

void ReconnectingPredictor::Drop() {
  predictor_.reset();
  connection_.reset();
  session_ids_.clear();
  session_kinds_.clear();
}

absl::Status ReconnectingPredictor::Open(const std::vector<std::int64_t>& ids, const std::vector<AgentKind>& kinds,
                                         const std::vector<Vec2>& goals) {
  predictor_.reset();  // closes the previous session (if the server is still there)
  if (connection_ == nullptr) {
    absl::StatusOr<std::shared_ptr<client::Connection>> connection = client::Connection::Create(spec_.client);
    if (!connection.ok()) return connection.status();
    connection_ = *std::move(connection);
  }
  SceneSpec scene;
  scene.kinds = kinds;
  scene.goals = goals;
  scene.radii.assign(kinds.size(), spec_.radius);
  scene.dt = spec_.dt;
  scene.horizon = spec_.horizon;
  absl::StatusOr<std::unique_ptr<client::RemotePredictor>> predictor =
      client::RemotePredictor::Create(connection_, spec_.kind, scene, spec_.config,
                                      {.stream = true, .close_on_destroy = true, .client_label = "atom-bridge"});
  if (!predictor.ok()) return predictor.status();
  predictor_ = *std::move(predictor);
  session_ids_ = ids;
  session_kinds_ = kinds;
  ++sessions_opened_;
  return absl::OkStatus();
}

absl::StatusOr<Prediction> ReconnectingPredictor::Observe(const std::vector<std::int64_t>& ids,
                                                          const std::vector<AgentKind>& kinds,
                                                          const std::vector<Vec2>& goals,
                                                          const JointObservation& observation, ObserveInfo* info) {
  *info = ObserveInfo{};
  absl::Duration backoff = spec_.backoff_initial;
  for (;;) {
    absl::Status status;
    if (predictor_ == nullptr || ids != session_ids_ || kinds != session_kinds_) {
      status = Open(ids, kinds, goals);
      if (status.ok()) info->new_session = true;
    }
    if (status.ok()) {
      absl::StatusOr<Prediction> prediction = predictor_->Observe(observation);
      if (prediction.ok()) {
        info->session = sessions_opened_;
        info->reconnected = info->failed_attempts > 0;
        return prediction;
      }
      status = prediction.status();
    }
    if (!IsTransient(status)) return status;
    ++info->failed_attempts;
    LogLine(absl::StrFormat("t=%g: %s; retrying in %s on a new connection and session", observation.time,
                            status.ToString(), absl::FormatDuration(backoff)));
    Drop();
    std::this_thread::sleep_for(absl::ToChronoNanoseconds(backoff));
    backoff = std::min(2 * backoff, spec_.backoff_max);
  }
}

}  // namespace atom::bridge
