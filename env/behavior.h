// Human behaviour models: how each human moves during one round. One model object per human
// per round holds that round's state; the ScenarioSpec's params describe it.
//
// Two ways of driving a Box2D body (the world code, env/env.cc, does the driving):
//  - kinematic models (scripted_path, doorway) decide at knot k where the human is at knot
//    k+1 (PlanStep). The human is a Box2D *kinematic* body whose velocity is set every substep
//    so that it arrives at that point exactly; it is snapped there at the end of the step and
//    its reported position is the script's double-precision point. The script is the ground
//    truth: nothing pushes a scripted human (not the robot, not walls), and it pushes the
//    robot out of its way (kinematic bodies have infinite mass), as a person walking a fixed
//    route would.
//  - force models (social_force) are *dynamic* bodies: every substep the model's acceleration
//    updates the body's velocity (semi-implicit Euler, capped at the model's maximum speed)
//    and Box2D integrates it, so walls and other agents stop them.
//
// Doorway yield rule (replacing the authors' manual `/moving` toggle). The human follows the
// same scripted path as scripted_path but may hold before the door. At the start of every
// control step, while it has not committed:
//   next      = its next scripted point; the next point "approaches" the door when
//               distance(next, door box) < wait_distance;
//   passed    = the robot's centre lies beyond the door's far face along the human's
//               start→goal direction u by more than the robot's radius:
//               (p_r − c)·u > h_u + r_r, c = door centre, h_u = door half-extent along u;
//   robot ETA = distance(p_r, door) / (v_r · unit vector from p_r to the closest door point);
//               0 inside the door, +∞ if the robot is not closing in;
//   human ETA = dt × number of scripted steps until its scripted point comes within its
//               radius of the door (+∞ if never);
//   yield     = not passed and (conservative, or cooperative and robot ETA < human ETA);
//               aggressive never yields.
// If the next point approaches and yield holds, the human holds at its current point for the
// step (velocity 0, the script does not advance: the round's script is delayed, as in the
// authors' toggle). Otherwise it advances, and advancing onto an approaching point commits it:
// it never yields again in the round. With max_wait_steps > 0 it commits after that many
// held steps. So the human waits at its last scripted point farther than wait_distance from
// the door, and resumes on the first step at which the yield condition is false (conservative:
// the robot has passed; cooperative: the robot has passed, stopped, turned away, or become
// slower to the door than the human).
#pragma once

#include <memory>
#include <string_view>
#include <vector>

#include "absl/types/span.h"
#include "atom/social_force.h"
#include "atom/types.h"
#include "env/random.h"
#include "env/scenario.h"
#include "env/scripted_path.h"

namespace atom::env {

// What a behaviour sees at knot k (before the step k → k+1).
struct BehaviorContext {
  absl::Span<const AgentState> agents;  // every agent at knot k; velocity = mean of the last step
  absl::Span<const double> radii;
  int robot = 0;
  int self = 0;
  int step = 0;
  double dt = 1.0;
  Rng* rng = nullptr;
};

// The force hook of a human that is a dynamic body (not kinematic): every sub-step the env
// integrates v += Acceleration·h (plus one noise kick per control step) and caps |v| at max_speed.
class ForceDrivenMotion {
 public:
  virtual ~ForceDrivenMotion() = default;
  virtual double preferred_speed() const = 0;
  virtual double max_speed() const = 0;
  virtual double noise_std() const = 0;  // m per control step
  // F_self from every agent's state (only agents[self] need be marked reactive; the others are
  // treated as obstacles that move at their velocity). scratch.size() >= agents.size().
  virtual Vec2 Acceleration(absl::Span<const SocialForceAgent> agents, int self, const ObstacleMap& obstacles,
                            absl::Span<Vec2> scratch) const = 0;
};

class HumanModel {
 public:
  virtual ~HumanModel() = default;
  // The proto's model name: "scripted_path", "doorway", "social_force".
  virtual std::string_view Name() const = 0;
  virtual bool kinematic() const = 0;
  // Velocity reported at knot 0.
  virtual Vec2 InitialVelocity() const = 0;
  // Kinematic models: the position at knot k+1 (consumes noise from ctx.rng if enabled).
  virtual Vec2 PlanStep(const BehaviorContext& ctx) = 0;
  // true once the script (including its waiting steps) is exhausted; always true for force
  // models, which never hold a round open.
  virtual bool finished() const = 0;
  // true if the human held its position to yield during the last step.
  virtual bool waiting() const { return false; }
  // Index of the current scripted point (-1 for force models).
  virtual int script_index() const { return -1; }
  // The round's scripted points (empty for force models).
  virtual const Path2& script() const;
  // Models that are not kinematic move by this hook; null for kinematic ones.
  virtual const ForceDrivenMotion* force() const { return nullptr; }
};

class ScriptedHuman : public HumanModel {
 public:
  ScriptedHuman(const AgentSpec& agent, const ScriptedPathParams& params, double noise_std, double dt);

  std::string_view Name() const override { return "scripted_path"; }
  bool kinematic() const override { return true; }
  Vec2 InitialVelocity() const override;
  Vec2 PlanStep(const BehaviorContext& ctx) override;
  bool finished() const override { return index_ + 1 >= static_cast<int>(trajectory_.points.size()); }
  int script_index() const override { return index_; }
  const Path2& script() const override { return trajectory_.points; }
  int moving_steps() const { return trajectory_.moving_steps; }

 protected:
  // The scripted point `index` plus this step's noise.
  Vec2 Emit(int index, const BehaviorContext& ctx) const;

  ScriptedTrajectory trajectory_;
  double noise_std_ = 0.0;
  double dt_ = 1.0;
  int index_ = 0;
};

class DoorwayHuman : public ScriptedHuman {
 public:
  DoorwayHuman(const AgentSpec& agent, const DoorwayParams& params, double noise_std, double dt);

  std::string_view Name() const override { return "doorway"; }
  Vec2 PlanStep(const BehaviorContext& ctx) override;
  bool waiting() const override { return waiting_; }
  bool committed() const { return committed_; }
  int steps_waited() const { return steps_waited_; }

  // The yield condition for the current state (exposed for tests).
  bool ShouldYield(const BehaviorContext& ctx) const;
  bool RobotHasPassed(const Vec2& robot_position, double robot_radius) const;
  double RobotEta(const Vec2& robot_position, const Vec2& robot_velocity) const;
  double HumanEta(double human_radius) const;

 private:
  DoorwayParams params_;
  Vec2 direction_ = Vec2::UnitX();  // unit start→goal
  double half_extent_ = 0.0;        // door half-extent along direction_
  bool committed_ = false;
  bool waiting_ = false;
  int steps_waited_ = 0;
};

class SocialForceHuman : public HumanModel, public ForceDrivenMotion {
 public:
  SocialForceHuman(const AgentSpec& agent, const SocialForceBehaviorParams& params, double noise_std, double dt);

  std::string_view Name() const override { return "social_force"; }
  bool kinematic() const override { return false; }
  Vec2 InitialVelocity() const override { return initial_velocity_; }
  Vec2 PlanStep(const BehaviorContext& ctx) override;  // returns the current position (unused)
  bool finished() const override { return true; }
  const ForceDrivenMotion* force() const override { return this; }

  double preferred_speed() const override { return params_.preferred_speed; }
  double max_speed() const override { return params_.preferred_speed * params_.max_speed_multiplier; }
  double noise_std() const override { return noise_std_; }
  Vec2 Acceleration(absl::Span<const SocialForceAgent> agents, int self, const ObstacleMap& obstacles,
                    absl::Span<Vec2> scratch) const override;

 private:
  SocialForceBehaviorParams params_;
  SocialForceModel model_;
  Vec2 initial_velocity_ = Vec2::Zero();
  double noise_std_ = 0.0;
};

// The model for one human in one round.
std::unique_ptr<HumanModel> MakeHumanModel(const AgentSpec& agent, const HumanBehaviorSpec& behavior, double dt);

}  // namespace atom::env
