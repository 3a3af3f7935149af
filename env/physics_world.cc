#include "env/physics_world.h"

#include <box2d/box2d.h>

#include <cmath>
#include <limits>

namespace atom::env {
namespace {

constexpr int kVelocityIterations = 8;
constexpr int kPositionIterations = 3;
constexpr float kAgentDensity = 1.0f;

// Fixture user data: 0 for walls, agent index + 1 for agents.
int AgentOf(b2Fixture* fixture) { return static_cast<int>(fixture->GetUserData().pointer) - 1; }

b2Vec2 ToB2(const Vec2& v) { return b2Vec2(static_cast<float>(v.x()), static_cast<float>(v.y())); }

}  // namespace

class PhysicsWorld::Listener : public b2ContactListener {
 public:
  explicit Listener(PhysicsWorld* world) : world_(world) {}
  void BeginContact(b2Contact* contact) override { Update(contact, +1); }
  void EndContact(b2Contact* contact) override { Update(contact, -1); }
  // Called for every touching contact Box2D is about to solve, with the bodies where Box2D
  // has them at that moment: in a continuous-collision (TOI) sub-step that is the time of
  // impact, between two Steps' end positions.
  void PreSolve(b2Contact* contact, const b2Manifold*) override {
    const int a = AgentOf(contact->GetFixtureA());
    const int b = AgentOf(contact->GetFixtureB());
    if (a < 0 || b < 0) return;
    const b2Vec2 d =
        contact->GetFixtureA()->GetBody()->GetPosition() - contact->GetFixtureB()->GetBody()->GetPosition();
    const double distance = std::hypot(static_cast<double>(d.x), static_cast<double>(d.y));
    const int n = world_->num_agents_;
    double& closest = world_->contact_distances_[std::min(a, b) * n + std::max(a, b)];
    closest = std::min(closest, distance);
  }

 private:
  void Update(b2Contact* contact, int delta) {
    const int a = AgentOf(contact->GetFixtureA());
    const int b = AgentOf(contact->GetFixtureB());
    const int n = world_->num_agents_;
    if (a >= 0 && b >= 0) {
      world_->pair_contacts_[a * n + b] += delta;
      world_->pair_contacts_[b * n + a] += delta;
    } else if (a >= 0) {
      world_->wall_contacts_[a] += delta;
    } else if (b >= 0) {
      world_->wall_contacts_[b] += delta;
    }
  }
  PhysicsWorld* world_;
};

PhysicsWorld::PhysicsWorld(const ScenarioSpec& spec) : listener_(std::make_unique<Listener>(this)) {
  for (const WallSpec& w : spec.walls) {
    WallShape shape;
    if (const auto* poly = std::get_if<Polygon>(&w.shape)) {
      shape.is_polygon = true;
      shape.vertices = poly->vertices;
    } else {
      const Segment& s = std::get<Segment>(w.shape);
      shape.vertices = {s.a, s.b};
    }
    walls_.push_back(std::move(shape));
  }
  if (spec.bounds.solid) {
    const Vec2 a = spec.bounds.min, c = spec.bounds.max;
    const Vec2 b(c.x(), a.y()), d(a.x(), c.y());
    for (const auto& [p, q] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, d}, std::pair{d, a}}) {
      walls_.push_back(WallShape{false, {p, q}});
    }
  }
  for (const AgentSpec& a : spec.agents) radii_.push_back(a.radius);
  num_agents_ = static_cast<int>(radii_.size());
  pair_contacts_.assign(num_agents_ * num_agents_, 0);
  wall_contacts_.assign(num_agents_, 0);
  contact_distances_.assign(num_agents_ * num_agents_, std::numeric_limits<double>::infinity());
}

PhysicsWorld::~PhysicsWorld() = default;

void PhysicsWorld::Build(absl::Span<const Vec2> positions, absl::Span<const BodyMode> modes) {
  world_.reset();
  bodies_.clear();
  std::fill(pair_contacts_.begin(), pair_contacts_.end(), 0);
  std::fill(wall_contacts_.begin(), wall_contacts_.end(), 0);

  world_.emplace(b2Vec2(0.0f, 0.0f));
  world_->SetAllowSleeping(false);
  world_->SetContactListener(listener_.get());

  b2BodyDef ground_def;
  ground_def.type = b2_staticBody;
  b2Body* ground = world_->CreateBody(&ground_def);
  for (const WallShape& w : walls_) {
    b2FixtureDef fd;
    fd.friction = 0.0f;
    fd.restitution = 0.0f;
    fd.userData.pointer = 0;
    if (w.is_polygon) {
      b2Vec2 v[b2_maxPolygonVertices];
      const int n = static_cast<int>(w.vertices.size());
      for (int i = 0; i < n; ++i) v[i] = ToB2(w.vertices[i]);
      b2PolygonShape shape;
      shape.Set(v, n);
      fd.shape = &shape;
      ground->CreateFixture(&fd);
    } else {
      b2EdgeShape shape;
      shape.SetTwoSided(ToB2(w.vertices[0]), ToB2(w.vertices[1]));
      fd.shape = &shape;
      ground->CreateFixture(&fd);
    }
  }

  for (int i = 0; i < num_agents_; ++i) {
    b2BodyDef def;
    def.type = modes[i] == BodyMode::kKinematic ? b2_kinematicBody : b2_dynamicBody;
    def.position = ToB2(positions[i]);
    def.fixedRotation = true;
    def.bullet = modes[i] == BodyMode::kDynamic;
    def.allowSleep = false;
    b2Body* body = world_->CreateBody(&def);
    b2CircleShape circle;
    circle.m_radius = static_cast<float>(radii_[i]);
    b2FixtureDef fd;
    fd.shape = &circle;
    fd.density = kAgentDensity;
    fd.friction = 0.0f;
    fd.restitution = 0.0f;
    fd.userData.pointer = static_cast<uintptr_t>(i + 1);
    body->CreateFixture(&fd);
    bodies_.push_back(body);
  }
}

void PhysicsWorld::SetVelocity(int agent, const Vec2& velocity) { bodies_[agent]->SetLinearVelocity(ToB2(velocity)); }

void PhysicsWorld::SetPosition(int agent, const Vec2& position) { bodies_[agent]->SetTransform(ToB2(position), 0.0f); }

Vec2 PhysicsWorld::Position(int agent) const {
  const b2Vec2& p = bodies_[agent]->GetPosition();
  return Vec2(p.x, p.y);
}

Vec2 PhysicsWorld::Velocity(int agent) const {
  const b2Vec2& v = bodies_[agent]->GetLinearVelocity();
  return Vec2(v.x, v.y);
}

void PhysicsWorld::ClearContactDistances() {
  std::fill(contact_distances_.begin(), contact_distances_.end(), std::numeric_limits<double>::infinity());
}

void PhysicsWorld::Step(double h) { world_->Step(static_cast<float>(h), kVelocityIterations, kPositionIterations); }

}  // namespace atom::env
