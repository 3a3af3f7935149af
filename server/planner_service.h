// PlannerService (proto/atom/v1/planner.proto): the sampling-MPC planner, stateless. Each Plan
// builds its planner from the request's parameters on a worker thread and plans once; no state
// survives the call, so concurrent calls never interact.
#pragma once

#include "atom/v1/planner.grpc.pb.h"
#include "server/service_core.h"

namespace atom::server {

class PlannerServiceImpl final : public v1::PlannerService::CallbackService {
 public:
  explicit PlannerServiceImpl(ServerCore& core) : core_(core) {}

  grpc::ServerUnaryReactor* Plan(grpc::CallbackServerContext* context, const v1::PlanRequest* request,
                                 v1::PlanResponse* response) override;

 private:
  absl::Status DoPlan(const v1::PlanRequest& request, v1::PlanResponse* response);

  ServerCore& core_;
};

}  // namespace atom::server
