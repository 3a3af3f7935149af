// The Box2D 2.4 side of the environment: static walls, one circle body per agent, contact
// bookkeeping. Plain C++ over Box2D; the Env (env/env.cc) decides velocities.
//
// Bodies: the robot and force-driven humans are dynamic *bullets* (continuous collision
// against every other body, so no tunnelling at any speed Box2D accepts); scripted humans are
// kinematic (they follow the velocity they are given; nothing pushes them). Walls are static
// polygons and two-sided edges; solid map bounds are four edges. Friction and restitution are
// 0: agents slide along walls. Sleeping is off. Box2D computes in float; positions are
// converted to double at this boundary.
//
// Build() destroys and recreates the b2World (in place), so that an episode does not depend on what
// happened before it (Box2D's broad-phase and contact ordering depend on history).
#pragma once

#include <algorithm>
#include <memory>
#include <optional>
#include <vector>

#include <box2d/b2_world.h>

#include "absl/types/span.h"
#include "atom/types.h"
#include "env/scenario.h"

class b2Body;

namespace atom::env {

class PhysicsWorld {
 public:
  enum class BodyMode { kKinematic, kDynamic };

  explicit PhysicsWorld(const ScenarioSpec& spec);
  ~PhysicsWorld();
  PhysicsWorld(const PhysicsWorld&) = delete;
  PhysicsWorld& operator=(const PhysicsWorld&) = delete;

  // A fresh world with the walls and one body per agent at `positions`.
  void Build(absl::Span<const Vec2> positions, absl::Span<const BodyMode> modes);

  void SetVelocity(int agent, const Vec2& velocity);
  // Teleports (used to place kinematic bodies exactly on their scripted point).
  void SetPosition(int agent, const Vec2& position);
  Vec2 Position(int agent) const;
  Vec2 Velocity(int agent) const;

  // One Box2D step of h seconds (8 velocity, 3 position iterations).
  void Step(double h);

  // Box2D reports the circles of agents a and b touching (after the last Step).
  bool Touching(int a, int b) const { return pair_contacts_[a * num_agents_ + b] > 0; }
  bool TouchingWall(int agent) const { return wall_contacts_[agent] > 0; }
  // The smallest centre distance of agents a and b at which Box2D solved a contact between
  // them since ClearContactDistances() (+inf if none): with continuous collision this is the
  // distance at the time of impact, which no Step's end position shows.
  double ContactDistance(int a, int b) const {
    return contact_distances_[std::min(a, b) * num_agents_ + std::max(a, b)];
  }
  void ClearContactDistances();
  int num_agents() const { return num_agents_; }

 private:
  class Listener;

  struct WallShape {
    bool is_polygon = false;
    std::vector<Vec2> vertices;  // polygon (CCW) or the segment's two end points
  };

  std::vector<WallShape> walls_;
  std::vector<double> radii_;
  int num_agents_ = 0;
  std::unique_ptr<Listener> listener_;
  // Constructed in place at every Build: b2World holds Box2D's 100 KB stack allocator, and
  // allocating it per reset made the C library return and re-fault that memory each time.
  std::optional<b2World> world_;
  std::vector<b2Body*> bodies_;
  std::vector<int> pair_contacts_;         // N×N, symmetric
  std::vector<int> wall_contacts_;         // N
  std::vector<double> contact_distances_;  // N×N, entry [min(a,b)·N + max(a,b)]
};

}  // namespace atom::env
