// EnvService (proto/atom/v1/env.proto): gym-style environments over gRPC.
//
// Lifecycle of an environment: CreateEnv (validated scenario → env::Env, registered under a
// fresh id) → Reset/Step/StepStream/Render (serialised per id) → CloseEnv, or reclaimed by the
// idle reaper (Server), or dropped at shutdown. Each transition writes one JSON log line.
// Threading: see server/service_core.h; every call's work runs on the worker pool.
//
// Render draws with env/render.h. The env keeps no history, so each env here keeps its
// agents' trails: the positions since the last Reset, at most kMaxTrailPoints per agent drawn.
// A frame is copied under the env's lock and drawn after releasing it (steps are not held up
// by drawing); a predictor session's last prediction is copied under the session's lock
// first (PredictorServiceImpl::LastPrediction), so no call ever holds two entries' locks.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "atom/v1/env.grpc.pb.h"
#include "env/env.h"
#include "env/render.h"
#include "env/vector_env.h"
#include "server/predictor_service.h"
#include "server/registry.h"
#include "server/request_ids.h"
#include "server/service_core.h"

namespace atom::server {

// Trail points per agent Render draws at most (the most recent ones of the round).
inline constexpr int kMaxTrailPoints = 512;

// A step applied with an expected_step: what a retry of that very request is answered with.
struct AppliedStep {
  std::uint32_t from = 0;  // the expected_step
  std::vector<double> action;
  v1::StepResponse response;
};

class EnvServiceImpl final : public CheckedStreams<v1::EnvService::CallbackService> {
 public:
  // `predictors`: whose sessions Render may draw; must outlive this service.
  EnvServiceImpl(ServerCore& core, PredictorServiceImpl& predictors);

  grpc::ServerUnaryReactor* ListScenarios(grpc::CallbackServerContext* context, const v1::ListScenariosRequest* request,
                                          v1::ListScenariosResponse* response) override;
  grpc::ServerUnaryReactor* CreateEnv(grpc::CallbackServerContext* context, const v1::CreateEnvRequest* request,
                                      v1::CreateEnvResponse* response) override;
  grpc::ServerUnaryReactor* Reset(grpc::CallbackServerContext* context, const v1::ResetRequest* request,
                                  v1::ResetResponse* response) override;
  grpc::ServerUnaryReactor* Step(grpc::CallbackServerContext* context, const v1::StepRequest* request,
                                 v1::StepResponse* response) override;
  // Served raw (see StreamReactor), in place of the generated typed handler.
  RawBidiReactor* OpenStepStream(grpc::CallbackServerContext* context);
  grpc::ServerUnaryReactor* CloseEnv(grpc::CallbackServerContext* context, const v1::CloseEnvRequest* request,
                                     v1::CloseEnvResponse* response) override;
  grpc::ServerUnaryReactor* Render(grpc::CallbackServerContext* context, const v1::RenderRequest* request,
                                   v1::RenderResponse* response) override;

  grpc::ServerUnaryReactor* CreateVectorEnv(grpc::CallbackServerContext* context,
                                            const v1::CreateVectorEnvRequest* request,
                                            v1::CreateVectorEnvResponse* response) override;
  grpc::ServerUnaryReactor* VectorReset(grpc::CallbackServerContext* context, const v1::VectorResetRequest* request,
                                        v1::VectorResetResponse* response) override;
  grpc::ServerUnaryReactor* VectorStep(grpc::CallbackServerContext* context, const v1::VectorStepRequest* request,
                                       v1::VectorStepResponse* response) override;
  RawBidiReactor* OpenVectorStepStream(grpc::CallbackServerContext* context);
  grpc::ServerUnaryReactor* CloseVectorEnv(grpc::CallbackServerContext* context,
                                           const v1::CloseVectorEnvRequest* request,
                                           v1::CloseVectorEnvResponse* response) override;

  int size() const { return envs_.size(); }
  // Env slots in use: one per env, N per vector env of N (bounded by --max-envs).
  int slots_in_use() const;
  // Closes environments idle for at least timeout_ns (one env_reclaimed line each).
  void ReclaimIdle(std::int64_t timeout_ns);
  // Drops every environment (shutdown).
  void CloseAll();

 private:
  struct EnvState {
    env::Env env;
    std::optional<std::uint64_t> first_seed;  // CreateEnv's seed, for the first Reset without one
    bool reset_once = false;
    std::uint64_t steps = 0;
    // Steps may run inline on a reactor thread (server/service_core.h): set at creation from
    // the estimated work of a step, cleared for good by the first step or reset measured slow.
    bool cheap = false;
    std::shared_ptr<const env::RenderScene> render_scene{};  // built once: the scenario is fixed
    // Per agent, positions since the last Reset, oldest first; at most 2·kMaxTrailPoints
    // (trimmed to the last kMaxTrailPoints when full: amortised O(1) per step).
    std::vector<Path2> trails{};
    std::string request_id{};  // CreateEnv's, forgotten when the env closes
    std::string peer{};        // PeerKey of the creator, whose slot this env holds
    // The last step applied with an expected_step, replayed to a retry of that very request.
    std::optional<AppliedStep> last_step{};
  };

  // A vector env (env/vector_env.h). Its calls always run on the worker pool.
  struct VectorEnvState {
    env::VectorEnv vector;
    std::optional<std::uint64_t> first_seed;
    bool reset_once = false;
    std::uint64_t steps = 0;
    std::vector<double> actions{};  // the decoded batch, reused
    std::string peer{};             // PeerKey of the creator, whose slots this holds
  };

  // --max-envs counts envs and vector sub-envs together; --max-envs-per-peer the same per
  // client address (PeerKey), so that one client cannot take every slot.
  class SlotBudget {
   public:
    SlotBudget(int max, int max_per_peer) : max_(max), per_peer_(max_per_peer, "--max-envs-per-peer") {}
    // RESOURCE_EXHAUSTED if fewer than count are free in total or for this peer.
    absl::Status Take(const std::string& peer, int count);
    void Give(const std::string& peer, int count);
    int used() const;

   private:
    const int max_;
    PeerQuota per_peer_;
    mutable std::mutex mutex_;
    int used_ = 0;
  };

  absl::Status DoCreateVector(const grpc::CallbackServerContext* context, const v1::CreateVectorEnvRequest& request,
                              v1::CreateVectorEnvResponse* response);
  absl::Status DoVectorReset(const v1::VectorResetRequest& request, v1::VectorResetResponse* response);
  absl::Status DoVectorStep(const v1::VectorStepRequest& request, v1::VectorStepResponse* response);
  absl::Status DoCloseVector(const v1::CloseVectorEnvRequest& request, v1::CloseVectorEnvResponse* response);

  absl::Status DoCreate(const grpc::CallbackServerContext* context, const v1::CreateEnvRequest& request,
                        v1::CreateEnvResponse* response);
  // may_block as DoStep (a reset rebuilds the Box2D world: as cheap as a few steps).
  std::optional<absl::Status> DoReset(const v1::ResetRequest& request, v1::ResetResponse* response, bool may_block);
  // may_block = false: the reactor's fast path; nullopt if the step would wait for the env's
  // lock or is not cheap (the call then goes to the pool with may_block = true).
  std::optional<absl::Status> DoStep(const v1::StepRequest& request, v1::StepResponse* response, bool may_block);
  // A StepRequest with expected_step: nullopt = apply it; OK = *response holds the replayed
  // response of that very step; an error = answer it.
  static std::optional<absl::Status> CheckExpectedStep(const v1::StepRequest& request, const EnvState& state,
                                                       v1::StepResponse* response);
  absl::Status DoClose(const v1::CloseEnvRequest& request, v1::CloseEnvResponse* response);
  absl::Status DoRender(const v1::RenderRequest& request, v1::RenderResponse* response);

  ServerCore& core_;
  PredictorServiceImpl& predictors_;
  Registry<EnvState> envs_;
  Registry<VectorEnvState> vector_envs_;
  SlotBudget slots_;
  RequestIds<v1::CreateEnvResponse> create_ids_;
  v1::ListScenariosResponse scenarios_;  // built once
};

}  // namespace atom::server
