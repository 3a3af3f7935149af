// PredictorService clients.
//
//  PredictorClient   typed unary calls (and an ObserveStream) returning the proto messages.
//  RemotePredictor   atom::Predictor over PredictorService: one remote session, used exactly
//                    like an in-process predictor (atom::MakePredictor) — same Prediction
//                    values bit for bit for the same scene, config and observations. Observe
//                    goes over one ObserveStream by default, or one unary call each;
//                    BeginRound() is sent with the next Observe.
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "atom/predictor.h"
#include "atom/predictors.h"
#include "atom/v1/predictor.grpc.pb.h"
#include "clients/cpp/connection.h"
#include "clients/cpp/round_trip_stream.h"

namespace atom::client {

class PredictorClient {
 public:
  explicit PredictorClient(std::shared_ptr<Connection> connection);

  absl::StatusOr<v1::ListPredictorsResponse> ListPredictors();
  absl::StatusOr<v1::CreateSessionResponse> CreateSession(const v1::CreateSessionRequest& request);
  absl::Status Observe(const v1::ObserveRequest& request, v1::ObserveResponse* response);
  absl::StatusOr<v1::CloseSessionResponse> CloseSession(const std::string& session_id);

  using ObserveStream = RoundTripStream<v1::ObserveRequest, v1::ObserveResponse>;
  std::unique_ptr<ObserveStream> NewObserveStream();

  const std::shared_ptr<Connection>& connection() const { return connection_; }

 private:
  std::shared_ptr<Connection> connection_;
  std::unique_ptr<v1::PredictorService::Stub> stub_;
};

struct RemotePredictorOptions {
  bool stream = true;             // Observe over ObserveStream (else unary calls)
  bool close_on_destroy = true;   // CloseSession in the destructor (errors ignored)
  std::string client_label = "";  // shown in the server's logs
};

class RemotePredictor final : public Predictor {
 public:
  // `config` is sent in full (every field explicit), so the server runs exactly it.
  static absl::StatusOr<std::unique_ptr<RemotePredictor>> Create(std::shared_ptr<Connection> connection,
                                                                 std::string_view kind, const SceneSpec& scene,
                                                                 const PredictorConfig& config = {},
                                                                 const RemotePredictorOptions& options = {});
  // A config message as given (absent fields = the server library's defaults).
  static absl::StatusOr<std::unique_ptr<RemotePredictor>> CreateFromProto(std::shared_ptr<Connection> connection,
                                                                          std::string_view kind, const SceneSpec& scene,
                                                                          const v1::PredictorConfig& config,
                                                                          const RemotePredictorOptions& options = {});
  ~RemotePredictor() override;
  RemotePredictor(const RemotePredictor&) = delete;
  RemotePredictor& operator=(const RemotePredictor&) = delete;

  std::string_view Kind() const override { return kind_; }
  const SceneSpec& Scene() const override { return scene_; }
  void BeginRound() override { begin_round_ = true; }
  absl::StatusOr<Prediction> Observe(const JointObservation& obs) override;

  const std::string& session_id() const { return session_id_; }
  // The last Observe's full response (sequence number, server time).
  const v1::ObserveResponse& last_response() const { return response_; }
  absl::Status Close();

 private:
  RemotePredictor(std::shared_ptr<Connection> connection, const RemotePredictorOptions& options);

  PredictorClient client_;
  RemotePredictorOptions options_;
  std::unique_ptr<PredictorClient::ObserveStream> stream_;
  std::string kind_;
  SceneSpec scene_;
  std::string session_id_;
  bool begin_round_ = false;
  bool closed_ = false;
  v1::ObserveRequest request_;
  v1::ObserveResponse response_;
};

}  // namespace atom::client
