// The gym-style environment: one Box2D world, one robot commanded by velocity, humans driven
// by the round's behaviour models (env/behavior.h), rounds as a first-class index.
//
// Time: knot k is time k·dt; Step() advances k → k+1 in `physics_substeps` Box2D steps of
// dt/physics_substeps. Within a step the robot's body velocity is set to the (clipped)
// command at every substep; scripted humans are kinematic bodies that arrive exactly at
// their next scripted point; social-force humans are dynamic bodies. Reported velocities are
// the mean velocity of the last step, (p_{k+1} − p_k)/dt, as in the authors' code (knot 0
// reports the scenario's initial velocity, or a scripted human's first scripted step).
// Precision: the robot's and social-force humans' positions come from Box2D, which computes
// in float (~1e-7 relative); scripted humans report their exact double-precision points.
// Robot and social-force humans are Box2D bullets (continuous collision against every body),
// so nothing tunnels through walls or agents. Contacts push the robot: walls stop it, a
// scripted human walking into it shoves it aside (the human has infinite mass).
//
// Gymnasium semantics:
//   terminated  the robot's centre is within goal_tolerance of its goal at k+1, or (if the
//               scenario sets collision_terminates) a robot–human collision began in the step;
//   truncated   not terminated and the round's step limit is reached: k+1 ≥ max_steps
//               (if > 0), or every scripted human has exhausted its script and its waiting
//               steps (end_when_scripts_done; the paper's rule).
// After either, Step() fails until Reset().
//
// Reward of a step (weights from the scenario's RewardWeights):
//   r = progress·(|p_k − g| − |p_{k+1} − g|)  − time  − collision·(robot–human collisions begun)
//       + goal·[terminated by reaching the goal]
//
// Collisions. A pair of agents (i, j) collides when Box2D reports their circles touching or
// their centre distance is < collision_distance, checked after every substep. An event is
// recorded when the pair enters that state (with the control step, the substep's time, the
// two agents and their distance); it is counted again only after the pair has separated.
// StepInfo::min_robot_distance reports the robot's closest approach at the same resolution
// (including the distance at which Box2D solved a contact), so a step with a robot–human
// collision event has a distance below collision_distance or at most the circles' radii.
//
// Observation as a flat float vector (a Gymnasium Box), N agents in scenario order:
//   [0] round index   [1] step k   [2] time k·dt
//   [3 + 8i + 0..7]  agent i: px, py, vx, vy, gx, gy, radius, kind (0 robot, 1 human)
// Bounds: see EnvSpec::observation_low/high (±inf where nothing bounds a value).
// Action: 2 doubles (vx, vy) in m/s, finite; clipped to the disc of radius max_speed, keeping
// its direction (for any finite action: one whose norm overflows is scaled down first).
//
// Rounds. The round index persists across resets. Reset() without options starts the next
// round (the first Reset starts round 0; after the last round it wraps to round 0 and
// ResetInfo::wrapped says so). ResetOptions::round picks a round; restart=true goes back to
// round 0. Seeds: Reset(seed) re-seeds the noise generator (std::mt19937_64); without a seed
// the generator continues (the first Reset without any seed uses seed 0). With the same seed
// and round an episode is bit-identical: the Box2D world is rebuilt at every Reset.
//
// Lifetimes: the observation and info pointers in ResetResult/StepResult point into the Env
// and stay valid until the next Reset/Step (or until the Env is moved or destroyed). Step()
// does not allocate.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "atom/predictor.h"
#include "atom/types.h"
#include "env/scenario.h"

namespace atom::env {

inline constexpr int kObsHeaderSize = 3;
inline constexpr int kObsPerAgent = 8;
inline constexpr int kActionSize = 2;
// Offset of agent i's block in the flat observation.
constexpr int ObsAgentOffset(int agent) { return kObsHeaderSize + kObsPerAgent * agent; }

struct AgentInfo {
  std::string name;
  AgentKind kind = AgentKind::kHuman;
  double radius = 0.0;
  double max_speed = 0.0;  // 0 = no cap

  bool operator==(const AgentInfo&) const = default;
};

struct EnvSpec {
  std::string scenario;
  double dt = 1.0;
  int num_rounds = 0;
  int robot = 0;  // index of the robot in `agents`
  std::vector<AgentInfo> agents;
  int observation_size = 0;  // kObsHeaderSize + kObsPerAgent·N
  std::vector<float> observation_low, observation_high;
  int action_size = kActionSize;
  // ±robot max speed, rounded toward zero to float: -robot_max_speed <= low, high <= robot_max_speed.
  std::vector<float> action_low, action_high;
  double robot_max_speed = 0.0;
  double goal_tolerance = 0.3;
  double collision_distance = 0.5;
  bool collision_terminates = false;  // a robot–human collision terminates the episode
  RewardSpec reward;                  // the reward weights (see "Reward of a step" above)
  std::vector<int> max_steps;         // per round, 0 = no fixed cap

  bool operator==(const EnvSpec&) const = default;
};

struct AgentObservation {
  Vec2 position = Vec2::Zero();
  Vec2 velocity = Vec2::Zero();
  Vec2 goal = Vec2::Zero();
  double radius = 0.0;
  AgentKind kind = AgentKind::kHuman;

  bool operator==(const AgentObservation&) const = default;
};

struct Observation {
  int round = 0;
  int step = 0;
  double time = 0.0;
  std::vector<AgentObservation> agents;
  std::vector<float> flat;  // layout above

  bool operator==(const Observation&) const = default;
};

struct CollisionEvent {
  int step = 0;           // the control step k+1 during which it began
  double time = 0.0;      // seconds since the round's start (substep resolution)
  int a = 0, b = 0;       // agent indices, a < b
  double distance = 0.0;  // centre distance when it began
  bool contact = false;   // Box2D reported touching (else: closer than collision_distance)

  bool operator==(const CollisionEvent&) const = default;
};

struct HumanStatus {
  std::string_view model;  // "scripted_path", "doorway", "social_force"; "" for the robot
  bool waiting = false;    // held position to yield during the step
  bool finished = true;    // script and waiting steps exhausted (always true: force models)
  int script_index = -1;

  bool operator==(const HumanStatus&) const = default;
};

struct StepInfo {
  int round = 0;
  int step = 0;
  Vec2 command = Vec2::Zero();  // velocity applied to the robot (after clipping/safety)
  bool action_clipped = false;  // the action exceeded the speed cap
  bool safety_stop = false;     // the robot-safety layer held the robot this step
  bool robot_wall_contact = false;
  std::vector<CollisionEvent> collisions;  // every pair's events begun this step
  int robot_human_collisions = 0;          // of those, robot–human
  int round_collisions = 0;                // robot–human events so far in the round
  // Per agent: the smallest robot–agent centre distance during the step, at the resolution
  // collisions are detected at: every physics substep's end, every contact Box2D solved
  // between them (continuous collision: at the time of impact), and knot k+1 (+inf for the
  // robot). The round's minimum is the smallest of these and the distance at knot 0.
  std::vector<double> min_robot_distance;
  double goal_distance = 0.0;  // robot to its goal at k+1
  bool reached_goal = false;
  bool step_limit = false;          // max_steps reached
  bool scripts_done = false;        // every scripted human finished
  std::vector<HumanStatus> humans;  // per agent (robot entry unused)

  bool operator==(const StepInfo&) const = default;
};

struct ResetInfo {
  int round = 0;
  int num_rounds = 0;
  bool wrapped = false;  // Reset() without a round went past the last round back to 0
  std::uint64_t seed = 0;
  int max_steps = 0;  // this round's fixed cap (0: none)
  std::string label;
  std::vector<std::string> behaviors;  // per agent: model name ("" for the robot)

  bool operator==(const ResetInfo&) const = default;
};

struct ResetOptions {
  std::optional<int> round;  // 0-based; InvalidArgument if out of range
  bool restart = false;      // start over from round 0
};

struct ResetResult {
  const Observation* observation = nullptr;
  const ResetInfo* info = nullptr;
};

struct StepResult {
  const Observation* observation = nullptr;
  double reward = 0.0;
  bool terminated = false;
  bool truncated = false;
  const StepInfo* info = nullptr;
};

// What a gym-style driver needs from an environment: the in-process Env below and the gRPC
// client's RemoteEnv (clients/cpp) both implement it, so one closed loop drives either.
class EnvInterface {
 public:
  virtual ~EnvInterface() = default;
  virtual const EnvSpec& Spec() const = 0;
  // What predictors need (kinds, goals, radii, obstacles, dt).
  virtual SceneSpec MakeScene(int horizon) const = 0;
  virtual absl::StatusOr<ResetResult> Reset(std::optional<std::uint64_t> seed, const ResetOptions& options) = 0;
  virtual absl::StatusOr<StepResult> Step(const Vec2& velocity) = 0;
};

class Env final : public EnvInterface {
 public:
  // Validates the spec (ValidateScenario) and builds the environment; call Reset() next.
  static absl::StatusOr<Env> Create(ScenarioSpec spec);

  Env(Env&&) noexcept;
  Env& operator=(Env&&) noexcept;
  ~Env() override;

  const EnvSpec& Spec() const override { return spec_; }
  const ScenarioSpec& Scenario() const { return scenario_; }
  SceneSpec MakeScene(int horizon = 10) const override { return MakeSceneSpec(scenario_, horizon); }

  absl::StatusOr<ResetResult> Reset(std::optional<std::uint64_t> seed = std::nullopt,
                                    const ResetOptions& options = {}) override;
  // action = (vx, vy). InvalidArgument for a wrong size or a non-finite value (the world is
  // left unchanged); FailedPrecondition before the first Reset or after the episode ended.
  absl::StatusOr<StepResult> Step(absl::Span<const double> action);
  absl::StatusOr<StepResult> Step(const Vec2& velocity) override;

  const Observation& observation() const;
  int round() const;  // the current (last reset) round, 0-based; -1 before the first Reset
  int step() const;
  bool episode_over() const;
  // The current round's scripted points of agent i (empty for the robot and force models).
  const Path2& ScriptOf(int agent) const;

 private:
  struct State;
  Env(EnvSpec spec, ScenarioSpec scenario);

  EnvSpec spec_;
  ScenarioSpec scenario_;
  std::unique_ptr<State> state_;
};

// Loads a built-in name or a path and creates the Env.
absl::StatusOr<Env> MakeEnv(std::string_view scenario_name_or_path);

}  // namespace atom::env
