#include "server/predictor_service.h"

#include <algorithm>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "atom/predictors.h"

namespace atom::server {

PredictorServiceImpl::PredictorServiceImpl(ServerCore& core)
    : core_(core), sessions_("session", "session_id", core.options.max_sessions) {}

grpc::ServerUnaryReactor* PredictorServiceImpl::ListPredictors(grpc::CallbackServerContext* context,
                                                               const v1::ListPredictorsRequest* request,
                                                               v1::ListPredictorsResponse* response) {
  return RunUnary(core_, context, "PredictorService/ListPredictors", [response] {
    for (const std::string& kind : PredictorKinds()) response->add_kinds(kind);
    return absl::OkStatus();
  });
}

grpc::ServerUnaryReactor* PredictorServiceImpl::CreateSession(grpc::CallbackServerContext* context,
                                                              const v1::CreateSessionRequest* request,
                                                              v1::CreateSessionResponse* response) {
  return RunUnary(core_, context, "PredictorService/CreateSession",
                  [this, context, request, response] { return DoCreate(context, *request, response); });
}

grpc::ServerUnaryReactor* PredictorServiceImpl::Observe(grpc::CallbackServerContext* context,
                                                        const v1::ObserveRequest* request,
                                                        v1::ObserveResponse* response) {
  const auto received = std::chrono::steady_clock::now();
  return RunUnary(core_, context, "PredictorService/Observe",
                  [this, request, response, received] { return DoObserve(*request, response, received); });
}

grpc::ServerBidiReactor<v1::ObserveRequest, v1::ObserveResponse>* PredictorServiceImpl::ObserveStream(
    grpc::CallbackServerContext* context) {
  return new StreamReactor<v1::ObserveRequest, v1::ObserveResponse>(
      core_, context, "PredictorService/ObserveStream",
      [this](const v1::ObserveRequest& request, v1::ObserveResponse* response,
             std::chrono::steady_clock::time_point received) { return DoObserve(request, response, received); });
}

grpc::ServerUnaryReactor* PredictorServiceImpl::CloseSession(grpc::CallbackServerContext* context,
                                                             const v1::CloseSessionRequest* request,
                                                             v1::CloseSessionResponse* response) {
  return RunUnary(core_, context, "PredictorService/CloseSession",
                  [this, request, response] { return DoClose(*request, response); });
}

bool PredictorServiceImpl::Reserve(std::int64_t bytes) {
  std::int64_t current = reserved_bytes_.load();
  do {
    if (current + bytes > core_.options.max_session_bytes) return false;
  } while (!reserved_bytes_.compare_exchange_weak(current, current + bytes));
  return true;
}

absl::Status PredictorServiceImpl::DoCreate(const grpc::CallbackServerContext* context,
                                            const v1::CreateSessionRequest& request,
                                            v1::CreateSessionResponse* response) {
  if (absl::Status s = CheckFinite(request); !s.ok()) return s;
  if (absl::Status s = CheckLabel("client_label", request.client_label(), core_.limits); !s.ok()) return s;
  const std::vector<std::string>& kinds = PredictorKinds();
  if (std::find(kinds.begin(), kinds.end(), request.predictor()) == kinds.end()) {
    std::string shown = request.predictor().substr(0, 80);
    for (char& c : shown) {
      if (c < 0x20 || c >= 0x7f) c = '?';
    }
    return absl::InvalidArgumentError(
        absl::StrCat("predictor: unknown kind '", shown, "' (available: ", absl::StrJoin(kinds, ", "), ")"));
  }
  if (absl::Status s = sessions_.CheckCapacity(); !s.ok()) return s;
  absl::StatusOr<SceneSpec> scene = SceneFromProto(request.scene());
  if (!scene.ok()) return scene.status();
  absl::StatusOr<PredictorConfig> config = PredictorConfigFromProto(request.config(), *scene, core_.limits, &request.scene());
  if (!config.ok()) return config.status();
  const bool game = request.predictor() == "atom" || request.predictor() == "game_static";
  if (game && core_.options.max_observe_seconds > 0.0) {
    // Solves per Observe: the UKF's 2L+1 sigma points (L = 2N) plus the prediction.
    const int solves = (request.predictor() == "atom" ? 4 * scene->num_agents() + 1 : 0) + 1;
    const double cap = core_.options.max_observe_seconds / solves;
    double& budget = config->atom.solver.max_time_s;
    if (budget == 0.0 || budget > cap) budget = cap;
  }
  const std::int64_t bytes = EstimateSessionBytes(request.predictor(), *scene, *config);
  if (!Reserve(bytes)) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "the session would need about %.1f MB and the server's sessions already hold %.1f of %.1f MB "
        "(fewer agents, a shorter horizon or fewer threads need less; close idle sessions)",
        bytes / 1e6, reserved_bytes_.load() / 1e6, core_.options.max_session_bytes / 1e6));
  }
  absl::StatusOr<std::unique_ptr<Predictor>> predictor = MakePredictor(request.predictor(), *scene, *config);
  if (!predictor.ok()) {
    reserved_bytes_.fetch_sub(bytes);
    return predictor.status();
  }
  SessionState state{*std::move(predictor), request.predictor(), bytes};
  absl::StatusOr<Registry<SessionState>::EntryPtr> entry = sessions_.Add(std::move(state), request.client_label());
  if (!entry.ok()) {
    reserved_bytes_.fetch_sub(bytes);
    return entry.status();
  }
  const int theta_size = game ? 2 * scene->num_agents() : 0;
  response->set_session_id((*entry)->id);
  response->set_predictor(request.predictor());
  response->set_num_agents(static_cast<std::uint32_t>(scene->num_agents()));
  response->set_horizon(static_cast<std::uint32_t>(scene->horizon));
  response->set_theta_size(static_cast<std::uint32_t>(theta_size));
  core_.log.Info("session_created", {{"session_id", (*entry)->id},
                                     {"predictor", request.predictor()},
                                     {"agents", static_cast<std::int64_t>(scene->num_agents())},
                                     {"horizon", static_cast<std::int64_t>(scene->horizon)},
                                     {"reserved_mb", bytes / 1e6},
                                     {"label", request.client_label()},
                                     {"peer", context->peer()},
                                     {"open_sessions", static_cast<std::int64_t>(sessions_.size())}});
  return absl::OkStatus();
}

absl::Status PredictorServiceImpl::DoObserve(const v1::ObserveRequest& request, v1::ObserveResponse* response,
                                             std::chrono::steady_clock::time_point received) {
  if (absl::Status s = CheckFinite(request); !s.ok()) return s;
  absl::StatusOr<Registry<SessionState>::Lease> lease = sessions_.Find(request.session_id());
  if (!lease.ok()) return lease.status();
  if (absl::Status s = lease->Lock(); !s.ok()) return s;
  SessionState& state = lease->value();
  absl::StatusOr<JointObservation> obs = JointObservationFromProto(request.observation(), state.predictor->Scene());
  if (!obs.ok()) return obs.status();
  if (request.begin_round()) state.predictor->BeginRound();
  absl::StatusOr<Prediction> prediction = state.predictor->Observe(*obs);
  if (!prediction.ok()) return prediction.status();
  response->set_session_id(request.session_id());
  response->set_step(static_cast<std::uint32_t>(std::max(0, prediction->step)));
  response->set_sequence(state.sequence++);
  PredictionToProto(*prediction, state.predictor->Scene(), response->mutable_prediction());
  state.last_prediction = *std::move(prediction);
  response->set_server_time_s(std::chrono::duration<double>(std::chrono::steady_clock::now() - received).count());
  return absl::OkStatus();
}

absl::StatusOr<PredictorServiceImpl::PredictionSnapshot> PredictorServiceImpl::LastPrediction(
    std::string_view session_id) {
  absl::StatusOr<Registry<SessionState>::Lease> lease = sessions_.Find(session_id);
  if (!lease.ok()) return lease.status();
  if (absl::Status s = lease->Lock(); !s.ok()) return s;
  const SessionState& state = lease->value();
  return PredictionSnapshot{state.kind, state.predictor->Scene().num_agents(), state.last_prediction};
}

absl::Status PredictorServiceImpl::DoClose(const v1::CloseSessionRequest& request,
                                           v1::CloseSessionResponse* response) {
  absl::StatusOr<Registry<SessionState>::EntryPtr> entry = sessions_.Remove(request.session_id());
  if (!entry.ok()) return entry.status();
  response->set_observations((*entry)->value.sequence);
  Released(**entry, "session_closed", "client");
  return absl::OkStatus();
}

void PredictorServiceImpl::Released(const Entry& entry, std::string_view event, std::string_view reason) {
  reserved_bytes_.fetch_sub(entry.value.bytes);
  core_.log.Info(event, {{"session_id", entry.id},
                         {"reason", std::string(reason)},
                         {"predictor", entry.value.kind},
                         {"observations", static_cast<std::int64_t>(entry.value.sequence)},
                         {"idle_s", static_cast<double>(MonotonicNanos() - entry.last_used_ns.load()) * 1e-9},
                         {"open_sessions", static_cast<std::int64_t>(sessions_.size())}});
}

void PredictorServiceImpl::ReclaimIdle(std::int64_t timeout_ns) {
  for (const auto& entry : sessions_.TakeIdle(timeout_ns)) Released(*entry, "session_reclaimed", "idle");
}

void PredictorServiceImpl::CloseAll() {
  for (const auto& entry : sessions_.TakeAll()) Released(*entry, "session_closed", "shutdown");
}

}  // namespace atom::server
