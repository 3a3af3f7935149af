#include "clients/cpp/env_client.h"

#include <algorithm>
#include <mutex>
#include <random>
#include <type_traits>
#include <set>
#include <utility>

#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "clients/cpp/client_convert.h"

namespace atom::client {
namespace {

bool Retryable(const absl::Status& status) { return absl::IsUnavailable(status) || absl::IsDeadlineExceeded(status); }

// Runs `call` until it succeeds, fails for good, or `retries` repeats are used up.
template <typename Call>
auto WithRetries(int retries, Call call) {
  auto result = call();
  absl::Duration backoff = absl::Milliseconds(50);
  for (int attempt = 0; attempt < retries; ++attempt) {
    absl::Status status;
    if constexpr (std::is_same_v<decltype(result), absl::Status>) {
      status = result;
    } else {
      status = result.status();
    }
    if (status.ok() || !Retryable(status)) break;
    absl::SleepFor(backoff);
    backoff = std::min(2 * backoff, absl::Seconds(2));
    result = call();
  }
  return result;
}

std::string RandomRequestId() {
  std::random_device device;
  return absl::StrFormat("%08x%08x%08x%08x", device(), device(), device(), device());
}

}  // namespace

EnvClient::EnvClient(std::shared_ptr<Connection> connection)
    : connection_(std::move(connection)), stub_(v1::EnvService::NewStub(connection_->channel())) {}

absl::StatusOr<v1::ListScenariosResponse> EnvClient::ListScenarios() {
  auto context = connection_->NewContext();
  v1::ListScenariosResponse response;
  grpc::Status status = stub_->ListScenarios(context.get(), v1::ListScenariosRequest(), &response);
  if (!status.ok()) return connection_->ToStatus(status, "EnvService/ListScenarios");
  return response;
}

absl::StatusOr<v1::CreateEnvResponse> EnvClient::CreateEnv(const v1::CreateEnvRequest& request) {
  auto context = connection_->NewContext();
  v1::CreateEnvResponse response;
  grpc::Status status = stub_->CreateEnv(context.get(), request, &response);
  if (!status.ok()) return connection_->ToStatus(status, "EnvService/CreateEnv");
  return response;
}

absl::StatusOr<v1::ResetResponse> EnvClient::Reset(const v1::ResetRequest& request) {
  auto context = connection_->NewContext();
  v1::ResetResponse response;
  grpc::Status status = stub_->Reset(context.get(), request, &response);
  if (!status.ok()) return connection_->ToStatus(status, "EnvService/Reset");
  return response;
}

absl::Status EnvClient::Step(const v1::StepRequest& request, v1::StepResponse* response) {
  auto context = connection_->NewContext();
  return connection_->ToStatus(stub_->Step(context.get(), request, response), "EnvService/Step");
}

absl::StatusOr<v1::CloseEnvResponse> EnvClient::CloseEnv(const std::string& env_id) {
  auto context = connection_->NewContext();
  v1::CloseEnvRequest request;
  request.set_env_id(env_id);
  v1::CloseEnvResponse response;
  grpc::Status status = stub_->CloseEnv(context.get(), request, &response);
  if (!status.ok()) return connection_->ToStatus(status, "EnvService/CloseEnv");
  return response;
}

absl::StatusOr<v1::RenderResponse> EnvClient::Render(const v1::RenderRequest& request) {
  auto context = connection_->NewContext();
  v1::RenderResponse response;
  grpc::Status status = stub_->Render(context.get(), request, &response);
  if (!status.ok()) return connection_->ToStatus(status, "EnvService/Render");
  return response;
}

std::unique_ptr<EnvClient::StepStream> EnvClient::NewStepStream() {
  v1::EnvService::Stub* stub = stub_.get();
  return std::make_unique<StepStream>(connection_, "EnvService/StepStream",
                                      [stub](grpc::ClientContext* context) { return stub->StepStream(context); });
}

RemoteEnv::RemoteEnv(std::shared_ptr<Connection> connection, const RemoteEnvOptions& options)
    : client_(std::move(connection)), options_(options) {}

absl::StatusOr<std::unique_ptr<RemoteEnv>> RemoteEnv::Create(std::shared_ptr<Connection> connection,
                                                             std::string_view scenario,
                                                             const RemoteEnvOptions& options) {
  v1::CreateEnvRequest request;
  request.set_name(std::string(scenario));
  return Create(std::move(connection), request, options);
}

absl::StatusOr<std::unique_ptr<RemoteEnv>> RemoteEnv::Create(std::shared_ptr<Connection> connection,
                                                             const v1::CreateEnvRequest& request,
                                                             const RemoteEnvOptions& options) {
  std::unique_ptr<RemoteEnv> env(new RemoteEnv(std::move(connection), options));
  v1::CreateEnvRequest create = request;
  if (create.request_id().empty()) create.set_request_id(RandomRequestId());
  absl::StatusOr<v1::CreateEnvResponse> created =
      WithRetries(options.retries, [&] { return env->client_.CreateEnv(create); });
  if (!created.ok()) return created.status();
  env->env_id_ = created->env_id();
  env->spec_proto_ = created->spec();
  env->spec_ = EnvSpecFromProto(env->spec_proto_);
  env->scene_ = SceneFromProto(env->spec_proto_.scene());
  for (const v1::AgentInfo& a : env->spec_proto_.agents()) {
    if (a.has_belief_prior()) {
      env->belief_priors_.push_back(BehaviourParams{a.belief_prior().v_max(), a.belief_prior().preferred_distance()});
    } else {
      env->belief_priors_.push_back(std::nullopt);
    }
  }
  env->step_request_.set_env_id(env->env_id_);
  if (options.stream) env->stream_ = env->client_.NewStepStream();
  return env;
}

RemoteEnv::~RemoteEnv() {
  if (options_.close_on_destroy) Close().IgnoreError();
}

absl::Status RemoteEnv::Close() {
  if (closed_) return absl::OkStatus();
  closed_ = true;
  if (stream_ != nullptr) stream_->Close();
  absl::StatusOr<v1::CloseEnvResponse> closed = client_.CloseEnv(env_id_);
  return closed.status();
}

SceneSpec RemoteEnv::MakeScene(int horizon) const {
  SceneSpec scene = scene_;
  scene.horizon = horizon;
  return scene;
}

absl::StatusOr<env::ResetResult> RemoteEnv::Reset(std::optional<std::uint64_t> seed, const env::ResetOptions& options) {
  v1::ResetRequest request;
  request.set_env_id(env_id_);
  if (seed.has_value()) request.set_seed(*seed);
  if (options.round.has_value()) {
    if (*options.round < 0) return absl::InvalidArgumentError("Reset: options.round must be >= 0");
    request.mutable_options()->set_round(static_cast<std::uint32_t>(*options.round));
  }
  request.mutable_options()->set_restart(options.restart);
  absl::StatusOr<v1::ResetResponse> response = client_.Reset(request);
  if (!response.ok()) return response.status();
  step_ = response->step();
  ObservationFromProto(response->observation(), &observation_);
  ResetInfoFromProto(response->info(), &reset_info_);
  return env::ResetResult{&observation_, &reset_info_};
}

absl::StatusOr<env::StepResult> RemoteEnv::Step(const Vec2& velocity) {
  step_request_.clear_action();
  step_request_.add_action(velocity.x());
  step_request_.add_action(velocity.y());
  step_request_.set_expected_step(step_);
  // A failed round trip closes the stream; the next one opens a new stream.
  const absl::Status status = WithRetries(options_.retries, [this] {
    return stream_ != nullptr ? stream_->RoundTrip(step_request_, &step_response_)
                              : client_.Step(step_request_, &step_response_);
  });
  if (!status.ok()) return status;
  step_ = step_response_.step();
  ObservationFromProto(step_response_.observation(), &observation_);
  StepInfoFromProto(
      step_response_.info(), [this](const std::string& name) { return Intern(name); }, &step_info_);
  return env::StepResult{&observation_, step_response_.reward(), step_response_.terminated(),
                         step_response_.truncated(), &step_info_};
}

// Behaviour-model names live for the whole process (like the in-process Env's literals), so
// copies of a StepInfo stay valid after the RemoteEnv is gone. There are only a few names.
std::string_view RemoteEnv::Intern(const std::string& name) {
  static std::mutex mutex;
  static auto* names = new std::set<std::string, std::less<>>();
  std::lock_guard<std::mutex> lock(mutex);
  return *names->insert(name).first;
}

}  // namespace atom::client
