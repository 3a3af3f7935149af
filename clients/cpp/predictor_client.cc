#include "clients/cpp/predictor_client.h"

#include <utility>

#include "clients/cpp/client_convert.h"

namespace atom::client {

PredictorClient::PredictorClient(std::shared_ptr<Connection> connection)
    : connection_(std::move(connection)), stub_(v1::PredictorService::NewStub(connection_->channel())) {}

absl::StatusOr<v1::ListPredictorsResponse> PredictorClient::ListPredictors() {
  auto context = connection_->NewContext();
  v1::ListPredictorsResponse response;
  grpc::Status status = stub_->ListPredictors(context.get(), v1::ListPredictorsRequest(), &response);
  if (!status.ok()) return connection_->ToStatus(status, "PredictorService/ListPredictors");
  return response;
}

absl::StatusOr<v1::CreateSessionResponse> PredictorClient::CreateSession(const v1::CreateSessionRequest& request) {
  auto context = connection_->NewContext();
  v1::CreateSessionResponse response;
  grpc::Status status = stub_->CreateSession(context.get(), request, &response);
  if (!status.ok()) return connection_->ToStatus(status, "PredictorService/CreateSession");
  return response;
}

absl::Status PredictorClient::Observe(const v1::ObserveRequest& request, v1::ObserveResponse* response) {
  auto context = connection_->NewContext();
  return connection_->ToStatus(stub_->Observe(context.get(), request, response), "PredictorService/Observe");
}

absl::StatusOr<v1::CloseSessionResponse> PredictorClient::CloseSession(const std::string& session_id) {
  auto context = connection_->NewContext();
  v1::CloseSessionRequest request;
  request.set_session_id(session_id);
  v1::CloseSessionResponse response;
  grpc::Status status = stub_->CloseSession(context.get(), request, &response);
  if (!status.ok()) return connection_->ToStatus(status, "PredictorService/CloseSession");
  return response;
}

std::unique_ptr<PredictorClient::ObserveStream> PredictorClient::NewObserveStream() {
  v1::PredictorService::Stub* stub = stub_.get();
  return std::make_unique<ObserveStream>(connection_, "PredictorService/ObserveStream",
                                         [stub](grpc::ClientContext* context) { return stub->ObserveStream(context); });
}

RemotePredictor::RemotePredictor(std::shared_ptr<Connection> connection, const RemotePredictorOptions& options)
    : client_(std::move(connection)), options_(options) {}

absl::StatusOr<std::unique_ptr<RemotePredictor>> RemotePredictor::Create(std::shared_ptr<Connection> connection,
                                                                         std::string_view kind, const SceneSpec& scene,
                                                                         const PredictorConfig& config,
                                                                         const RemotePredictorOptions& options) {
  v1::PredictorConfig proto;
  PredictorConfigToProto(config, &proto);
  return CreateFromProto(std::move(connection), kind, scene, proto, options);
}

absl::StatusOr<std::unique_ptr<RemotePredictor>> RemotePredictor::CreateFromProto(
    std::shared_ptr<Connection> connection, std::string_view kind, const SceneSpec& scene,
    const v1::PredictorConfig& config, const RemotePredictorOptions& options) {
  std::unique_ptr<RemotePredictor> predictor(new RemotePredictor(std::move(connection), options));
  v1::CreateSessionRequest request;
  request.set_predictor(std::string(kind));
  SceneToProto(scene, request.mutable_scene());
  *request.mutable_config() = config;
  request.set_client_label(options.client_label);
  absl::StatusOr<v1::CreateSessionResponse> created = predictor->client_.CreateSession(request);
  if (!created.ok()) return created.status();
  predictor->kind_ = created->predictor();
  predictor->scene_ = scene;
  predictor->session_id_ = created->session_id();
  predictor->request_.set_session_id(predictor->session_id_);
  if (options.stream) predictor->stream_ = predictor->client_.NewObserveStream();
  return predictor;
}

RemotePredictor::~RemotePredictor() {
  if (options_.close_on_destroy) Close().IgnoreError();
}

absl::Status RemotePredictor::Close() {
  if (closed_) return absl::OkStatus();
  closed_ = true;
  if (stream_ != nullptr) stream_->Close();
  return client_.CloseSession(session_id_).status();
}

absl::StatusOr<Prediction> RemotePredictor::Observe(const JointObservation& obs) {
  JointObservationToProto(obs, request_.mutable_observation());
  request_.set_begin_round(begin_round_);
  const absl::Status status =
      stream_ != nullptr ? stream_->RoundTrip(request_, &response_) : client_.Observe(request_, &response_);
  if (!status.ok()) return status;  // a pending BeginRound stays pending
  begin_round_ = false;
  Prediction prediction;
  if (absl::Status s =
          PredictionFromProto(response_.prediction(), static_cast<int>(response_.step()), scene_, &prediction);
      !s.ok()) {
    return s;
  }
  return prediction;
}

}  // namespace atom::client
