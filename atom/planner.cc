#include "atom/planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "atom/geometry.h"

namespace atom {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// min over τ ∈ [0, 1] of ‖a + τ·b‖; exactly ‖a‖ when the minimum is at τ = 0.
double ClosestApproach(const Vec2& a, const Vec2& b) {
  const double bb = b.squaredNorm();
  if (bb <= 0.0) return a.norm();
  const double tau = std::clamp(-a.dot(b) / bb, 0.0, 1.0);
  return (a + tau * b).norm();
}

PlanCost InfiniteCost() { return PlanCost{kInf, kInf, kInf}; }

// Euclidean distance between the boxes [lo0, hi0] and [lo1, hi1] (0 if they overlap): a
// lower bound on the distance between anything inside them.
double BoxDistance(const Vec2& lo0, const Vec2& hi0, const Vec2& lo1, const Vec2& hi1) {
  const double dx = std::max({0.0, lo0.x() - hi1.x(), lo1.x() - hi0.x()});
  const double dy = std::max({0.0, lo0.y() - hi1.y(), lo1.y() - hi0.y()});
  return std::sqrt(dx * dx + dy * dy);
}

// SweptClearance (geometry.h) restricted to one polygon.
double PolygonSweptClearance(const Polygon& polygon, const Vec2& p0, const Vec2& p1) {
  if (ContainsPoint(polygon, p0) || ContainsPoint(polygon, p1)) {
    return std::min(SignedDistanceToPolygon(polygon, p0).distance, SignedDistanceToPolygon(polygon, p1).distance);
  }
  const auto& v = polygon.vertices;
  double clearance = kInf;
  for (size_t i = 0; i < v.size(); ++i) {
    clearance = std::min(clearance, SegmentSegmentDistance(p0, p1, v[i], v[(i + 1) % v.size()]));
  }
  return clearance;
}

bool SameObstacles(const ObstacleMap& a, const ObstacleMap& b) {
  if (a.polygons.size() != b.polygons.size() || a.segments.size() != b.segments.size()) return false;
  for (size_t i = 0; i < a.polygons.size(); ++i) {
    if (a.polygons[i].vertices != b.polygons[i].vertices) return false;
  }
  for (size_t i = 0; i < a.segments.size(); ++i) {
    if (a.segments[i].a != b.segments[i].a || a.segments[i].b != b.segments[i].b) return false;
  }
  return true;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// SamplingMpcPlanner

absl::StatusOr<std::unique_ptr<SamplingMpcPlanner>> SamplingMpcPlanner::Create(const SamplingMpcParams& params) {
  if (absl::Status s = ValidateSamplingMpcParams(params); !s.ok()) return s;
  return std::unique_ptr<SamplingMpcPlanner>(new SamplingMpcPlanner(params));
}

SamplingMpcPlanner::SamplingMpcPlanner(const SamplingMpcParams& params) : params_(params) {
  const int num_headings = params_.num_headings;
  cos_offsets_.resize(num_headings);
  sin_offsets_.resize(num_headings);
  for (int h = 0; h < num_headings; ++h) {
    const double a = 2.0 * std::numbers::pi * h / num_headings;
    cos_offsets_[h] = h == 0 ? 1.0 : std::cos(a);
    sin_offsets_[h] = h == 0 ? 0.0 : std::sin(a);
  }
  const int num_speeds = static_cast<int>(params_.speed_fractions.size());
  const int families = params_.turn_after > 0 ? 2 : 1;
  candidates_.resize(1 + families * num_speeds * num_headings);
  for (int f = 0; f < families; ++f) {
    for (int s = 0; s < num_speeds; ++s) {
      for (int h = 0; h < num_headings; ++h) {
        CandidateResult& c = candidates_[1 + (f * num_speeds + s) * num_headings + h];
        c.heading_index = h;
        c.speed_index = s;
        c.turns = f == 1;
      }
    }
  }
  rollout_.resize(params_.rollout_steps + 1);
}

absl::StatusOr<Plan> SamplingMpcPlanner::PlanStep(const PlanningProblem& problem) {
  Plan plan;
  if (absl::Status s = PlanStepInto(problem, &plan); !s.ok()) return s;
  return plan;
}

void SamplingMpcPlanner::Rollout(const PlanningProblem& problem, const Vec2& dir, double speed, bool turns) {
  const Vec2& r0 = problem.robot.position;
  const double step = speed * problem.dt;
  rollout_[0] = r0;
  const int straight = turns ? std::min(params_.turn_after, params_.rollout_steps) : params_.rollout_steps;
  for (int k = 1; k <= straight; ++k) rollout_[k] = r0 + std::min(k * step, goal_distance_) * dir;
  for (int k = straight + 1; k <= params_.rollout_steps; ++k) {
    const Vec2 to_goal = problem.goal - rollout_[k - 1];
    const double d = to_goal.norm();
    rollout_[k] = d > 0.0 ? Vec2(rollout_[k - 1] + (std::min(step, d) / d) * to_goal) : rollout_[k - 1];
  }
}

bool SamplingMpcPlanner::WallHit(const ObstacleMap& map, const Vec2& a, const Vec2& b) const {
  // Obstacles whose box is at least wall_limit_ away cannot be closer than it.
  const Vec2 lo = a.cwiseMin(b), hi = a.cwiseMax(b);
  const size_t num_polygons = map.polygons.size();
  for (size_t i = 0; i < obstacle_lo_.size(); ++i) {
    const double bound = BoxDistance(lo, hi, obstacle_lo_[i], obstacle_hi_[i]);
    if (bound > 0.0 && bound >= wall_limit_) continue;
    const double clearance = i < num_polygons ? PolygonSweptClearance(map.polygons[i], a, b)
                                              : SegmentSegmentDistance(a, b, map.segments[i - num_polygons].a,
                                                                       map.segments[i - num_polygons].b);
    if (clearance < wall_limit_) return true;
  }
  return false;
}

double SamplingMpcPlanner::WallDistance(const ObstacleMap& map, const Vec2& p, double cutoff) const {
  double best = kInf;
  const size_t num_polygons = map.polygons.size();
  for (size_t i = 0; i < obstacle_lo_.size(); ++i) {
    const double bound = BoxDistance(p, p, obstacle_lo_[i], obstacle_hi_[i]);
    if (bound > 0.0 && bound >= std::min(best, cutoff)) continue;
    const double d = i < num_polygons ? SignedDistanceToPolygon(map.polygons[i], p).distance
                                      : DistanceToSegment(map.segments[i - num_polygons], p).distance;
    best = std::min(best, d);
  }
  return best;
}

Rejection SamplingMpcPlanner::Check(const PlanningProblem& problem, int* step, int* human) const {
  const int num_knots = params_.rollout_steps + 1;
  const int num_humans = static_cast<int>(problem.humans.size());
  const bool walls = !problem.obstacles.empty();
  for (int k = 1; k < num_knots; ++k) {
    const Vec2& a = rollout_[k - 1];
    const Vec2& b = rollout_[k];
    *step = k;
    if (walls && WallHit(problem.obstacles, a, b)) return Rejection::kWall;
    for (int j = 0; j < num_humans; ++j) {
      *human = j;
      const Vec2& h0 = human_pos_[j * num_knots + k - 1];
      const Vec2& h1 = human_pos_[j * num_knots + k];
      if (ClosestApproach(a - h0, (b - a) - (h1 - h0)) < human_limit_[j]) return Rejection::kHuman;
      if (k == 1 && params_.check_current_positions && (b - h0).norm() < human_limit_[j]) return Rejection::kHuman;
    }
    *human = -1;
  }
  *step = 0;
  return Rejection::kNone;
}

PlanCost SamplingMpcPlanner::Cost(const PlanningProblem& problem) const {
  // Knots 1..last are costed: the episode ends at the first knot within goal_tolerance.
  int last = params_.rollout_steps;
  for (int k = 1; k < params_.rollout_steps; ++k) {
    if (params_.goal_tolerance > 0.0 && (problem.goal - rollout_[k]).norm() <= params_.goal_tolerance) {
      last = k;
      break;
    }
  }
  const int num_knots = last + 1;
  const int stride = params_.rollout_steps + 1;  // of human_pos_ / human_dir_
  const int num_humans = static_cast<int>(problem.humans.size());
  PlanCost cost;

  // Goal: the authors' normalised extra distance, summed over the rollout, squared.
  const double d0 = route_distance_;
  const double full_step = problem.max_speed * problem.dt;
  double goal_sum = 0.0;
  for (int k = 1; k < num_knots; ++k) {
    const double s = std::min(k * full_step, d0);
    if (s <= 0.0) continue;
    const double distance = route_ ? route_->At(rollout_[k]).distance : (problem.goal - rollout_[k]).norm();
    const double extra = distance - (d0 - s);
    goal_sum += std::max(0.0, extra) / (2.0 * s);
  }
  cost.goal = params_.goal_weight * goal_sum * goal_sum;

  // Social: asymmetric Gaussian per human and knot, summed over knots, squared, summed over humans.
  const double inv_front = 0.5 / (params_.sigma_front * params_.sigma_front);
  const double inv_rear = 0.5 / (params_.sigma_rear * params_.sigma_rear);
  const double inv_side = 0.5 / (params_.sigma_side * params_.sigma_side);
  const double inv_static = 0.5 / (params_.sigma_static * params_.sigma_static);
  double social = 0.0;
  for (int j = 0; j < num_humans; ++j) {
    double sum = 0.0;
    for (int k = 1; k < num_knots; ++k) {
      const Vec2 d = rollout_[k] - human_pos_[j * stride + k];
      const Vec2& u = human_dir_[j * stride + k];
      if (u.x() == 0.0 && u.y() == 0.0) {
        sum += std::exp(-d.squaredNorm() * inv_static);
      } else {
        const double along = d.dot(u);
        const double lateral = u.x() * d.y() - u.y() * d.x();
        sum += std::exp(-along * along * (along > 0.0 ? inv_front : inv_rear) - lateral * lateral * inv_side);
      }
    }
    social += sum * sum;
  }
  cost.social = params_.social_weight * social;

  // Walls: squared hinge on the clearance of each knot below wall_margin.
  double wall = 0.0;
  if (!problem.obstacles.empty()) {
    const double m = params_.wall_margin;
    const double cutoff = problem.robot_radius + m;  // farther obstacles cost nothing
    for (int k = 1; k < num_knots; ++k) {
      const double clearance = WallDistance(problem.obstacles, rollout_[k], cutoff) - problem.robot_radius;
      const double x = std::max(0.0, m - clearance) / m;
      wall += x * x;
    }
  }
  cost.wall = params_.wall_weight * wall;
  return cost;
}

absl::Status SamplingMpcPlanner::PlanStepInto(const PlanningProblem& problem, Plan* plan) {
  if (plan == nullptr) return absl::InvalidArgumentError("plan is null");
  if (absl::Status s = ValidatePlanningProblem(problem); !s.ok()) return s;
  const Vec2& r0 = problem.robot.position;
  const Vec2 to_goal = problem.goal - r0;
  goal_distance_ = to_goal.norm();
  PrepareHumans(problem);
  PrepareObstacles(problem);
  PrepareRoute(problem);
  const Vec2 e0 = params_.heading_frame == HeadingFrame::kGoal && goal_distance_ > 0.0 ? Vec2(to_goal / goal_distance_)
                                                                                       : Vec2(1.0, 0.0);
  ScoreCandidates(problem, e0, plan);
  return absl::OkStatus();
}

void SamplingMpcPlanner::PrepareHumans(const PlanningProblem& problem) {
  const int num_knots = params_.rollout_steps + 1;
  const int num_humans = static_cast<int>(problem.humans.size());
  const Vec2& r0 = problem.robot.position;
  human_pos_.resize(static_cast<size_t>(num_humans) * num_knots);
  human_dir_.resize(human_pos_.size());
  human_limit_.resize(num_humans);
  for (int j = 0; j < num_humans; ++j) {
    const PredictedHuman& human = problem.humans[j];
    const int last = static_cast<int>(human.path.size()) - 1;
    for (int k = 0; k < num_knots; ++k) {
      const Vec2& h = human.path[std::min(k, last)];
      human_pos_[j * num_knots + k] = h;
      Vec2 dir = Vec2::Zero();
      if (k > 0) {
        const Vec2 u = (h - human_pos_[j * num_knots + k - 1]) / problem.dt;
        const double speed = u.norm();
        if (speed >= params_.static_speed && speed > 0.0) dir = u / speed;
      }
      human_dir_[j * num_knots + k] = dir;
    }
    const double rho = std::max(params_.collision_distance, problem.robot_radius + human.radius);
    human_limit_[j] = std::min(rho, (r0 - human.path[0]).norm());
  }
}

void SamplingMpcPlanner::PrepareObstacles(const PlanningProblem& problem) {
  const Vec2& r0 = problem.robot.position;
  const size_t num_polygons = problem.obstacles.polygons.size();
  obstacle_lo_.resize(num_polygons + problem.obstacles.segments.size());
  obstacle_hi_.resize(obstacle_lo_.size());
  for (size_t i = 0; i < num_polygons; ++i) {
    const std::vector<Vec2>& v = problem.obstacles.polygons[i].vertices;
    obstacle_lo_[i] = obstacle_hi_[i] = v[0];
    for (const Vec2& q : v) {
      obstacle_lo_[i] = obstacle_lo_[i].cwiseMin(q);
      obstacle_hi_[i] = obstacle_hi_[i].cwiseMax(q);
    }
  }
  for (size_t i = 0; i < problem.obstacles.segments.size(); ++i) {
    const Segment& segment = problem.obstacles.segments[i];
    obstacle_lo_[num_polygons + i] = segment.a.cwiseMin(segment.b);
    obstacle_hi_[num_polygons + i] = segment.a.cwiseMax(segment.b);
  }
  wall_limit_ = problem.obstacles.empty() ? -kInf
                                          : std::min(problem.robot_radius + params_.wall_hard_margin,
                                                     SweptClearance(problem.obstacles, r0, r0));
}

void SamplingMpcPlanner::PrepareRoute(const PlanningProblem& problem) {
  if (params_.route_around_obstacles && !problem.obstacles.empty()) {
    if (!route_ || route_goal_ != problem.goal || route_clearance_ != problem.robot_radius ||
        !SameObstacles(route_obstacles_, problem.obstacles)) {
      route_ = std::make_unique<ShortestPathField>(problem.obstacles, problem.goal,
                                                   problem.robot_radius + params_.wall_margin);
      route_goal_ = problem.goal;
      route_obstacles_ = problem.obstacles;
      route_clearance_ = problem.robot_radius;
    }
  } else {
    route_.reset();
  }
  route_distance_ = route_ ? route_->At(problem.robot.position).distance : goal_distance_;
}

void SamplingMpcPlanner::ScoreCandidates(const PlanningProblem& problem, const Vec2& e0, Plan* plan) {
  int best = -1;
  double best_total = kInf;
  Vec2 best_dir = Vec2::Zero();
  plan->trajectory.resize(params_.rollout_steps + 1);
  const int num_candidates = this->num_candidates();
  int num_feasible = 0;
  for (int c = 0; c < num_candidates; ++c) {
    CandidateResult& result = candidates_[c];
    Vec2 dir = Vec2::Zero();
    double speed = 0.0;
    if (c > 0) {
      const double ch = cos_offsets_[result.heading_index];
      const double sh = sin_offsets_[result.heading_index];
      dir = Vec2(e0.x() * ch - e0.y() * sh, e0.x() * sh + e0.y() * ch);
      speed = params_.speed_fractions[result.speed_index] * problem.max_speed;
    }
    Rollout(problem, dir, speed, result.turns);
    result.velocity = (rollout_[1] - rollout_[0]) / problem.dt;
    result.rejected_at_step = 0;
    result.rejected_by = -1;
    result.rejection = Check(problem, &result.rejected_at_step, &result.rejected_by);
    if (!result.feasible()) {
      result.cost = InfiniteCost();
      continue;
    }
    ++num_feasible;
    result.cost = Cost(problem);
    const double total = result.cost.total();
    if (total < best_total) {
      best = c;
      best_total = total;
      best_dir = dir;
      std::copy(rollout_.begin(), rollout_.end(), plan->trajectory.begin());
    }
  }

  plan->num_candidates = num_candidates;
  plan->num_feasible = num_feasible;
  if (best < 0) {
    Rollout(problem, Vec2::Zero(), 0.0);
    std::copy(rollout_.begin(), rollout_.end(), plan->trajectory.begin());
    plan->velocity = Vec2::Zero();
    plan->heading_index = -1;
    plan->speed_index = -1;
    plan->heading = 0.0;
    plan->speed = 0.0;
    plan->cost = Cost(problem);
    plan->status = PlanStatus::kInfeasible;
    return;
  }
  const CandidateResult& chosen = candidates_[best];
  plan->velocity = chosen.velocity;
  plan->heading_index = chosen.heading_index;
  plan->speed_index = chosen.speed_index;
  plan->heading = best > 0 ? std::atan2(best_dir.y(), best_dir.x()) : 0.0;
  plan->speed = chosen.velocity.norm();
  plan->cost = chosen.cost;
  plan->status = PlanStatus::kOk;
}

}  // namespace atom
