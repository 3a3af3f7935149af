#include "server/env_service.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "env/scenario_loader.h"

namespace atom::server {

EnvServiceImpl::EnvServiceImpl(ServerCore& core) : core_(core), envs_("env", "env_id", core.options.max_envs) {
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
  if (may_block) {
    if (absl::Status s = lease->Lock(); !s.ok()) return s;
  } else {
    absl::Status s;
    if (!lease->TryLock(&s)) return std::nullopt;
    if (!s.ok()) return s;
    if (!lease->value().cheap) return std::nullopt;
  }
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
  if (may_block) {
    if (absl::Status s = lease->Lock(); !s.ok()) return s;
  } else {
    absl::Status s;
    if (!lease->TryLock(&s)) return std::nullopt;
    if (!s.ok()) return s;
    if (!lease->value().cheap) return std::nullopt;
  }
  EnvState& state = lease->value();
  absl::StatusOr<env::StepResult> result =
      state.env.Step(absl::MakeConstSpan(request.action().data(), static_cast<size_t>(request.action_size())));
  if (!result.ok()) return result.status();
  ++state.steps;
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
