// Vector environments at the server boundary: CreateVectorEnvRequest → VectorEnvOptions,
// Tensor ↔ arrays. Tensors are little-endian C-order arrays (env.proto); this file copies
// memory as is, so it requires a little-endian host.
#include <bit>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "server/convert.h"

namespace atom::server {
namespace {

static_assert(std::endian::native == std::endian::little, "Tensor data is little-endian: add byte swapping");

template <typename T>
void SetTensor(v1::DType dtype, std::initializer_list<std::int64_t> shape, const std::vector<T>& values,
               v1::Tensor* tensor) {
  tensor->set_dtype(dtype);
  tensor->clear_shape();
  for (std::int64_t d : shape) tensor->add_shape(d);
  tensor->set_data(values.data(), values.size() * sizeof(T));
}

const char* DTypeName(v1::DType dtype) {
  switch (dtype) {
    case v1::DTYPE_FLOAT32:
      return "float32";
    case v1::DTYPE_FLOAT64:
      return "float64";
    case v1::DTYPE_UINT8:
      return "uint8";
    case v1::DTYPE_INT32:
      return "int32";
    default:
      return "unspecified";
  }
}

}  // namespace

absl::StatusOr<env::ScenarioSpec> ScenarioFromVectorRequest(const v1::CreateVectorEnvRequest& request,
                                                            const ConvertLimits& limits) {
  v1::CreateEnvRequest single;
  switch (request.scenario_case()) {
    case v1::CreateVectorEnvRequest::kName:
      single.set_name(request.name());
      break;
    case v1::CreateVectorEnvRequest::kScenarioText:
      single.set_scenario_text(request.scenario_text());
      break;
    case v1::CreateVectorEnvRequest::kScenarioMessage:
      *single.mutable_scenario_message() = request.scenario_message();
      break;
    default:
      break;  // ScenarioFromRequest names the missing scenario
  }
  return ScenarioFromRequest(single, limits);
}

absl::StatusOr<env::VectorEnvOptions> VectorEnvOptionsFromProto(const v1::CreateVectorEnvRequest& request,
                                                                const ConvertLimits& limits) {
  env::VectorEnvOptions options;
  if (request.num_envs() < 1 || request.num_envs() > static_cast<std::uint32_t>(limits.max_vector_envs)) {
    return absl::InvalidArgumentError(absl::StrCat("num_envs: ", request.num_envs(), ", need 1..",
                                                   limits.max_vector_envs, " (the server's --max-vector-envs)"));
  }
  options.num_envs = static_cast<int>(request.num_envs());
  const std::uint32_t threads = request.threads() == 0 ? 1 : request.threads();
  if (threads > static_cast<std::uint32_t>(limits.max_vector_threads)) {
    return absl::InvalidArgumentError(absl::StrCat("threads: ", threads, ", need 0..", limits.max_vector_threads,
                                                   " (the server's --max-vector-threads)"));
  }
  options.threads = static_cast<int>(threads);
  switch (request.autoreset_mode()) {
    case v1::AUTORESET_MODE_UNSPECIFIED:
    case v1::AUTORESET_MODE_NEXT_STEP:
      options.autoreset_mode = env::AutoresetMode::kNextStep;
      break;
    case v1::AUTORESET_MODE_SAME_STEP:
      options.autoreset_mode = env::AutoresetMode::kSameStep;
      break;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("autoreset_mode: ", static_cast<int>(request.autoreset_mode()), " is not an AutoresetMode"));
  }
  if (!request.predictor().empty()) {
    const std::vector<std::string>& kinds = PredictorKinds();
    if (std::find(kinds.begin(), kinds.end(), request.predictor()) == kinds.end()) {
      return absl::NotFoundError(absl::StrCat("predictor: no predictor '", request.predictor().substr(0, 80),
                                              "' (available: ", absl::StrJoin(kinds, ", "), ")"));
    }
    if (request.prediction_horizon() < 1 || request.prediction_horizon() > static_cast<std::uint32_t>(kMaxHorizon)) {
      return absl::InvalidArgumentError(absl::StrCat("prediction_horizon: ", request.prediction_horizon(), ", need 1..",
                                                     kMaxHorizon, " with a predictor"));
    }
    options.predictor = request.predictor();
    options.prediction_horizon = static_cast<int>(request.prediction_horizon());
  } else if (request.prediction_horizon() != 0) {
    return absl::InvalidArgumentError("prediction_horizon: set without a predictor");
  }
  return options;
}

v1::AutoresetMode AutoresetModeToProto(env::AutoresetMode mode) {
  return mode == env::AutoresetMode::kSameStep ? v1::AUTORESET_MODE_SAME_STEP : v1::AUTORESET_MODE_NEXT_STEP;
}

absl::Status ActionsFromTensor(const v1::Tensor& tensor, int num_envs, std::vector<double>* out) {
  if (tensor.dtype() != v1::DTYPE_FLOAT32 && tensor.dtype() != v1::DTYPE_FLOAT64) {
    return absl::InvalidArgumentError(
        absl::StrCat("actions.dtype: ", DTypeName(tensor.dtype()), ", need DTYPE_FLOAT32 or DTYPE_FLOAT64"));
  }
  if (tensor.shape_size() != 2 || tensor.shape(0) != num_envs || tensor.shape(1) != env::kActionSize) {
    return absl::InvalidArgumentError(absl::StrCat("actions.shape: [", absl::StrJoin(tensor.shape(), ", "), "], need [",
                                                   num_envs, ", ", env::kActionSize, "]"));
  }
  const size_t count = static_cast<size_t>(num_envs) * env::kActionSize;
  const size_t width = tensor.dtype() == v1::DTYPE_FLOAT32 ? sizeof(float) : sizeof(double);
  if (tensor.data().size() != count * width) {
    return absl::InvalidArgumentError(absl::StrCat("actions.data: ", tensor.data().size(), " bytes, need ", count,
                                                   " × ", width, " = ", count * width, " for shape [", num_envs,
                                                   ", 2] of ", DTypeName(tensor.dtype())));
  }
  out->resize(count);
  if (tensor.dtype() == v1::DTYPE_FLOAT64) {
    std::memcpy(out->data(), tensor.data().data(), count * sizeof(double));
  } else {
    for (size_t k = 0; k < count; ++k) {
      float f;
      std::memcpy(&f, tensor.data().data() + k * sizeof(float), sizeof(float));
      (*out)[k] = f;
    }
  }
  return absl::OkStatus();
}

void VectorBatchToProto(const env::VectorBatch& b, env::AutoresetMode mode, v1::VectorBatch* proto) {
  const std::int64_t n = b.num_envs, d = b.observation_size;
  proto->set_num_envs(static_cast<std::uint32_t>(n));
  SetTensor(v1::DTYPE_FLOAT32, {n, d}, b.observations, proto->mutable_observations());
  SetTensor(v1::DTYPE_FLOAT64, {n}, b.rewards, proto->mutable_rewards());
  SetTensor(v1::DTYPE_UINT8, {n}, b.terminated, proto->mutable_terminated());
  SetTensor(v1::DTYPE_UINT8, {n}, b.truncated, proto->mutable_truncated());
  SetTensor(v1::DTYPE_INT32, {n}, b.round, proto->mutable_round());
  SetTensor(v1::DTYPE_INT32, {n}, b.step, proto->mutable_step());
  SetTensor(v1::DTYPE_INT32, {n}, b.collisions, proto->mutable_collisions());
  SetTensor(v1::DTYPE_UINT8, {n}, b.reached_goal, proto->mutable_reached_goal());
  SetTensor(v1::DTYPE_UINT8, {n}, b.autoreset, proto->mutable_autoreset());
  if (mode == env::AutoresetMode::kSameStep) {
    SetTensor(v1::DTYPE_UINT8, {n}, b.final_valid, proto->mutable_final_valid());
    SetTensor(v1::DTYPE_FLOAT32, {n, d}, b.final_observations, proto->mutable_final_observations());
    SetTensor(v1::DTYPE_INT32, {n}, b.final_round, proto->mutable_final_round());
    SetTensor(v1::DTYPE_INT32, {n}, b.final_step, proto->mutable_final_step());
    SetTensor(v1::DTYPE_INT32, {n}, b.final_collisions, proto->mutable_final_collisions());
    SetTensor(v1::DTYPE_UINT8, {n}, b.final_reached_goal, proto->mutable_final_reached_goal());
  }
  proto->set_prediction_failures(static_cast<std::uint64_t>(b.prediction_failures));
}

std::int64_t VectorBatchBytes(int num_envs, int observation_size, env::AutoresetMode mode) {
  const std::int64_t n = num_envs, d = observation_size;
  // Per env: observation, reward, 3 int32 and 4 uint8 fields; same-step doubles the
  // observation and adds 3 int32 + 2 uint8. Plus framing per tensor (tag, dtype, shape).
  std::int64_t bytes = n * (4 * d + 8 + 12 + 4);
  if (mode == env::AutoresetMode::kSameStep) bytes += n * (4 * d + 12 + 2);
  return bytes + 17 * 40 + 128;
}

}  // namespace atom::server
