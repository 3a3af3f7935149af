#include "server/predictor_service.h"

#include "absl/cleanup/cleanup.h"

#include <algorithm>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "atom/predictors.h"

namespace atom::server {

PredictorServiceImpl::PredictorServiceImpl(ServerCore& core)
    : core_(core),
      sessions_("session", "session_id", core.options.max_sessions),
      per_peer_(core.options.max_sessions_per_peer, "--max-sessions-per-peer") {
  InstallCheckedStream(v1::PredictorService::service_full_name(), "ObserveStream",
                       [this](grpc::CallbackServerContext* context) { return OpenObserveStream(context); });
}

grpc::ServerUnaryReactor* PredictorServiceImpl::ListPredictors(grpc::CallbackServerContext* context,
                                                               const v1::ListPredictorsRequest* request,
                                                               v1::ListPredictorsResponse* response) {
  return RunUnary(
      core_, context, "PredictorService/ListPredictors",
      [this, response] {
        for (const PredictorEntry& entry : Predictors()) {
          response->add_kinds(entry.kind);
          v1::PredictorInfo* info = response->add_predictors();
          info->set_kind(entry.kind);
          info->set_summary(entry.summary);
          info->set_has_theta(entry.has_theta);
          info->set_adapts_theta(entry.adapts_theta);
          info->set_robot_is_belief(entry.robot_is_belief);
          info->set_goal_driven(entry.goal_driven);
          // Every built-in kind takes scenes up to the protocol's limit (AToM as local games above
          // kMaxAgents), and this server at most --max-agents.
          info->set_max_agents(std::min(kMaxSceneAgents, core_.options.max_agents));
          info->set_max_horizon(kMaxHorizon);
        }
        return absl::OkStatus();
      },
      nullptr, Admit(*request, Lane::kLight));
}

grpc::ServerUnaryReactor* PredictorServiceImpl::CreateSession(grpc::CallbackServerContext* context,
                                                              const v1::CreateSessionRequest* request,
                                                              v1::CreateSessionResponse* response) {
  return RunUnary(
      core_, context, "PredictorService/CreateSession",
      [this, context, request, response] { return DoCreate(context, *request, response); }, nullptr,
      Admit(*request, Lane::kLight));
}

grpc::ServerUnaryReactor* PredictorServiceImpl::Observe(grpc::CallbackServerContext* context,
                                                        const v1::ObserveRequest* request,
                                                        v1::ObserveResponse* response) {
  const auto received = std::chrono::steady_clock::now();
  // Game Observes estimated to hold a worker for more than kHeavySeconds take the heavy lane.
  return RunUnary(
      core_, context, "PredictorService/Observe",
      [this, context, request, response, received] { return DoObserve(*request, response, received, context); },
      nullptr, Admit(*request, IsHeavyObserve(*request) ? Lane::kHeavy : Lane::kLight));
}

RawBidiReactor* PredictorServiceImpl::OpenObserveStream(grpc::CallbackServerContext* context) {
  return new StreamReactor<v1::ObserveRequest, v1::ObserveResponse>(
      core_, context, "PredictorService/ObserveStream",
      [this, context](const v1::ObserveRequest& request, v1::ObserveResponse* response,
                      std::chrono::steady_clock::time_point received) {
        return DoObserve(request, response, received, context);
      });
}

grpc::ServerUnaryReactor* PredictorServiceImpl::CloseSession(grpc::CallbackServerContext* context,
                                                             const v1::CloseSessionRequest* request,
                                                             v1::CloseSessionResponse* response) {
  return RunUnary(
      core_, context, "PredictorService/CloseSession",
      [this, request, response] { return DoClose(*request, response); }, nullptr, Admit(*request, Lane::kLight));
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
  if (absl::Status s = CheckFieldValues(request); !s.ok()) return s;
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
  std::optional<v1::CreateSessionResponse> replay;
  if (absl::Status s = create_ids_.Begin(request.request_id(), FingerprintWithoutRequestId(request), &replay);
      !s.ok()) {
    return s;
  }
  if (replay.has_value()) {  // a retry of a create that succeeded: the same session
    *response = *std::move(replay);
    return absl::OkStatus();
  }
  bool created = false;
  absl::Cleanup forget_id = [&] {
    if (!created) create_ids_.Abandon(request.request_id());
  };
  const std::string peer = PeerKey(context->peer());
  if (absl::Status s = per_peer_.Take(peer, 1, "sessions"); !s.ok()) return s;
  absl::Cleanup give_back = [&] {
    if (!created) per_peer_.Give(peer, 1);
  };
  absl::StatusOr<SceneSpec> scene = SceneFromProto(request.scene());
  if (!scene.ok()) return scene.status();
  if (scene->num_agents() > core_.options.max_agents) {
    return absl::InvalidArgumentError(absl::StrCat("scene.agents: ", scene->num_agents(),
                                                   " agents, the server takes at most ", core_.options.max_agents,
                                                   " (--max-agents)"));
  }
  absl::StatusOr<PredictorConfig> config =
      PredictorConfigFromProto(request.config(), *scene, core_.limits, &request.scene());
  if (!config.ok()) return config.status();
  absl::StatusOr<const PredictorEntry*> kind = FindPredictor(request.predictor());
  if (!kind.ok()) return kind.status();
  double observe_seconds = 0.0;
  if ((*kind)->observe_cost != nullptr) {
    const ObserveCost cost = (*kind)->observe_cost(*scene, *config);
    const double budget = core_.options.max_observe_seconds;
    if (budget > 0.0 && cost.least_s > kRefuseFactor * budget) {
      return absl::ResourceExhaustedError(absl::StrFormat(
          "scene: %d agents over horizon %d with predictor '%s' (%d sigma-point solves on %d thread(s) + the "
          "prediction, about %.3g s per solver iteration) need at least %.3g s per Observe even if every game "
          "solve converged at once, over %g x the server's budget of %g s (--max-observe-seconds): use fewer "
          "agents, a shorter scene.horizon, more config.atom.threads, config.atom.local_game_neighbours, or "
          "game_static",
          scene->num_agents(), scene->horizon, request.predictor(), cost.sigma_solves,
          std::max(1, config->atom.threads), cost.iteration_s, cost.least_s, kRefuseFactor, budget));
    }
    observe_seconds = cost.worst_s;
    // The deadline bounds every Observe: the budget plus about one iteration of each phase.
    if (budget > 0.0) observe_seconds = std::min(observe_seconds, budget + 2.0 * cost.iteration_s);
  }
  const std::int64_t bytes = (*kind)->session_bytes(*scene, *config);
  if (!Reserve(bytes)) {
    return absl::ResourceExhaustedError(
        absl::StrFormat("the session would need about %.1f MB and the server's sessions already hold %.1f of %.1f MB "
                        "(fewer agents, a shorter horizon or fewer threads need less; close idle sessions)",
                        bytes / 1e6, reserved_bytes_.load() / 1e6, core_.options.max_session_bytes / 1e6));
  }
  absl::StatusOr<std::unique_ptr<Predictor>> predictor = MakePredictor(request.predictor(), *scene, *config);
  if (!predictor.ok()) {
    reserved_bytes_.fetch_sub(bytes);
    return predictor.status();
  }
  SessionState state{*std::move(predictor), request.predictor(), bytes};
  state.observe_seconds = observe_seconds;
  state.peer = peer;
  state.request_id = request.request_id();
  absl::StatusOr<Registry<SessionState>::EntryPtr> entry = sessions_.Add(std::move(state), request.client_label());
  if (!entry.ok()) {
    reserved_bytes_.fetch_sub(bytes);
    return entry.status();
  }
  created = true;
  const int theta_size = (*kind)->has_theta ? 2 * scene->num_agents() : 0;
  response->set_session_id((*entry)->id);
  response->set_predictor(request.predictor());
  response->set_num_agents(static_cast<std::uint32_t>(scene->num_agents()));
  response->set_horizon(static_cast<std::uint32_t>(scene->horizon));
  response->set_theta_size(static_cast<std::uint32_t>(theta_size));
  create_ids_.Done(request.request_id(), *response);
  core_.log.Info("session_created", {{"session_id", (*entry)->id},
                                     {"predictor", request.predictor()},
                                     {"agents", static_cast<std::int64_t>(scene->num_agents())},
                                     {"horizon", static_cast<std::int64_t>(scene->horizon)},
                                     {"reserved_mb", bytes / 1e6},
                                     {"observe_s_estimate", observe_seconds},
                                     {"label", request.client_label()},
                                     {"peer", context->peer()},
                                     {"open_sessions", static_cast<std::int64_t>(sessions_.size())}});
  return absl::OkStatus();
}

absl::Status PredictorServiceImpl::DoObserve(const v1::ObserveRequest& request, v1::ObserveResponse* response,
                                             std::chrono::steady_clock::time_point received,
                                             const grpc::CallbackServerContext* context) {
  const auto start = std::chrono::steady_clock::now();
  if (absl::Status s = CheckFieldValues(request); !s.ok()) return s;
  absl::StatusOr<Registry<SessionState>::Lease> lease = sessions_.Find(request.session_id());
  if (!lease.ok()) return lease.status();
  if (absl::Status s = lease->Lock(); !s.ok()) return s;
  SessionState& state = lease->value();
  absl::StatusOr<JointObservation> obs = JointObservationFromProto(request.observation(), state.predictor->Scene());
  if (!obs.ok()) return obs.status();
  const double budget = core_.options.max_observe_seconds;
  const Interrupt interrupt(
      budget > 0.0 ? start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                 std::chrono::duration<double>(budget))
                   : Interrupt::Clock::time_point::max(),
      [this, context] { return core_.stopping.load(std::memory_order_relaxed) || context->IsCancelled(); });
  // BeginRound only forgets the previous observation: harmless to repeat when a cancelled
  // Observe is retried.
  if (request.begin_round()) state.predictor->BeginRound();
  absl::StatusOr<Prediction> prediction = state.predictor->ObserveInterruptible(*obs, interrupt);
  if (!prediction.ok()) {
    if (prediction.status().code() != absl::StatusCode::kCancelled) return prediction.status();
    if (core_.stopping.load()) {
      return absl::UnavailableError(
          absl::StrCat("server shutting down: the Observe was stopped and the session is unchanged (",
                       prediction.status().message(), ")"));
    }
    return absl::CancelledError(
        absl::StrCat("the call was cancelled (client deadline or disconnect): ", prediction.status().message()));
  }
  if (interrupt.reason() == StopReason::kDeadline) {
    std::string& message = prediction->solver.message;
    message = absl::StrFormat("the Observe's budget of %g s (--max-observe-seconds) ran out%s%s", budget,
                              message.empty() ? "" : ": ", message);
  }
  response->set_session_id(request.session_id());
  response->set_step(static_cast<std::uint32_t>(std::max(0, prediction->step)));
  response->set_sequence(state.sequence++);
  PredictionToProto(*prediction, state.predictor->Scene(), response->mutable_prediction());
  state.last_prediction = *std::move(prediction);
  response->set_server_time_s(std::chrono::duration<double>(std::chrono::steady_clock::now() - received).count());
  return absl::OkStatus();
}

double PredictorServiceImpl::EstimateObserveSeconds(const v1::ObserveRequest& request) {
  if (request.session_id().empty()) return 0.0;
  absl::StatusOr<Registry<SessionState>::Lease> lease = sessions_.Find(request.session_id());
  if (!lease.ok()) return 0.0;
  // observe_seconds is written before the entry is published and never after: no lock needed.
  return lease->entry().value.observe_seconds;
}

absl::StatusOr<PredictorServiceImpl::PredictionSnapshot> PredictorServiceImpl::LastPrediction(
    std::string_view session_id) {
  absl::StatusOr<Registry<SessionState>::Lease> lease = sessions_.Find(session_id);
  if (!lease.ok()) return lease.status();
  if (absl::Status s = lease->Lock(); !s.ok()) return s;
  const SessionState& state = lease->value();
  return PredictionSnapshot{state.kind, state.predictor->Scene().num_agents(), state.last_prediction};
}

absl::Status PredictorServiceImpl::DoClose(const v1::CloseSessionRequest& request, v1::CloseSessionResponse* response) {
  absl::StatusOr<Registry<SessionState>::EntryPtr> entry = sessions_.Remove(request.session_id());
  if (!entry.ok()) return entry.status();
  response->set_observations((*entry)->value.sequence);
  Released(**entry, "session_closed", "client");
  return absl::OkStatus();
}

void PredictorServiceImpl::Released(const Entry& entry, std::string_view event, std::string_view reason) {
  reserved_bytes_.fetch_sub(entry.value.bytes);
  per_peer_.Give(entry.value.peer, 1);
  create_ids_.Forget(entry.value.request_id);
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
