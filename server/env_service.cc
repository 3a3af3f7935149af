#include "server/env_service.h"

#include <utility>

#include "absl/strings/str_cat.h"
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

// Room for a RenderResponse's non-image fields and framing (bytes).
constexpr std::int64_t kRenderResponseOverhead = 1024;

}  // namespace

EnvServiceImpl::EnvServiceImpl(ServerCore& core, PredictorServiceImpl& predictors)
    : core_(core), predictors_(predictors), envs_("env", "env_id", core.options.max_envs) {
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
  return RunUnary(core_, context, "EnvService/ListScenarios", [this, response] {
    *response = scenarios_;
    return absl::OkStatus();
  });
}

grpc::ServerUnaryReactor* EnvServiceImpl::CreateEnv(grpc::CallbackServerContext* context,
                                                    const v1::CreateEnvRequest* request,
                                                    v1::CreateEnvResponse* response) {
  return RunUnary(core_, context, "EnvService/CreateEnv",
                  [this, context, request, response] { return DoCreate(context, *request, response); });
}

grpc::ServerUnaryReactor* EnvServiceImpl::Reset(grpc::CallbackServerContext* context, const v1::ResetRequest* request,
                                                v1::ResetResponse* response) {
  return RunUnary(
      core_, context, "EnvService/Reset", [this, request, response] { return *DoReset(*request, response, true); },
      [this, request, response] { return DoReset(*request, response, false); });
}

grpc::ServerUnaryReactor* EnvServiceImpl::Step(grpc::CallbackServerContext* context, const v1::StepRequest* request,
                                               v1::StepResponse* response) {
  return RunUnary(
      core_, context, "EnvService/Step", [this, request, response] { return *DoStep(*request, response, true); },
      [this, request, response] { return DoStep(*request, response, false); });
}

grpc::ServerBidiReactor<v1::StepRequest, v1::StepResponse>* EnvServiceImpl::StepStream(
    grpc::CallbackServerContext* context) {
  return new StreamReactor<v1::StepRequest, v1::StepResponse>(
      core_, context, "EnvService/StepStream",
      [this](const v1::StepRequest& request, v1::StepResponse* response, std::chrono::steady_clock::time_point) {
        return *DoStep(request, response, true);
      },
      [this](const v1::StepRequest& request, v1::StepResponse* response) { return DoStep(request, response, false); });
}

grpc::ServerUnaryReactor* EnvServiceImpl::CloseEnv(grpc::CallbackServerContext* context,
                                                   const v1::CloseEnvRequest* request,
                                                   v1::CloseEnvResponse* response) {
  return RunUnary(core_, context, "EnvService/CloseEnv",
                  [this, request, response] { return DoClose(*request, response); });
}

grpc::ServerUnaryReactor* EnvServiceImpl::Render(grpc::CallbackServerContext* context, const v1::RenderRequest* request,
                                                 v1::RenderResponse* response) {
  return RunUnary(core_, context, "EnvService/Render",
                  [this, request, response] { return DoRender(*request, response); });
}

absl::Status EnvServiceImpl::DoCreate(const grpc::CallbackServerContext* context, const v1::CreateEnvRequest& request,
                                      v1::CreateEnvResponse* response) {
  if (absl::Status s = CheckFinite(request); !s.ok()) return s;
  if (absl::Status s = CheckLabel("client_label", request.client_label(), core_.limits); !s.ok()) return s;
  if (absl::Status s = envs_.CheckCapacity(); !s.ok()) return s;  // before the expensive part
  absl::StatusOr<env::ScenarioSpec> scenario = ScenarioFromRequest(request, core_.limits);
  if (!scenario.ok()) return scenario.status();
  absl::StatusOr<env::Env> env = env::Env::Create(*std::move(scenario));
  if (!env.ok()) return env.status();
  EnvState state{*std::move(env), std::nullopt};
  if (request.has_seed()) state.first_seed = request.seed();
  state.render_scene = std::make_shared<const env::RenderScene>(env::RenderSceneFromScenario(state.env.Scenario()));
  // A step costs about physics_substeps × agents Box2D/behaviour updates: a few µs when small.
  state.cheap = state.env.Scenario().physics_substeps * state.env.Scenario().num_agents() <= 64;
  const env::EnvSpec spec = state.env.Spec();
  v1::EnvSpec spec_proto;
  EnvSpecToProto(spec, state.env.Scenario(), &spec_proto);
  absl::StatusOr<Registry<EnvState>::EntryPtr> entry = envs_.Add(std::move(state), request.client_label());
  if (!entry.ok()) return entry.status();
  response->set_env_id((*entry)->id);
  *response->mutable_spec() = std::move(spec_proto);
  core_.log.Info("env_created", {{"env_id", (*entry)->id},
                                 {"scenario", spec.scenario},
                                 {"agents", static_cast<std::int64_t>(spec.agents.size())},
                                 {"label", request.client_label()},
                                 {"peer", context->peer()},
                                 {"open_envs", static_cast<std::int64_t>(envs_.size())}});
  return absl::OkStatus();
}

std::optional<absl::Status> EnvServiceImpl::DoReset(const v1::ResetRequest& request, v1::ResetResponse* response,
                                                    bool may_block) {
  absl::StatusOr<env::ResetOptions> options = ResetOptionsFromProto(request);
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
  absl::StatusOr<env::ResetResult> result = state.env.Reset(seed, *options);
  if (!result.ok()) return result.status();
  state.reset_once = true;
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
  absl::StatusOr<env::StepResult> result =
      state.env.Step(absl::MakeConstSpan(request.action().data(), static_cast<size_t>(request.action_size())));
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
  return absl::OkStatus();
}

absl::Status EnvServiceImpl::DoClose(const v1::CloseEnvRequest& request, v1::CloseEnvResponse* response) {
  absl::StatusOr<Registry<EnvState>::EntryPtr> entry = envs_.Remove(request.env_id());
  if (!entry.ok()) return entry.status();
  // Remove() marked it closed under its mutex: no call is using it any more.
  response->set_steps((*entry)->value.steps);
  core_.log.Info("env_closed", {{"env_id", (*entry)->id},
                                {"reason", std::string("client")},
                                {"steps", static_cast<std::int64_t>((*entry)->value.steps)},
                                {"open_envs", static_cast<std::int64_t>(envs_.size())}});
  return absl::OkStatus();
}

absl::Status EnvServiceImpl::DoRender(const v1::RenderRequest& request, v1::RenderResponse* response) {
  if (absl::Status s = CheckFinite(request); !s.ok()) return s;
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
      return absl::InvalidArgumentError(absl::StrCat(
          "session_id: the session predicts ", session->num_agents, " agents, the env has ", num_agents,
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
    return absl::ResourceExhaustedError(absl::StrFormat(
        "the %dx%d frame is %d bytes (PNG%s), more than the server's message limit of %d bytes "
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
    core_.log.Info("env_reclaimed",
                   {{"env_id", entry->id},
                    {"reason", std::string("idle")},
                    {"idle_s", static_cast<double>(MonotonicNanos() - entry->last_used_ns.load()) * 1e-9},
                    {"steps", static_cast<std::int64_t>(entry->value.steps)},
                    {"open_envs", static_cast<std::int64_t>(envs_.size())}});
  }
}

void EnvServiceImpl::CloseAll() {
  for (const auto& entry : envs_.TakeAll()) {
    core_.log.Info("env_closed", {{"env_id", entry->id},
                                  {"reason", std::string("shutdown")},
                                  {"steps", static_cast<std::int64_t>(entry->value.steps)}});
  }
}

}  // namespace atom::server
