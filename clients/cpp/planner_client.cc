#include "clients/cpp/planner_client.h"

#include <utility>

#include "clients/cpp/client_convert.h"

namespace atom::client {

PlannerClient::PlannerClient(std::shared_ptr<Connection> connection)
    : connection_(std::move(connection)), stub_(v1::PlannerService::NewStub(connection_->channel())) {}

absl::Status PlannerClient::Call(const v1::PlanRequest& request, v1::PlanResponse* response) {
  auto context = connection_->NewContext();
  return connection_->ToStatus(stub_->Plan(context.get(), request, response), "PlannerService/Plan");
}

absl::StatusOr<atom::Plan> PlannerClient::Plan(const PlanningProblem& problem, const PlannerChoice& choice) {
  request_.Clear();
  PlanningProblemToProto(problem, &request_);
  request_.set_preset(choice.preset);
  if (choice.params.has_value()) SamplingMpcParamsToProto(*choice.params, request_.mutable_params());
  response_.Clear();
  if (absl::Status s = Call(request_, &response_); !s.ok()) return s;
  atom::Plan plan;
  if (absl::Status s = PlanFromProto(response_, &plan); !s.ok()) return s;
  return plan;
}

}  // namespace atom::client
