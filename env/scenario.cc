#include "env/scenario.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "atom/geometry.h"
#include "env/scripted_path.h"

namespace atom::env {
namespace {

// Box2D 2.4's b2_maxTranslation: a body never moves more than this in one b2World::Step.
constexpr double kBox2dMaxTranslation = 2.0;
constexpr int kMaxSubsteps = 1000;
constexpr double kMinWallEdge = 0.01;        // m
constexpr double kMinFloatWallEdge = 0.005;  // m, twice Box2D's weld distance
constexpr int kMaxBasePoints = 10000;
constexpr int kMaxWaitSteps = 100000;
constexpr int kMaxStepLimit = 1000000;

bool Finite(double x) { return std::isfinite(x); }
bool Finite(const Vec2& v) { return std::isfinite(v.x()) && std::isfinite(v.y()); }

// Box2D computes in float: a coordinate beyond float's range is inf there, and one beyond ±1e6 m
// (the predictors' bound too) has float steps of 6 cm or more, which can weld a wall's vertices.
constexpr double kMaxCoordinate = 1e6;  // m
constexpr char kOnMapReason[] = "must be finite and within ±1e6 m";
bool OnMap(const Vec2& v) {
  return Finite(v) && std::abs(v.x()) <= kMaxCoordinate && std::abs(v.y()) <= kMaxCoordinate;
}

// A polygon as Box2D receives it: its vertices rounded to float.
Polygon AsFloats(const Polygon& p) {
  Polygon q = p;
  for (Vec2& v : q.vertices) v = Vec2(static_cast<float>(v.x()), static_cast<float>(v.y()));
  return q;
}

std::string Fmt(const Vec2& v) { return absl::StrFormat("(%g, %g)", v.x(), v.y()); }

std::string WallLabel(const ScenarioSpec& spec, int w) {
  const std::string& name = spec.walls[w].name;
  return name.empty() ? absl::StrCat("walls[", w, "]") : absl::StrCat("wall '", name, "' (walls[", w, "])");
}

FieldError Err(std::string field, std::string reason) { return {std::move(field), std::move(reason)}; }

std::optional<FieldError> CheckBox(const std::string& field, const Box& box) {
  if (!Finite(box.min) || !Finite(box.max)) return Err(field, "coordinates must be finite");
  if (!(box.min.x() < box.max.x() && box.min.y() < box.max.y())) {
    return Err(field, absl::StrCat("min ", Fmt(box.min), " must be < max ", Fmt(box.max), " in x and y"));
  }
  return std::nullopt;
}

std::optional<FieldError> CheckPositive(const std::string& field, double x) {
  if (!Finite(x) || x <= 0.0) return Err(field, absl::StrFormat("%g must be a finite number > 0", x));
  return std::nullopt;
}
std::optional<FieldError> CheckNonNegative(const std::string& field, double x) {
  if (!Finite(x) || x < 0.0) return Err(field, absl::StrFormat("%g must be a finite number >= 0", x));
  return std::nullopt;
}

// Clearance between a circle at p and wall w (negative: the centre is inside a polygon).
double WallClearance(const WallSpec& wall, const Vec2& p) {
  if (const auto* poly = std::get_if<Polygon>(&wall.shape)) return SignedDistanceToPolygon(*poly, p).distance;
  return DistanceToSegment(std::get<Segment>(wall.shape), p).distance;
}

std::optional<FieldError> CheckPointAgainstWalls(const ScenarioSpec& spec, const std::string& field, const Vec2& p,
                                                 double radius) {
  for (int w = 0; w < static_cast<int>(spec.walls.size()); ++w) {
    const double d = WallClearance(spec.walls[w], p);
    if (d < 0.0) return Err(field, absl::StrCat(Fmt(p), " is inside ", WallLabel(spec, w)));
    if (d < radius) {
      return Err(field, absl::StrFormat("%s: the agent's circle (radius %g m) overlaps %s (clearance %.3g m)", Fmt(p),
                                        radius, WallLabel(spec, w), d));
    }
  }
  const BoundsSpec& b = spec.bounds;
  if (p.x() < b.min.x() || p.x() > b.max.x() || p.y() < b.min.y() || p.y() > b.max.y()) {
    return Err(field, absl::StrCat(Fmt(p), " is outside the map bounds [", b.min.x(), ", ", b.max.x(), "] x [",
                                   b.min.y(), ", ", b.max.y(), "]"));
  }
  if (b.solid && (p.x() - radius < b.min.x() || p.x() + radius > b.max.x() || p.y() - radius < b.min.y() ||
                  p.y() + radius > b.max.y())) {
    return Err(field,
               absl::StrFormat("%s: the agent's circle (radius %g m) crosses the solid map boundary", Fmt(p), radius));
  }
  return std::nullopt;
}

// Displacement per Box2D step must stay below b2_maxTranslation or Box2D silently clamps it.
std::optional<FieldError> CheckSubstepSpeed(const ScenarioSpec& spec, const std::string& field, double speed,
                                            const std::string& who) {
  const double per_substep = speed * spec.dt / spec.physics_substeps;
  if (per_substep >= kBox2dMaxTranslation) {
    return Err(field, absl::StrFormat("%s moves %g m per physics substep (speed %g m/s, dt %g s, %d substeps); "
                                      "Box2D allows < %g m: raise physics_substeps",
                                      who, per_substep, speed, spec.dt, spec.physics_substeps, kBox2dMaxTranslation));
  }
  return std::nullopt;
}

std::optional<FieldError> CheckScriptedPath(const ScenarioSpec& spec, const std::string& field,
                                            const ScriptedPathParams& p, const AgentSpec& agent,
                                            const std::string& who) {
  if (auto e = CheckPositive(field + ".v", p.v)) return e;
  if (!Finite(p.detour)) return Err(field + ".detour", "must be finite");
  if (auto e = CheckPositive(field + ".sigma", p.sigma)) return e;
  if (p.n_base_points < 2 || p.n_base_points > kMaxBasePoints) {
    return Err(field + ".n_base_points", absl::StrCat(p.n_base_points, " must be in [2, ", kMaxBasePoints, "]"));
  }
  if (Finite(agent.start) && Finite(agent.goal)) {
    const double steps = ScriptedPathLength(agent.start, agent.goal, p) / p.v;
    if (!(steps <= kMaxScriptedPathSteps)) {
      return Err(field + ".v",
                 absl::StrCat("the path is ", ScriptedPathLength(agent.start, agent.goal, p), " m long: steps of ", p.v,
                              " m make more than ", kMaxScriptedPathSteps, " steps (a larger v or a smaller detour)"));
    }
  }
  if (p.wait_steps < 0 || p.wait_steps > kMaxWaitSteps) {
    return Err(field + ".wait_steps", absl::StrCat(p.wait_steps, " must be in [0, ", kMaxWaitSteps, "]"));
  }
  return CheckSubstepSpeed(spec, field + ".v", p.v / spec.dt, who);
}

std::optional<FieldError> CheckBehavior(const ScenarioSpec& spec, const std::string& base, const HumanBehaviorSpec& h) {
  const std::string who = absl::StrCat("human '", spec.agents[h.agent].name, "'");
  if (auto e = CheckNonNegative(base + ".noise_std", h.noise_std)) return e;
  if (const auto* p = std::get_if<ScriptedPathParams>(&h.model)) {
    return CheckScriptedPath(spec, base + ".scripted_path", *p, spec.agents[h.agent], who);
  }
  if (const auto* d = std::get_if<DoorwayParams>(&h.model)) {
    const std::string f = base + ".doorway";
    if (auto e = CheckScriptedPath(spec, f + ".path", d->path, spec.agents[h.agent], who)) return e;
    if (auto e = CheckBox(f + ".door", d->door)) return e;
    if (auto e = CheckNonNegative(f + ".wait_distance", d->wait_distance)) return e;
    if (d->max_wait_steps < 0) return Err(f + ".max_wait_steps", "must be >= 0");
    return std::nullopt;
  }
  const auto& s = std::get<SocialForceBehaviorParams>(h.model);
  const std::string f = base + ".social_force";
  if (auto e = CheckPositive(f + ".preferred_speed", s.preferred_speed)) return e;
  if (auto e = CheckNonNegative(f + ".v0", s.v0)) return e;
  if (auto e = CheckPositive(f + ".sigma", s.sigma)) return e;
  if (auto e = CheckNonNegative(f + ".lookahead_time", s.lookahead_time)) return e;
  if (auto e = CheckPositive(f + ".tau", s.tau)) return e;
  if (!Finite(s.field_of_view_deg) || s.field_of_view_deg < 0.0 || s.field_of_view_deg > 360.0) {
    return Err(f + ".field_of_view_deg", absl::StrFormat("%g must be in [0, 360]", s.field_of_view_deg));
  }
  if (auto e = CheckNonNegative(f + ".out_of_view_factor", s.out_of_view_factor)) return e;
  if (auto e = CheckPositive(f + ".max_speed_multiplier", s.max_speed_multiplier)) return e;
  if (auto e = CheckNonNegative(f + ".obstacle_u0", s.obstacle_u0)) return e;
  if (auto e = CheckPositive(f + ".obstacle_r", s.obstacle_r)) return e;
  if (auto e = CheckNonNegative(f + ".arrival_radius", s.arrival_radius)) return e;
  return CheckSubstepSpeed(spec, f + ".preferred_speed", s.preferred_speed * s.max_speed_multiplier, who);
}

// A round needs something that ends it: a step cap, or a script that cannot wait forever.
bool RoundIsBounded(const ScenarioSpec& spec, const RoundSpec& round) {
  if (round.max_steps > 0) return true;
  if (!spec.end_when_scripts_done) return false;
  bool any_scripted = false;
  for (const HumanBehaviorSpec& h : round.humans) {
    if (std::holds_alternative<ScriptedPathParams>(h.model)) {
      any_scripted = true;
    } else if (const auto* d = std::get_if<DoorwayParams>(&h.model)) {
      any_scripted = true;
      // A yielding human may wait for a robot that never comes.
      if (d->style != DoorwayStyle::kAggressive && d->max_wait_steps == 0) return false;
    }
  }
  return any_scripted;
}

}  // namespace

double Box::Distance(const Vec2& p) const { return (p - ClosestPoint(p)).norm(); }

Vec2 Box::ClosestPoint(const Vec2& p) const {
  return Vec2(std::clamp(p.x(), min.x(), max.x()), std::clamp(p.y(), min.y(), max.y()));
}

std::string_view DoorwayStyleName(DoorwayStyle style) {
  switch (style) {
    case DoorwayStyle::kConservative:
      return "conservative";
    case DoorwayStyle::kCooperative:
      return "cooperative";
    case DoorwayStyle::kAggressive:
      return "aggressive";
  }
  return "unknown";
}

std::string_view BehaviorModelName(const BehaviorModel& model) {
  switch (model.index()) {
    case 0:
      return "scripted_path";
    case 1:
      return "doorway";
    default:
      return "social_force";
  }
}

int ScenarioSpec::robot_index() const {
  for (int i = 0; i < num_agents(); ++i) {
    if (agents[i].kind == AgentKind::kRobot) return i;
  }
  return -1;
}

ObstacleMap ScenarioSpec::Obstacles() const {
  ObstacleMap map;
  for (const WallSpec& w : walls) {
    if (const auto* poly = std::get_if<Polygon>(&w.shape)) {
      map.polygons.push_back(*poly);
    } else {
      map.segments.push_back(std::get<Segment>(w.shape));
    }
  }
  if (bounds.solid) {
    // Four slabs just outside the box, not its four sides as segments: a segment is two-sided,
    // so an agent model that crosses one (an intermediate iterate of the game solver does) is
    // pushed further out; a slab's signed distance is negative inside and pushes back into the
    // map. The slabs overlap at the corners so the corners are closed.
    const double t = kBoundsSlabThickness;
    const Vec2 lo = bounds.min, hi = bounds.max;
    map.polygons.push_back(Rectangle(lo.x() - t, lo.y() - t, hi.x() + t, lo.y()));  // below
    map.polygons.push_back(Rectangle(lo.x() - t, hi.y(), hi.x() + t, hi.y() + t));  // above
    map.polygons.push_back(Rectangle(lo.x() - t, lo.y() - t, lo.x(), hi.y() + t));  // left
    map.polygons.push_back(Rectangle(hi.x(), lo.y() - t, hi.x() + t, hi.y() + t));  // right
  }
  return map;
}

std::optional<FieldError> FindScenarioError(const ScenarioSpec& spec) {
  if (spec.name.empty()) return Err("name", "must not be empty");
  if (auto e = CheckPositive("dt", spec.dt)) return e;
  if (spec.physics_substeps < 1 || spec.physics_substeps > kMaxSubsteps) {
    return Err("physics_substeps", absl::StrCat(spec.physics_substeps, " must be in [1, ", kMaxSubsteps, "]"));
  }
  if (!OnMap(spec.bounds.min) || !OnMap(spec.bounds.max)) {
    return Err("bounds", absl::StrCat("coordinates ", kOnMapReason));
  }
  if (!(spec.bounds.min.x() < spec.bounds.max.x() && spec.bounds.min.y() < spec.bounds.max.y())) {
    return Err("bounds", absl::StrCat("min ", Fmt(spec.bounds.min), " must be < max ", Fmt(spec.bounds.max),
                                      " in x and y (is the bounds field missing?)"));
  }

  if (spec.walls.size() > static_cast<size_t>(kMaxWalls)) {
    return Err("walls", absl::StrCat(spec.walls.size(), " walls; at most ", kMaxWalls, " are supported"));
  }
  for (int w = 0; w < static_cast<int>(spec.walls.size()); ++w) {
    const std::string f = absl::StrCat("walls[", w, "]");
    if (const auto* poly = std::get_if<Polygon>(&spec.walls[w].shape)) {
      const int n = static_cast<int>(poly->vertices.size());
      if (n < 3 || n > kMaxWallVertices) {
        return Err(f + ".polygon", absl::StrCat(n, " vertices; a polygon needs 3..", kMaxWallVertices));
      }
      for (const Vec2& v : poly->vertices) {
        if (!OnMap(v)) return Err(f + ".polygon", absl::StrCat("vertices ", kOnMapReason));
      }
      // Checked as Box2D will see it, in float.
      const Polygon as_floats = AsFloats(*poly);
      if (!IsConvexCcw(as_floats)) {
        return Err(f + ".polygon", "vertices must form a convex polygon in counter-clockwise order");
      }
      // Box2D welds vertices closer than half its linear slop (2.5 mm) and aborts the process
      // on a hull that collapses: every edge must be longer than that, with a margin, also
      // after rounding to float.
      for (int k = 0; k < n; ++k) {
        const double edge = (poly->vertices[(k + 1) % n] - poly->vertices[k]).norm();
        if (edge < kMinWallEdge) {
          return Err(f + ".polygon", absl::StrCat("edge ", k, " is ", edge, " m long; walls need edges of at least ",
                                                  kMinWallEdge, " m (a box at least that wide and high)"));
        }
        const double float_edge = (as_floats.vertices[(k + 1) % n] - as_floats.vertices[k]).norm();
        if (float_edge < kMinFloatWallEdge) {
          return Err(f + ".polygon", absl::StrCat("edge ", k, " is ", float_edge, " m long in Box2D's float ",
                                                  "precision at these coordinates; it needs at least ",
                                                  kMinFloatWallEdge, " m (move the map nearer the origin)"));
        }
      }
    } else {
      const Segment& s = std::get<Segment>(spec.walls[w].shape);
      if (!OnMap(s.a) || !OnMap(s.b)) return Err(f + ".segment", absl::StrCat("end points ", kOnMapReason));
      if ((s.a - s.b).norm() < 1e-6) return Err(f + ".segment", "end points must differ");
    }
  }

  if (spec.agents.empty()) return Err("agents", "no agents; a scenario needs one robot and at least one human");
  if (spec.num_agents() > kMaxAgents) {
    return Err("agents", absl::StrCat(spec.num_agents(), " agents; at most ", kMaxAgents, " are supported"));
  }
  int robots = 0, humans = 0;
  std::set<std::string> names;
  for (int i = 0; i < spec.num_agents(); ++i) {
    const AgentSpec& a = spec.agents[i];
    const std::string f = absl::StrCat("agents[", i, "]");
    if (a.name.empty()) return Err(f + ".name", "must not be empty");
    if (!names.insert(a.name).second) return Err(f + ".name", absl::StrCat("duplicate agent name '", a.name, "'"));
    if (a.kind == AgentKind::kRobot) {
      if (++robots > 1)
        return Err(f + ".kind", absl::StrCat("a second robot ('", a.name, "'); exactly one is supported"));
    } else {
      ++humans;
    }
    if (auto e = CheckPositive(f + ".radius", a.radius)) return e;
    if (a.belief_prior) {
      const BehaviourParams& b = *a.belief_prior;
      if (!(Finite(b.v_max) && b.v_max > 0.0)) {
        return Err(f + ".belief_prior.v_max", absl::StrFormat("%g must be a finite number > 0", b.v_max));
      }
      if (!(Finite(b.preferred_distance) && b.preferred_distance >= 0.0)) {
        return Err(f + ".belief_prior.preferred_distance",
                   absl::StrFormat("%g must be a finite number >= 0", b.preferred_distance));
      }
    }
    if (!Finite(a.max_speed) || a.max_speed < 0.0) {
      return Err(f + ".max_speed", absl::StrFormat("%g must be a finite number >= 0", a.max_speed));
    }
    if (a.kind == AgentKind::kRobot) {
      if (a.max_speed <= 0.0) return Err(f + ".max_speed", "the robot needs a speed cap > 0");
      if (auto e = CheckSubstepSpeed(spec, f + ".max_speed", a.max_speed, "the robot")) return e;
    }
    if (!OnMap(a.start)) return Err(f + ".start", kOnMapReason);
    if (!OnMap(a.goal)) return Err(f + ".goal", kOnMapReason);
    if (!Finite(a.initial_velocity)) return Err(f + ".initial_velocity", "must be finite");
    if (auto e = CheckPointAgainstWalls(spec, f + ".start", a.start, a.radius)) return e;
    if (auto e = CheckPointAgainstWalls(spec, f + ".goal", a.goal, a.radius)) return e;
    for (int j = 0; j < i; ++j) {
      const double d = (a.start - spec.agents[j].start).norm();
      const double need = a.radius + spec.agents[j].radius;
      if (d < need) {
        return Err(f + ".start", absl::StrFormat("overlaps agent '%s' at the start (distance %g m < %g m, the sum of "
                                                 "their radii)",
                                                 spec.agents[j].name, d, need));
      }
    }
  }
  if (robots == 0) return Err("agents", "no robot (an agent with kind: AGENT_KIND_ROBOT)");
  if (humans == 0) return Err("agents", "no human (an agent with kind: AGENT_KIND_HUMAN)");

  if (spec.rounds.empty()) return Err("rounds", "the schedule is empty; add at least one round");
  if (spec.num_rounds() > kMaxRounds) {
    return Err("rounds", absl::StrCat(spec.num_rounds(), " rounds; at most ", kMaxRounds, " are supported"));
  }
  for (int r = 0; r < spec.num_rounds(); ++r) {
    const RoundSpec& round = spec.rounds[r];
    const std::string f = absl::StrCat("rounds[", r, "]");
    if (round.max_steps < 0 || round.max_steps > kMaxStepLimit) {
      return Err(f + ".max_steps", absl::StrCat(round.max_steps, " must be in [0, ", kMaxStepLimit, "]"));
    }
    std::vector<bool> seen(spec.agents.size(), false);
    for (const HumanBehaviorSpec& h : round.humans) {
      if (h.agent < 0 || h.agent >= spec.num_agents() || spec.agents[h.agent].kind != AgentKind::kHuman) {
        return Err(f + ".humans", absl::StrCat("entry for agent index ", h.agent, ", which is not a human"));
      }
      if (seen[h.agent])
        return Err(f + ".humans", absl::StrCat("two behaviours for '", spec.agents[h.agent].name, "'"));
      seen[h.agent] = true;
      const std::string base = h.source_index >= 0 ? absl::StrCat(f, ".humans[", h.source_index, "]")
                                                   : absl::StrCat("agents[", h.agent, "].default_behavior");
      if (auto e = CheckBehavior(spec, base, h)) return e;
    }
    for (int i = 0; i < spec.num_agents(); ++i) {
      if (spec.agents[i].kind == AgentKind::kHuman && !seen[i]) {
        return Err(f, absl::StrCat("no behaviour for human '", spec.agents[i].name,
                                   "' (give it an entry in this round or a default_behavior)"));
      }
    }
    if (!RoundIsBounded(spec, round)) {
      return Err(f,
                 "the round has no step limit: max_steps is 0 and no human's script bounds it (social-force "
                 "humans, and doorway humans that yield without max_wait_steps, may go on forever); set "
                 "max_steps");
    }
  }

  if (auto e = CheckPositive("goal_tolerance", spec.goal_tolerance)) return e;
  if (auto e = CheckNonNegative("collision_distance", spec.collision_distance)) return e;
  if (!Finite(spec.reward.progress)) return Err("reward.progress", "must be finite");
  if (!Finite(spec.reward.time)) return Err("reward.time", "must be finite");
  if (!Finite(spec.reward.collision)) return Err("reward.collision", "must be finite");
  if (!Finite(spec.reward.goal)) return Err("reward.goal", "must be finite");
  if (auto e = CheckNonNegative("robot_safety.human_stop_distance", spec.robot_safety.human_stop_distance)) return e;
  if (spec.robot_safety.keep_out.size() > static_cast<size_t>(kMaxKeepOutBoxes)) {
    return Err("robot_safety.keep_out",
               absl::StrCat(spec.robot_safety.keep_out.size(), " boxes; at most ", kMaxKeepOutBoxes, " are supported"));
  }
  for (size_t k = 0; k < spec.robot_safety.keep_out.size(); ++k) {
    if (auto e = CheckBox(absl::StrCat("robot_safety.keep_out[", k, "]"), spec.robot_safety.keep_out[k])) return e;
  }
  return std::nullopt;
}

absl::Status ValidateScenario(const ScenarioSpec& spec) {
  const std::optional<FieldError> error = FindScenarioError(spec);
  if (!error) return absl::OkStatus();
  const std::string source = spec.source.empty() ? std::string("scenario") : spec.source;
  return absl::InvalidArgumentError(error->field.empty()
                                        ? absl::StrCat(source, ": ", error->reason)
                                        : absl::StrCat(source, ": ", error->field, ": ", error->reason));
}

SceneSpec MakeSceneSpec(const ScenarioSpec& spec, int horizon) {
  SceneSpec scene;
  for (const AgentSpec& a : spec.agents) {
    scene.kinds.push_back(a.kind);
    scene.goals.push_back(a.goal);
    scene.radii.push_back(a.radius);
  }
  scene.obstacles = spec.Obstacles();
  scene.dt = spec.dt;
  scene.horizon = horizon;
  return scene;
}

}  // namespace atom::env
