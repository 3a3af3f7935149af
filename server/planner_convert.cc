// PlannerService request checks: the planning problem (checked, then converted by the library),
// the planner's parameters (a preset or the defaults with the request's fields applied), its work.
#include <cmath>
#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "env/scenario_loader.h"
#include "server/convert.h"

namespace atom::server {
namespace {

absl::Status Bad(std::string_view field, std::string_view reason) {
  return absl::InvalidArgumentError(absl::StrCat(std::string(field), ": ", std::string(reason)));
}

void Apply(bool has, double value, double* out) {
  if (has) *out = value;
}

}  // namespace

absl::StatusOr<PlanningProblem> PlanningProblemFromProto(const v1::PlanRequest& request) {
  if (!(std::isfinite(request.robot_radius()) && request.robot_radius() >= 0.0)) {
    return Bad("robot_radius", "must be finite and >= 0");
  }
  if (!(std::isfinite(request.max_speed()) && request.max_speed() >= 0.0)) {
    return Bad("max_speed", "must be finite and >= 0");
  }
  if (absl::Status s = CheckObstacles(request.obstacles(), "obstacles"); !s.ok()) return s;
  if (!(std::isfinite(request.dt()) && request.dt() > 0.0)) return Bad("dt", "must be finite and > 0");
  if (request.humans_size() > kMaxPlanHumans) {
    return Bad("humans", absl::StrCat(request.humans_size(), " entries, at most ", kMaxPlanHumans));
  }
  for (int j = 0; j < request.humans_size(); ++j) {
    const v1::PredictedHuman& h = request.humans(j);
    const std::string f = absl::StrCat("humans[", j, "]");
    const int values = h.path_xy_size();
    if (values < 2 || values % 2 != 0 || values > 2 * kMaxPathKnots) {
      return Bad(f + ".path_xy", absl::StrCat(values, " values, need shape [K, 2] with K in 1..", kMaxPathKnots,
                                              " (an even number of values)"));
    }
    if (!(std::isfinite(h.radius()) && h.radius() >= 0.0)) return Bad(f + ".radius", "must be finite and >= 0");
  }
  PlanningProblem problem = convert::PlanningProblemFromProto(request);
  if (absl::Status s = ValidatePlanningProblem(problem); !s.ok()) return s;
  return problem;
}

absl::StatusOr<SamplingMpcParams> PlannerParamsFromProto(const v1::PlanRequest& request) {
  SamplingMpcParams params;
  if (!request.preset().empty()) {
    absl::StatusOr<SamplingMpcParams> preset = env::BuiltinPlannerParams(request.preset());
    if (!preset.ok()) {
      std::string shown = request.preset().substr(0, 80);
      for (char& c : shown) {
        if (c < 0x20 || c >= 0x7f) c = '?';
      }
      return Bad("preset", absl::StrCat("unknown preset '", shown, "' (",
                                        absl::StrJoin(env::BuiltinScenarioNames(), ", "), ", or empty)"));
    }
    params = *std::move(preset);
  }
  const v1::SamplingMpcConfig& p = request.params();
  if (p.has_num_headings()) {
    if (p.num_headings() < 1 || p.num_headings() > 3600) {
      return Bad("params.num_headings", absl::StrCat(p.num_headings(), ", need 1..3600"));
    }
    params.num_headings = static_cast<int>(p.num_headings());
  }
  switch (p.heading_frame()) {
    case v1::HEADING_FRAME_UNSPECIFIED:
      break;
    case v1::HEADING_FRAME_GOAL:
      params.heading_frame = HeadingFrame::kGoal;
      break;
    case v1::HEADING_FRAME_WORLD:
      params.heading_frame = HeadingFrame::kWorld;
      break;
    default:
      return Bad("params.heading_frame", absl::StrCat("unknown value ", p.heading_frame()));
  }
  if (p.speed_fractions_size() > 0) {
    if (p.speed_fractions_size() > 32) {
      return Bad("params.speed_fractions", absl::StrCat(p.speed_fractions_size(), " entries, at most 32"));
    }
    params.speed_fractions.assign(p.speed_fractions().begin(), p.speed_fractions().end());
  }
  if (p.has_rollout_steps()) {
    if (p.rollout_steps() < 1 || p.rollout_steps() > 200) {
      return Bad("params.rollout_steps", absl::StrCat(p.rollout_steps(), ", need 1..200"));
    }
    params.rollout_steps = static_cast<int>(p.rollout_steps());
  }
  Apply(p.has_goal_weight(), p.goal_weight(), &params.goal_weight);
  Apply(p.has_social_weight(), p.social_weight(), &params.social_weight);
  Apply(p.has_wall_weight(), p.wall_weight(), &params.wall_weight);
  Apply(p.has_sigma_front(), p.sigma_front(), &params.sigma_front);
  Apply(p.has_sigma_rear(), p.sigma_rear(), &params.sigma_rear);
  Apply(p.has_sigma_side(), p.sigma_side(), &params.sigma_side);
  Apply(p.has_sigma_static(), p.sigma_static(), &params.sigma_static);
  Apply(p.has_static_speed(), p.static_speed(), &params.static_speed);
  Apply(p.has_wall_margin(), p.wall_margin(), &params.wall_margin);
  Apply(p.has_wall_hard_margin(), p.wall_hard_margin(), &params.wall_hard_margin);
  Apply(p.has_collision_distance(), p.collision_distance(), &params.collision_distance);
  if (p.has_check_current_positions()) params.check_current_positions = p.check_current_positions();
  if (p.has_turn_after()) {
    if (p.turn_after() > 200) return Bad("params.turn_after", absl::StrCat(p.turn_after(), ", need 0..200"));
    params.turn_after = static_cast<int>(p.turn_after());
  }
  // The planner's own validation names the struct field, which matches the proto's.
  if (absl::Status s = ValidateSamplingMpcParams(params); !s.ok()) return s;
  return params;
}

double PlanWork(const PlanningProblem& problem, const SamplingMpcParams& params) {
  double edges = static_cast<double>(problem.obstacles.segments.size());
  for (const Polygon& p : problem.obstacles.polygons) edges += static_cast<double>(p.vertices.size());
  const double families = params.turn_after > 0 ? 2.0 : 1.0;
  const double candidates =
      1.0 + families * static_cast<double>(params.num_headings) * static_cast<double>(params.speed_fractions.size());
  return candidates * params.rollout_steps * (1.0 + problem.humans.size() + edges);
}

}  // namespace atom::server
