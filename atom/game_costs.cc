#include "atom/game_costs.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "atom/geometry.h"

namespace atom {
namespace {

constexpr double kTiny = 1e-9;
constexpr double kMinLeg = 0.05;  // m

bool Finite(const Vec2& v) { return std::isfinite(v.x()) && std::isfinite(v.y()); }

// The C² one-sided quadratic h(s) of the banner: value, h'(s) and h''(s).
struct Hinge {
  double value = 0.0, d1 = 0.0, d2 = 0.0;
  bool active() const { return d2 > 0.0 || d1 > 0.0; }
};
Hinge SmoothHinge(double s, double delta) {
  const double t = s + 0.5 * delta;  // distance into the blend
  if (t <= 0.0) return {};
  if (t >= delta) return {0.5 * s * s + delta * delta / 24.0, s, 1.0};
  return {t * t * t / (6.0 * delta), 0.5 * t * t / delta, t / delta};
}

// w·h(‖v‖ − limit): adds the gradient (2) and Hessian (2×2) in v; returns the value.
double SpeedPenalty(const Vec2& v, double limit, double w, double delta, Vec2* grad, Eigen::Matrix2d* hess) {
  const double speed = v.norm();
  const Hinge h = SmoothHinge(speed - limit, delta);
  if (!h.active()) return w * h.value;
  if (speed < kTiny) {  // only reachable with limit < 0: the direction is undefined
    if (hess) *hess += w * h.d2 * Eigen::Matrix2d::Identity();
    return w * h.value;
  }
  const Vec2 e = v / speed;
  *grad += w * h.d1 * e;
  if (hess) {
    const Eigen::Matrix2d eet = e * e.transpose();
    *hess += w * (h.d2 * eet + (h.d1 / speed) * (Eigen::Matrix2d::Identity() - eet));
  }
  return w * h.value;
}

}  // namespace

absl::Status ValidateGameSpec(const GameSpec& spec) {
  const int n = spec.num_agents();
  if (n < 1) return absl::InvalidArgumentError("game: no agents");
  if (static_cast<int>(spec.goals.size()) != n || static_cast<int>(spec.radii.size()) != n) {
    return absl::InvalidArgumentError(
        absl::StrCat("game: ", n, " agents but ", spec.goals.size(), " goals and ", spec.radii.size(), " radii"));
  }
  for (int i = 0; i < n; ++i) {
    if (!Finite(spec.goals[i])) return absl::InvalidArgumentError(absl::StrCat("game.goals[", i, "] is not finite"));
    if (!(spec.radii[i] >= 0.0)) return absl::InvalidArgumentError(absl::StrCat("game.radii[", i, "] must be >= 0"));
  }
  if (!(spec.dt > 0.0 && std::isfinite(spec.dt))) return absl::InvalidArgumentError("game.dt must be > 0");
  if (spec.horizon < 1) return absl::InvalidArgumentError("game.horizon must be >= 1");
  const GameWeights& w = spec.costs.weights;
  for (double v :
       {w.goal, w.speed, w.proximity, w.obstacle, spec.costs.obstacle_margin, spec.costs.activation_smoothing}) {
    if (!(v >= 0.0 && std::isfinite(v)))
      return absl::InvalidArgumentError("game.costs: weights and margins must be finite and >= 0");
  }
  if (!(w.control > 0.0 && std::isfinite(w.control))) {
    return absl::InvalidArgumentError("game.costs.weights.control must be > 0 (R ≻ 0)");
  }
  if (!(spec.costs.goal_epsilon > 0.0)) return absl::InvalidArgumentError("game.costs.goal_epsilon must be > 0");
  for (const Polygon& p : spec.obstacles.polygons) {
    if (!IsConvexCcw(p))
      return absl::InvalidArgumentError("game.obstacles: polygons must be convex and counter-clockwise");
  }
  return absl::OkStatus();
}

absl::Status ValidateTheta(const GameSpec& spec, const Eigen::VectorXd& theta) {
  if (theta.size() != 2 * spec.num_agents()) {
    return absl::InvalidArgumentError(
        absl::StrCat("theta: ", theta.size(), " entries, need 2 per agent = ", 2 * spec.num_agents()));
  }
  if (!theta.allFinite()) return absl::InvalidArgumentError("theta has a NaN or Inf entry");
  return absl::OkStatus();
}

GameCostParams AuthorsGameCostParams() {
  GameCostParams params;
  params.weights.speed = 1000.0;
  params.goal_shape = GoalCostShape::kQuadratic;
  params.goal_time_weighted = true;
  params.activation_smoothing = 0.0;
  return params;
}

GameCosts::GameCosts(const GameSpec& spec, const JointDynamics& dynamics) : spec_(spec), dynamics_(dynamics) {
  if (spec_.costs.route_around_obstacles && !spec_.obstacles.empty()) {
    for (int i = 0; i < spec_.num_agents(); ++i) {
      routes_.emplace_back(spec_.obstacles, spec_.goals[i], spec_.radii[i] + spec_.costs.obstacle_margin);
    }
  }
}

ShortestPathField::Query GameCosts::GoalDistance(int i, const Vec2& p) const {
  if (!routes_.empty()) return routes_[i].At(p);
  ShortestPathField::Query q;
  const Vec2 diff = p - spec_.goals[i];
  q.distance = q.leg = diff.norm();
  if (q.leg > 0.0) q.gradient = diff / q.leg;
  return q;
}

double GameCosts::GoalWeight(int k) const {
  const double w = spec_.costs.weights.goal;
  return spec_.costs.goal_time_weighted ? w * static_cast<double>(k) / spec_.horizon : w;
}

double GameCosts::StateCost(int i, int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                            const Eigen::VectorXd& theta) const {
  double value = 0.0;
  const GameCostParams& c = spec_.costs;
  const double delta = c.activation_smoothing;
  const Vec2 p = dynamics_.Position(x, i);
  const double r_goal = GoalDistance(i, p).distance;
  const double wg = GoalWeight(k);
  value += c.goal_shape == GoalCostShape::kQuadratic
               ? 0.5 * wg * r_goal * r_goal
               : wg * (std::sqrt(r_goal * r_goal + c.goal_epsilon * c.goal_epsilon) - c.goal_epsilon);
  const int o = dynamics_.StateOffset(i);
  switch (dynamics_.kind(i)) {
    case DynamicsKind::kSingleIntegrator:
      break;
    case DynamicsKind::kDoubleIntegrator: {
      Vec2 g = Vec2::Zero();
      value += SpeedPenalty(x.segment<2>(o + 2), ThetaSpeed(theta, i), c.weights.speed, delta, &g, nullptr);
      break;
    }
    case DynamicsKind::kUnicycle:
      value += c.weights.speed * SmoothHinge(std::abs(x[o + 3]) - ThetaSpeed(theta, i), delta).value;
      break;
  }
  const double d = ThetaDistance(theta, i);
  for (int j = 0; j < dynamics_.num_agents(); ++j) {
    if (j == i) continue;
    const double r = (p - dynamics_.Position(x, j)).norm();
    value += c.weights.proximity * SmoothHinge(d - r, delta).value;
  }
  if (!spec_.obstacles.empty() && c.weights.obstacle > 0.0) {
    const double clearance = spec_.radii[i] + c.obstacle_margin;
    value += c.weights.obstacle * SmoothHinge(clearance - NearestObstacle(spec_.obstacles, p)->distance, delta).value;
  }
  return value;
}

double GameCosts::ControlCost(int i, const Eigen::Ref<const Eigen::VectorXd>& u, const Eigen::VectorXd& theta) const {
  const Vec2 ui = u.segment<2>(dynamics_.ControlOffset(i));
  double value = 0.5 * spec_.costs.weights.control * ui.squaredNorm();
  if (dynamics_.kind(i) == DynamicsKind::kSingleIntegrator) {
    Vec2 g = Vec2::Zero();
    value += SpeedPenalty(ui, ThetaSpeed(theta, i), spec_.costs.weights.speed, spec_.costs.activation_smoothing, &g,
                          nullptr);
  }
  return value;
}

void GameCosts::AddStateDerivatives(int i, int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                                    const Eigen::VectorXd& theta, Eigen::MatrixXd* Q,
                                    Eigen::Ref<Eigen::VectorXd> q) const {
  const GameCostParams& c = spec_.costs;
  const double delta = c.activation_smoothing;
  const int o = dynamics_.StateOffset(i);
  const Vec2 p = dynamics_.Position(x, i);

  // Goal: φ(D) with ∇D = e (unit) and ∇²D = (I − eeᵀ)/leg (navigation.h).
  const double wg = GoalWeight(k);
  const ShortestPathField::Query goal = GoalDistance(i, p);
  const double D = goal.distance;
  double d1, d2, d1_over_D;  // φ'(D), φ''(D), φ'(D)/D (finite as D → 0)
  if (c.goal_shape == GoalCostShape::kQuadratic) {
    d1 = D;
    d2 = 1.0;
    d1_over_D = 1.0;
  } else {
    const double root = std::sqrt(D * D + c.goal_epsilon * c.goal_epsilon);
    d1 = D / root;
    d2 = c.goal_epsilon * c.goal_epsilon / (root * root * root);
    d1_over_D = 1.0 / root;
  }
  q.segment<2>(o) += wg * d1 * goal.gradient;
  if (Q) {
    const Eigen::Matrix2d eet = goal.gradient * goal.gradient.transpose();
    // Heading for a corner, the tangential curvature φ'/leg grows without bound as the agent
    // reaches it: capped at a 5 cm leg.
    const double curvature = goal.direct ? d1_over_D : d1 / std::max(goal.leg, kMinLeg);
    Q->block<2, 2>(o, o) += wg * (d2 * eet + curvature * (Eigen::Matrix2d::Identity() - eet));
  }

  // Speed (state-velocity models).
  if (dynamics_.kind(i) == DynamicsKind::kDoubleIntegrator) {
    Vec2 g = Vec2::Zero();
    Eigen::Matrix2d h = Eigen::Matrix2d::Zero();
    SpeedPenalty(x.segment<2>(o + 2), ThetaSpeed(theta, i), c.weights.speed, delta, &g, Q ? &h : nullptr);
    q.segment<2>(o + 2) += g;
    if (Q) Q->block<2, 2>(o + 2, o + 2) += h;
  } else if (dynamics_.kind(i) == DynamicsKind::kUnicycle) {
    const double s = x[o + 3];
    const Hinge h = SmoothHinge(std::abs(s) - ThetaSpeed(theta, i), delta);
    if (h.active()) {
      q[o + 3] += c.weights.speed * h.d1 * (s >= 0.0 ? 1.0 : -1.0);
      if (Q) (*Q)(o + 3, o + 3) += c.weights.speed * h.d2;
    }
  }

  // Proximity to every other agent.
  const double d = ThetaDistance(theta, i);
  const double ws = c.weights.proximity;
  for (int j = 0; j < dynamics_.num_agents(); ++j) {
    if (j == i) continue;
    const int oj = dynamics_.StateOffset(j);
    const Vec2 diff = p - dynamics_.Position(x, j);
    const double r = diff.norm();
    const Hinge hinge = SmoothHinge(d - r, delta);
    if (!hinge.active()) continue;
    const Vec2 e = r > kTiny ? Vec2(diff / r) : Vec2(1.0, 0.0);
    const Vec2 g = -ws * hinge.d1 * e;  // ∂/∂p_i; ∂/∂p_j = −g
    q.segment<2>(o) += g;
    q.segment<2>(oj) -= g;
    if (Q) {
      Eigen::Matrix2d h = ws * hinge.d2 * e * e.transpose();
      if (c.hessian == HessianMode::kExact && r > kTiny) {
        h -= ws * (hinge.d1 / r) * (Eigen::Matrix2d::Identity() - e * e.transpose());
      }
      Q->block<2, 2>(o, o) += h;
      Q->block<2, 2>(oj, oj) += h;
      Q->block<2, 2>(o, oj) -= h;
      Q->block<2, 2>(oj, o) -= h;
    }
  }

  // Obstacles (Gauss–Newton: the curvature of the distance field is dropped).
  if (!spec_.obstacles.empty() && c.weights.obstacle > 0.0) {
    const double clearance = spec_.radii[i] + c.obstacle_margin;
    const ObstacleDistance od = *NearestObstacle(spec_.obstacles, p);
    const Hinge hinge = SmoothHinge(clearance - od.distance, delta);
    if (hinge.active()) {
      const double wo = c.weights.obstacle;
      q.segment<2>(o) += -wo * hinge.d1 * od.gradient;
      if (Q) Q->block<2, 2>(o, o) += wo * hinge.d2 * od.gradient * od.gradient.transpose();
    }
  }
}

void GameCosts::ControlDerivatives(int i, const Eigen::Ref<const Eigen::VectorXd>& u, const Eigen::VectorXd& theta,
                                   Eigen::Matrix2d* R, Eigen::Vector2d* r) const {
  const Vec2 ui = u.segment<2>(dynamics_.ControlOffset(i));
  const double wc = spec_.costs.weights.control;
  *r = wc * ui;
  if (R) *R = wc * Eigen::Matrix2d::Identity();
  if (dynamics_.kind(i) == DynamicsKind::kSingleIntegrator) {
    Eigen::Matrix2d h = Eigen::Matrix2d::Zero();
    Vec2 g = Vec2::Zero();
    SpeedPenalty(ui, ThetaSpeed(theta, i), spec_.costs.weights.speed, spec_.costs.activation_smoothing, &g,
                 R ? &h : nullptr);
    *r += g;
    if (R) *R += h;
  }
}

void GameCosts::TrajectoryCosts(const Eigen::MatrixXd& states, const Eigen::MatrixXd& controls,
                                const Eigen::VectorXd& theta, Eigen::Ref<Eigen::VectorXd> costs) const {
  const int T = spec_.horizon;
  for (int i = 0; i < dynamics_.num_agents(); ++i) {
    double total = 0.0;
    for (int k = 0; k < T; ++k) {
      total += ControlCost(i, controls.col(k), theta);
      total += StateCost(i, k + 1, states.col(k + 1), theta);
    }
    costs[i] = total;
  }
}

}  // namespace atom
