// PredictorService (proto/atom/v1/predictor.proto): prediction sessions over gRPC.
//
// Lifecycle of a session: CreateSession (validated scene + config → atom::MakePredictor,
// registered under a fresh id, its estimated memory reserved against
// ServerOptions::max_session_bytes) → Observe/ObserveStream (serialised per id; the
// predictor's state, e.g. AToM's θ̂, lives only in that session) → CloseSession, or reclaimed
// by the idle reaper, or dropped at shutdown. Each transition writes one JSON log line.
// Threading: see server/service_core.h; solves run on the worker pool, never on a reactor.
//
// Deadlines. Each Observe's work runs under one atom::Interrupt (atom/interrupt.h) that every
// game solve of it checks between iterations, on every thread of the session:
//  - its deadline is --max-observe-seconds after a worker starts the call (waiting in the queue
//    or for the session's previous call does not count; the client's own deadline covers
//    that). At the deadline the Observe still answers OK, within about one solver iteration:
//    the belief update is skipped if it was not done (θ̂ unchanged) and the prediction is the
//    best iterate so far, with solver.status "max_time" and a solver.message that names the
//    budget and how far the work got. A robot gets a flagged prediction in bounded time; a
//    client that prefers an error sets its own gRPC deadline.
//  - its cancellation is the call's (client deadline, disconnect: CANCELLED) or the server's
//    shutdown (ServerCore::stopping: UNAVAILABLE, "server shutting down", so that the exit
//    takes one iteration, not the solve). Only game predictors (atom, game_static) stop: cv and
//    sf Observes take microseconds and finish within the grace like every other call. A cancelled Observe leaves the
//    session as before the call (θ̂, P, previous observation, step, sequence; only a begin_round request has begun its
//    round, which its retry repeats harmlessly): a retry is safe.
// Admission. CreateSession computes the session's per-Observe cost (atom/cost_model.h) and
// refuses a game session (RESOURCE_EXHAUSTED) whose cheapest possible Observe — every game
// solve converging in one iteration — is estimated above kRefuseFactor × --max-observe-seconds:
// such a session could only ever answer cut-short predictions. Below that the deadline decides.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "atom/cost_model.h"
#include "atom/predictor.h"
#include "atom/v1/predictor.grpc.pb.h"
#include "server/registry.h"
#include "server/request_ids.h"
#include "server/service_core.h"

namespace atom::server {

class PredictorServiceImpl final : public CheckedStreams<v1::PredictorService::CallbackService> {
 public:
  explicit PredictorServiceImpl(ServerCore& core);

  grpc::ServerUnaryReactor* ListPredictors(grpc::CallbackServerContext* context,
                                           const v1::ListPredictorsRequest* request,
                                           v1::ListPredictorsResponse* response) override;
  grpc::ServerUnaryReactor* CreateSession(grpc::CallbackServerContext* context, const v1::CreateSessionRequest* request,
                                          v1::CreateSessionResponse* response) override;
  grpc::ServerUnaryReactor* Observe(grpc::CallbackServerContext* context, const v1::ObserveRequest* request,
                                    v1::ObserveResponse* response) override;
  // Served raw (see StreamReactor), in place of the generated typed handler.
  RawBidiReactor* OpenObserveStream(grpc::CallbackServerContext* context);
  grpc::ServerUnaryReactor* CloseSession(grpc::CallbackServerContext* context, const v1::CloseSessionRequest* request,
                                         v1::CloseSessionResponse* response) override;

  // What EnvService.Render draws of a session: a copy of its last prediction, taken under the
  // session's lock (a concurrent Observe is wholly before or after it; the caller holds no
  // other lock). INVALID_ARGUMENT for an empty id, NOT_FOUND for an unknown or closed one.
  struct PredictionSnapshot {
    std::string kind;
    int num_agents = 0;
    std::optional<Prediction> prediction;  // none before the session's first Observe
  };
  absl::StatusOr<PredictionSnapshot> LastPrediction(std::string_view session_id);

  // Scheduling. The seconds one Observe on request.session_id is estimated to hold a worker:
  // min(the cost model's worst case, --max-observe-seconds + one solver iteration of each of
  // the update and the prediction) for atom/game_static sessions; 0 for cv and sf (microseconds)
  // and for an empty or unknown id (the call fails fast). Estimates are for the reference VM
  // (atom/cost_model.h): within ×0.2…×1.7 per iteration, while the iteration counts between
  // the bounds depend on the scene. Takes only the session table's mutex, briefly, never a
  // session's: callable on a reactor thread.
  double EstimateObserveSeconds(const v1::ObserveRequest& request);
  // Observes estimated above this hold a worker long enough to belong in a separate lane.
  static constexpr double kHeavySeconds = 0.05;
  bool IsHeavyObserve(const v1::ObserveRequest& request) { return EstimateObserveSeconds(request) > kHeavySeconds; }
  // CreateSession refuses sessions whose least Observe cost exceeds this × --max-observe-seconds.
  static constexpr double kRefuseFactor = 3.0;

  int size() const { return sessions_.size(); }
  std::int64_t reserved_bytes() const { return reserved_bytes_.load(); }
  void ReclaimIdle(std::int64_t timeout_ns);
  void CloseAll();

 private:
  struct SessionState {
    std::unique_ptr<Predictor> predictor;
    std::string kind;
    std::int64_t bytes = 0;  // reserved against the memory budget; constant
    std::uint64_t sequence = 0;
    std::optional<Prediction> last_prediction{};  // of the last successful Observe (Render)
    double observe_seconds = 0.0;                 // EstimateObserveSeconds; constant, readable without the lock
    std::string peer{};                           // PeerKey of the creator (--max-sessions-per-peer)
    std::string request_id{};                     // CreateSession's, forgotten when the session closes
  };
  using Entry = Registry<SessionState>::Entry;

  absl::Status DoCreate(const grpc::CallbackServerContext* context, const v1::CreateSessionRequest& request,
                        v1::CreateSessionResponse* response);
  absl::Status DoObserve(const v1::ObserveRequest& request, v1::ObserveResponse* response,
                         std::chrono::steady_clock::time_point received, const grpc::CallbackServerContext* context);
  absl::Status DoClose(const v1::CloseSessionRequest& request, v1::CloseSessionResponse* response);
  bool Reserve(std::int64_t bytes);
  void Released(const Entry& entry, std::string_view event, std::string_view reason);

  ServerCore& core_;
  Registry<SessionState> sessions_;
  std::atomic<std::int64_t> reserved_bytes_{0};
  PeerQuota per_peer_;
  RequestIds<v1::CreateSessionResponse> create_ids_;
};

}  // namespace atom::server
