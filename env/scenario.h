// ScenarioSpec: the plain-C++ description of a scenario (what proto/atom/v1/scenario.proto
// describes, after defaults are applied and per-round behaviours are merged). Loaded by
// env/scenario_loader.h; consumed by the world and the Env. Field names mirror the proto's so
// a validation error's field path ("agents[1].start") can be located in the source file.
//
// Units and frame: metres, seconds, m/s, one world frame (x right, y up). Agent indices are
// the order of `agents`; rounds are indexed 0..rounds.size()-1.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "absl/status/status.h"
#include "atom/planner.h"
#include "atom/predictor.h"
#include "atom/types.h"

namespace atom::env {

struct Box {
  Vec2 min = Vec2::Zero();
  Vec2 max = Vec2::Zero();

  Vec2 center() const { return 0.5 * (min + max); }
  bool Contains(const Vec2& p) const {
    return p.x() >= min.x() && p.x() <= max.x() && p.y() >= min.y() && p.y() <= max.y();
  }
  // Euclidean distance from p to the box (0 inside).
  double Distance(const Vec2& p) const;
  Vec2 ClosestPoint(const Vec2& p) const;
};

// A wall is a convex polygon (boxes are converted) or a two-sided segment.
struct WallSpec {
  std::string name;
  std::variant<Polygon, Segment> shape;
};

struct BoundsSpec {
  Vec2 min = Vec2::Zero();
  Vec2 max = Vec2::Zero();
  bool solid = false;
};

inline constexpr double kDefaultRadius = 0.25;

inline constexpr double kBoundsSlabThickness = 1.0;  // m

// Size limits of a scenario (besides atom::kMaxAgents agents). The loader checks them on the
// raw message, before converting anything, so refusing an oversized scenario costs time and
// memory proportional to its size in bytes only; FindScenarioError checks them again.
inline constexpr int kMaxWalls = 1000;
inline constexpr int kMaxRounds = 1000;
inline constexpr int kMaxKeepOutBoxes = 1000;
// Vertices of a polygon wall (Box2D's b2_maxPolygonVertices), checked by FindScenarioError.
inline constexpr int kMaxWallVertices = 8;

struct AgentSpec {
  std::string name;
  AgentKind kind = AgentKind::kHuman;
  Vec2 start = Vec2::Zero();
  Vec2 goal = Vec2::Zero();
  double radius = kDefaultRadius;
  double max_speed = 0.0;  // robot: the action's speed cap (> 0); humans: 0 = none
  Vec2 initial_velocity = Vec2::Zero();
  std::optional<BehaviourParams> belief_prior;  // the humans' initial belief about this agent's θ
};

enum class DetourSide : std::uint8_t { kLeft, kRight };

// The paper's scripted human path; recipe in env/scripted_path.h.
struct ScriptedPathParams {
  double v = 0.0;       // metres per control step
  double detour = 0.0;  // metres, signed (side below)
  double sigma = 5.0;   // metres
  int n_base_points = 11;
  DetourSide side = DetourSide::kLeft;
  int wait_steps = 10;
};

enum class DoorwayStyle : std::uint8_t { kConservative, kCooperative, kAggressive };
std::string_view DoorwayStyleName(DoorwayStyle style);

// Yield rule documented in proto/atom/v1/scenario.proto (message Doorway) and env/behavior.h.
struct DoorwayParams {
  DoorwayStyle style = DoorwayStyle::kAggressive;
  ScriptedPathParams path;
  Box door;
  double wait_distance = 0.5;
  int max_wait_steps = 0;  // 0 = unlimited
};

// atom::SocialForceParams plus the pedestrian's preferred speed.
struct SocialForceBehaviorParams {
  double preferred_speed = 1.0;
  double v0 = 2.1;
  double sigma = 0.3;
  double lookahead_time = 0.4;
  double tau = 0.5;
  double field_of_view_deg = 200.0;
  double out_of_view_factor = 0.5;
  double max_speed_multiplier = 1.3;
  double obstacle_u0 = 10.0;
  double obstacle_r = 0.2;
  double arrival_radius = 0.0;
};

using BehaviorModel = std::variant<ScriptedPathParams, DoorwayParams, SocialForceBehaviorParams>;
// "scripted_path", "doorway" or "social_force" (the proto's oneof field names).
std::string_view BehaviorModelName(const BehaviorModel& model);

struct HumanBehaviorSpec {
  int agent = -1;  // index into ScenarioSpec::agents (a human)
  BehaviorModel model;
  double noise_std = 0.0;  // metres per axis; 0 = off
  // Index of this entry in the round's `humans` list in the source (-1: from the agent's
  // default_behavior only); used to locate validation errors.
  int source_index = -1;
};

struct RoundSpec {
  std::string label;
  // Exactly one entry per human agent, ordered by agent index.
  std::vector<HumanBehaviorSpec> humans;
  int max_steps = 0;  // 0 = no fixed cap (Scenario.max_steps unless the round overrides it)
};

struct RewardSpec {
  double progress = 1.0;
  double time = 0.1;
  double collision = 5.0;
  double goal = 10.0;

  bool operator==(const RewardSpec&) const = default;
};

struct RobotSafetySpec {
  double human_stop_distance = 0.0;  // 0 = off
  std::vector<Box> keep_out;
};

struct ScenarioSpec {
  std::string name;
  std::string description;
  std::string source;  // file path or "builtin:<name>"; for messages only
  double dt = 1.0;
  int physics_substeps = 4;
  BoundsSpec bounds;
  std::vector<WallSpec> walls;
  std::vector<AgentSpec> agents;
  std::vector<RoundSpec> rounds;
  bool end_when_scripts_done = true;
  double goal_tolerance = 0.3;
  double collision_distance = 0.5;
  bool collision_terminates = false;
  RewardSpec reward;
  RobotSafetySpec robot_safety;
  // The sampling MPC parameters tuned for this scenario: the library defaults with the
  // scenario's `planner` overrides (scenario.proto PlannerPreset) applied.
  SamplingMpcParams planner;

  int num_agents() const { return static_cast<int>(agents.size()); }
  int num_rounds() const { return static_cast<int>(rounds.size()); }
  // Index of the (only) robot; -1 if there is none (invalid spec).
  int robot_index() const;
  const AgentSpec& robot() const { return agents.at(robot_index()); }
  double robot_max_speed() const { return robot().max_speed; }
  // All walls as an ObstacleMap (polygons and segments; solid bounds as four slabs of
  // kBoundsSlabThickness just outside the box).
  ObstacleMap Obstacles() const;
};

// A validation failure: the field it concerns, as a proto-style path ("agents[1].start",
// "rounds[2].humans[0].scripted_path.v", "" for the whole scenario), and the reason.
struct FieldError {
  std::string field;
  std::string reason;
};

// The first problem found in the spec, or nullopt if it is valid. Checks: names, dt,
// substeps vs Box2D's per-step translation limit, bounds, walls (≤ kMaxWalls; finite, convex
// CCW, ≤ kMaxWallVertices vertices, non-degenerate), agents (≤ kMaxAgents, exactly one robot,
// unique names, radius > 0, robot max_speed > 0, no negative speeds, starts/goals inside the
// bounds and not overlapping a wall, starts not overlapping each other), rounds (1..kMaxRounds,
// one behaviour per human, valid parameters, a bounded step limit), reward and safety values
// (≤ kMaxKeepOutBoxes keep-out boxes).
std::optional<FieldError> FindScenarioError(const ScenarioSpec& spec);
// The same as a Status: InvalidArgument("<source>: <field>: <reason>").
absl::Status ValidateScenario(const ScenarioSpec& spec);

// What a predictor is told about the scenario (kinds, goals, radii, obstacles, dt).
SceneSpec MakeSceneSpec(const ScenarioSpec& spec, int horizon = 10);

}  // namespace atom::env
