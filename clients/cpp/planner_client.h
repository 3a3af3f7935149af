// PlannerService clients.
//
//  PlannerClient  one Plan call: a PlanningProblem and either explicit SamplingMpcParams or a
//                 scenario preset name → atom::Plan (bit-identical to SamplingMpcPlanner::PlanStep
//                 in-process with the same parameters).
//  RemotePlanner  atom::Planner over PlannerService with fixed parameters, so code written
//                 against atom::Planner plans remotely unchanged.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "atom/planner.h"
#include "atom/v1/planner.grpc.pb.h"
#include "clients/cpp/connection.h"

namespace atom::client {

// Which parameters the server plans with: `preset` ("" = library defaults, or the name of one
// of the server's built-in scenarios, ListScenarios: its file's planner preset), with `params`
// (if set) replacing them entirely.
struct PlannerChoice {
  std::string preset = "";
  std::optional<SamplingMpcParams> params;
};

class PlannerClient {
 public:
  explicit PlannerClient(std::shared_ptr<Connection> connection);

  absl::StatusOr<atom::Plan> Plan(const PlanningProblem& problem, const PlannerChoice& choice = {});
  // The raw call.
  absl::Status Call(const v1::PlanRequest& request, v1::PlanResponse* response);

  const std::shared_ptr<Connection>& connection() const { return connection_; }

 private:
  std::shared_ptr<Connection> connection_;
  std::unique_ptr<v1::PlannerService::Stub> stub_;
  v1::PlanRequest request_;
  v1::PlanResponse response_;
};

class RemotePlanner final : public Planner {
 public:
  RemotePlanner(std::shared_ptr<Connection> connection, PlannerChoice choice)
      : client_(std::move(connection)), choice_(std::move(choice)) {}

  std::string_view Kind() const override { return "sampling_mpc"; }
  absl::StatusOr<atom::Plan> PlanStep(const PlanningProblem& problem) override {
    return client_.Plan(problem, choice_);
  }

 private:
  PlannerClient client_;
  PlannerChoice choice_;
};

}  // namespace atom::client
