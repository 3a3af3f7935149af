// PredictorService request checks: scenes and observations (checked, then converted by the
// library), predictor configurations (the library defaults with the request's fields applied).
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include "absl/strings/str_cat.h"
#include "atom/dynamics.h"
#include "atom/game_costs.h"
#include "server/convert.h"

namespace atom::server {
namespace {

absl::Status Bad(std::string_view field, std::string_view reason) {
  return absl::InvalidArgumentError(absl::StrCat(std::string(field), ": ", std::string(reason)));
}

// Optional scalar checks: apply `value` to *out if the field is present and in range.
absl::Status Positive(bool has, double value, const std::string& field, double* out) {
  if (!has) return absl::OkStatus();
  if (!(std::isfinite(value) && value > 0.0))
    return Bad(field, absl::StrCat("must be finite and > 0 (got ", value, ")"));
  *out = value;
  return absl::OkStatus();
}
absl::Status NonNegative(bool has, double value, const std::string& field, double* out) {
  if (!has) return absl::OkStatus();
  if (!(std::isfinite(value) && value >= 0.0))
    return Bad(field, absl::StrCat("must be finite and >= 0 (got ", value, ")"));
  *out = value;
  return absl::OkStatus();
}
absl::Status AnyFinite(bool has, double value, const std::string& field, double* out) {
  if (!has) return absl::OkStatus();
  if (!std::isfinite(value)) return Bad(field, "must be finite");
  *out = value;
  return absl::OkStatus();
}

#define ATOM_RETURN_IF_ERROR(expr)                     \
  do {                                                 \
    if (absl::Status _s = (expr); !_s.ok()) return _s; \
  } while (false)

// θ entries: v_max > 0, preferred distance >= 0.
absl::Status ApplyBehaviour(const v1::BehaviourParams& p, const std::string& field, BehaviourParams* out) {
  ATOM_RETURN_IF_ERROR(Positive(p.has_v_max(), p.v_max(), field + ".v_max", &out->v_max));
  ATOM_RETURN_IF_ERROR(NonNegative(p.has_preferred_distance(), p.preferred_distance(), field + ".preferred_distance",
                                   &out->preferred_distance));
  return absl::OkStatus();
}
// Standard deviations: both > 0.
absl::Status ApplySd(const v1::BehaviourParams& p, const std::string& field, BehaviourParams* out) {
  ATOM_RETURN_IF_ERROR(Positive(p.has_v_max(), p.v_max(), field + ".v_max", &out->v_max));
  ATOM_RETURN_IF_ERROR(Positive(p.has_preferred_distance(), p.preferred_distance(), field + ".preferred_distance",
                                &out->preferred_distance));
  return absl::OkStatus();
}

absl::Status ApplyCosts(const v1::GameCostConfig& p, GameCostParams* out) {
  const std::string f = "config.atom.costs";
  if (p.authors_costs()) *out = AuthorsGameCostParams();
  const v1::GameWeights& w = p.weights();
  ATOM_RETURN_IF_ERROR(NonNegative(w.has_goal(), w.goal(), f + ".weights.goal", &out->weights.goal));
  ATOM_RETURN_IF_ERROR(Positive(w.has_control(), w.control(), f + ".weights.control", &out->weights.control));
  ATOM_RETURN_IF_ERROR(NonNegative(w.has_speed(), w.speed(), f + ".weights.speed", &out->weights.speed));
  ATOM_RETURN_IF_ERROR(
      NonNegative(w.has_proximity(), w.proximity(), f + ".weights.proximity", &out->weights.proximity));
  ATOM_RETURN_IF_ERROR(NonNegative(w.has_obstacle(), w.obstacle(), f + ".weights.obstacle", &out->weights.obstacle));
  switch (p.goal_shape()) {
    case v1::GOAL_COST_SHAPE_UNSPECIFIED:
      break;
    case v1::GOAL_COST_SHAPE_QUADRATIC:
      out->goal_shape = GoalCostShape::kQuadratic;
      break;
    case v1::GOAL_COST_SHAPE_DISTANCE:
      out->goal_shape = GoalCostShape::kDistance;
      break;
    default:
      return Bad(f + ".goal_shape", absl::StrCat("unknown value ", p.goal_shape()));
  }
  ATOM_RETURN_IF_ERROR(Positive(p.has_goal_epsilon(), p.goal_epsilon(), f + ".goal_epsilon", &out->goal_epsilon));
  if (p.has_goal_time_weighted()) out->goal_time_weighted = p.goal_time_weighted();
  ATOM_RETURN_IF_ERROR(
      NonNegative(p.has_obstacle_margin(), p.obstacle_margin(), f + ".obstacle_margin", &out->obstacle_margin));
  ATOM_RETURN_IF_ERROR(NonNegative(p.has_activation_smoothing(), p.activation_smoothing(), f + ".activation_smoothing",
                                   &out->activation_smoothing));
  if (p.has_route_around_obstacles()) out->route_around_obstacles = p.route_around_obstacles();
  switch (p.hessian()) {
    case v1::HESSIAN_MODE_UNSPECIFIED:
      break;
    case v1::HESSIAN_MODE_GAUSS_NEWTON:
      out->hessian = HessianMode::kGaussNewton;
      break;
    case v1::HESSIAN_MODE_EXACT:
      out->hessian = HessianMode::kExact;
      break;
    default:
      return Bad(f + ".hessian", absl::StrCat("unknown value ", p.hessian()));
  }
  return absl::OkStatus();
}

absl::Status ApplySolver(const v1::SolverConfig& p, AtomPredictorParams* out) {
  const std::string f = "config.atom.solver";
  switch (p.nash()) {
    case v1::NASH_EQUILIBRIUM_UNSPECIFIED:
      break;
    // The equilibrium is the solver's setting (IlqSolverParams::nash).
    case v1::NASH_EQUILIBRIUM_FEEDBACK:
      out->solver.nash = NashKind::kFeedback;
      break;
    case v1::NASH_EQUILIBRIUM_OPEN_LOOP:
      out->solver.nash = NashKind::kOpenLoop;
      break;
    default:
      return Bad(f + ".nash", absl::StrCat("unknown value ", p.nash()));
  }
  if (p.has_max_iterations()) {
    if (p.max_iterations() < 1 || p.max_iterations() > 1000) {
      return Bad(f + ".max_iterations", absl::StrCat(p.max_iterations(), ", need 1..1000"));
    }
    out->solver.max_iterations = static_cast<int>(p.max_iterations());
  }
  IlqSolverParams& s = out->solver;
  ATOM_RETURN_IF_ERROR(NonNegative(p.has_max_time_s(), p.max_time_s(), f + ".max_time_s", &s.max_time_s));
  ATOM_RETURN_IF_ERROR(Positive(p.has_tolerance(), p.tolerance(), f + ".tolerance", &s.tolerance));
  ATOM_RETURN_IF_ERROR(Positive(p.has_trust_region(), p.trust_region(), f + ".trust_region", &s.trust_region));
  ATOM_RETURN_IF_ERROR(
      Positive(p.has_min_trust_region(), p.min_trust_region(), f + ".min_trust_region", &s.min_trust_region));
  if (s.min_trust_region > s.trust_region) {
    return Bad(f + ".min_trust_region", absl::StrCat(s.min_trust_region, " exceeds trust_region ", s.trust_region));
  }
  return absl::OkStatus();
}

absl::Status ApplyAtom(const v1::AtomConfig& p, const SceneSpec& scene, const v1::Scene* scene_proto,
                       const ConvertLimits& limits, AtomPredictorParams* out) {
  const std::string f = "config.atom";
  switch (p.dynamics()) {
    case v1::DYNAMICS_UNSPECIFIED:
      break;
    case v1::DYNAMICS_SINGLE_INTEGRATOR:
      out->dynamics = DynamicsKind::kSingleIntegrator;
      break;
    case v1::DYNAMICS_DOUBLE_INTEGRATOR:
      out->dynamics = DynamicsKind::kDoubleIntegrator;
      break;
    case v1::DYNAMICS_UNICYCLE:
      out->dynamics = DynamicsKind::kUnicycle;
      break;
    default:
      return Bad(f + ".dynamics", absl::StrCat("unknown value ", p.dynamics()));
  }
  ATOM_RETURN_IF_ERROR(ApplyCosts(p.costs(), &out->costs));
  ATOM_RETURN_IF_ERROR(ApplySolver(p.solver(), out));
  ATOM_RETURN_IF_ERROR(ApplyBehaviour(p.human_prior(), f + ".human_prior", &out->human_prior));
  ATOM_RETURN_IF_ERROR(ApplyBehaviour(p.robot_prior(), f + ".robot_prior", &out->robot_prior));
  if (p.priors_size() != 0) {
    if (p.priors_size() != scene.num_agents()) {
      return Bad(f + ".priors",
                 absl::StrCat(p.priors_size(), " entries, need 0 or one per agent (", scene.num_agents(), ")"));
    }
    out->priors.clear();
    for (int i = 0; i < p.priors_size(); ++i) {
      BehaviourParams b = scene.kinds[i] == AgentKind::kRobot ? out->robot_prior : out->human_prior;
      ATOM_RETURN_IF_ERROR(ApplyBehaviour(p.priors(i), absl::StrCat(f, ".priors[", i, "]"), &b));
      out->priors.push_back(b);
    }
  }
  // Without explicit priors, the scene's belief priors (SceneAgent.belief_prior; EnvSpec.scene
  // carries the scenario's), each absent field taking the agent's kind prior.
  bool scene_priors = false;
  if (p.priors_size() == 0 && scene_proto != nullptr && scene_proto->agents_size() == scene.num_agents()) {
    for (const v1::SceneAgent& a : scene_proto->agents()) scene_priors = scene_priors || a.has_belief_prior();
  }
  if (scene_priors) {
    out->priors.clear();
    for (int i = 0; i < scene.num_agents(); ++i) {
      BehaviourParams b = scene.kinds[i] == AgentKind::kRobot ? out->robot_prior : out->human_prior;
      ATOM_RETURN_IF_ERROR(ApplyBehaviour(scene_proto->agents(i).belief_prior(),
                                          absl::StrCat("scene.agents[", i, "].belief_prior"), &b));
      out->priors.push_back(b);
    }
  }
  ATOM_RETURN_IF_ERROR(ApplySd(p.prior_sd(), f + ".prior_sd", &out->prior_sd));
  ATOM_RETURN_IF_ERROR(ApplySd(p.process_sd(), f + ".process_sd", &out->process_sd));
  ATOM_RETURN_IF_ERROR(
      Positive(p.has_position_noise_sd(), p.position_noise_sd(), f + ".position_noise_sd", &out->position_noise_sd));
  ATOM_RETURN_IF_ERROR(
      Positive(p.has_velocity_noise_sd(), p.velocity_noise_sd(), f + ".velocity_noise_sd", &out->velocity_noise_sd));
  ATOM_RETURN_IF_ERROR(ApplyBehaviour(p.theta_min(), f + ".theta_min", &out->theta_min));
  ATOM_RETURN_IF_ERROR(ApplyBehaviour(p.theta_max(), f + ".theta_max", &out->theta_max));
  if (!(out->theta_min.v_max < out->theta_max.v_max) ||
      !(out->theta_min.preferred_distance < out->theta_max.preferred_distance)) {
    return Bad(f + ".theta_max", "must exceed theta_min in both entries");
  }
  const auto in_box = [&](const BehaviourParams& b) {
    return b.v_max >= out->theta_min.v_max && b.v_max <= out->theta_max.v_max &&
           b.preferred_distance >= out->theta_min.preferred_distance &&
           b.preferred_distance <= out->theta_max.preferred_distance;
  };
  for (size_t i = 0; i < out->priors.size(); ++i) {
    if (!in_box(out->priors[i])) {
      return Bad(
          scene_priors ? absl::StrCat("scene.agents[", i, "].belief_prior") : absl::StrCat(f, ".priors[", i, "]"),
          "outside [theta_min, theta_max]");
    }
  }
  if (out->priors.empty()) {
    if (!in_box(out->human_prior)) return Bad(f + ".human_prior", "outside [theta_min, theta_max]");
    if (!in_box(out->robot_prior)) return Bad(f + ".robot_prior", "outside [theta_min, theta_max]");
  }
  const v1::UkfConfig& u = p.ukf();
  ATOM_RETURN_IF_ERROR(Positive(u.has_alpha(), u.alpha(), f + ".ukf.alpha", &out->ukf.alpha));
  ATOM_RETURN_IF_ERROR(AnyFinite(u.has_beta(), u.beta(), f + ".ukf.beta", &out->ukf.beta));
  ATOM_RETURN_IF_ERROR(AnyFinite(u.has_kappa(), u.kappa(), f + ".ukf.kappa", &out->ukf.kappa));
  if (p.has_reset_covariance_each_step()) out->reset_covariance_each_step = p.reset_covariance_each_step();
  ATOM_RETURN_IF_ERROR(
      Positive(p.has_sigma_tolerance(), p.sigma_tolerance(), f + ".sigma_tolerance", &out->sigma_tolerance));
  if (p.has_sigma_max_iterations()) {
    if (p.sigma_max_iterations() < 1 || p.sigma_max_iterations() > 1000) {
      return Bad(f + ".sigma_max_iterations", absl::StrCat(p.sigma_max_iterations(), ", need 1..1000"));
    }
    out->sigma_max_iterations = static_cast<int>(p.sigma_max_iterations());
  }
  if (p.has_threads()) {
    if (p.threads() < 1 || p.threads() > static_cast<std::uint32_t>(limits.max_predictor_threads)) {
      return Bad(f + ".threads", absl::StrCat(p.threads(), ", need 1..", limits.max_predictor_threads,
                                              " (the server's --max-predictor-threads)"));
    }
    out->threads = static_cast<int>(p.threads());
  }
  if (p.local_game_neighbours() >= static_cast<std::uint32_t>(kMaxSceneAgents)) {
    return Bad(f + ".local_game_neighbours",
               absl::StrCat(p.local_game_neighbours(), ", need 0..", kMaxSceneAgents - 1));
  }
  out->local_game_neighbours = static_cast<int>(p.local_game_neighbours());
  return absl::OkStatus();
}

absl::Status ApplySf(const v1::SocialForceConfig& p, const SceneSpec& scene, SfPredictorParams* out) {
  const std::string f = "config.sf";
  SocialForceParams& m = out->model;
  ATOM_RETURN_IF_ERROR(NonNegative(p.has_v0(), p.v0(), f + ".v0", &m.v0));
  ATOM_RETURN_IF_ERROR(Positive(p.has_sigma(), p.sigma(), f + ".sigma", &m.sigma));
  ATOM_RETURN_IF_ERROR(
      NonNegative(p.has_lookahead_time(), p.lookahead_time(), f + ".lookahead_time", &m.lookahead_time));
  ATOM_RETURN_IF_ERROR(Positive(p.has_tau(), p.tau(), f + ".tau", &m.tau));
  ATOM_RETURN_IF_ERROR(
      NonNegative(p.has_field_of_view_deg(), p.field_of_view_deg(), f + ".field_of_view_deg", &m.field_of_view_deg));
  ATOM_RETURN_IF_ERROR(NonNegative(p.has_out_of_view_factor(), p.out_of_view_factor(), f + ".out_of_view_factor",
                                   &m.out_of_view_factor));
  ATOM_RETURN_IF_ERROR(Positive(p.has_max_speed_multiplier(), p.max_speed_multiplier(), f + ".max_speed_multiplier",
                                &m.max_speed_multiplier));
  ATOM_RETURN_IF_ERROR(NonNegative(p.has_obstacle_u0(), p.obstacle_u0(), f + ".obstacle_u0", &m.obstacle_u0));
  ATOM_RETURN_IF_ERROR(Positive(p.has_obstacle_r(), p.obstacle_r(), f + ".obstacle_r", &m.obstacle_r));
  ATOM_RETURN_IF_ERROR(
      NonNegative(p.has_arrival_radius(), p.arrival_radius(), f + ".arrival_radius", &m.arrival_radius));
  if (p.has_substeps()) {
    if (p.substeps() < 1 || p.substeps() > 1000)
      return Bad(f + ".substeps", absl::StrCat(p.substeps(), ", need 1..1000"));
    out->substeps = static_cast<int>(p.substeps());
  }
  if (p.preferred_speeds_size() != 0) {
    if (p.preferred_speeds_size() != scene.num_agents()) {
      return Bad(f + ".preferred_speeds", absl::StrCat(p.preferred_speeds_size(), " entries, need 0 or one per agent (",
                                                       scene.num_agents(), ")"));
    }
    out->preferred_speeds.clear();
    for (int i = 0; i < p.preferred_speeds_size(); ++i) {
      double v = 0.0;
      ATOM_RETURN_IF_ERROR(NonNegative(true, p.preferred_speeds(i), absl::StrCat(f, ".preferred_speeds[", i, "]"), &v));
      out->preferred_speeds.push_back(v);
    }
  }
  ATOM_RETURN_IF_ERROR(NonNegative(p.has_default_preferred_speed(), p.default_preferred_speed(),
                                   f + ".default_preferred_speed", &out->default_preferred_speed));
  ATOM_RETURN_IF_ERROR(NonNegative(p.has_min_observed_speed(), p.min_observed_speed(), f + ".min_observed_speed",
                                   &out->min_observed_speed));
  if (absl::Status s = ValidateSocialForceParams(m); !s.ok()) return Bad(f, std::string(s.message()));
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<SceneSpec> SceneFromProto(const v1::Scene& proto, std::string_view field_view) {
  const std::string field(field_view);
  const int n = proto.agents_size();
  if (n < 1 || n > kMaxSceneAgents) {
    return Bad(field + ".agents", absl::StrCat(n, " agents, need 1..", kMaxSceneAgents));
  }
  bool any_human = false;
  for (int i = 0; i < n; ++i) {
    const v1::SceneAgent& a = proto.agents(i);
    const std::string f = absl::StrCat(field, ".agents[", i, "]");
    const std::optional<AgentKind> kind = convert::AgentKindFromProto(a.kind());
    if (!kind.has_value()) return Bad(f + ".kind", "must be AGENT_KIND_ROBOT or AGENT_KIND_HUMAN");
    any_human = any_human || *kind == AgentKind::kHuman;
    if (!convert::Vec2FromProto(a.goal()).allFinite()) return Bad(f + ".goal", "not finite");
    if (!(std::isfinite(a.radius()) && a.radius() >= 0.0)) return Bad(f + ".radius", "must be finite and >= 0");
    if (a.has_belief_prior()) {
      BehaviourParams unused;
      ATOM_RETURN_IF_ERROR(ApplyBehaviour(a.belief_prior(), f + ".belief_prior", &unused));
    }
  }
  if (!any_human) return Bad(field + ".agents", "no human to predict (every agent is a robot)");
  ATOM_RETURN_IF_ERROR(CheckObstacles(proto.obstacles(), field + ".obstacles"));
  if (!(std::isfinite(proto.dt()) && proto.dt() > 0.0)) return Bad(field + ".dt", "must be finite and > 0");
  if (proto.horizon() < 1 || proto.horizon() > static_cast<std::uint32_t>(kMaxHorizon)) {
    return Bad(field + ".horizon", absl::StrCat(proto.horizon(), ", need 1..", kMaxHorizon));
  }
  SceneSpec scene = convert::SceneFromProto(proto);
  if (absl::Status s = ValidateScene(scene); !s.ok()) return s;
  return scene;
}

absl::StatusOr<PredictorConfig> PredictorConfigFromProto(const v1::PredictorConfig& proto, const SceneSpec& scene,
                                                         const ConvertLimits& limits, const v1::Scene* scene_proto) {
  PredictorConfig config;
  if (absl::Status s = ApplyAtom(proto.atom(), scene, scene_proto, limits, &config.atom); !s.ok()) return s;
  if (absl::Status s = ApplySf(proto.sf(), scene, &config.sf); !s.ok()) return s;
  return config;
}

absl::StatusOr<JointObservation> JointObservationFromProto(const v1::JointObservation& proto, const SceneSpec& scene,
                                                           std::string_view field_view) {
  const std::string field(field_view);
  if (proto.agents_size() != scene.num_agents()) {
    return Bad(field + ".agents",
               absl::StrCat(proto.agents_size(), " entries, the session's scene has ", scene.num_agents(), " agents"));
  }
  if (!std::isfinite(proto.time())) return Bad(field + ".time", "not finite");
  for (int i = 0; i < proto.agents_size(); ++i) {
    const v1::AgentState& a = proto.agents(i);
    if (!convert::Vec2FromProto(a.position()).allFinite() || !convert::Vec2FromProto(a.velocity()).allFinite()) {
      return Bad(absl::StrCat(field, ".agents[", i, "]"), "position or velocity not finite");
    }
  }
  return convert::JointObservationFromProto(proto);
}

}  // namespace atom::server
