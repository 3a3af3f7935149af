// EnvService clients.
//
//  EnvClient   typed unary calls (and a StepStream) returning the proto messages, for tools
//              that want the whole response.
//  RemoteEnv   env::EnvInterface over EnvService: the closed loop of atom-bench (or any gym
//              driver) runs unchanged against a remote atomd. Observations, rewards and step
//              information are exactly those of an in-process env::Env on the same scenario
//              and seeds (float64 on the wire, copied bit for bit). Steps go over one
//              StepStream by default (the fast path), or one unary Step call each.
//
// Errors: absl::Status with the server's code and message, prefixed by the method
// ("EnvService/Step: action[0]: not finite"); see clients/cpp/connection.h for deadlines.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "atom/atom_predictor.h"
#include "atom/v1/env.grpc.pb.h"
#include "clients/cpp/connection.h"
#include "clients/cpp/round_trip_stream.h"
#include "env/env.h"

namespace atom::client {

class EnvClient {
 public:
  explicit EnvClient(std::shared_ptr<Connection> connection);

  absl::StatusOr<v1::ListScenariosResponse> ListScenarios();
  absl::StatusOr<v1::CreateEnvResponse> CreateEnv(const v1::CreateEnvRequest& request);
  absl::StatusOr<v1::ResetResponse> Reset(const v1::ResetRequest& request);
  absl::Status Step(const v1::StepRequest& request, v1::StepResponse* response);
  absl::StatusOr<v1::CloseEnvResponse> CloseEnv(const std::string& env_id);
  // A PNG (and, with include_rgb, raw RGB) of the env's current knot. Large RGB frames need
  // a server --max-message-bytes and ClientOptions::max_message_bytes to match.
  absl::StatusOr<v1::RenderResponse> Render(const v1::RenderRequest& request);

  using StepStream = RoundTripStream<v1::StepRequest, v1::StepResponse>;
  // Opened lazily by its first RoundTrip.
  std::unique_ptr<StepStream> NewStepStream();

  const std::shared_ptr<Connection>& connection() const { return connection_; }

 private:
  std::shared_ptr<Connection> connection_;
  std::unique_ptr<v1::EnvService::Stub> stub_;
};

struct RemoteEnvOptions {
  bool stream = true;            // steps over StepStream (else unary Step calls)
  bool close_on_destroy = true;  // CloseEnv in the destructor (errors ignored)
  // How often a CreateEnv or Step that failed with UNAVAILABLE or DEADLINE_EXCEEDED is sent
  // again (backoff 50 ms, doubling). Safe: creates carry a request_id and steps an
  // expected_step, so the server never creates or steps twice for one call (env.proto).
  int retries = 3;
};

class RemoteEnv final : public env::EnvInterface {
 public:
  // CreateEnv with the request as given (built-in name, inline text or message; seed).
  static absl::StatusOr<std::unique_ptr<RemoteEnv>> Create(std::shared_ptr<Connection> connection,
                                                           const v1::CreateEnvRequest& request,
                                                           const RemoteEnvOptions& options = {});
  // A built-in scenario by name.
  static absl::StatusOr<std::unique_ptr<RemoteEnv>> Create(std::shared_ptr<Connection> connection,
                                                           std::string_view scenario,
                                                           const RemoteEnvOptions& options = {});
  ~RemoteEnv() override;
  RemoteEnv(const RemoteEnv&) = delete;
  RemoteEnv& operator=(const RemoteEnv&) = delete;

  const env::EnvSpec& Spec() const override { return spec_; }
  SceneSpec MakeScene(int horizon) const override;
  absl::StatusOr<env::ResetResult> Reset(std::optional<std::uint64_t> seed, const env::ResetOptions& options) override;
  absl::StatusOr<env::StepResult> Step(const Vec2& velocity) override;

  const std::string& env_id() const { return env_id_; }
  // The spec as the server sent it (spaces, layout, bounds, scene, belief priors).
  const v1::EnvSpec& spec_proto() const { return spec_proto_; }
  // Per agent: the scenario's belief prior (AToM's prior θ), if the scenario sets one.
  const std::vector<std::optional<BehaviourParams>>& belief_priors() const { return belief_priors_; }
  // The last Step's full response (e.g. observation.flat as sent to gym clients).
  const v1::StepResponse& last_step_response() const { return step_response_; }
  // CloseEnv now (later calls fail). Idempotent.
  absl::Status Close();

 private:
  RemoteEnv(std::shared_ptr<Connection> connection, const RemoteEnvOptions& options);
  static std::string_view Intern(const std::string& name);

  EnvClient client_;
  RemoteEnvOptions options_;
  std::unique_ptr<EnvClient::StepStream> stream_;
  std::string env_id_;
  bool closed_ = false;
  v1::EnvSpec spec_proto_;
  env::EnvSpec spec_;
  SceneSpec scene_;
  std::vector<std::optional<BehaviourParams>> belief_priors_;

  std::uint32_t step_ = 0;  // the env's step as last answered: StepRequest.expected_step
  v1::StepRequest step_request_;
  v1::StepResponse step_response_;
  env::Observation observation_;
  env::ResetInfo reset_info_;
  env::StepInfo step_info_;
};

}  // namespace atom::client
