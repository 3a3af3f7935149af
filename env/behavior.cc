#include "env/behavior.h"

#include <cmath>
#include <limits>

namespace atom::env {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

atom::SocialForceParams ToModelParams(const SocialForceBehaviorParams& p) {
  atom::SocialForceParams m;
  m.v0 = p.v0;
  m.sigma = p.sigma;
  m.lookahead_time = p.lookahead_time;
  m.tau = p.tau;
  m.field_of_view_deg = p.field_of_view_deg;
  m.out_of_view_factor = p.out_of_view_factor;
  m.max_speed_multiplier = p.max_speed_multiplier;
  m.obstacle_u0 = p.obstacle_u0;
  m.obstacle_r = p.obstacle_r;
  m.arrival_radius = p.arrival_radius;
  return m;
}

}  // namespace

const Path2& HumanModel::script() const {
  static const Path2 kEmpty;
  return kEmpty;
}

// ---- scripted_path ---------------------------------------------------------------------------

ScriptedHuman::ScriptedHuman(const AgentSpec& agent, const ScriptedPathParams& params, double noise_std, double dt)
    : trajectory_(GenerateScriptedPath(agent.start, agent.goal, params)), noise_std_(noise_std), dt_(dt) {}

Vec2 ScriptedHuman::InitialVelocity() const {
  // As the authors' human node: the first scripted displacement.
  if (trajectory_.points.size() < 2) return Vec2::Zero();
  return (trajectory_.points[1] - trajectory_.points[0]) / dt_;
}

Vec2 ScriptedHuman::Emit(int index, const BehaviorContext& ctx) const {
  Vec2 p = trajectory_.points[index];
  if (noise_std_ > 0.0 && ctx.rng != nullptr) {
    const double nx = ctx.rng->Normal();
    const double ny = ctx.rng->Normal();
    p += noise_std_ * Vec2(nx, ny);
  }
  return p;
}

Vec2 ScriptedHuman::PlanStep(const BehaviorContext& ctx) {
  if (!finished()) ++index_;
  return Emit(index_, ctx);
}

// ---- doorway ---------------------------------------------------------------------------------

DoorwayHuman::DoorwayHuman(const AgentSpec& agent, const DoorwayParams& params, double noise_std, double dt)
    : ScriptedHuman(agent, params.path, noise_std, dt), params_(params) {
  const Vec2 d = agent.goal - agent.start;
  if (d.norm() > 0.0) direction_ = d.normalized();
  const Vec2 size = params_.door.max - params_.door.min;
  half_extent_ = 0.5 * (std::abs(direction_.x()) * size.x() + std::abs(direction_.y()) * size.y());
  // Starting inside the approach zone: there is nothing left to yield before.
  committed_ = params_.door.Distance(trajectory_.points.front()) < params_.wait_distance;
}

bool DoorwayHuman::RobotHasPassed(const Vec2& robot_position, double robot_radius) const {
  return (robot_position - params_.door.center()).dot(direction_) > half_extent_ + robot_radius;
}

double DoorwayHuman::RobotEta(const Vec2& robot_position, const Vec2& robot_velocity) const {
  const Vec2 closest = params_.door.ClosestPoint(robot_position);
  const Vec2 to_door = closest - robot_position;
  const double distance = to_door.norm();
  if (distance == 0.0) return 0.0;
  const double closing = robot_velocity.dot(to_door / distance);
  if (!(closing > 1e-9)) return kInf;
  return distance / closing;
}

double DoorwayHuman::HumanEta(double human_radius) const {
  const int n = static_cast<int>(trajectory_.points.size());
  for (int i = index_; i < n; ++i) {
    if (params_.door.Distance(trajectory_.points[i]) <= human_radius) return (i - index_) * dt_;
  }
  return kInf;
}

bool DoorwayHuman::ShouldYield(const BehaviorContext& ctx) const {
  const AgentState& robot = ctx.agents[ctx.robot];
  if (RobotHasPassed(robot.position, ctx.radii[ctx.robot])) return false;
  switch (params_.style) {
    case DoorwayStyle::kConservative:
      return true;
    case DoorwayStyle::kCooperative: {
      const double robot_eta = RobotEta(robot.position, robot.velocity);
      return robot_eta < HumanEta(ctx.radii[ctx.self]);
    }
    case DoorwayStyle::kAggressive:
      return false;
  }
  return false;
}

Vec2 DoorwayHuman::PlanStep(const BehaviorContext& ctx) {
  waiting_ = false;
  if (finished()) return Emit(index_, ctx);
  if (!committed_) {
    const Vec2& next = trajectory_.points[index_ + 1];
    if (params_.door.Distance(next) < params_.wait_distance) {
      const bool may_wait = params_.max_wait_steps == 0 || steps_waited_ < params_.max_wait_steps;
      if (may_wait && ShouldYield(ctx)) {
        waiting_ = true;
        ++steps_waited_;
        return Emit(index_, ctx);
      }
      committed_ = true;
    }
  }
  ++index_;
  return Emit(index_, ctx);
}

// ---- social_force ----------------------------------------------------------------------------

SocialForceHuman::SocialForceHuman(const AgentSpec& agent, const SocialForceBehaviorParams& params, double noise_std,
                                   double dt)
    : params_(params),
      model_(ToModelParams(params)),
      initial_velocity_(agent.initial_velocity),
      noise_std_(noise_std) {}

Vec2 SocialForceHuman::PlanStep(const BehaviorContext& ctx) { return ctx.agents[ctx.self].position; }

Vec2 SocialForceHuman::Acceleration(absl::Span<const SocialForceAgent> agents, int self, const ObstacleMap& obstacles,
                                    absl::Span<Vec2> scratch) const {
  model_.Accelerations(agents, obstacles, scratch.subspan(0, agents.size()));
  return scratch[self];
}

std::unique_ptr<HumanModel> MakeHumanModel(const AgentSpec& agent, const HumanBehaviorSpec& behavior, double dt) {
  if (const auto* p = std::get_if<ScriptedPathParams>(&behavior.model)) {
    return std::make_unique<ScriptedHuman>(agent, *p, behavior.noise_std, dt);
  }
  if (const auto* d = std::get_if<DoorwayParams>(&behavior.model)) {
    return std::make_unique<DoorwayHuman>(agent, *d, behavior.noise_std, dt);
  }
  return std::make_unique<SocialForceHuman>(agent, std::get<SocialForceBehaviorParams>(behavior.model),
                                            behavior.noise_std, dt);
}

}  // namespace atom::env
