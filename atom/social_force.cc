// Helbing & Molnár social force; the maths and conventions are in social_force.h.
#include "atom/social_force.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "atom/geometry.h"

namespace atom {
namespace {

// socialforce clamps the radicand of 2b at this value (torch.clamp(in_sqrt, min=1e-8)).
constexpr double kMinRadicand = 1e-8;

Vec2 UnitOrZero(const Vec2& v, double norm) { return norm > 0.0 ? Vec2(v / norm) : Vec2::Zero(); }

}  // namespace

absl::Status ValidateSocialForceParams(const SocialForceParams& p) {
  struct Check {
    const char* what;
    bool ok;
  };
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  auto non_negative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  const Check checks[] = {
      {"v0 must be >= 0", non_negative(p.v0)},
      {"sigma must be > 0", positive(p.sigma)},
      {"lookahead_time must be >= 0", non_negative(p.lookahead_time)},
      {"tau must be > 0", positive(p.tau)},
      {"field_of_view_deg must be in [0, 360]", p.field_of_view_deg >= 0.0 && p.field_of_view_deg <= 360.0},
      {"out_of_view_factor must be >= 0", non_negative(p.out_of_view_factor)},
      {"max_speed_multiplier must be > 0", positive(p.max_speed_multiplier)},
      {"obstacle_u0 must be >= 0", non_negative(p.obstacle_u0)},
      {"obstacle_r must be > 0", positive(p.obstacle_r)},
      {"arrival_radius must be >= 0", non_negative(p.arrival_radius)},
  };
  for (const Check& check : checks) {
    if (!check.ok) return absl::InvalidArgumentError(std::string("SocialForceParams.") + check.what);
  }
  return absl::OkStatus();
}

SocialForceModel::SocialForceModel(const SocialForceParams& params)
    : params_(params), cos_phi_(std::cos(params.field_of_view_deg / 2.0 / 180.0 * std::numbers::pi)) {
  if (absl::Status s = ValidateSocialForceParams(params_); !s.ok())
    throw std::invalid_argument(std::string(s.message()));
}

Vec2 SocialForceModel::DesiredDirection(const SocialForceAgent& agent) {
  const Vec2 to_goal = agent.goal - agent.position;
  const double norm = to_goal.norm();
  return norm == 0.0 ? Vec2::Zero() : Vec2(to_goal / norm);
}

PedPedInteraction SocialForceModel::Interaction(const SocialForceAgent& a, const SocialForceAgent& b) const {
  const Vec2 r = a.position - b.position;
  const double s = params_.lookahead_time * b.velocity.norm();
  const Vec2 r2 = r - s * DesiredDirection(b);
  const double n1 = r.norm();
  const double n2 = r2.norm();
  const double sum = n1 + n2;
  const double radicand = sum * sum - s * s;

  PedPedInteraction out;
  const bool clamped = !(radicand > kMinRadicand);
  out.b = 0.5 * std::sqrt(clamped ? kMinRadicand : radicand);
  out.potential = params_.v0 * std::exp(-out.b / params_.sigma);
  if (!clamped) {
    const Vec2 grad_b = sum * (UnitOrZero(r, n1) + UnitOrZero(r2, n2)) / (4.0 * out.b);
    out.force = (out.potential / params_.sigma) * grad_b;
  }
  return out;
}

double SocialForceModel::FieldOfViewWeight(const Vec2& desired_direction, const Vec2& to_other) const {
  return desired_direction.dot(to_other) > to_other.norm() * cos_phi_ ? 1.0 : params_.out_of_view_factor;
}

double SocialForceModel::ObstaclePotential(const Vec2& p, const ObstacleMap& obstacles) const {
  double u = 0.0;
  auto add = [&](const ObstacleDistance& d) { u += params_.obstacle_u0 * std::exp(-d.distance / params_.obstacle_r); };
  for (const Polygon& polygon : obstacles.polygons) add(SignedDistanceToPolygon(polygon, p));
  for (const Segment& segment : obstacles.segments) add(DistanceToSegment(segment, p));
  return u;
}

Vec2 SocialForceModel::ObstacleForce(const Vec2& p, const ObstacleMap& obstacles) const {
  Vec2 f = Vec2::Zero();
  const double k = params_.obstacle_u0 / params_.obstacle_r;
  auto add = [&](const ObstacleDistance& d) { f += k * std::exp(-d.distance / params_.obstacle_r) * d.gradient; };
  for (const Polygon& polygon : obstacles.polygons) add(SignedDistanceToPolygon(polygon, p));
  for (const Segment& segment : obstacles.segments) add(DistanceToSegment(segment, p));
  return f;
}

Vec2 SocialForceModel::Acceleration(absl::Span<const SocialForceAgent> agents, size_t index,
                                    const ObstacleMap& obstacles) const {
  if (index >= agents.size()) throw std::invalid_argument("SocialForceModel::Acceleration: index out of range");
  const SocialForceAgent& agent = agents[index];
  if (!agent.reactive) return Vec2::Zero();
  const Vec2 e = DesiredDirection(agent);
  double desired_speed = agent.preferred_speed;
  if (params_.arrival_radius > 0.0) {
    desired_speed *= std::min(1.0, (agent.goal - agent.position).norm() / params_.arrival_radius);
  }
  Vec2 force = (1.0 / params_.tau) * (desired_speed * e - agent.velocity);  // socialforce's order
  for (size_t b = 0; b < agents.size(); ++b) {
    if (b == index) continue;
    force += FieldOfViewWeight(e, agents[b].position - agent.position) * Interaction(agent, agents[b]).force;
  }
  if (!obstacles.empty()) force += ObstacleForce(agent.position, obstacles);
  return force;
}

void SocialForceModel::Accelerations(absl::Span<const SocialForceAgent> agents, const ObstacleMap& obstacles,
                                     absl::Span<Vec2> out) const {
  if (out.size() != agents.size()) {
    throw std::invalid_argument("SocialForceModel::Accelerations: out.size() != agents.size()");
  }
  for (size_t a = 0; a < agents.size(); ++a) out[a] = Acceleration(agents, a, obstacles);
}

void SocialForceModel::Step(absl::Span<SocialForceAgent> agents, const ObstacleMap& obstacles, double dt, int substeps,
                            absl::Span<Vec2> scratch) const {
  if (!(dt > 0.0 && std::isfinite(dt)) || substeps < 1) {
    throw std::invalid_argument("SocialForceModel::Step: need dt > 0 and substeps >= 1");
  }
  if (scratch.size() < agents.size()) throw std::invalid_argument("SocialForceModel::Step: scratch too small");
  for (const SocialForceAgent& agent : agents) {
    if (!(agent.preferred_speed >= 0.0 && std::isfinite(agent.preferred_speed))) {
      throw std::invalid_argument("SocialForceModel::Step: preferred_speed must be finite and >= 0");
    }
  }
  const absl::Span<Vec2> forces = scratch.subspan(0, agents.size());
  const double h = dt / substeps;
  for (int step = 0; step < substeps; ++step) {
    Accelerations(agents, obstacles, forces);
    for (size_t a = 0; a < agents.size(); ++a) {
      SocialForceAgent& agent = agents[a];
      if (!agent.reactive) {
        agent.position += agent.velocity * h;
        continue;
      }
      const Vec2& f = forces[a];
      agent.position = agent.position + agent.velocity * h + 0.5 * f * (h * h);
      Vec2 v = agent.velocity + 0.5 * (agent.acceleration + f) * h;
      const double speed = v.norm();
      const double max_speed = params_.max_speed_multiplier * agent.preferred_speed;
      if (speed > max_speed) v = v * (max_speed / speed);
      agent.velocity = v;
      agent.acceleration = f;
    }
  }
}

void SocialForceModel::Step(absl::Span<SocialForceAgent> agents, const ObstacleMap& obstacles, double dt,
                            int substeps) {
  if (workspace_.size() < agents.size()) workspace_.resize(agents.size());
  static_cast<const SocialForceModel&>(*this).Step(agents, obstacles, dt, substeps, absl::MakeSpan(workspace_));
}

}  // namespace atom
