// The parts of planner.h that are not a planner: problem validation and construction, plan
// status names, Planner's default PlanStepInto, the sampling MPC's parameter validation and the
// paper presets. In atom_api, so that a client (clients/cpp's RemotePlanner) has them without
// linking the planner itself (planner.cc, in the algorithm library).
#include "atom/planner.h"

#include <cmath>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "atom/geometry.h"

namespace atom {
namespace {

constexpr int kMaxHeadings = 3600;
constexpr int kMaxRolloutSteps = 200;
constexpr int kMaxSpeeds = 32;

bool Finite(const Vec2& v) { return std::isfinite(v.x()) && std::isfinite(v.y()); }

// Field names are C strings so that a passing check allocates nothing.
absl::Status CheckFiniteVec(const Vec2& v, const char* field) {
  if (!Finite(v)) return absl::InvalidArgumentError(absl::StrCat(field, " is not finite"));
  return absl::OkStatus();
}

absl::Status CheckNonNegative(double x, const char* field) {
  if (!(std::isfinite(x) && x >= 0.0)) {
    return absl::InvalidArgumentError(absl::StrCat(field, " must be finite and >= 0, got ", x));
  }
  return absl::OkStatus();
}

absl::Status CheckPositive(double x, const char* field) {
  if (!(std::isfinite(x) && x > 0.0)) {
    return absl::InvalidArgumentError(absl::StrCat(field, " must be finite and > 0, got ", x));
  }
  return absl::OkStatus();
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Problem

absl::Status ValidatePlanningProblem(const PlanningProblem& problem) {
  if (absl::Status s = CheckFiniteVec(problem.robot.position, "problem.robot.position"); !s.ok()) return s;
  if (absl::Status s = CheckFiniteVec(problem.robot.velocity, "problem.robot.velocity"); !s.ok()) return s;
  if (absl::Status s = CheckFiniteVec(problem.goal, "problem.goal"); !s.ok()) return s;
  if (absl::Status s = CheckNonNegative(problem.robot_radius, "problem.robot_radius"); !s.ok()) return s;
  if (absl::Status s = CheckNonNegative(problem.max_speed, "problem.max_speed"); !s.ok()) return s;
  if (absl::Status s = CheckPositive(problem.dt, "problem.dt"); !s.ok()) return s;
  for (size_t p = 0; p < problem.obstacles.polygons.size(); ++p) {
    const Polygon& polygon = problem.obstacles.polygons[p];
    for (const Vec2& v : polygon.vertices) {
      if (!Finite(v)) {
        return absl::InvalidArgumentError(absl::StrCat("problem.obstacles.polygons[", p, "] has a non-finite vertex"));
      }
    }
    if (!IsConvexCcw(polygon)) {
      return absl::InvalidArgumentError(
          absl::StrCat("problem.obstacles.polygons[", p, "] must be convex and counter-clockwise with >= 3 vertices"));
    }
  }
  for (size_t s = 0; s < problem.obstacles.segments.size(); ++s) {
    const Segment& segment = problem.obstacles.segments[s];
    if (!Finite(segment.a) || !Finite(segment.b)) {
      return absl::InvalidArgumentError(absl::StrCat("problem.obstacles.segments[", s, "] is not finite"));
    }
  }
  for (size_t j = 0; j < problem.humans.size(); ++j) {
    const PredictedHuman& human = problem.humans[j];
    if (human.path.empty()) {
      return absl::InvalidArgumentError(absl::StrCat("problem.humans[", j, "].path is empty (need knot 0 = now)"));
    }
    for (size_t k = 0; k < human.path.size(); ++k) {
      if (!Finite(human.path[k])) {
        return absl::InvalidArgumentError(absl::StrCat("problem.humans[", j, "].path[", k, "] is not finite"));
      }
    }
    if (!(std::isfinite(human.radius) && human.radius >= 0.0)) {
      return absl::InvalidArgumentError(
          absl::StrCat("problem.humans[", j, "].radius must be finite and >= 0, got ", human.radius));
    }
  }
  return absl::OkStatus();
}

absl::Status FillPlanningProblem(const SceneSpec& scene, const Prediction& prediction, int robot_index,
                                 const AgentState& robot, double max_speed, PlanningProblem* problem) {
  if (problem == nullptr) return absl::InvalidArgumentError("problem is null");
  if (absl::Status s = ValidateScene(scene); !s.ok()) return s;
  const int n = scene.num_agents();
  if (robot_index < 0 || robot_index >= n) {
    return absl::InvalidArgumentError(absl::StrCat("robot_index: ", robot_index, ", the scene has ", n, " agents"));
  }
  if (static_cast<int>(prediction.trajectories.size()) != n) {
    return absl::InvalidArgumentError(absl::StrCat("prediction.trajectories: ", prediction.trajectories.size(),
                                                   " paths, the scene has ", n, " agents"));
  }
  if (absl::Status s = CheckNonNegative(max_speed, "max_speed"); !s.ok()) return s;
  problem->robot = robot;
  problem->goal = scene.goals[robot_index];
  problem->robot_radius = scene.radii[robot_index];
  problem->max_speed = max_speed;
  problem->obstacles = scene.obstacles;  // element-wise assignment: reuses capacity
  problem->dt = scene.dt;
  problem->humans.resize(n - 1);
  int h = 0;
  for (int j = 0; j < n; ++j) {
    if (j == robot_index) continue;
    const Path2& path = prediction.trajectories[j];
    if (path.empty()) return absl::InvalidArgumentError(absl::StrCat("prediction.trajectories[", j, "] is empty"));
    PredictedHuman& human = problem->humans[h++];
    human.path.assign(path.begin(), path.end());
    human.radius = scene.radii[j];
    human.agent = j;
  }
  return ValidatePlanningProblem(*problem);
}

absl::StatusOr<PlanningProblem> MakePlanningProblem(const SceneSpec& scene, const Prediction& prediction,
                                                    int robot_index, const AgentState& robot, double max_speed) {
  PlanningProblem problem;
  if (absl::Status s = FillPlanningProblem(scene, prediction, robot_index, robot, max_speed, &problem); !s.ok()) {
    return s;
  }
  return problem;
}

std::string_view PlanStatusName(PlanStatus status) {
  switch (status) {
    case PlanStatus::kOk:
      return "ok";
    case PlanStatus::kInfeasible:
      return "infeasible";
  }
  return "unknown";
}

absl::Status Planner::PlanStepInto(const PlanningProblem& problem, Plan* plan) {
  absl::StatusOr<Plan> result = PlanStep(problem);
  if (!result.ok()) return result.status();
  *plan = *std::move(result);
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------------------------
// Parameters

absl::Status ValidateSamplingMpcParams(const SamplingMpcParams& p) {
  if (p.num_headings < 1 || p.num_headings > kMaxHeadings) {
    return absl::InvalidArgumentError(
        absl::StrCat("params.num_headings: ", p.num_headings, ", need 1..", kMaxHeadings));
  }
  if (p.heading_frame != HeadingFrame::kGoal && p.heading_frame != HeadingFrame::kWorld) {
    return absl::InvalidArgumentError("params.heading_frame is not a HeadingFrame");
  }
  if (p.speed_fractions.empty() || static_cast<int>(p.speed_fractions.size()) > kMaxSpeeds) {
    return absl::InvalidArgumentError(
        absl::StrCat("params.speed_fractions: ", p.speed_fractions.size(), " entries, need 1..", kMaxSpeeds));
  }
  for (size_t s = 0; s < p.speed_fractions.size(); ++s) {
    const double f = p.speed_fractions[s];
    if (!(f > 0.0 && f <= 1.0)) {
      return absl::InvalidArgumentError(
          absl::StrCat("params.speed_fractions[", s, "] = ", f, ", need (0, 1] (stop is always a candidate)"));
    }
  }
  if (p.turn_after < 0) return absl::InvalidArgumentError("params.turn_after must be >= 0");
  if (p.rollout_steps < 1 || p.rollout_steps > kMaxRolloutSteps) {
    return absl::InvalidArgumentError(
        absl::StrCat("params.rollout_steps: ", p.rollout_steps, ", need 1..", kMaxRolloutSteps));
  }
  const std::pair<double, const char*> non_negative[] = {
      {p.goal_weight, "params.goal_weight"},           {p.social_weight, "params.social_weight"},
      {p.wall_weight, "params.wall_weight"},           {p.static_speed, "params.static_speed"},
      {p.wall_hard_margin, "params.wall_hard_margin"}, {p.collision_distance, "params.collision_distance"},
      {p.goal_tolerance, "params.goal_tolerance"},
  };
  for (const auto& [value, field] : non_negative) {
    if (absl::Status s = CheckNonNegative(value, field); !s.ok()) return s;
  }
  const std::pair<double, const char*> positive[] = {
      {p.sigma_front, "params.sigma_front"}, {p.sigma_rear, "params.sigma_rear"},
      {p.sigma_side, "params.sigma_side"},   {p.sigma_static, "params.sigma_static"},
      {p.wall_margin, "params.wall_margin"},
  };
  for (const auto& [value, field] : positive) {
    if (absl::Status s = CheckPositive(value, field); !s.ok()) return s;
  }
  return absl::OkStatus();
}

}  // namespace atom
