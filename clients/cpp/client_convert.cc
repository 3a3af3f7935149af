#include "clients/cpp/client_convert.h"

#include "absl/strings/str_cat.h"

namespace atom::client {
namespace {

Vec2 FromProto(const v1::Vec2& v) { return Vec2(v.x(), v.y()); }
void ToProto(const Vec2& v, v1::Vec2* out) {
  out->set_x(v.x());
  out->set_y(v.y());
}
AgentKind KindFromProto(v1::AgentKind kind) {
  return kind == v1::AGENT_KIND_ROBOT ? AgentKind::kRobot : AgentKind::kHuman;
}
v1::AgentKind KindToProto(AgentKind kind) {
  return kind == AgentKind::kRobot ? v1::AGENT_KIND_ROBOT : v1::AGENT_KIND_HUMAN;
}
void BehaviourToProto(const BehaviourParams& b, v1::BehaviourParams* out) {
  out->set_v_max(b.v_max);
  out->set_preferred_distance(b.preferred_distance);
}

}  // namespace

void ObstaclesToProto(const ObstacleMap& map, v1::Obstacles* proto) {
  proto->Clear();
  for (const Polygon& polygon : map.polygons) {
    v1::Polygon* p = proto->add_polygons();
    for (const Vec2& v : polygon.vertices) ToProto(v, p->add_vertices());
  }
  for (const Segment& s : map.segments) {
    v1::Segment* out = proto->add_segments();
    ToProto(s.a, out->mutable_a());
    ToProto(s.b, out->mutable_b());
  }
}

ObstacleMap ObstaclesFromProto(const v1::Obstacles& proto) {
  ObstacleMap map;
  for (const v1::Polygon& p : proto.polygons()) {
    Polygon polygon;
    for (const v1::Vec2& v : p.vertices()) polygon.vertices.push_back(FromProto(v));
    map.polygons.push_back(std::move(polygon));
  }
  for (const v1::Segment& s : proto.segments()) map.segments.push_back({FromProto(s.a()), FromProto(s.b())});
  return map;
}

void SceneToProto(const SceneSpec& scene, v1::Scene* proto) {
  proto->Clear();
  for (int i = 0; i < scene.num_agents(); ++i) {
    v1::SceneAgent* a = proto->add_agents();
    a->set_kind(KindToProto(scene.kinds[i]));
    if (i < static_cast<int>(scene.goals.size())) ToProto(scene.goals[i], a->mutable_goal());
    if (i < static_cast<int>(scene.radii.size())) a->set_radius(scene.radii[i]);
  }
  ObstaclesToProto(scene.obstacles, proto->mutable_obstacles());
  proto->set_dt(scene.dt);
  proto->set_horizon(static_cast<std::uint32_t>(std::max(0, scene.horizon)));
}

SceneSpec SceneFromProto(const v1::Scene& proto) {
  SceneSpec scene;
  for (const v1::SceneAgent& a : proto.agents()) {
    scene.kinds.push_back(KindFromProto(a.kind()));
    scene.goals.push_back(FromProto(a.goal()));
    scene.radii.push_back(a.radius());
  }
  scene.obstacles = ObstaclesFromProto(proto.obstacles());
  scene.dt = proto.dt();
  scene.horizon = static_cast<int>(proto.horizon());
  return scene;
}

env::EnvSpec EnvSpecFromProto(const v1::EnvSpec& proto) {
  env::EnvSpec spec;
  spec.scenario = proto.scenario();
  spec.dt = proto.dt();
  spec.num_rounds = static_cast<int>(proto.num_rounds());
  spec.robot = static_cast<int>(proto.robot());
  for (const v1::AgentInfo& a : proto.agents()) {
    env::AgentInfo info;
    info.name = a.name();
    info.kind = KindFromProto(a.kind());
    info.radius = a.radius();
    info.max_speed = a.max_speed();
    spec.agents.push_back(std::move(info));
  }
  const v1::BoxSpace& obs = proto.observation_space();
  spec.observation_size = obs.shape_size() > 0 ? static_cast<int>(obs.shape(0)) : 0;
  spec.observation_low.assign(obs.low().begin(), obs.low().end());
  spec.observation_high.assign(obs.high().begin(), obs.high().end());
  const v1::BoxSpace& act = proto.action_space();
  spec.action_size = act.shape_size() > 0 ? static_cast<int>(act.shape(0)) : env::kActionSize;
  spec.action_low.assign(act.low().begin(), act.low().end());
  spec.action_high.assign(act.high().begin(), act.high().end());
  spec.robot_max_speed = proto.robot_max_speed();
  spec.goal_tolerance = proto.goal_tolerance();
  spec.collision_distance = proto.collision_distance();
  spec.collision_terminates = proto.collision_terminates();
  // Absent weights (a server that does not send them) keep the library defaults.
  const v1::RewardWeights& w = proto.reward();
  if (w.has_progress()) spec.reward.progress = w.progress();
  if (w.has_time()) spec.reward.time = w.time();
  if (w.has_collision()) spec.reward.collision = w.collision();
  if (w.has_goal()) spec.reward.goal = w.goal();
  spec.max_steps.assign(proto.max_steps().begin(), proto.max_steps().end());
  return spec;
}

void ObservationFromProto(const v1::Observation& proto, env::Observation* out) {
  out->round = static_cast<int>(proto.round());
  out->step = static_cast<int>(proto.step());
  out->time = proto.time();
  out->flat.assign(proto.flat().begin(), proto.flat().end());
  out->agents.resize(proto.agents_size());
  for (int i = 0; i < proto.agents_size(); ++i) {
    const v1::AgentObservation& a = proto.agents(i);
    env::AgentObservation& o = out->agents[i];
    o.position = FromProto(a.position());
    o.velocity = FromProto(a.velocity());
    o.goal = FromProto(a.goal());
    o.radius = a.radius();
    o.kind = KindFromProto(a.kind());
  }
}

void ResetInfoFromProto(const v1::ResetInfo& proto, env::ResetInfo* out) {
  out->round = static_cast<int>(proto.round());
  out->num_rounds = static_cast<int>(proto.num_rounds());
  out->wrapped = proto.wrapped();
  out->seed = proto.seed();
  out->max_steps = static_cast<int>(proto.max_steps());
  out->label = proto.label();
  out->behaviors.assign(proto.behaviors().begin(), proto.behaviors().end());
}

void StepInfoFromProto(const v1::StepInfo& proto, const std::function<std::string_view(const std::string&)>& intern,
                       env::StepInfo* out) {
  out->round = static_cast<int>(proto.round());
  out->step = static_cast<int>(proto.step());
  out->command = FromProto(proto.command());
  out->action_clipped = proto.action_clipped();
  out->safety_stop = proto.safety_stop();
  out->robot_wall_contact = proto.robot_wall_contact();
  out->collisions.resize(proto.collisions_size());
  for (int i = 0; i < proto.collisions_size(); ++i) {
    const v1::CollisionEvent& e = proto.collisions(i);
    env::CollisionEvent& c = out->collisions[i];
    c.step = static_cast<int>(e.step());
    c.time = e.time();
    c.a = static_cast<int>(e.a());
    c.b = static_cast<int>(e.b());
    c.distance = e.distance();
    c.contact = e.contact();
  }
  out->robot_human_collisions = static_cast<int>(proto.robot_human_collisions());
  out->round_collisions = static_cast<int>(proto.round_collisions());
  out->goal_distance = proto.goal_distance();
  out->reached_goal = proto.reached_goal();
  out->step_limit = proto.step_limit();
  out->scripts_done = proto.scripts_done();
  out->min_robot_distance.assign(proto.min_robot_distance().begin(), proto.min_robot_distance().end());
  out->humans.resize(proto.humans_size());
  for (int i = 0; i < proto.humans_size(); ++i) {
    const v1::HumanStatus& h = proto.humans(i);
    env::HumanStatus& s = out->humans[i];
    s.model = intern(h.model());
    s.waiting = h.waiting();
    s.finished = h.finished();
    s.script_index = h.script_index();
  }
}

void PredictorConfigToProto(const PredictorConfig& config, v1::PredictorConfig* proto) {
  proto->Clear();
  const AtomPredictorParams& a = config.atom;
  v1::AtomConfig* atom = proto->mutable_atom();
  switch (a.dynamics) {
    case DynamicsKind::kSingleIntegrator:
      atom->set_dynamics(v1::DYNAMICS_SINGLE_INTEGRATOR);
      break;
    case DynamicsKind::kDoubleIntegrator:
      atom->set_dynamics(v1::DYNAMICS_DOUBLE_INTEGRATOR);
      break;
    case DynamicsKind::kUnicycle:
      atom->set_dynamics(v1::DYNAMICS_UNICYCLE);
      break;
  }
  v1::GameCostConfig* costs = atom->mutable_costs();
  costs->mutable_weights()->set_goal(a.costs.weights.goal);
  costs->mutable_weights()->set_control(a.costs.weights.control);
  costs->mutable_weights()->set_speed(a.costs.weights.speed);
  costs->mutable_weights()->set_proximity(a.costs.weights.proximity);
  costs->mutable_weights()->set_obstacle(a.costs.weights.obstacle);
  costs->set_goal_shape(a.costs.goal_shape == GoalCostShape::kQuadratic ? v1::GOAL_COST_SHAPE_QUADRATIC
                                                                        : v1::GOAL_COST_SHAPE_DISTANCE);
  costs->set_goal_epsilon(a.costs.goal_epsilon);
  costs->set_goal_time_weighted(a.costs.goal_time_weighted);
  costs->set_obstacle_margin(a.costs.obstacle_margin);
  costs->set_activation_smoothing(a.costs.activation_smoothing);
  costs->set_route_around_obstacles(a.costs.route_around_obstacles);
  costs->set_hessian(a.costs.hessian == HessianMode::kExact ? v1::HESSIAN_MODE_EXACT : v1::HESSIAN_MODE_GAUSS_NEWTON);
  v1::SolverConfig* solver = atom->mutable_solver();
  // The equilibrium is the solver's setting (IlqSolverParams::nash).
  solver->set_nash(a.solver.nash == NashKind::kFeedback ? v1::NASH_EQUILIBRIUM_FEEDBACK
                                                        : v1::NASH_EQUILIBRIUM_OPEN_LOOP);
  solver->set_max_iterations(static_cast<std::uint32_t>(std::max(0, a.solver.max_iterations)));
  solver->set_max_time_s(a.solver.max_time_s);
  solver->set_tolerance(a.solver.tolerance);
  solver->set_trust_region(a.solver.trust_region);
  solver->set_min_trust_region(a.solver.min_trust_region);
  BehaviourToProto(a.human_prior, atom->mutable_human_prior());
  BehaviourToProto(a.robot_prior, atom->mutable_robot_prior());
  for (const BehaviourParams& b : a.priors) BehaviourToProto(b, atom->add_priors());
  BehaviourToProto(a.prior_sd, atom->mutable_prior_sd());
  BehaviourToProto(a.process_sd, atom->mutable_process_sd());
  atom->set_position_noise_sd(a.position_noise_sd);
  atom->set_velocity_noise_sd(a.velocity_noise_sd);
  BehaviourToProto(a.theta_min, atom->mutable_theta_min());
  BehaviourToProto(a.theta_max, atom->mutable_theta_max());
  atom->mutable_ukf()->set_alpha(a.ukf.alpha);
  atom->mutable_ukf()->set_beta(a.ukf.beta);
  atom->mutable_ukf()->set_kappa(a.ukf.kappa);
  atom->set_reset_covariance_each_step(a.reset_covariance_each_step);
  atom->set_threads(static_cast<std::uint32_t>(std::max(1, a.threads)));
  atom->set_sigma_tolerance(a.sigma_tolerance);
  atom->set_sigma_max_iterations(static_cast<std::uint32_t>(std::max(0, a.sigma_max_iterations)));
  atom->set_local_game_neighbours(static_cast<std::uint32_t>(std::max(0, a.local_game_neighbours)));

  const SfPredictorParams& s = config.sf;
  v1::SocialForceConfig* sf = proto->mutable_sf();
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
  sf->set_substeps(static_cast<std::uint32_t>(std::max(0, s.substeps)));
  for (double v : s.preferred_speeds) sf->add_preferred_speeds(v);
  sf->set_default_preferred_speed(s.default_preferred_speed);
  sf->set_min_observed_speed(s.min_observed_speed);
}

void JointObservationToProto(const JointObservation& obs, v1::JointObservation* proto) {
  proto->set_time(obs.time);
  auto* agents = proto->mutable_agents();
  agents->Clear();
  for (const AgentState& a : obs.agents) {
    v1::AgentState* out = agents->Add();
    ToProto(a.position, out->mutable_position());
    ToProto(a.velocity, out->mutable_velocity());
  }
}

absl::Status PredictionFromProto(const v1::Prediction& proto, int step, const SceneSpec& scene, Prediction* out) {
  const int n = scene.num_agents();
  if (proto.trajectories_size() != n) {
    return absl::InternalError(
        absl::StrCat("prediction: ", proto.trajectories_size(), " trajectories for ", n, " agents"));
  }
  out->step = step;
  out->trajectories.resize(n);
  for (int i = 0; i < n; ++i) {
    const auto& xy = proto.trajectories(i).xy();
    if (xy.size() % 2 != 0) return absl::InternalError(absl::StrCat("prediction.trajectories[", i, "]: odd length"));
    Path2& path = out->trajectories[i];
    path.resize(xy.size() / 2);
    for (int k = 0; k < xy.size() / 2; ++k) path[k] = Vec2(xy[2 * k], xy[2 * k + 1]);
  }
  const int l = proto.theta_mean_size();
  if (proto.theta_cov_size() != l * l) {
    return absl::InternalError(
        absl::StrCat("prediction: theta_cov has ", proto.theta_cov_size(), " entries for a theta of size ", l));
  }
  out->theta_mean.resize(l);
  for (int k = 0; k < l; ++k) out->theta_mean[k] = proto.theta_mean(k);
  out->theta_cov.resize(l, l);
  for (int r = 0; r < l; ++r) {
    for (int c = 0; c < l; ++c) out->theta_cov(r, c) = proto.theta_cov(r * l + c);
  }
  out->solver.status = proto.solver().status();
  out->solver.iterations = static_cast<int>(proto.solver().iterations());
  out->solver.residual = proto.solver().residual();
  out->solver.unconverged_sigma_solves = static_cast<int>(proto.solver().unconverged_sigma_solves());
  out->solver.message = proto.solver().message();
  out->solver.step_norm = proto.solver().step_norm();
  out->wall_time_s = proto.wall_time_s();
  return absl::OkStatus();
}

void PlanningProblemToProto(const PlanningProblem& problem, v1::PlanRequest* proto) {
  ToProto(problem.robot.position, proto->mutable_robot()->mutable_position());
  ToProto(problem.robot.velocity, proto->mutable_robot()->mutable_velocity());
  ToProto(problem.goal, proto->mutable_goal());
  proto->set_robot_radius(problem.robot_radius);
  proto->set_max_speed(problem.max_speed);
  ObstaclesToProto(problem.obstacles, proto->mutable_obstacles());
  proto->set_dt(problem.dt);
  auto* humans = proto->mutable_humans();
  humans->Clear();
  for (const PredictedHuman& h : problem.humans) {
    v1::PredictedHuman* out = humans->Add();
    out->mutable_path_xy()->Reserve(2 * static_cast<int>(h.path.size()));
    for (const Vec2& p : h.path) {
      out->add_path_xy(p.x());
      out->add_path_xy(p.y());
    }
    out->set_radius(h.radius);
    out->set_agent(h.agent);
  }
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

absl::Status PlanFromProto(const v1::PlanResponse& proto, Plan* out) {
  if (proto.trajectory_xy_size() % 2 != 0) return absl::InternalError("plan: trajectory_xy has an odd length");
  out->velocity = FromProto(proto.velocity());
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
  return absl::OkStatus();
}

}  // namespace atom::client
