#include "clients/bench/remote_parts.h"

#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include <google/protobuf/text_format.h>

#include "absl/strings/str_cat.h"
#include "clients/bench/policies.h"
#include "clients/cpp/env_client.h"
#include "clients/cpp/planner_client.h"
#include "clients/cpp/predictor_client.h"
#include "env/scenario_loader.h"

namespace atom::bench {
namespace {

constexpr char kClientLabel[] = "atom-bench";

bool IsScripted(v1::HumanBehavior::ModelCase model) {
  return model == v1::HumanBehavior::kScriptedPath || model == v1::HumanBehavior::kDoorway;
}

// A built-in scenario goes by name (the server embeds the same files); a path is sent inline; a
// noisy one as a message with the noise set.
absl::StatusOr<v1::CreateEnvRequest> CreateEnvRequestFor(const std::string& source, std::optional<double> human_noise) {
  v1::CreateEnvRequest request;
  request.set_client_label(kClientLabel);
  const absl::StatusOr<std::string_view> builtin = env::BuiltinScenarioText(source);
  if (builtin.ok() && !human_noise) {
    request.set_name(source);
    return request;
  }
  absl::StatusOr<std::string> text = builtin.ok() ? std::string(*builtin) : client::ReadTextFile(source);
  if (!text.ok()) return text.status();
  if (!human_noise) {
    request.set_scenario_text(*std::move(text));
    return request;
  }
  v1::Scenario message;  // the run loaded the same text: it parses
  if (!google::protobuf::TextFormat::ParseFromString(*text, &message)) {
    return absl::InvalidArgumentError(absl::StrCat(source, ": not a scenario in text format"));
  }
  SetScriptedHumanNoise(message, *human_noise);
  *request.mutable_scenario_message() = std::move(message);
  return request;
}

absl::StatusOr<RunParts> MakeRemoteParts(const std::shared_ptr<client::Connection>& connection,
                                         const RunPartsRequest& request) {
  absl::StatusOr<v1::CreateEnvRequest> create = CreateEnvRequestFor(request.scenario_source, request.human_noise);
  if (!create.ok()) return create.status();
  absl::StatusOr<std::unique_ptr<client::RemoteEnv>> env = client::RemoteEnv::Create(connection, *create);
  if (!env.ok()) return env.status();
  const SceneSpec scene = (*env)->MakeScene(request.horizon);

  RunParts parts;
  if (request.predictor != "none") {
    absl::StatusOr<std::unique_ptr<client::RemotePredictor>> predictor = client::RemotePredictor::Create(
        connection, request.predictor, scene, request.predictor_config, {.client_label = kClientLabel});
    if (!predictor.ok()) return predictor.status();
    parts.predictor = *std::move(predictor);
  }
  if (request.planner == "sampling_mpc") {
    auto planner = std::make_unique<client::RemotePlanner>(
        connection, client::PlannerChoice{.preset = "", .params = BenchMpcParams(*request.scenario)});
    parts.policy = std::make_unique<PlannerPolicy>(std::move(planner), scene);
  } else {  // go_to_goal needs no service
    absl::StatusOr<std::unique_ptr<RobotPolicy>> policy = MakePolicy(request.planner, *request.scenario, scene);
    if (!policy.ok()) return policy.status();
    parts.policy = *std::move(policy);
  }
  parts.env = *std::move(env);
  return parts;
}

}  // namespace

void SetScriptedHumanNoise(v1::Scenario& scenario, double sigma) {
  // The round entries first, against the defaults as they were: an entry without noise_std of
  // its own inherits its default's (env/scenario_loader.cc, Merge).
  for (v1::Round& round : *scenario.mutable_rounds()) {
    for (v1::HumanBehavior& entry : *round.mutable_humans()) {
      const v1::Agent* agent = nullptr;
      for (const v1::Agent& a : scenario.agents()) {
        if (a.name() == entry.agent()) agent = &a;
      }
      const bool has_default = agent != nullptr && agent->has_default_behavior();
      const v1::HumanBehavior::ModelCase model = entry.model_case() != v1::HumanBehavior::MODEL_NOT_SET || !has_default
                                                     ? entry.model_case()
                                                     : agent->default_behavior().model_case();
      if (IsScripted(model)) {
        entry.set_noise_std(sigma);
      } else if (!entry.has_noise_std() && has_default && agent->default_behavior().has_noise_std()) {
        entry.set_noise_std(agent->default_behavior().noise_std());
      }
    }
  }
  for (v1::Agent& agent : *scenario.mutable_agents()) {
    if (agent.has_default_behavior() && IsScripted(agent.default_behavior().model_case())) {
      agent.mutable_default_behavior()->set_noise_std(sigma);
    }
  }
}

RunPartsFactory RemoteRunParts(std::shared_ptr<client::Connection> connection) {
  return [connection = std::move(connection)](const RunPartsRequest& request) {
    return MakeRemoteParts(connection, request);
  };
}

RunPartsFactory WithRemotePredictor(RunPartsFactory base, std::shared_ptr<client::Connection> predictors) {
  return [base = std::move(base),
          predictors = std::move(predictors)](const RunPartsRequest& request) -> absl::StatusOr<RunParts> {
    RunPartsRequest without = request;
    without.predictor = "none";
    absl::StatusOr<RunParts> parts = base(without);
    if (!parts.ok() || request.predictor == "none") return parts;
    absl::StatusOr<std::unique_ptr<client::RemotePredictor>> predictor =
        client::RemotePredictor::Create(predictors, request.predictor, parts->env->MakeScene(request.horizon),
                                        request.predictor_config, {.client_label = kClientLabel});
    if (!predictor.ok()) return predictor.status();
    parts->predictor = *std::move(predictor);
    return parts;
  };
}

absl::StatusOr<PredictorCatalog> RemotePredictorCatalog(std::shared_ptr<client::Connection> connection,
                                                        std::string source) {
  absl::StatusOr<v1::ListPredictorsResponse> listed = client::PredictorClient(std::move(connection)).ListPredictors();
  if (!listed.ok()) return listed.status();
  PredictorCatalog catalog{.source = std::move(source), .kinds = {}};
  for (const std::string& kind : listed->kinds()) {
    PredictorTraits traits;
    traits.kind = kind;
    for (const v1::PredictorInfo& info : listed->predictors()) {
      if (info.kind() != kind) continue;
      traits.has_theta = info.has_theta();
      traits.robot_is_belief = info.robot_is_belief();
    }
    catalog.kinds.push_back(std::move(traits));
  }
  if (catalog.kinds.empty()) return absl::FailedPreconditionError("ListPredictors: the server offers no predictor");
  return catalog;
}

absl::Status CheckServer(std::shared_ptr<client::Connection> connection) {
  return client::EnvClient(std::move(connection)).ListScenarios().status();
}

}  // namespace atom::bench
