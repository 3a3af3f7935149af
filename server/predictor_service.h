// PredictorService (proto/atom/v1/predictor.proto): prediction sessions over gRPC.
//
// Lifecycle of a session: CreateSession (validated scene + config → atom::MakePredictor,
// registered under a fresh id, its estimated memory reserved against
// ServerOptions::max_session_bytes) → Observe/ObserveStream (serialised per id; the
// predictor's state, e.g. AToM's θ̂, lives only in that session) → CloseSession, or reclaimed
// by the idle reaper, or dropped at shutdown. Each transition writes one JSON log line.
// Threading: see server/service_core.h; solves run on the worker pool, never on a reactor.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "atom/predictor.h"
#include "atom/v1/predictor.grpc.pb.h"
#include "server/registry.h"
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
  };
  using Entry = Registry<SessionState>::Entry;

  absl::Status DoCreate(const grpc::CallbackServerContext* context, const v1::CreateSessionRequest& request,
                        v1::CreateSessionResponse* response);
  absl::Status DoObserve(const v1::ObserveRequest& request, v1::ObserveResponse* response,
                         std::chrono::steady_clock::time_point received);
  absl::Status DoClose(const v1::CloseSessionRequest& request, v1::CloseSessionResponse* response);
  bool Reserve(std::int64_t bytes);
  void Released(const Entry& entry, std::string_view event, std::string_view reason);

  ServerCore& core_;
  Registry<SessionState> sessions_;
  std::atomic<std::int64_t> reserved_bytes_{0};
};

}  // namespace atom::server
