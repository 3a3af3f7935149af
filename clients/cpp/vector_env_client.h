// RemoteVectorEnv: a vector env of EnvService (CreateVectorEnv, VectorReset, VectorStep /
// VectorStepStream) with the interface of the in-process env::VectorEnv: Reset and Step return
// an env::VectorBatch decoded from the wire's little-endian Tensors, byte for byte what the
// in-process VectorEnv computes for the same scenario, options and seeds (tested).
//
// Steps go over one VectorStepStream by default (round trips bounded by the connection's
// timeout, clients/cpp/round_trip_stream.h), or one unary VectorStep each.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "atom/v1/env.grpc.pb.h"
#include "clients/cpp/connection.h"
#include "clients/cpp/round_trip_stream.h"
#include "env/vector_env.h"

namespace atom::client {

// Decodes a VectorBatch message into `out`, checking every Tensor's dtype, shape and size
// against num_envs and observation_size (InvalidArgument naming the field otherwise).
absl::Status VectorBatchFromProto(const v1::VectorBatch& proto, int observation_size, env::VectorBatch* out);

struct RemoteVectorEnvOptions {
  bool stream = true;            // steps over VectorStepStream (else unary VectorStep calls)
  bool close_on_destroy = true;  // CloseVectorEnv in the destructor (errors ignored)
};

class RemoteVectorEnv {
 public:
  static absl::StatusOr<std::unique_ptr<RemoteVectorEnv>> Create(std::shared_ptr<Connection> connection,
                                                                 const v1::CreateVectorEnvRequest& request,
                                                                 const RemoteVectorEnvOptions& options = {});
  ~RemoteVectorEnv();
  RemoteVectorEnv(const RemoteVectorEnv&) = delete;
  RemoteVectorEnv& operator=(const RemoteVectorEnv&) = delete;

  const v1::CreateVectorEnvResponse& created() const { return created_; }
  const std::string& id() const { return created_.vector_env_id(); }
  int num_envs() const { return static_cast<int>(created_.num_envs()); }
  int observation_size() const { return observation_size_; }

  absl::StatusOr<const env::VectorBatch*> Reset(std::optional<std::uint64_t> seed = std::nullopt,
                                                const env::ResetOptions& options = {});
  // actions: [N, 2] row-major, sent as float64.
  absl::StatusOr<const env::VectorBatch*> Step(absl::Span<const double> actions);
  const env::VectorBatch& batch() const { return batch_; }
  absl::Status Close();

 private:
  using Stream = RoundTripStream<v1::VectorStepRequest, v1::VectorStepResponse>;
  RemoteVectorEnv(std::shared_ptr<Connection> connection, const RemoteVectorEnvOptions& options);

  std::shared_ptr<Connection> connection_;
  std::unique_ptr<v1::EnvService::Stub> stub_;
  RemoteVectorEnvOptions options_;
  v1::CreateVectorEnvResponse created_;
  int observation_size_ = 0;
  std::unique_ptr<Stream> stream_;
  v1::VectorStepRequest step_request_;
  v1::VectorStepResponse step_response_;
  env::VectorBatch batch_;
  bool closed_ = false;
};

}  // namespace atom::client
