// libFuzzer target: every request type of EnvService, PredictorService and PlannerService.
// The first byte selects the request message (kRequestTypes below, modulo their count), the
// rest is parsed as that serialised message and goes through what the server does with it
// before any registry lookup: CheckFieldValues, labels, and the request's conversion/validation
// functions of server/convert.h. Accepted env requests are then applied to real in-process
// envs (a CreateEnv's scenario is built, reset and stepped; Reset options and Step actions
// are applied to a built-in env), accepted Observe/Render inputs are converted against the
// built-in scene. Seeds: tests/fuzz/corpus/requests (one valid request of each type).
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "atom/v1/env.pb.h"
#include "atom/v1/planner.pb.h"
#include "atom/v1/predictor.pb.h"
#include "server/convert.h"
#include "tests/fuzz/fuzz_common.h"
#include "tests/fuzz/request_types.h"

namespace atom::fuzz {
namespace {

using google::protobuf::Message;
using server::ConvertLimits;

std::unique_ptr<Message> NewRequest(RequestType type) {
  switch (type) {
    case kListScenarios:
      return std::make_unique<v1::ListScenariosRequest>();
    case kCreateEnv:
      return std::make_unique<v1::CreateEnvRequest>();
    case kReset:
      return std::make_unique<v1::ResetRequest>();
    case kStep:
      return std::make_unique<v1::StepRequest>();
    case kCloseEnv:
      return std::make_unique<v1::CloseEnvRequest>();
    case kRender:
      return std::make_unique<v1::RenderRequest>();
    case kCreateVectorEnv:
      return std::make_unique<v1::CreateVectorEnvRequest>();
    case kVectorReset:
      return std::make_unique<v1::VectorResetRequest>();
    case kVectorStep:
      return std::make_unique<v1::VectorStepRequest>();
    case kCloseVectorEnv:
      return std::make_unique<v1::CloseVectorEnvRequest>();
    case kListPredictors:
      return std::make_unique<v1::ListPredictorsRequest>();
    case kCreateSession:
      return std::make_unique<v1::CreateSessionRequest>();
    case kObserve:
      return std::make_unique<v1::ObserveRequest>();
    case kCloseSession:
      return std::make_unique<v1::CloseSessionRequest>();
    case kPlan:
      return std::make_unique<v1::PlanRequest>();
    case kNumRequestTypes:
      break;
  }
  return nullptr;
}

// A built-in env, reset, that Reset/Step requests are applied to (fresh per input, so that
// every input replays alone).
env::Env FreshEnv() {
  absl::StatusOr<env::Env> env = env::MakeEnv("exchange");
  if (!env.ok()) __builtin_trap();
  return *std::move(env);
}

void Run(RequestType type, const Message& message) {
  const ConvertLimits limits;
  if (!server::CheckFieldValues(message).ok()) return;
  switch (type) {
    case kCreateEnv: {
      const auto& r = static_cast<const v1::CreateEnvRequest&>(message);
      if (!server::CheckLabel("client_label", r.client_label(), limits).ok()) return;
      absl::StatusOr<env::ScenarioSpec> spec = server::ScenarioFromRequest(r, limits);
      if (!spec.ok()) return;
      if (CheapToRun(*spec)) {
        absl::StatusOr<env::Env> env = env::Env::Create(*spec);
        if (env.ok()) {
          v1::EnvSpec proto;
          server::EnvSpecToProto(env->Spec(), env->Scenario(), &proto);
        }
      }
      Exercise(*std::move(spec), r.has_seed() ? std::optional<std::uint64_t>(r.seed()) : std::nullopt);
      return;
    }
    case kReset: {
      const auto& r = static_cast<const v1::ResetRequest&>(message);
      absl::StatusOr<env::ResetOptions> options = server::ResetOptionsFromProto(r.options());
      if (!options.ok()) return;
      env::Env env = FreshEnv();
      absl::StatusOr<env::ResetResult> reset =
          env.Reset(r.has_seed() ? std::optional<std::uint64_t>(r.seed()) : std::nullopt, *options);
      if (reset.ok()) {
        v1::Observation observation;
        server::ObservationToProto(*reset->observation, &observation);
        v1::ResetInfo info;
        server::ResetInfoToProto(*reset->info, &info);
      }
      return;
    }
    case kStep: {
      const auto& r = static_cast<const v1::StepRequest&>(message);
      if (!server::CheckAction(r).ok()) return;
      env::Env env = FreshEnv();
      if (!env.Reset(std::uint64_t{0}).ok()) __builtin_trap();
      absl::StatusOr<env::StepResult> step = env.Step(absl::MakeConstSpan(r.action().data(), r.action_size()));
      if (step.ok()) {
        v1::Observation observation;
        server::ObservationToProto(*step->observation, &observation);
        v1::StepInfo info;
        server::StepInfoToProto(*step->info, &info);
      }
      return;
    }
    case kRender: {
      const auto& r = static_cast<const v1::RenderRequest&>(message);
      (void)server::RenderOptionsFromProto(r.options());
      if (r.has_prediction()) {
        (void)server::PredictionPathsFromProto(r.prediction(), static_cast<int>(FreshEnv().Spec().agents.size()));
      }
      return;
    }
    case kCreateVectorEnv: {
      const auto& r = static_cast<const v1::CreateVectorEnvRequest&>(message);
      absl::StatusOr<env::ScenarioSpec> spec = server::ScenarioFromVectorRequest(r, limits);
      (void)server::VectorEnvOptionsFromProto(r, limits);
      if (spec.ok()) Exercise(*std::move(spec), std::nullopt);
      return;
    }
    case kVectorReset: {
      (void)server::ResetOptionsFromProto(static_cast<const v1::VectorResetRequest&>(message).options());
      return;
    }
    case kVectorStep: {
      const auto& r = static_cast<const v1::VectorStepRequest&>(message);
      std::vector<double> actions;
      for (int num_envs : {1, 4, limits.max_vector_envs})
        (void)server::ActionsFromTensor(r.actions(), num_envs, &actions);
      return;
    }
    case kCreateSession: {
      const auto& r = static_cast<const v1::CreateSessionRequest&>(message);
      if (!server::CheckLabel("client_label", r.client_label(), limits).ok()) return;
      absl::StatusOr<SceneSpec> scene = server::SceneFromProto(r.scene());
      if (!scene.ok()) return;
      v1::Scene round_trip;
      server::SceneToProto(*scene, &round_trip);
      absl::StatusOr<PredictorConfig> config = server::PredictorConfigFromProto(r.config(), *scene, limits);
      if (!config.ok()) return;
      if (absl::StatusOr<const PredictorEntry*> kind = FindPredictor(r.predictor()); kind.ok()) {
        (void)(*kind)->session_bytes(*scene, *config);
      }
      return;
    }
    case kObserve: {
      const auto& r = static_cast<const v1::ObserveRequest&>(message);
      (void)server::JointObservationFromProto(r.observation(), FreshEnv().MakeScene(10));
      return;
    }
    case kPlan: {
      const auto& r = static_cast<const v1::PlanRequest&>(message);
      absl::StatusOr<PlanningProblem> problem = server::PlanningProblemFromProto(r);
      absl::StatusOr<SamplingMpcParams> params = server::PlannerParamsFromProto(r);
      if (problem.ok() && params.ok()) (void)server::PlanWork(*problem, *params);
      return;
    }
    case kListScenarios:
    case kCloseEnv:
    case kCloseVectorEnv:
    case kListPredictors:
    case kCloseSession:
    case kNumRequestTypes:
      return;  // nothing but ids and CheckFieldValues before the registry
  }
}

}  // namespace
}  // namespace atom::fuzz

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  atom::fuzz::QuietProtobuf();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const auto type = static_cast<atom::fuzz::RequestType>(data[0] % atom::fuzz::kNumRequestTypes);
  std::unique_ptr<google::protobuf::Message> message = atom::fuzz::NewRequest(type);
  if (!message->ParseFromArray(data + 1, static_cast<int>(size - 1))) return 0;
  atom::fuzz::Run(type, *message);
  return 0;
}
