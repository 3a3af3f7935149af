#include "clients/cpp/vector_env_client.h"

#include <bit>
#include <cstring>
#include <utility>

#include "absl/strings/str_cat.h"

namespace atom::client {
namespace {

static_assert(std::endian::native == std::endian::little, "Tensor data is little-endian: add byte swapping");

template <typename T>
constexpr v1::DType DTypeOf() {
  if constexpr (std::is_same_v<T, float>) return v1::DTYPE_FLOAT32;
  if constexpr (std::is_same_v<T, double>) return v1::DTYPE_FLOAT64;
  if constexpr (std::is_same_v<T, std::uint8_t>) return v1::DTYPE_UINT8;
  return v1::DTYPE_INT32;
}

// Copies a Tensor of `rows` × `cols` (cols = 0: a vector of `rows`) into `out`.
template <typename T>
absl::Status FromTensor(const v1::Tensor& t, std::string_view field, std::int64_t rows, std::int64_t cols,
                        std::vector<T>* out) {
  const bool shape_ok = cols == 0 ? (t.shape_size() == 1 && t.shape(0) == rows)
                                  : (t.shape_size() == 2 && t.shape(0) == rows && t.shape(1) == cols);
  const std::int64_t count = cols == 0 ? rows : rows * cols;
  if (t.dtype() != DTypeOf<T>() || !shape_ok || t.data().size() != static_cast<size_t>(count) * sizeof(T)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "VectorBatch.", std::string(field), ": dtype ", static_cast<int>(t.dtype()), ", ", t.shape_size(), " dims, ",
        t.data().size(), " bytes do not match ", count, " elements of dtype ", static_cast<int>(DTypeOf<T>())));
  }
  out->resize(static_cast<size_t>(count));
  std::memcpy(out->data(), t.data().data(), t.data().size());
  return absl::OkStatus();
}

}  // namespace

absl::Status VectorBatchFromProto(const v1::VectorBatch& p, int observation_size, env::VectorBatch* out) {
  const std::int64_t n = p.num_envs(), d = observation_size;
  out->num_envs = static_cast<int>(n);
  out->observation_size = observation_size;
  for (absl::Status s :
       {FromTensor(p.observations(), "observations", n, d, &out->observations),
        FromTensor(p.rewards(), "rewards", n, 0, &out->rewards),
        FromTensor(p.terminated(), "terminated", n, 0, &out->terminated),
        FromTensor(p.truncated(), "truncated", n, 0, &out->truncated),
        FromTensor(p.round(), "round", n, 0, &out->round), FromTensor(p.step(), "step", n, 0, &out->step),
        FromTensor(p.collisions(), "collisions", n, 0, &out->collisions),
        FromTensor(p.reached_goal(), "reached_goal", n, 0, &out->reached_goal),
        FromTensor(p.autoreset(), "autoreset", n, 0, &out->autoreset)}) {
    if (!s.ok()) return s;
  }
  if (p.has_final_valid()) {
    for (absl::Status s : {FromTensor(p.final_valid(), "final_valid", n, 0, &out->final_valid),
                           FromTensor(p.final_observations(), "final_observations", n, d, &out->final_observations),
                           FromTensor(p.final_round(), "final_round", n, 0, &out->final_round),
                           FromTensor(p.final_step(), "final_step", n, 0, &out->final_step),
                           FromTensor(p.final_collisions(), "final_collisions", n, 0, &out->final_collisions),
                           FromTensor(p.final_reached_goal(), "final_reached_goal", n, 0, &out->final_reached_goal)}) {
      if (!s.ok()) return s;
    }
  }
  out->prediction_failures = static_cast<std::int64_t>(p.prediction_failures());
  return absl::OkStatus();
}

RemoteVectorEnv::RemoteVectorEnv(std::shared_ptr<Connection> connection, const RemoteVectorEnvOptions& options)
    : connection_(std::move(connection)), stub_(v1::EnvService::NewStub(connection_->channel())), options_(options) {}

absl::StatusOr<std::unique_ptr<RemoteVectorEnv>> RemoteVectorEnv::Create(std::shared_ptr<Connection> connection,
                                                                         const v1::CreateVectorEnvRequest& request,
                                                                         const RemoteVectorEnvOptions& options) {
  std::unique_ptr<RemoteVectorEnv> v(new RemoteVectorEnv(std::move(connection), options));
  auto context = v->connection_->NewContext();
  grpc::Status status = v->stub_->CreateVectorEnv(context.get(), request, &v->created_);
  if (!status.ok()) {
    v->closed_ = true;
    return v->connection_->ToStatus(status, "EnvService/CreateVectorEnv");
  }
  const v1::BoxSpace& space = v->created_.single_observation_space();
  v->observation_size_ = space.shape_size() == 1 ? static_cast<int>(space.shape(0)) : 0;
  v->step_request_.set_vector_env_id(v->created_.vector_env_id());
  v->step_request_.mutable_actions()->set_dtype(v1::DTYPE_FLOAT64);
  v->step_request_.mutable_actions()->add_shape(v->num_envs());
  v->step_request_.mutable_actions()->add_shape(env::kActionSize);
  if (options.stream) {
    v1::EnvService::Stub* stub = v->stub_.get();
    v->stream_ = std::make_unique<Stream>(v->connection_, "EnvService/VectorStepStream",
                                          [stub](grpc::ClientContext* c) { return stub->VectorStepStream(c); });
  }
  return v;
}

RemoteVectorEnv::~RemoteVectorEnv() {
  if (options_.close_on_destroy) Close().IgnoreError();
}

absl::Status RemoteVectorEnv::Close() {
  if (closed_) return absl::OkStatus();
  closed_ = true;
  if (stream_ != nullptr) stream_->Close();
  auto context = connection_->NewContext();
  v1::CloseVectorEnvRequest request;
  request.set_vector_env_id(id());
  v1::CloseVectorEnvResponse response;
  return connection_->ToStatus(stub_->CloseVectorEnv(context.get(), request, &response), "EnvService/CloseVectorEnv");
}

absl::StatusOr<const env::VectorBatch*> RemoteVectorEnv::Reset(std::optional<std::uint64_t> seed,
                                                               const env::ResetOptions& options) {
  v1::VectorResetRequest request;
  request.set_vector_env_id(id());
  if (seed.has_value()) request.set_seed(*seed);
  if (options.round.has_value()) {
    if (*options.round < 0) return absl::InvalidArgumentError("VectorReset: options.round must be >= 0");
    request.mutable_options()->set_round(static_cast<std::uint32_t>(*options.round));
  }
  request.mutable_options()->set_restart(options.restart);
  auto context = connection_->NewContext();
  v1::VectorResetResponse response;
  grpc::Status status = stub_->VectorReset(context.get(), request, &response);
  if (!status.ok()) return connection_->ToStatus(status, "EnvService/VectorReset");
  if (absl::Status s = VectorBatchFromProto(response.batch(), observation_size_, &batch_); !s.ok()) return s;
  return &batch_;
}

absl::StatusOr<const env::VectorBatch*> RemoteVectorEnv::Step(absl::Span<const double> actions) {
  step_request_.mutable_actions()->set_data(actions.data(), actions.size() * sizeof(double));
  absl::Status status;
  if (stream_ != nullptr) {
    status = stream_->RoundTrip(step_request_, &step_response_);
  } else {
    auto context = connection_->NewContext();
    status = connection_->ToStatus(stub_->VectorStep(context.get(), step_request_, &step_response_),
                                   "EnvService/VectorStep");
  }
  if (!status.ok()) return status;
  if (absl::Status s = VectorBatchFromProto(step_response_.batch(), observation_size_, &batch_); !s.ok()) return s;
  return &batch_;
}

}  // namespace atom::client
