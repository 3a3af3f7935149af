// RunBridge: the per-frame loop of bridge.h and its stderr notes on sessions and reconnects.
#include "clients/bridge/bridge.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "clients/bridge/log.h"

namespace atom::bridge {

absl::Status RunBridge(const BridgeOptions& options, FrameQueue* queue, OutputWriter* out) {
  ObservationBuilder builder(options.selection);
  ReconnectingPredictor predictor(options.session);
  BuiltObservation built;
  SourceFrame frame;
  for (std::int64_t step = 0; (options.max_steps == 0 || step < options.max_steps) && queue->Pop(&frame); ++step) {
    builder.Build(frame, &built);
    if (!built.skip_reason.empty()) {
      out->Skipped(step, frame.time, built.skip_reason);
    } else {
      ObserveInfo info;
      absl::StatusOr<Prediction> prediction =
          predictor.Observe(built.ids, built.kinds, built.goals, built.observation, &info);
      if (!prediction.ok()) {
        if (IsFatal(prediction.status())) {
          return absl::Status(prediction.status().code(),
                              absl::StrCat("step ", step, " (t=", frame.time, "): ", prediction.status().message()));
        }
        LogLine(absl::StrFormat("step %d (t=%g): %s", step, frame.time, prediction.status().ToString()));
        out->Error(step, frame.time, prediction.status().ToString());
      } else {
        if (info.reconnected) {
          LogLine(absl::StrFormat(
              "reconnected to %s after %d failed attempt(s): session %d is a new session, so the predictor's state "
              "restarts (AToM's UKF θ̂ is back at its prior); %d buffered observation(s) follow in order",
              options.session.client.address, info.failed_attempts, info.session, queue->size()));
        }
        if (info.new_session) {
          LogLine(absl::StrFormat("step %d (t=%g): session %d (%s) opened for agents %s", step, frame.time,
                                  info.session, options.session.kind, absl::StrJoin(built.ids, ",")));
        }
        out->Prediction(step, info.session, built.ids, built.kinds, built.observation, *prediction,
                        options.session.horizon);
      }
    }
    if (!out->ok()) return absl::DataLossError(absl::StrCat("step ", step, ": cannot write the output"));
  }
  return absl::OkStatus();
}

}  // namespace atom::bridge
