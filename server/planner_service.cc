#include "server/planner_service.h"

#include <chrono>

#include "absl/strings/str_format.h"
#include "atom/planner.h"

namespace atom::server {

grpc::ServerUnaryReactor* PlannerServiceImpl::Plan(grpc::CallbackServerContext* context, const v1::PlanRequest* request,
                                                   v1::PlanResponse* response) {
  return RunUnary(
      core_, context, "PlannerService/Plan", [this, request, response] { return DoPlan(*request, response); }, nullptr,
      Admit(*request));
}

double PlannerServiceImpl::EstimatePlanWork(const v1::PlanRequest& request) {
  absl::StatusOr<PlanningProblem> problem = PlanningProblemFromProto(request);
  if (!problem.ok()) return 0.0;
  absl::StatusOr<SamplingMpcParams> params = PlannerParamsFromProto(request);
  if (!params.ok()) return 0.0;
  return PlanWork(*problem, *params);
}

absl::Status PlannerServiceImpl::DoPlan(const v1::PlanRequest& request, v1::PlanResponse* response) {
  const auto start = std::chrono::steady_clock::now();
  if (absl::Status s = CheckFieldValues(request); !s.ok()) return s;
  absl::StatusOr<PlanningProblem> problem = PlanningProblemFromProto(request);
  if (!problem.ok()) return problem.status();
  absl::StatusOr<SamplingMpcParams> params = PlannerParamsFromProto(request);
  if (!params.ok()) return params.status();
  const double work = PlanWork(*problem, *params);
  if (work > core_.options.max_plan_work) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "params: the plan needs %.3g units of work (candidates x rollout_steps x (1 + humans + obstacle edges)), "
        "the server's limit is %.3g: use fewer headings, speeds or rollout steps",
        work, core_.options.max_plan_work));
  }
  absl::StatusOr<std::unique_ptr<SamplingMpcPlanner>> planner = SamplingMpcPlanner::Create(*params);
  if (!planner.ok()) return planner.status();
  absl::StatusOr<atom::Plan> plan = (*planner)->PlanStep(*problem);
  if (!plan.ok()) return plan.status();
  PlanToProto(*plan, response);
  response->set_wall_time_s(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return absl::OkStatus();
}

}  // namespace atom::server
