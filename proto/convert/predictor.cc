// PredictorService conversions: predictor configurations, joint observations, predictions.
#include <algorithm>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>

#include "proto/convert/convert.h"

namespace atom::convert {
namespace {

std::uint32_t Count(int n) { return static_cast<std::uint32_t>(std::max(0, n)); }

// The two enums, value for value: one table for both directions.
constexpr std::pair<SolveStatus, v1::SolveStatus> kSolveStatusToProto[] = {
    {SolveStatus::kConverged, v1::SOLVE_STATUS_CONVERGED},
    {SolveStatus::kMaxIterations, v1::SOLVE_STATUS_MAX_ITERATIONS},
    {SolveStatus::kMaxTime, v1::SOLVE_STATUS_MAX_TIME},
    {SolveStatus::kNumericalFailure, v1::SOLVE_STATUS_NUMERICAL_FAILURE},
    {SolveStatus::kCancelled, v1::SOLVE_STATUS_CANCELLED},
};

v1::SolveStatus SolveStatusToProto(SolveStatus status) {
  for (const auto& [ours, theirs] : kSolveStatusToProto) {
    if (ours == status) return theirs;
  }
  return v1::SOLVE_STATUS_UNSPECIFIED;
}

// The enum when set, else the name (a server from before solve_status sends only the name).
std::optional<SolveStatus> SolveStatusFromProto(const v1::SolverSummary& summary) {
  for (const auto& [ours, theirs] : kSolveStatusToProto) {
    if (theirs == summary.solve_status()) return ours;
  }
  return SolveStatusFromName(summary.status());
}

v1::Dynamics DynamicsToProto(DynamicsKind kind) {
  switch (kind) {
    case DynamicsKind::kSingleIntegrator:
      return v1::DYNAMICS_SINGLE_INTEGRATOR;
    case DynamicsKind::kDoubleIntegrator:
      return v1::DYNAMICS_DOUBLE_INTEGRATOR;
    case DynamicsKind::kUnicycle:
      return v1::DYNAMICS_UNICYCLE;
  }
  return v1::DYNAMICS_UNSPECIFIED;
}

void CostsToProto(const GameCostParams& c, v1::GameCostConfig* costs) {
  costs->mutable_weights()->set_goal(c.weights.goal);
  costs->mutable_weights()->set_control(c.weights.control);
  costs->mutable_weights()->set_speed(c.weights.speed);
  costs->mutable_weights()->set_proximity(c.weights.proximity);
  costs->mutable_weights()->set_obstacle(c.weights.obstacle);
  costs->set_goal_shape(c.goal_shape == GoalCostShape::kQuadratic ? v1::GOAL_COST_SHAPE_QUADRATIC
                                                                  : v1::GOAL_COST_SHAPE_DISTANCE);
  costs->set_goal_epsilon(c.goal_epsilon);
  costs->set_goal_time_weighted(c.goal_time_weighted);
  costs->set_obstacle_margin(c.obstacle_margin);
  costs->set_activation_smoothing(c.activation_smoothing);
  costs->set_route_around_obstacles(c.route_around_obstacles);
  costs->set_hessian(c.hessian == HessianMode::kExact ? v1::HESSIAN_MODE_EXACT : v1::HESSIAN_MODE_GAUSS_NEWTON);
}

void SolverToProto(const IlqSolverParams& s, v1::SolverConfig* solver) {
  // The equilibrium is the solver's setting (IlqSolverParams::nash).
  solver->set_nash(s.nash == NashKind::kFeedback ? v1::NASH_EQUILIBRIUM_FEEDBACK : v1::NASH_EQUILIBRIUM_OPEN_LOOP);
  solver->set_max_iterations(Count(s.max_iterations));
  solver->set_max_time_s(s.max_time_s);
  solver->set_tolerance(s.tolerance);
  solver->set_trust_region(s.trust_region);
  solver->set_min_trust_region(s.min_trust_region);
}

void AtomToProto(const AtomPredictorParams& a, v1::AtomConfig* atom) {
  atom->set_dynamics(DynamicsToProto(a.dynamics));
  CostsToProto(a.costs, atom->mutable_costs());
  SolverToProto(a.solver, atom->mutable_solver());
  BehaviourParamsToProto(a.human_prior, atom->mutable_human_prior());
  BehaviourParamsToProto(a.robot_prior, atom->mutable_robot_prior());
  for (const BehaviourParams& b : a.priors) BehaviourParamsToProto(b, atom->add_priors());
  BehaviourParamsToProto(a.prior_sd, atom->mutable_prior_sd());
  BehaviourParamsToProto(a.process_sd, atom->mutable_process_sd());
  atom->set_position_noise_sd(a.position_noise_sd);
  atom->set_velocity_noise_sd(a.velocity_noise_sd);
  BehaviourParamsToProto(a.theta_min, atom->mutable_theta_min());
  BehaviourParamsToProto(a.theta_max, atom->mutable_theta_max());
  atom->mutable_ukf()->set_alpha(a.ukf.alpha);
  atom->mutable_ukf()->set_beta(a.ukf.beta);
  atom->mutable_ukf()->set_kappa(a.ukf.kappa);
  atom->set_reset_covariance_each_step(a.reset_covariance_each_step);
  atom->set_threads(static_cast<std::uint32_t>(std::max(1, a.threads)));
  atom->set_sigma_tolerance(a.sigma_tolerance);
  atom->set_sigma_max_iterations(Count(a.sigma_max_iterations));
  atom->set_local_game_neighbours(Count(a.local_game_neighbours));
}

void SfToProto(const SfPredictorParams& s, v1::SocialForceConfig* sf) {
  sf->set_v0(s.model.v0);
  sf->set_sigma(s.model.sigma);
  sf->set_lookahead_time(s.model.lookahead_time);
  sf->set_tau(s.model.tau);
  sf->set_field_of_view_deg(s.model.field_of_view_deg);
  sf->set_out_of_view_factor(s.model.out_of_view_factor);
  sf->set_max_speed_multiplier(s.model.max_speed_multiplier);
  sf->set_obstacle_u0(s.model.obstacle_u0);
  sf->set_obstacle_r(s.model.obstacle_r);
  sf->set_arrival_radius(s.model.arrival_radius);
  sf->set_substeps(Count(s.substeps));
  for (double v : s.preferred_speeds) sf->add_preferred_speeds(v);
  sf->set_default_preferred_speed(s.default_preferred_speed);
  sf->set_min_observed_speed(s.min_observed_speed);
}

}  // namespace

void PredictorConfigToProto(const PredictorConfig& config, v1::PredictorConfig* proto) {
  proto->Clear();
  AtomToProto(config.atom, proto->mutable_atom());
  SfToProto(config.sf, proto->mutable_sf());
}

void JointObservationToProto(const JointObservation& observation, v1::JointObservation* proto) {
  proto->set_time(observation.time);
  auto* agents = proto->mutable_agents();
  agents->Clear();
  for (const AgentState& a : observation.agents) {
    v1::AgentState* out = agents->Add();
    Vec2ToProto(a.position, out->mutable_position());
    Vec2ToProto(a.velocity, out->mutable_velocity());
  }
}

JointObservation JointObservationFromProto(const v1::JointObservation& proto) {
  JointObservation observation;
  observation.time = proto.time();
  observation.agents.resize(proto.agents_size());
  for (int i = 0; i < proto.agents_size(); ++i) {
    observation.agents[i].position = Vec2FromProto(proto.agents(i).position());
    observation.agents[i].velocity = Vec2FromProto(proto.agents(i).velocity());
  }
  return observation;
}

void PredictionToProto(const Prediction& prediction, const SceneSpec& scene, v1::Prediction* proto) {
  auto* trajectories = proto->mutable_trajectories();
  trajectories->Clear();
  for (size_t i = 0; i < prediction.trajectories.size(); ++i) {
    v1::AgentTrajectory* t = trajectories->Add();
    t->set_agent(static_cast<std::uint32_t>(i));
    const bool robot = i < scene.kinds.size() && scene.kinds[i] == AgentKind::kRobot;
    t->set_kind(robot ? v1::AGENT_KIND_ROBOT : v1::AGENT_KIND_HUMAN);
    t->mutable_xy()->Clear();
    PathToXy(prediction.trajectories[i], t->mutable_xy());
  }
  proto->mutable_theta_mean()->Clear();
  for (Eigen::Index k = 0; k < prediction.theta_mean.size(); ++k) proto->add_theta_mean(prediction.theta_mean[k]);
  proto->mutable_theta_cov()->Clear();
  for (Eigen::Index r = 0; r < prediction.theta_cov.rows(); ++r) {
    for (Eigen::Index c = 0; c < prediction.theta_cov.cols(); ++c) proto->add_theta_cov(prediction.theta_cov(r, c));
  }
  v1::SolverSummary* s = proto->mutable_solver();
  if (prediction.solver.status) {
    s->set_status(std::string(SolveStatusName(*prediction.solver.status)));
    s->set_solve_status(SolveStatusToProto(*prediction.solver.status));
  }
  s->set_iterations(Count(prediction.solver.iterations));
  s->set_residual(prediction.solver.residual);
  s->set_unconverged_sigma_solves(Count(prediction.solver.unconverged_sigma_solves));
  s->set_total_iterations(Count(prediction.solver.total_iterations));
  s->set_message(prediction.solver.message);
  s->set_step_norm(prediction.solver.step_norm);
  proto->set_wall_time_s(prediction.wall_time_s);
}

void PredictionFromProto(const v1::Prediction& proto, int step, Prediction* out) {
  out->step = step;
  out->trajectories.resize(proto.trajectories_size());
  for (int i = 0; i < proto.trajectories_size(); ++i) {
    const auto& xy = proto.trajectories(i).xy();
    Path2& path = out->trajectories[i];
    path.resize(xy.size() / 2);
    for (int k = 0; k < xy.size() / 2; ++k) path[k] = Vec2(xy[2 * k], xy[2 * k + 1]);
  }
  const int l = proto.theta_mean_size();
  out->theta_mean.resize(l);
  for (int k = 0; k < l; ++k) out->theta_mean[k] = proto.theta_mean(k);
  out->theta_cov.resize(l, l);
  for (int r = 0; r < l; ++r) {
    for (int c = 0; c < l; ++c) {
      out->theta_cov(r, c) = r * l + c < proto.theta_cov_size() ? proto.theta_cov(r * l + c) : 0.0;
    }
  }
  out->solver.status = SolveStatusFromProto(proto.solver());
  out->solver.iterations = static_cast<int>(proto.solver().iterations());
  out->solver.residual = proto.solver().residual();
  out->solver.unconverged_sigma_solves = static_cast<int>(proto.solver().unconverged_sigma_solves());
  out->solver.total_iterations = static_cast<int>(proto.solver().total_iterations());
  out->solver.message = proto.solver().message();
  out->solver.step_norm = proto.solver().step_norm();
  out->wall_time_s = proto.wall_time_s();
}

}  // namespace atom::convert
