#include "env/env.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "atom/social_force.h"
#include "env/behavior.h"
#include "env/physics_world.h"
#include "env/random.h"
#include "env/scenario_loader.h"

namespace atom::env {
namespace {

constexpr float kInfF = std::numeric_limits<float>::infinity();
constexpr std::uint64_t kDefaultSeed = 0;

// The float nearest to x that does not exceed it in magnitude. static_cast rounds to nearest,
// which can round away from zero (0.6 → 0.6000000238): a bound sent as float must not promise
// more than the double it stands for.
float TowardZero(double x) {
  float f = static_cast<float>(x);
  if (std::abs(static_cast<double>(f)) > std::abs(x)) f = std::nextafter(f, 0.0f);
  return f;
}

EnvSpec MakeEnvSpec(const ScenarioSpec& s) {
  EnvSpec spec;
  spec.scenario = s.name;
  spec.dt = s.dt;
  spec.num_rounds = s.num_rounds();
  spec.robot = s.robot_index();
  spec.robot_max_speed = s.robot_max_speed();
  spec.goal_tolerance = s.goal_tolerance;
  spec.collision_distance = s.collision_distance;
  spec.collision_terminates = s.collision_terminates;
  spec.reward = s.reward;
  double max_radius = 0.0;
  for (const AgentSpec& a : s.agents) {
    spec.agents.push_back({a.name, a.kind, a.radius, a.max_speed});
    max_radius = std::max(max_radius, a.radius);
  }
  bool any_unbounded_round = false;
  int max_steps = 0;
  for (const RoundSpec& r : s.rounds) {
    spec.max_steps.push_back(r.max_steps);
    if (r.max_steps == 0) any_unbounded_round = true;
    max_steps = std::max(max_steps, r.max_steps);
  }
  const int n = s.num_agents();
  spec.observation_size = kObsHeaderSize + kObsPerAgent * n;
  auto& lo = spec.observation_low;
  auto& hi = spec.observation_high;
  lo.assign(spec.observation_size, -kInfF);
  hi.assign(spec.observation_size, kInfF);
  lo[0] = 0.0f;
  hi[0] = static_cast<float>(s.num_rounds() - 1);
  lo[1] = 0.0f;
  hi[1] = any_unbounded_round ? kInfF : static_cast<float>(max_steps);
  lo[2] = 0.0f;
  hi[2] = any_unbounded_round ? kInfF : static_cast<float>(max_steps * s.dt);
  const Vec2 bmin = s.bounds.min, bmax = s.bounds.max;
  for (int i = 0; i < n; ++i) {
    const int o = ObsAgentOffset(i);
    if (s.bounds.solid) {
      lo[o + 0] = static_cast<float>(bmin.x());
      hi[o + 0] = static_cast<float>(bmax.x());
      lo[o + 1] = static_cast<float>(bmin.y());
      hi[o + 1] = static_cast<float>(bmax.y());
    }
    lo[o + 4] = static_cast<float>(bmin.x());
    hi[o + 4] = static_cast<float>(bmax.x());
    lo[o + 5] = static_cast<float>(bmin.y());
    hi[o + 5] = static_cast<float>(bmax.y());
    lo[o + 6] = 0.0f;
    hi[o + 6] = static_cast<float>(max_radius);
    lo[o + 7] = 0.0f;
    hi[o + 7] = 1.0f;
  }
  // Every action in the box is within the speed cap per axis: |high| <= robot_max_speed.
  // (The observation bounds above round to nearest, as the observation's values do, so that
  // every observation lies in its box.)
  const float v = TowardZero(s.robot_max_speed());
  spec.action_low = {-v, -v};
  spec.action_high = {v, v};
  return spec;
}

}  // namespace

struct Env::State {
  explicit State(const ScenarioSpec& s) : world(s), obstacles(s.Obstacles()) {}

  PhysicsWorld world;
  ObstacleMap obstacles;  // for the social-force model (walls + solid bounds)
  Rng rng{kDefaultSeed};
  std::uint64_t seed = kDefaultSeed;

  int round = -1;
  int step = 0;
  bool over = true;
  int round_collisions = 0;
  bool any_scripted = false;
  bool any_force = false;

  std::vector<std::unique_ptr<HumanModel>> models;     // per agent; null for the robot
  std::vector<const ForceDrivenMotion*> force_models;  // per agent; null unless force-driven
  std::vector<PhysicsWorld::BodyMode> modes;
  std::vector<AgentState> agents;  // knot k: position, mean velocity of the last step
  std::vector<Vec2> previous;      // positions at knot k while stepping
  std::vector<Vec2> targets;       // kinematic humans: position at knot k+1
  std::vector<double> radii;
  std::vector<std::uint8_t> colliding;  // N×N pair state, for edge-triggered events
  std::vector<SocialForceAgent> sf_agents;
  std::vector<Vec2> sf_scratch;
  std::vector<Vec2> kicks;  // force-driven humans' noise this control step

  void BeginStep();
  Vec2 ApplySafety(const ScenarioSpec& sc, int robot, Vec2 command);
  void PlanKinematicHumans(const ScenarioSpec& sc, int robot);
  void DrawForceKicks(double dt);
  void SetSubStepVelocities(const ScenarioSpec& sc, int robot, const Vec2& command, int sub, double h);
  void RecordContacts(const ScenarioSpec& sc, int robot, double t);
  void SettleKnot(const ScenarioSpec& sc, int robot);
  StepResult Outcome(const ScenarioSpec& sc, int robot);

  Observation obs;
  StepInfo info;
  ResetInfo reset_info;
};

Env::Env(EnvSpec spec, ScenarioSpec scenario)
    : spec_(std::move(spec)), scenario_(std::move(scenario)), state_(std::make_unique<State>(scenario_)) {
  State& s = *state_;
  const int n = scenario_.num_agents();
  s.models.resize(n);
  s.force_models.assign(n, nullptr);
  s.modes.assign(n, PhysicsWorld::BodyMode::kDynamic);
  s.agents.resize(n);
  s.previous.resize(n);
  s.targets.resize(n);
  for (const AgentSpec& a : scenario_.agents) s.radii.push_back(a.radius);
  s.colliding.assign(n * n, 0);
  s.sf_agents.resize(n);
  s.sf_scratch.resize(n);
  s.kicks.assign(n, Vec2::Zero());
  s.obs.agents.resize(n);
  s.obs.flat.assign(spec_.observation_size, 0.0f);
  s.info.humans.resize(n);
  s.info.min_robot_distance.assign(n, std::numeric_limits<double>::infinity());
  // Enough for every pair colliding in every substep; no allocation in Step.
  s.info.collisions.reserve(static_cast<size_t>(n) * n * scenario_.physics_substeps + 1);
}

Env::Env(Env&&) noexcept = default;
Env& Env::operator=(Env&&) noexcept = default;
Env::~Env() = default;

absl::StatusOr<Env> Env::Create(ScenarioSpec spec) {
  if (absl::Status status = ValidateScenario(spec); !status.ok()) return status;
  EnvSpec env_spec = MakeEnvSpec(spec);
  return Env(std::move(env_spec), std::move(spec));
}

absl::StatusOr<Env> MakeEnv(std::string_view scenario_name_or_path) {
  absl::StatusOr<ScenarioSpec> spec = LoadScenario(scenario_name_or_path);
  if (!spec.ok()) return spec.status();
  return Env::Create(*std::move(spec));
}

const Observation& Env::observation() const { return state_->obs; }
int Env::round() const { return state_->round; }
int Env::step() const { return state_->step; }
bool Env::episode_over() const { return state_->over; }

const Path2& Env::ScriptOf(int agent) const {
  static const Path2 kEmpty;
  if (agent < 0 || agent >= scenario_.num_agents() || state_->models[agent] == nullptr) return kEmpty;
  return state_->models[agent]->script();
}

namespace {

void FillObservation(const ScenarioSpec& scenario, int round, int step, absl::Span<const AgentState> agents,
                     Observation* obs) {
  obs->round = round;
  obs->step = step;
  obs->time = step * scenario.dt;
  float* f = obs->flat.data();
  f[0] = static_cast<float>(round);
  f[1] = static_cast<float>(step);
  f[2] = static_cast<float>(obs->time);
  for (int i = 0; i < scenario.num_agents(); ++i) {
    const AgentSpec& a = scenario.agents[i];
    AgentObservation& o = obs->agents[i];
    o.position = agents[i].position;
    o.velocity = agents[i].velocity;
    o.goal = a.goal;
    o.radius = a.radius;
    o.kind = a.kind;
    float* g = f + ObsAgentOffset(i);
    g[0] = static_cast<float>(o.position.x());
    g[1] = static_cast<float>(o.position.y());
    g[2] = static_cast<float>(o.velocity.x());
    g[3] = static_cast<float>(o.velocity.y());
    g[4] = static_cast<float>(o.goal.x());
    g[5] = static_cast<float>(o.goal.y());
    g[6] = static_cast<float>(o.radius);
    g[7] = a.kind == AgentKind::kRobot ? 0.0f : 1.0f;
  }
}

}  // namespace

absl::StatusOr<ResetResult> Env::Reset(std::optional<std::uint64_t> seed, const ResetOptions& options) {
  State& s = *state_;
  const int num_rounds = scenario_.num_rounds();
  int round = 0;
  bool wrapped = false;
  if (options.round.has_value()) {
    if (*options.round < 0 || *options.round >= num_rounds) {
      return absl::InvalidArgumentError(absl::StrCat("reset options.round: ", *options.round, " is not a round of '",
                                                     scenario_.name, "' (0..", num_rounds - 1, ")"));
    }
    round = *options.round;
  } else if (options.restart || s.round < 0) {
    round = 0;
  } else {
    round = s.round + 1;
    if (round >= num_rounds) {
      round = 0;
      wrapped = true;
    }
  }
  if (seed.has_value()) {
    s.seed = *seed;
    s.rng.Seed(*seed);
  }

  const RoundSpec& spec = scenario_.rounds[round];
  const int n = scenario_.num_agents();
  const int robot = spec_.robot;
  s.round = round;
  s.step = 0;
  s.over = false;
  s.round_collisions = 0;
  s.any_scripted = false;
  s.any_force = false;
  for (int i = 0; i < n; ++i) {
    s.models[i].reset();
    s.force_models[i] = nullptr;
  }
  s.reset_info = ResetInfo{};
  s.reset_info.behaviors.assign(n, "");
  for (const HumanBehaviorSpec& h : spec.humans) {
    s.models[h.agent] = MakeHumanModel(scenario_.agents[h.agent], h, scenario_.dt);
    s.reset_info.behaviors[h.agent] = std::string(s.models[h.agent]->Name());
  }
  for (int i = 0; i < n; ++i) {
    const AgentSpec& a = scenario_.agents[i];
    s.agents[i].position = a.start;
    if (i == robot) {
      s.agents[i].velocity = a.initial_velocity;
      s.modes[i] = PhysicsWorld::BodyMode::kDynamic;
      continue;
    }
    HumanModel& m = *s.models[i];
    s.agents[i].velocity = m.InitialVelocity();
    if (m.kinematic()) {
      s.modes[i] = PhysicsWorld::BodyMode::kKinematic;
      s.any_scripted = true;
    } else {
      s.modes[i] = PhysicsWorld::BodyMode::kDynamic;
      s.force_models[i] = m.force();
      s.any_force = true;
    }
  }
  for (int i = 0; i < n; ++i) s.previous[i] = s.agents[i].position;
  s.world.Build(s.previous, s.modes);
  for (int i = 0; i < n; ++i) {
    if (s.modes[i] == PhysicsWorld::BodyMode::kDynamic && i != robot) s.world.SetVelocity(i, s.agents[i].velocity);
  }
  std::fill(s.colliding.begin(), s.colliding.end(), 0);
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      s.colliding[i * n + j] = (s.agents[i].position - s.agents[j].position).norm() < scenario_.collision_distance;
    }
  }

  FillObservation(scenario_, round, 0, s.agents, &s.obs);
  s.reset_info.round = round;
  s.reset_info.num_rounds = num_rounds;
  s.reset_info.wrapped = wrapped;
  s.reset_info.seed = s.seed;
  s.reset_info.max_steps = spec.max_steps;
  s.reset_info.label = spec.label;
  return ResetResult{&s.obs, &s.reset_info};
}

absl::StatusOr<StepResult> Env::Step(const Vec2& velocity) {
  const double a[2] = {velocity.x(), velocity.y()};
  return Step(absl::MakeConstSpan(a, 2));
}

namespace {

absl::Status ValidateAction(absl::Span<const double> action) {
  if (action.size() != kActionSize) {
    return absl::InvalidArgumentError(
        absl::StrCat("action: expected ", kActionSize, " values (vx, vy) in m/s, got ", action.size()));
  }
  for (int i = 0; i < kActionSize; ++i) {
    if (!std::isfinite(action[i])) {
      return absl::InvalidArgumentError(
          absl::StrFormat("action[%d] (%s) is %s; actions must be finite", i, i == 0 ? "vx" : "vy",
                          std::isnan(action[i]) ? "NaN" : (action[i] > 0 ? "+Inf" : "-Inf")));
    }
  }
  return absl::OkStatus();
}

// The action clipped to the disc |v| <= vmax (direction kept); *clipped says whether it was.
Vec2 ClipToSpeed(absl::Span<const double> action, double vmax, bool* clipped) {
  Vec2 command(action[0], action[1]);
  const double speed = command.norm();
  if (std::isfinite(speed)) {
    *clipped = speed > vmax * (1.0 + 1e-12);
    if (*clipped) command *= vmax / speed;
    return command;
  }
  // |action| ≳ 1.3e154: the squares overflow (and vmax/inf would stop the robot). Scale by
  // the larger component first, which keeps the direction; the speed is far over the cap.
  command /= std::max(std::abs(command.x()), std::abs(command.y()));
  command *= vmax / command.norm();
  *clipped = true;
  return command;
}

}  // namespace

// Step's phases, in the order they consume the RNG (kinematic humans' noise, then the force kicks).
void Env::State::BeginStep() {
  info.collisions.clear();
  info.robot_human_collisions = 0;
  info.robot_wall_contact = false;
  info.safety_stop = false;
  std::fill(info.min_robot_distance.begin(), info.min_robot_distance.end(), std::numeric_limits<double>::infinity());
}

// The optional safety layer: hold the robot if its next point is too close to a human or in a box.
Vec2 Env::State::ApplySafety(const ScenarioSpec& sc, int robot, Vec2 command) {
  const RobotSafetySpec& safety = sc.robot_safety;
  if (safety.human_stop_distance <= 0.0 && safety.keep_out.empty()) return command;
  const Vec2 next = agents[robot].position + command * sc.dt;
  bool hold = false;
  for (int i = 0; i < sc.num_agents() && !hold; ++i) {
    if (i != robot && (next - agents[i].position).norm() < safety.human_stop_distance) hold = true;
  }
  for (const Box& box : safety.keep_out) hold = hold || box.Contains(next);
  if (!hold) return command;
  info.safety_stop = true;
  return Vec2::Zero();
}

// Kinematic humans decide where they will be at k+1, from the state at k.
void Env::State::PlanKinematicHumans(const ScenarioSpec& sc, int robot) {
  BehaviorContext ctx;
  ctx.agents = agents;
  ctx.radii = radii;
  ctx.robot = robot;
  ctx.step = step;
  ctx.dt = sc.dt;
  ctx.rng = &rng;
  for (int i = 0; i < sc.num_agents(); ++i) {
    previous[i] = agents[i].position;
    if (i == robot || !models[i]->kinematic()) continue;
    ctx.self = i;
    targets[i] = models[i]->PlanStep(ctx);
  }
}

// Force-driven humans' noise: one velocity kick per control step.
void Env::State::DrawForceKicks(double dt) {
  std::fill(kicks.begin(), kicks.end(), Vec2::Zero());
  if (!any_force) return;
  for (size_t i = 0; i < kicks.size(); ++i) {
    const ForceDrivenMotion* m = force_models[i];
    if (m != nullptr && m->noise_std() > 0.0) {
      const double nx = rng.Normal();
      const double ny = rng.Normal();
      kicks[i] = (m->noise_std() / dt) * Vec2(nx, ny);
    }
  }
}

// Velocities for sub-step `sub` of h: the robot's command, kinematic humans towards their
// target, force-driven humans integrated from the forces on every agent's current state.
void Env::State::SetSubStepVelocities(const ScenarioSpec& sc, int robot, const Vec2& command, int sub, double h) {
  const int n = sc.num_agents();
  world.SetVelocity(robot, command);
  const double remaining = (sc.physics_substeps - sub) * h;
  for (int i = 0; i < n; ++i) {
    if (modes[i] != PhysicsWorld::BodyMode::kKinematic) continue;
    world.SetVelocity(i, (targets[i] - world.Position(i)) / remaining);
  }
  if (!any_force) return;
  for (int j = 0; j < n; ++j) {
    SocialForceAgent& a = sf_agents[j];
    a.position = world.Position(j);
    a.velocity = modes[j] == PhysicsWorld::BodyMode::kKinematic ? (targets[j] - previous[j]) / sc.dt
                 : j == robot                                   ? command
                                                                : world.Velocity(j);
    a.goal = sc.agents[j].goal;
    a.preferred_speed = force_models[j] != nullptr ? force_models[j]->preferred_speed() : 0.0;
    a.acceleration = Vec2::Zero();
    a.reactive = false;
  }
  for (int i = 0; i < n; ++i) {
    const ForceDrivenMotion* m = force_models[i];
    if (m == nullptr) continue;
    sf_agents[i].reactive = true;
    const Vec2 acc = m->Acceleration(sf_agents, i, obstacles, absl::MakeSpan(sf_scratch));
    sf_agents[i].reactive = false;
    Vec2 v = sf_agents[i].velocity + acc * h + (sub == 0 ? kicks[i] : Vec2::Zero());
    const double cap = m->max_speed();
    if (v.norm() > cap) v *= cap / v.norm();
    world.SetVelocity(i, v);
  }
}

// After a sub-step ending at time t: edge-triggered collision events and the robot's closest
// approach (the sub-step's end, and any contact Box2D solved during it, at a time of impact).
void Env::State::RecordContacts(const ScenarioSpec& sc, int robot, double t) {
  const int n = sc.num_agents();
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const double d = (world.Position(i) - world.Position(j)).norm();
      const bool contact = world.Touching(i, j);
      const bool now = contact || d < sc.collision_distance;
      std::uint8_t& was = colliding[i * n + j];
      if (now && !was) {
        info.collisions.push_back(CollisionEvent{step + 1, t, i, j, d, contact});
        if (i == robot || j == robot) ++info.robot_human_collisions;
      }
      was = now;
      if (i == robot || j == robot) {
        double& closest = info.min_robot_distance[i == robot ? j : i];
        closest = std::min({closest, d, world.ContactDistance(i, j)});
      }
    }
  }
  info.robot_wall_contact = info.robot_wall_contact || world.TouchingWall(robot);
}

// Knot k+1: positions and mean velocities over the step. Scripted humans sit exactly on their
// (double precision) scripted point, not Box2D's float one.
void Env::State::SettleKnot(const ScenarioSpec& sc, int robot) {
  const int n = sc.num_agents();
  for (int i = 0; i < n; ++i) {
    if (modes[i] == PhysicsWorld::BodyMode::kKinematic) {
      world.SetPosition(i, targets[i]);
      world.SetVelocity(i, Vec2::Zero());
      agents[i].position = targets[i];
    } else {
      agents[i].position = world.Position(i);
    }
    agents[i].velocity = (agents[i].position - previous[i]) / sc.dt;
  }
  for (int i = 0; i < n; ++i) {
    if (i == robot) continue;
    double& closest = info.min_robot_distance[i];
    closest = std::min(closest, (agents[i].position - agents[robot].position).norm());
  }
  ++step;
  round_collisions += info.robot_human_collisions;
}

// The step's info, termination and reward, from the knot just settled.
StepResult Env::State::Outcome(const ScenarioSpec& sc, int robot) {
  const Vec2& goal = sc.agents[robot].goal;
  const double d_before = (previous[robot] - goal).norm();
  const double d_after = (agents[robot].position - goal).norm();
  info.round = round;
  info.step = step;
  info.goal_distance = d_after;
  info.reached_goal = d_after <= sc.goal_tolerance;
  info.round_collisions = round_collisions;
  bool scripts_done = any_scripted;
  for (int i = 0; i < sc.num_agents(); ++i) {
    HumanStatus& hs = info.humans[i];
    if (i == robot) {
      hs = HumanStatus{};
      continue;
    }
    const HumanModel& m = *models[i];
    hs.model = m.Name();
    hs.waiting = m.waiting();
    hs.finished = m.finished();
    hs.script_index = m.script_index();
    if (m.kinematic() && !m.finished()) scripts_done = false;
  }
  info.scripts_done = scripts_done;
  const int max_steps = sc.rounds[round].max_steps;
  info.step_limit = max_steps > 0 && step >= max_steps;

  StepResult result;
  result.observation = &obs;
  result.info = &info;
  result.terminated = info.reached_goal || (sc.collision_terminates && info.robot_human_collisions > 0);
  result.truncated = !result.terminated && (info.step_limit || (sc.end_when_scripts_done && scripts_done));
  const RewardSpec& w = sc.reward;
  result.reward = w.progress * (d_before - d_after) - w.time - w.collision * info.robot_human_collisions +
                  (info.reached_goal ? w.goal : 0.0);
  over = result.terminated || result.truncated;
  return result;
}

absl::StatusOr<StepResult> Env::Step(absl::Span<const double> action) {
  // Validate before touching anything: a refused action leaves the world as it was.
  if (absl::Status valid = ValidateAction(action); !valid.ok()) return valid;
  State& s = *state_;
  if (s.round < 0) return absl::FailedPreconditionError("Step before the first Reset");
  if (s.over) return absl::FailedPreconditionError("the episode is over (terminated or truncated); call Reset");

  const ScenarioSpec& sc = scenario_;
  const int robot = spec_.robot;
  const double h = sc.dt / sc.physics_substeps;
  s.BeginStep();
  const Vec2 command = s.ApplySafety(sc, robot, ClipToSpeed(action, sc.robot_max_speed(), &s.info.action_clipped));
  s.info.command = command;
  s.PlanKinematicHumans(sc, robot);
  s.DrawForceKicks(sc.dt);

  const double t0 = s.step * sc.dt;
  s.world.ClearContactDistances();
  for (int sub = 0; sub < sc.physics_substeps; ++sub) {
    s.SetSubStepVelocities(sc, robot, command, sub, h);
    s.world.Step(h);
    s.RecordContacts(sc, robot, t0 + (sub + 1) * h);
  }
  s.SettleKnot(sc, robot);
  FillObservation(sc, s.round, s.step, s.agents, &s.obs);
  return s.Outcome(sc, robot);
}

}  // namespace atom::env
