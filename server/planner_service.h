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

  // Scheduling: the plan's work in the units of --max-plan-work (candidates × rollout_steps ×
  // (1 + humans + obstacle edges)), the number Plan checks against that limit before any work;
  // 0 if the request does not convert (Plan then fails at once). Converts the request (linear in
  // its size, no planning): callable on a reactor thread.
  static double EstimatePlanWork(const v1::PlanRequest& request);

 private:
  absl::Status DoPlan(const v1::PlanRequest& request, v1::PlanResponse* response);

  ServerCore& core_;
};

}  // namespace atom::server
