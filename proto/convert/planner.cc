// PlannerService conversions: the planning problem, the planner's parameters, the plan.
#include <algorithm>
#include <cstdint>

#include "proto/convert/convert.h"

namespace atom::convert {

void PlanningProblemToProto(const PlanningProblem& problem, v1::PlanRequest* proto) {
  Vec2ToProto(problem.robot.position, proto->mutable_robot()->mutable_position());
  Vec2ToProto(problem.robot.velocity, proto->mutable_robot()->mutable_velocity());
  Vec2ToProto(problem.goal, proto->mutable_goal());
  proto->set_robot_radius(problem.robot_radius);
  proto->set_max_speed(problem.max_speed);
  ObstaclesToProto(problem.obstacles, proto->mutable_obstacles());
  proto->set_dt(problem.dt);
  auto* humans = proto->mutable_humans();
  humans->Clear();
  for (const PredictedHuman& h : problem.humans) {
    v1::PredictedHuman* out = humans->Add();
    PathToXy(h.path, out->mutable_path_xy());
    out->set_radius(h.radius);
    out->set_agent(h.agent);
  }
}

PlanningProblem PlanningProblemFromProto(const v1::PlanRequest& proto) {
  PlanningProblem problem;
  problem.robot.position = Vec2FromProto(proto.robot().position());
  problem.robot.velocity = Vec2FromProto(proto.robot().velocity());
  problem.goal = Vec2FromProto(proto.goal());
  problem.robot_radius = proto.robot_radius();
  problem.max_speed = proto.max_speed();
  problem.obstacles = ObstaclesFromProto(proto.obstacles());
  problem.dt = proto.dt();
  problem.humans.resize(proto.humans_size());
  for (int j = 0; j < proto.humans_size(); ++j) {
    const v1::PredictedHuman& h = proto.humans(j);
    problem.humans[j].path = PathFromXy(h.path_xy());
    problem.humans[j].radius = h.radius();
    problem.humans[j].agent = h.agent();
  }
  return problem;
}

void SamplingMpcParamsToProto(const SamplingMpcParams& p, v1::SamplingMpcConfig* proto) {
  proto->Clear();
  proto->set_num_headings(static_cast<std::uint32_t>(std::max(0, p.num_headings)));
  proto->set_heading_frame(p.heading_frame == HeadingFrame::kWorld ? v1::HEADING_FRAME_WORLD : v1::HEADING_FRAME_GOAL);
  for (double f : p.speed_fractions) proto->add_speed_fractions(f);
  proto->set_rollout_steps(static_cast<std::uint32_t>(std::max(0, p.rollout_steps)));
  proto->set_goal_weight(p.goal_weight);
  proto->set_social_weight(p.social_weight);
  proto->set_wall_weight(p.wall_weight);
  proto->set_sigma_front(p.sigma_front);
  proto->set_sigma_rear(p.sigma_rear);
  proto->set_sigma_side(p.sigma_side);
  proto->set_sigma_static(p.sigma_static);
  proto->set_static_speed(p.static_speed);
  proto->set_wall_margin(p.wall_margin);
  proto->set_wall_hard_margin(p.wall_hard_margin);
  proto->set_collision_distance(p.collision_distance);
  proto->set_check_current_positions(p.check_current_positions);
  proto->set_turn_after(static_cast<std::uint32_t>(std::max(0, p.turn_after)));
}

void PlanToProto(const Plan& plan, v1::PlanResponse* proto) {
  Vec2ToProto(plan.velocity, proto->mutable_velocity());
  proto->mutable_trajectory_xy()->Clear();
  PathToXy(plan.trajectory, proto->mutable_trajectory_xy());
  proto->set_heading_index(plan.heading_index);
  proto->set_speed_index(plan.speed_index);
  proto->set_heading(plan.heading);
  proto->set_speed(plan.speed);
  v1::PlanCost* cost = proto->mutable_cost();
  cost->set_goal(plan.cost.goal);
  cost->set_social(plan.cost.social);
  cost->set_wall(plan.cost.wall);
  cost->set_total(plan.cost.total());
  proto->set_status(plan.status == PlanStatus::kOk ? v1::PLAN_STATUS_OK : v1::PLAN_STATUS_INFEASIBLE);
  proto->set_feasible(plan.status == PlanStatus::kOk);
  proto->set_num_candidates(static_cast<std::uint32_t>(plan.num_candidates));
  proto->set_num_feasible(static_cast<std::uint32_t>(plan.num_feasible));
}

void PlanFromProto(const v1::PlanResponse& proto, Plan* out) {
  out->velocity = Vec2FromProto(proto.velocity());
  out->trajectory.resize(proto.trajectory_xy_size() / 2);
  for (size_t k = 0; k < out->trajectory.size(); ++k) {
    out->trajectory[k] = Vec2(proto.trajectory_xy(2 * k), proto.trajectory_xy(2 * k + 1));
  }
  out->heading_index = proto.heading_index();
  out->speed_index = proto.speed_index();
  out->heading = proto.heading();
  out->speed = proto.speed();
  out->cost.goal = proto.cost().goal();
  out->cost.social = proto.cost().social();
  out->cost.wall = proto.cost().wall();
  out->status = proto.status() == v1::PLAN_STATUS_INFEASIBLE ? PlanStatus::kInfeasible : PlanStatus::kOk;
  out->num_candidates = static_cast<int>(proto.num_candidates());
  out->num_feasible = static_cast<int>(proto.num_feasible());
}

}  // namespace atom::convert
