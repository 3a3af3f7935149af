// The Helbing & Molnár (1995) social force model, matching svenkreiss/socialforce 0.2.3
// (oracle: golden/socialforce_hm1995_golden.json), plus a pedestrian–obstacle repulsion.
//
// Every agent a has position r_a, velocity v_a, goal g_a and preferred speed v0_a.
//   e_a   = (g_a − r_a)/|g_a − r_a|                     desired direction (0 at the goal)
//   F0_a  = (v0_a·e_a − v_a)/τ                           relaxation to the desired velocity
// Pedestrian–pedestrian (b ≠ a), with r = r_ab = r_a − r_b, s = |v_b|·Δt_b, e = e_b:
//   2b(r) = sqrt((|r| + |r − s·e|)² − s²)               semi-minor axis of the ellipse through
//                                                        r_a with foci r_b and r_b + s·e_b
//   V(b)  = V0·exp(−b/σ)
//   f_ab  = −∇_r V(b(r)) = (V/σ)·∇_r b,
//   ∇_r b = (|r| + |r − s·e|)·(r̂ + (r − s·e)^) / (4b)   (hats: unit vectors; 0 for a 0 vector)
//   The radicand is clamped at 1e-8 as in socialforce; where the clamp is active ∇b = 0.
//   w_ab  = 1 if e_a·(r_b − r_a) > |r_b − r_a|·cos(φ) (b inside a's field of view 2φ), else c
//   (socialforce 0.2.3 tests the direction to b, not the force direction: the two differ once
//   the agents have passed each other, and only this one reproduces the golden simulations)
// Pedestrian–obstacle, for every polygon and every segment B of the ObstacleMap separately
// (socialforce sums one closest point per boundary), d = signed distance to B (geometry.h):
//   U(d) = U0·exp(−d/R),  f_aB = −∇U = (U0/R)·exp(−d/R)·∇d   (∇d: unit, away from B)
// Total: F_a = F0_a + Σ_b w_ab·f_ab + Σ_B f_aB   (an acceleration: unit mass).
//
// Integration (socialforce's LeapfrogIntegrator), substep h = dt/substeps, F from the state
// at the start of the substep, a_prev = the agent's stored acceleration (0 for a new agent):
//   r ← r + v·h + ½·F·h²;  v ← cap(v + ½·(a_prev + F)·h);  a_prev ← F
//   cap(v) = v·(v_max/|v|) if |v| > v_max, v_max = max_speed_multiplier·v0_a.
// socialforce takes v0_a = the agent's initial speed; here it is the explicit preferred_speed.
//
// Index conventions: agents are indexed in the order of the span; pair quantities are
// "on a (row) from b (column)", as in the golden file.
//
// Thread-safety: every const member function is thread-safe (no shared mutable state). The
// non-const Step overload uses a workspace owned by the model: one model per thread for it.
#pragma once

#include <vector>

#include "absl/status/status.h"
#include "absl/types/span.h"
#include "atom/types.h"

namespace atom {

// Defaults are socialforce 0.2.3's (and the golden file's), except the two obstacle constants
// which are socialforce's PedSpacePotential defaults (u0 = 10, r = 0.2), and arrival_radius
// which socialforce does not have (0 = off, socialforce's behaviour).
struct SocialForceParams {
  double v0 = 2.1;                    // ped–ped potential strength V0, m²/s²
  double sigma = 0.3;                 // ped–ped potential range σ, m
  double lookahead_time = 0.4;        // Δt_b in b (socialforce's delta_t_step), s
  double tau = 0.5;                   // relaxation time τ, s
  double field_of_view_deg = 200.0;   // full field-of-view angle 2φ, degrees
  double out_of_view_factor = 0.5;    // c: weight of forces from agents outside the field of view
  double max_speed_multiplier = 1.3;  // speed cap = multiplier × preferred speed
  double obstacle_u0 = 10.0;          // U0, m²/s²
  double obstacle_r = 0.2;            // R, m
  // If > 0, the desired speed falls linearly to 0 inside this distance of the goal, so agents
  // stop at their goal instead of oscillating around it.
  double arrival_radius = 0.0;
};

struct SocialForceAgent {
  Vec2 position = Vec2::Zero();
  Vec2 velocity = Vec2::Zero();
  Vec2 goal = Vec2::Zero();
  double preferred_speed = 1.0;  // v0_a, m/s (≥ 0)
  // Leapfrog memory: the acceleration of the last substep. Zero for a fresh agent; Step
  // updates it. Keep it across Step calls to continue one simulation exactly.
  Vec2 acceleration = Vec2::Zero();
  // false: the agent exerts forces on the others (as an ordinary agent b, with its goal giving
  // e_b) but is not driven by the model; Step moves it at its constant velocity (a robot, or
  // an agent scripted from outside). Its acceleration is left at zero.
  bool reactive = true;
};

// InvalidArgument naming the first parameter out of range (SocialForceModel's constructor
// throws std::invalid_argument with the same message: validate user input with this first).
absl::Status ValidateSocialForceParams(const SocialForceParams& params);

// One ordered pair (force on a from b).
struct PedPedInteraction {
  double b = 0.0;             // semi-minor axis b_ab, m
  double potential = 0.0;     // V_ab
  Vec2 force = Vec2::Zero();  // f_ab = −∇_{r_ab} V, before the field-of-view weight
};

class SocialForceModel {
 public:
  explicit SocialForceModel(const SocialForceParams& params = {});

  const SocialForceParams& params() const { return params_; }

  // e_a: unit vector towards the goal, 0 if the agent is at its goal.
  static Vec2 DesiredDirection(const SocialForceAgent& agent);

  // The ped–ped quantities of the pair (a, b); a and b must be different agents.
  PedPedInteraction Interaction(const SocialForceAgent& a, const SocialForceAgent& b) const;
  // w_ab for an agent a with desired direction e_a and to_other = r_b − r_a.
  double FieldOfViewWeight(const Vec2& desired_direction, const Vec2& to_other) const;

  // Σ_B U(d_B) and its force −∇ Σ_B U at point p (0 for an empty map).
  double ObstaclePotential(const Vec2& p, const ObstacleMap& obstacles) const;
  Vec2 ObstacleForce(const Vec2& p, const ObstacleMap& obstacles) const;

  // F_a of the one agent agents[index] (0 if it is not reactive).
  Vec2 Acceleration(absl::Span<const SocialForceAgent> agents, size_t index, const ObstacleMap& obstacles) const;
  // out[a] = F_a for every agent (non-reactive agents get 0). out.size() == agents.size().
  void Accelerations(absl::Span<const SocialForceAgent> agents, const ObstacleMap& obstacles,
                     absl::Span<Vec2> out) const;

  // Advances all agents by dt seconds in `substeps` leapfrog substeps (dt > 0, substeps ≥ 1).
  // scratch.size() >= agents.size(); no allocation, thread-safe.
  void Step(absl::Span<SocialForceAgent> agents, const ObstacleMap& obstacles, double dt, int substeps,
            absl::Span<Vec2> scratch) const;
  // The same with a workspace owned by the model (allocates only when the agent count grows).
  void Step(absl::Span<SocialForceAgent> agents, const ObstacleMap& obstacles, double dt, int substeps);

 private:
  SocialForceParams params_;
  double cos_phi_;
  std::vector<Vec2> workspace_;
};

}  // namespace atom
