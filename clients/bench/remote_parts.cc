#include "clients/bench/remote_parts.h"

#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "clients/bench/policies.h"
#include "clients/cpp/env_client.h"
#include "clients/cpp/planner_client.h"
#include "clients/cpp/predictor_client.h"
#include "env/scenario_loader.h"

namespace atom::bench {
namespace {

constexpr char kClientLabel[] = "atom-bench";

// A built-in scenario goes by name (the server embeds the same files); a path is sent inline.
absl::StatusOr<v1::CreateEnvRequest> CreateEnvRequestFor(const std::string& source) {
  v1::CreateEnvRequest request;
  request.set_client_label(kClientLabel);
  if (env::BuiltinScenarioText(source).ok()) {
    request.set_name(source);
    return request;
  }
  absl::StatusOr<std::string> text = client::ReadTextFile(source);
  if (!text.ok()) return text.status();
  request.set_scenario_text(*std::move(text));
  return request;
}

absl::StatusOr<RunParts> MakeRemoteParts(const std::shared_ptr<client::Connection>& connection,
                                         const RunPartsRequest& request) {
  absl::StatusOr<v1::CreateEnvRequest> create = CreateEnvRequestFor(request.scenario_source);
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
        connection, client::PlannerChoice{.preset = "", .params = BenchMpcParams(request.scenario->name)});
    parts.policy = std::make_unique<PlannerPolicy>(std::move(planner), scene);
  } else {  // go_to_goal needs no service
    absl::StatusOr<std::unique_ptr<RobotPolicy>> policy = MakePolicy(request.planner, request.scenario->name, scene);
    if (!policy.ok()) return policy.status();
    parts.policy = *std::move(policy);
  }
  parts.env = *std::move(env);
  return parts;
}

}  // namespace

RunPartsFactory RemoteRunParts(std::shared_ptr<client::Connection> connection) {
  return [connection = std::move(connection)](const RunPartsRequest& request) {
    return MakeRemoteParts(connection, request);
  };
}

absl::Status CheckServer(std::shared_ptr<client::Connection> connection) {
  return client::EnvClient(std::move(connection)).ListScenarios().status();
}

}  // namespace atom::bench
