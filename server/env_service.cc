#include "server/env_service.h"

#include <algorithm>
#include <chrono>
#include <utility>
#include <variant>

#include "absl/strings/str_cat.h"
#include "absl/cleanup/cleanup.h"
#include "absl/strings/str_format.h"
#include "env/scenario_loader.h"

namespace atom::server {
namespace {

// Appends the observation's positions to the trails (a Reset starts them afresh).
void RecordTrails(const env::Observation& obs, bool reset, std::vector<Path2>* trails) {
  if (reset || trails->size() != obs.agents.size()) trails->assign(obs.agents.size(), Path2());
  for (size_t i = 0; i < obs.agents.size(); ++i) {
    Path2& trail = (*trails)[i];
    if (trail.size() >= 2 * static_cast<size_t>(kMaxTrailPoints)) {
      trail.erase(trail.begin(), trail.end() - (kMaxTrailPoints - 1));
    }
    trail.push_back(obs.agents[i].position);
  }
}

// Locks the env for a Reset/Step. A worker (may_block) waits for the lock; the reactor's fast
// path takes it only if it is free and the env is cheap to step, else nullopt: hand the call to
// a worker.
template <typename Lease>
std::optional<absl::Status> LockForCall(Lease& lease, bool may_block) {
  if (may_block) return lease.Lock();
  absl::Status s;
  if (!lease.TryLock(&s)) return std::nullopt;
  if (!s.ok()) return s;
  if (!lease.value().cheap) return std::nullopt;
  return absl::OkStatus();
}

// The work of one step, in Box2D body/contact and social-force pair updates: every sub-step
// moves every body and tests it against the walls, and each social-force human sums forces
// from every other agent and every wall. The most social-force humans of any round count.
std::int64_t StepWork(const env::ScenarioSpec& scenario) {
  std::int64_t social_force = 0;
  for (const env::RoundSpec& round : scenario.rounds) {
    std::int64_t n = 0;
    for (const env::HumanBehaviorSpec& h : round.humans) {
      n += std::holds_alternative<env::SocialForceBehaviorParams>(h.model) ? 1 : 0;
    }
    social_force = std::max(social_force, n);
  }
  const std::int64_t bodies = scenario.num_agents() + static_cast<std::int64_t>(scenario.walls.size());
  return scenario.physics_substeps * bodies * (1 + social_force);
}

// Steps of at most this much work may run on a reactor thread (the paper's scenarios: 12–28).
constexpr std::int64_t kInlineStepWork = 64;
// A step (or reset) measured slower than this sends the env to the workers for good, whatever
// the estimate said: a reactor thread must never be held up.
constexpr std::chrono::microseconds kInlineStepTime(200);

// Room for a RenderResponse's non-image fields and framing (bytes).
constexpr std::int64_t kRenderResponseOverhead = 1024;

}  // namespace

EnvServiceImpl::EnvServiceImpl(ServerCore& core, PredictorServiceImpl& predictors)
    : core_(core),
      predictors_(predictors),
      envs_("env", "env_id", core.options.max_envs),
      vector_envs_("venv", "vector_env_id", core.options.max_envs),
      slots_(core.options.max_envs, core.options.max_envs_per_peer) {
  InstallCheckedStream(v1::EnvService::service_full_name(), "StepStream",
                       [this](grpc::CallbackServerContext* context) { return OpenStepStream(context); });
  InstallCheckedStream(v1::EnvService::service_full_name(), "VectorStepStream",
                       [this](grpc::CallbackServerContext* context) { return OpenVectorStepStream(context); });
  for (const std::string& name : env::BuiltinScenarioNames()) {
    absl::StatusOr<env::ScenarioSpec> spec = env::LoadScenario(name);
    if (!spec.ok()) continue;  // a broken built-in is reported by CreateEnv
    v1::ScenarioInfo* info = scenarios_.add_scenarios();
    info->set_name(name);
    info->set_description(spec->description);
    info->set_num_rounds(static_cast<std::uint32_t>(spec->num_rounds()));
    info->set_num_agents(static_cast<std::uint32_t>(spec->num_agents()));
  }
}

grpc::ServerUnaryReactor* EnvServiceImpl::ListScenarios(grpc::CallbackServerContext* context,
                                                        const v1::ListScenariosRequest* request,
                                                        v1::ListScenariosResponse* response) {
  return RunUnary(
      core_, context, "EnvService/ListScenarios",
      [this, response] {
        *response = scenarios_;
        return absl::OkStatus();
      },
      nullptr, Admit(*request, Lane::kLight));
}

grpc::ServerUnaryReactor* EnvServiceImpl::CreateEnv(grpc::CallbackServerContext* context,
                                                    const v1::CreateEnvRequest* request,
                                                    v1::CreateEnvResponse* response) {
  return RunUnary(
      core_, context, "EnvService/CreateEnv",
      [this, context, request, response] { return DoCreate(context, *request, response); }, nullptr, Admit(*request));
}

grpc::ServerUnaryReactor* EnvServiceImpl::Reset(grpc::CallbackServerContext* context, const v1::ResetRequest* request,
                                                v1::ResetResponse* response) {
  return RunUnary(
      core_, context, "EnvService/Reset", [this, request, response] { return *DoReset(*request, response, true); },
      [this, request, response] { return DoReset(*request, response, false); }, Admit(*request));
}

grpc::ServerUnaryReactor* EnvServiceImpl::Step(grpc::CallbackServerContext* context, const v1::StepRequest* request,
                                               v1::StepResponse* response) {
  return RunUnary(
      core_, context, "EnvService/Step", [this, request, response] { return *DoStep(*request, response, true); },
      [this, request, response] { return DoStep(*request, response, false); }, Admit(*request));
}

RawBidiReactor* EnvServiceImpl::OpenStepStream(grpc::CallbackServerContext* context) {
  return new StreamReactor<v1::StepRequest, v1::StepResponse>(
      core_, context, "EnvService/StepStream",
      [this](const v1::StepRequest& request, v1::StepResponse* response, std::chrono::steady_clock::time_point) {
        return *DoStep(request, response, true);
      },
      [this](const v1::StepRequest& request, v1::StepResponse* response) { return DoStep(request, response, false); });
}

grpc::ServerUnaryReactor* EnvServiceImpl::CloseEnv(grpc::CallbackServerContext* context,
                                                   const v1::CloseEnvRequest* request, v1::CloseEnvResponse* response) {
  return RunUnary(
      core_, context, "EnvService/CloseEnv", [this, request, response] { return DoClose(*request, response); }, nullptr,
      Admit(*request, Lane::kLight));
}

grpc::ServerUnaryReactor* EnvServiceImpl::Render(grpc::CallbackServerContext* context, const v1::RenderRequest* request,
                                                 v1::RenderResponse* response) {
  return RunUnary(
      core_, context, "EnvService/Render", [this, request, response] { return DoRender(*request, response); }, nullptr,
      Admit(*request));
}

absl::Status EnvServiceImpl::DoCreate(const grpc::CallbackServerContext* context, const v1::CreateEnvRequest& request,
                                      v1::CreateEnvResponse* response) {
  if (absl::Status s = CheckFieldValues(request); !s.ok()) return s;
  if (absl::Status s = CheckLabel("client_label", request.client_label(), core_.limits); !s.ok()) return s;
  std::optional<v1::CreateEnvResponse> replay;
  if (absl::Status s = create_ids_.Begin(request.request_id(), FingerprintWithoutRequestId(request), &replay);
      !s.ok()) {
    return s;
  }
  if (replay.has_value()) {  // a retry of a create that succeeded: the same env, nothing new
    *response = *std::move(replay);
    return absl::OkStatus();
  }
  bool created = false;
  absl::Cleanup forget_id = [&] {
    if (!created) create_ids_.Abandon(request.request_id());
  };
  const std::string peer = PeerKey(context->peer());
  if (absl::Status s = slots_.Take(peer, 1); !s.ok()) return s;  // before the expensive part
  absl::Cleanup give_back = [&] {
    if (!created) slots_.Give(peer, 1);
  };
  absl::StatusOr<env::ScenarioSpec> scenario = ScenarioFromRequest(request, core_.limits);
  if (!scenario.ok()) return scenario.status();
  absl::StatusOr<env::Env> env = env::Env::Create(*std::move(scenario));
  if (!env.ok()) return env.status();
  EnvState state{*std::move(env), std::nullopt};
  if (request.has_seed()) state.first_seed = request.seed();
  state.render_scene = std::make_shared<const env::RenderScene>(env::RenderSceneFromScenario(state.env.Scenario()));
  state.cheap = StepWork(state.env.Scenario()) <= kInlineStepWork;
  state.request_id = request.request_id();
  state.peer = peer;
  const bool cheap = state.cheap;
  const env::EnvSpec spec = state.env.Spec();
  v1::EnvSpec spec_proto;
  EnvSpecToProto(spec, state.env.Scenario(), &spec_proto);
  // A reply the transport cannot send must not leave an env behind that nobody can find.
  constexpr std::int64_t kReplyOverhead = 256;  // env_id and framing
  if (const auto bytes = static_cast<std::int64_t>(spec_proto.ByteSizeLong()) + kReplyOverhead;
      bytes > core_.options.max_message_bytes) {
    return absl::ResourceExhaustedError(
        absl::StrCat("the env's EnvSpec is ", bytes, " bytes, more than the server's message limit of ",
                     core_.options.max_message_bytes, " bytes (--max-message-bytes): no env was created"));
  }
  absl::StatusOr<Registry<EnvState>::EntryPtr> entry = envs_.Add(std::move(state), request.client_label());
  if (!entry.ok()) return entry.status();
  created = true;
  response->set_env_id((*entry)->id);
  *response->mutable_spec() = std::move(spec_proto);
  create_ids_.Done(request.request_id(), *response);
  core_.log.Info("env_created", {{"env_id", (*entry)->id},
                                 {"scenario", spec.scenario},
                                 {"agents", static_cast<std::int64_t>(spec.agents.size())},
                                 {"inline_steps", cheap},
                                 {"label", request.client_label()},
                                 {"peer", context->peer()},
                                 {"open_envs", static_cast<std::int64_t>(envs_.size())}});
  return absl::OkStatus();
}

std::optional<absl::Status> EnvServiceImpl::DoReset(const v1::ResetRequest& request, v1::ResetResponse* response,
                                                    bool may_block) {
  absl::StatusOr<env::ResetOptions> options = ResetOptionsFromProto(request.options());
  if (!options.ok()) return options.status();
  absl::StatusOr<Registry<EnvState>::Lease> lease = envs_.Find(request.env_id());
  if (!lease.ok()) return lease.status();
  if (std::optional<absl::Status> locked = LockForCall(*lease, may_block); !locked || !locked->ok()) return locked;
  EnvState& state = lease->value();
  std::optional<std::uint64_t> seed;
  if (request.has_seed()) {
    seed = request.seed();
  } else if (!state.reset_once) {
    seed = state.first_seed;
  }
  const auto start = std::chrono::steady_clock::now();
  absl::StatusOr<env::ResetResult> result = state.env.Reset(seed, *options);
  if (std::chrono::steady_clock::now() - start > kInlineStepTime) state.cheap = false;
  if (!result.ok()) return result.status();
  state.reset_once = true;
  state.last_step.reset();
  RecordTrails(*result->observation, /*reset=*/true, &state.trails);
  response->set_env_id(request.env_id());
  response->set_step(static_cast<std::uint32_t>(result->observation->step));
  ObservationToProto(*result->observation, response->mutable_observation());
  ResetInfoToProto(*result->info, response->mutable_info());
  return absl::OkStatus();
}

std::optional<absl::Status> EnvServiceImpl::DoStep(const v1::StepRequest& request, v1::StepResponse* response,
                                                   bool may_block) {
  if (absl::Status s = CheckAction(request); !s.ok()) return s;
  absl::StatusOr<Registry<EnvState>::Lease> lease = envs_.Find(request.env_id());
  if (!lease.ok()) return lease.status();
  if (std::optional<absl::Status> locked = LockForCall(*lease, may_block); !locked || !locked->ok()) return locked;
  EnvState& state = lease->value();
  if (request.has_expected_step()) {
    if (std::optional<absl::Status> s = CheckExpectedStep(request, state, response); s.has_value()) return s;
  }
  const auto start = std::chrono::steady_clock::now();
  absl::StatusOr<env::StepResult> result =
      state.env.Step(absl::MakeConstSpan(request.action().data(), static_cast<size_t>(request.action_size())));
  if (std::chrono::steady_clock::now() - start > kInlineStepTime) state.cheap = false;
  if (!result.ok()) return result.status();
  ++state.steps;
  RecordTrails(*result->observation, /*reset=*/false, &state.trails);
  response->set_env_id(request.env_id());
  response->set_step(static_cast<std::uint32_t>(result->observation->step));
  ObservationToProto(*result->observation, response->mutable_observation());
  response->set_reward(result->reward);
  response->set_terminated(result->terminated);
  response->set_truncated(result->truncated);
  StepInfoToProto(*result->info, response->mutable_info());
  if (request.has_expected_step()) {
    if (!state.last_step.has_value()) state.last_step.emplace();
    state.last_step->from = request.expected_step();
    state.last_step->action.assign(request.action().begin(), request.action().end());
    state.last_step->response = *response;
  } else {
    state.last_step.reset();
  }
  return absl::OkStatus();
}

std::optional<absl::Status> EnvServiceImpl::CheckExpectedStep(const v1::StepRequest& request, const EnvState& state,
                                                              v1::StepResponse* response) {
  const std::uint32_t at = state.reset_once ? static_cast<std::uint32_t>(state.env.observation().step) : 0;
  if (request.expected_step() == at) return std::nullopt;  // apply it
  const auto& last = state.last_step;
  if (last.has_value() && last->from == request.expected_step() && at == last->from + 1 &&
      std::equal(last->action.begin(), last->action.end(), request.action().begin(), request.action().end())) {
    *response = last->response;  // the retry of the step just applied: its response again
    return absl::OkStatus();
  }
  return absl::FailedPreconditionError(
      absl::StrCat("expected_step: the request expects the env at step ", request.expected_step(), ", it is at step ",
                   at, state.reset_once ? "" : " (not reset yet)",
                   " (a step applied twice or skipped; only the retry of the last step applied is answered again)"));
}

absl::Status EnvServiceImpl::DoClose(const v1::CloseEnvRequest& request, v1::CloseEnvResponse* response) {
  absl::StatusOr<Registry<EnvState>::EntryPtr> entry = envs_.Remove(request.env_id());
  if (!entry.ok()) return entry.status();
  create_ids_.Forget((*entry)->value.request_id);
  // Remove() marked it closed under its mutex: no call is using it any more.
  slots_.Give((*entry)->value.peer, 1);
  response->set_steps((*entry)->value.steps);
  core_.log.Info("env_closed", {{"env_id", (*entry)->id},
                                {"reason", std::string("client")},
                                {"steps", static_cast<std::int64_t>((*entry)->value.steps)},
                                {"open_envs", static_cast<std::int64_t>(envs_.size())}});
  return absl::OkStatus();
}

absl::Status EnvServiceImpl::DoRender(const v1::RenderRequest& request, v1::RenderResponse* response) {
  if (absl::Status s = CheckFieldValues(request); !s.ok()) return s;
  absl::StatusOr<env::RenderOptions> options = RenderOptionsFromProto(request.options());
  if (!options.ok()) return options.status();
  // The session's prediction first, under the session's lock alone (never two locks at once).
  std::optional<PredictorServiceImpl::PredictionSnapshot> session;
  if (request.predictions_case() == v1::RenderRequest::kSessionId) {
    absl::StatusOr<PredictorServiceImpl::PredictionSnapshot> snapshot =
        predictors_.LastPrediction(request.session_id());
    if (!snapshot.ok()) return snapshot.status();
    session = *std::move(snapshot);
  }
  // The frame, copied under the env's lock; drawn after releasing it.
  std::shared_ptr<const env::RenderScene> scene;
  env::RenderFrame frame;
  {
    absl::StatusOr<Registry<EnvState>::Lease> lease = envs_.Find(request.env_id());
    if (!lease.ok()) return lease.status();
    if (absl::Status s = lease->Lock(); !s.ok()) return s;
    const EnvState& state = lease->value();
    if (!state.reset_once) {
      return absl::FailedPreconditionError("env_id: Render before the first Reset (there is no state to draw yet)");
    }
    scene = state.render_scene;
    frame = env::RenderFrameFromObservation(state.env.observation());
    frame.trails.reserve(state.trails.size());
    for (const Path2& trail : state.trails) {
      const size_t first = trail.size() > static_cast<size_t>(kMaxTrailPoints) ? trail.size() - kMaxTrailPoints : 0;
      frame.trails.emplace_back(trail.begin() + static_cast<std::ptrdiff_t>(first), trail.end());
    }
  }
  const int num_agents = static_cast<int>(scene->agents.size());
  if (request.has_prediction()) {
    absl::StatusOr<std::vector<Path2>> paths = PredictionPathsFromProto(request.prediction(), num_agents);
    if (!paths.ok()) return paths.status();
    frame.predictions = *std::move(paths);
  } else if (session.has_value()) {
    if (session->num_agents != num_agents) {
      return absl::InvalidArgumentError(absl::StrCat("session_id: the session predicts ", session->num_agents,
                                                     " agents, the env has ", num_agents,
                                                     " (create the session from this env's EnvSpec.scene)"));
    }
    if (session->prediction.has_value()) frame.predictions = std::move(session->prediction->trajectories);
    frame.predictor = session->kind;
  }
  frame.caption = request.options().caption();
  absl::StatusOr<env::RenderTransform> transform = env::ComputeRenderTransform(*scene, *options);
  if (!transform.ok()) return transform.status();
  // Refuse what cannot be sent before drawing it (the transport would fail the call).
  const std::int64_t pixels = static_cast<std::int64_t>(transform->width) * transform->height;
  const std::int64_t limit = core_.options.max_message_bytes;
  if (request.include_rgb() && 3 * pixels + kRenderResponseOverhead > limit) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "include_rgb: a %dx%d frame is %d bytes of RGB, more than the server's message limit of %d bytes "
        "(--max-message-bytes): ask for a smaller image, or for the PNG only",
        transform->width, transform->height, 3 * pixels, limit));
  }
  absl::StatusOr<std::string> png = env::RenderPng(*scene, frame, *options);
  if (!png.ok()) return png.status();
  std::vector<std::uint8_t> rgb;
  if (request.include_rgb()) {
    absl::StatusOr<std::vector<std::uint8_t>> pixels_rgb = env::RenderRgb(*scene, frame, *options);
    if (!pixels_rgb.ok()) return pixels_rgb.status();
    rgb = *std::move(pixels_rgb);
  }
  const std::int64_t bytes = static_cast<std::int64_t>(png->size() + rgb.size());
  if (bytes + kRenderResponseOverhead > limit) {
    return absl::ResourceExhaustedError(
        absl::StrFormat("the %dx%d frame is %d bytes (PNG%s), more than the server's message limit of %d bytes "
                        "(--max-message-bytes): ask for a smaller image%s",
                        transform->width, transform->height, bytes, request.include_rgb() ? " and RGB" : "", limit,
                        request.include_rgb() ? ", or for the PNG only" : ""));
  }
  response->set_env_id(request.env_id());
  response->set_step(static_cast<std::uint32_t>(frame.step.value_or(0)));
  response->set_png(*std::move(png));
  if (request.include_rgb()) response->set_rgb(rgb.data(), rgb.size());
  response->set_width(static_cast<std::uint32_t>(transform->width));
  response->set_height(static_cast<std::uint32_t>(transform->height));
  return absl::OkStatus();
}

void EnvServiceImpl::ReclaimIdle(std::int64_t timeout_ns) {
  for (const auto& entry : envs_.TakeIdle(timeout_ns)) {
    slots_.Give(entry->value.peer, 1);
    create_ids_.Forget(entry->value.request_id);
    core_.log.Info("env_reclaimed",
                   {{"env_id", entry->id},
                    {"reason", std::string("idle")},
                    {"idle_s", static_cast<double>(MonotonicNanos() - entry->last_used_ns.load()) * 1e-9},
                    {"steps", static_cast<std::int64_t>(entry->value.steps)},
                    {"open_envs", static_cast<std::int64_t>(envs_.size())}});
  }
  for (const auto& entry : vector_envs_.TakeIdle(timeout_ns)) {
    slots_.Give(entry->value.peer, entry->value.vector.num_envs());
    core_.log.Info("vector_env_reclaimed",
                   {{"vector_env_id", entry->id},
                    {"reason", std::string("idle")},
                    {"idle_s", static_cast<double>(MonotonicNanos() - entry->last_used_ns.load()) * 1e-9},
                    {"steps", static_cast<std::int64_t>(entry->value.steps)},
                    {"env_slots_in_use", static_cast<std::int64_t>(slots_.used())}});
  }
}

void EnvServiceImpl::CloseAll() {
  for (const auto& entry : vector_envs_.TakeAll()) {
    slots_.Give(entry->value.peer, entry->value.vector.num_envs());
    core_.log.Info("vector_env_closed", {{"vector_env_id", entry->id},
                                         {"reason", std::string("shutdown")},
                                         {"steps", static_cast<std::int64_t>(entry->value.steps)}});
  }
  for (const auto& entry : envs_.TakeAll()) {
    slots_.Give(entry->value.peer, 1);
    create_ids_.Forget(entry->value.request_id);
    core_.log.Info("env_closed", {{"env_id", entry->id},
                                  {"reason", std::string("shutdown")},
                                  {"steps", static_cast<std::int64_t>(entry->value.steps)}});
  }
}

// --- vector environments ---------------------------------------------------------------------

absl::Status EnvServiceImpl::SlotBudget::Take(const std::string& peer, int count) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (used_ + count > max_) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "too many open envs: ", count == 1 ? "1 more" : absl::StrCat(count, " more (a vector env counts each sub-env)"),
        " would exceed the server's limit of ", max_, " (--max-envs; ", used_,
        " in use): close some, or wait for idle ones to be reclaimed"));
  }
  if (absl::Status s = per_peer_.Take(peer, count, "envs"); !s.ok()) return s;
  used_ += count;
  return absl::OkStatus();
}

void EnvServiceImpl::SlotBudget::Give(const std::string& peer, int count) {
  std::lock_guard<std::mutex> lock(mutex_);
  used_ -= count;
  per_peer_.Give(peer, count);
}

int EnvServiceImpl::SlotBudget::used() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return used_;
}

int EnvServiceImpl::slots_in_use() const { return slots_.used(); }

grpc::ServerUnaryReactor* EnvServiceImpl::CreateVectorEnv(grpc::CallbackServerContext* context,
                                                          const v1::CreateVectorEnvRequest* request,
                                                          v1::CreateVectorEnvResponse* response) {
  return RunUnary(
      core_, context, "EnvService/CreateVectorEnv",
      [this, context, request, response] { return DoCreateVector(context, *request, response); }, nullptr,
      Admit(*request));
}

grpc::ServerUnaryReactor* EnvServiceImpl::VectorReset(grpc::CallbackServerContext* context,
                                                      const v1::VectorResetRequest* request,
                                                      v1::VectorResetResponse* response) {
  return RunUnary(
      core_, context, "EnvService/VectorReset", [this, request, response] { return DoVectorReset(*request, response); },
      nullptr, Admit(*request));
}

grpc::ServerUnaryReactor* EnvServiceImpl::VectorStep(grpc::CallbackServerContext* context,
                                                     const v1::VectorStepRequest* request,
                                                     v1::VectorStepResponse* response) {
  return RunUnary(
      core_, context, "EnvService/VectorStep", [this, request, response] { return DoVectorStep(*request, response); },
      nullptr, Admit(*request));
}

RawBidiReactor* EnvServiceImpl::OpenVectorStepStream(grpc::CallbackServerContext* context) {
  return new StreamReactor<v1::VectorStepRequest, v1::VectorStepResponse>(
      core_, context, "EnvService/VectorStepStream",
      [this](const v1::VectorStepRequest& request, v1::VectorStepResponse* response,
             std::chrono::steady_clock::time_point) { return DoVectorStep(request, response); });
}

grpc::ServerUnaryReactor* EnvServiceImpl::CloseVectorEnv(grpc::CallbackServerContext* context,
                                                         const v1::CloseVectorEnvRequest* request,
                                                         v1::CloseVectorEnvResponse* response) {
  return RunUnary(
      core_, context, "EnvService/CloseVectorEnv",
      [this, request, response] { return DoCloseVector(*request, response); }, nullptr, Admit(*request, Lane::kLight));
}

absl::Status EnvServiceImpl::DoCreateVector(const grpc::CallbackServerContext* context,
                                            const v1::CreateVectorEnvRequest& request,
                                            v1::CreateVectorEnvResponse* response) {
  if (absl::Status s = CheckFieldValues(request); !s.ok()) return s;
  if (absl::Status s = CheckLabel("client_label", request.client_label(), core_.limits); !s.ok()) return s;
  absl::StatusOr<env::VectorEnvOptions> options = VectorEnvOptionsFromProto(request, core_.limits);
  if (!options.ok()) return options.status();
  const std::string peer = PeerKey(context->peer());
  if (absl::Status s = slots_.Take(peer, options->num_envs); !s.ok()) return s;  // before the expensive part
  bool keep_slots = false;
  absl::Cleanup give_back = [&] {
    if (!keep_slots) slots_.Give(peer, options->num_envs);
  };
  absl::StatusOr<env::ScenarioSpec> scenario = ScenarioFromVectorRequest(request, core_.limits);
  if (!scenario.ok()) return scenario.status();
  absl::StatusOr<env::VectorEnv> vector = env::VectorEnv::Create(*scenario, *options);
  if (!vector.ok()) return vector.status();
  const std::int64_t batch_bytes =
      VectorBatchBytes(vector->num_envs(), vector->observation_size(), options->autoreset_mode);
  if (batch_bytes > core_.options.max_message_bytes) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "num_envs: a batch of ", vector->num_envs(), " observations of ", vector->observation_size(),
        " floats is about ", batch_bytes, " bytes, more than the server's message limit of ",
        core_.options.max_message_bytes, " (--max-message-bytes): use fewer envs or a shorter prediction horizon"));
  }
  VectorEnvState state{*std::move(vector), std::nullopt};
  state.peer = peer;
  if (request.has_seed()) state.first_seed = request.seed();
  const env::VectorEnv& v = state.vector;
  response->set_num_envs(static_cast<std::uint32_t>(v.num_envs()));
  response->set_autoreset_mode(AutoresetModeToProto(options->autoreset_mode));
  EnvSpecToProto(v.single_spec(), v.env(0).Scenario(), response->mutable_spec());
  v1::BoxSpace* space = response->mutable_single_observation_space();
  *space = response->spec().observation_space();
  space->set_shape(0, v.observation_size());
  for (int k = 0; k < v.prediction_size(); ++k) {
    space->add_low(-std::numeric_limits<double>::infinity());
    space->add_high(std::numeric_limits<double>::infinity());
  }
  if (!options->predictor.empty()) {
    v1::PredictionLayout* layout = response->mutable_prediction_layout();
    layout->set_predictor(options->predictor);
    layout->set_horizon(static_cast<std::uint32_t>(options->prediction_horizon));
    layout->set_offset(static_cast<std::uint32_t>(v.single_spec().observation_size));
    for (int a = 0; a < static_cast<int>(v.single_spec().agents.size()); ++a) {
      if (a != v.single_spec().robot) layout->add_agents(static_cast<std::uint32_t>(a));
    }
  }
  absl::StatusOr<Registry<VectorEnvState>::EntryPtr> entry = vector_envs_.Add(std::move(state), request.client_label());
  if (!entry.ok()) return entry.status();
  keep_slots = true;
  response->set_vector_env_id((*entry)->id);
  core_.log.Info("vector_env_created",
                 {{"vector_env_id", (*entry)->id},
                  {"scenario", response->spec().scenario()},
                  {"num_envs", static_cast<std::int64_t>(options->num_envs)},
                  {"threads", static_cast<std::int64_t>(options->threads)},
                  {"autoreset_mode", std::string(env::AutoresetModeName(options->autoreset_mode))},
                  {"predictor", options->predictor},
                  {"label", request.client_label()},
                  {"peer", context->peer()},
                  {"env_slots_in_use", static_cast<std::int64_t>(slots_.used())}});
  return absl::OkStatus();
}

absl::Status EnvServiceImpl::DoVectorReset(const v1::VectorResetRequest& request, v1::VectorResetResponse* response) {
  absl::StatusOr<env::ResetOptions> options = ResetOptionsFromProto(request.options());
  if (!options.ok()) return options.status();
  absl::StatusOr<Registry<VectorEnvState>::Lease> lease = vector_envs_.Find(request.vector_env_id());
  if (!lease.ok()) return lease.status();
  if (absl::Status s = lease->Lock(); !s.ok()) return s;
  VectorEnvState& state = lease->value();
  std::optional<std::uint64_t> seed;
  if (request.has_seed()) {
    seed = request.seed();
  } else if (!state.reset_once) {
    seed = state.first_seed.value_or(0);
  }
  absl::StatusOr<const env::VectorBatch*> batch = state.vector.Reset(seed, *options);
  if (!batch.ok()) return batch.status();
  state.reset_once = true;
  response->set_vector_env_id(request.vector_env_id());
  VectorBatchToProto(**batch, state.vector.options().autoreset_mode, response->mutable_batch());
  return absl::OkStatus();
}

absl::Status EnvServiceImpl::DoVectorStep(const v1::VectorStepRequest& request, v1::VectorStepResponse* response) {
  absl::StatusOr<Registry<VectorEnvState>::Lease> lease = vector_envs_.Find(request.vector_env_id());
  if (!lease.ok()) return lease.status();
  if (absl::Status s = lease->Lock(); !s.ok()) return s;
  VectorEnvState& state = lease->value();
  if (absl::Status s = ActionsFromTensor(request.actions(), state.vector.num_envs(), &state.actions); !s.ok()) {
    return s;
  }
  absl::StatusOr<const env::VectorBatch*> batch = state.vector.Step(state.actions);
  if (!batch.ok()) return batch.status();
  ++state.steps;
  response->set_vector_env_id(request.vector_env_id());
  VectorBatchToProto(**batch, state.vector.options().autoreset_mode, response->mutable_batch());
  return absl::OkStatus();
}

absl::Status EnvServiceImpl::DoCloseVector(const v1::CloseVectorEnvRequest& request,
                                           v1::CloseVectorEnvResponse* response) {
  absl::StatusOr<Registry<VectorEnvState>::EntryPtr> entry = vector_envs_.Remove(request.vector_env_id());
  if (!entry.ok()) return entry.status();
  slots_.Give((*entry)->value.peer, (*entry)->value.vector.num_envs());
  response->set_steps((*entry)->value.steps);
  core_.log.Info("vector_env_closed", {{"vector_env_id", (*entry)->id},
                                       {"reason", std::string("client")},
                                       {"steps", static_cast<std::int64_t>((*entry)->value.steps)},
                                       {"env_slots_in_use", static_cast<std::int64_t>(slots_.used())}});
  return absl::OkStatus();
}

}  // namespace atom::server
