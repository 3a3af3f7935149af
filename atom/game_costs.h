// The human's internal model: a general-sum dynamic game. Player i's cost over the horizon
//
//   J_i = Σ_{k=1..T} ℓ_i(x_k, k) + Σ_{k=0..T-1} ℓ^u_i(x_k, u_k)
//
// with x_0 the observed joint state (not costed), knot k at time t + k·dt, and
//
//   goal       w_g·ω_k·φ(D_i(p_i))         ω_k = k/T (time-weighted, the authors' 0.1·k at T = 10) or 1;
//                                          D_i = ‖p_i − g_i‖, or with walls the shortest-path length
//                                          around them (atom/navigation.h, route_around_obstacles)
//                                          φ(r) = ½r² (quadratic) or √(r² + ε²) − ε (distance:
//                                          a pull of constant strength w_g, the robust choice)
//   speed      w_v·h(‖v_i‖ − v_max,i)       (v_i = u_i for a single integrator, the state velocity
//                                          for a double integrator, |s| for a unicycle)
//   proximity  w_s·h(d_i − ‖p_i − p_j‖)     for every other agent j
//   obstacle   w_o·h(c_i − sd(p_i))         sd = signed distance to the nearest wall,
//                                          c_i = radius_i + obstacle_margin
//   control    ½·w_c·‖u_i‖²
//
// h is the one-sided quadratic ½·max(0, s)² of ilqgames and the authors' code, made C² by a
// cubic blend of width δ = activation_smoothing centred on the threshold:
//   h(s) = 0 (s ≤ −δ/2),   (s + δ/2)³/(6δ) (|s| < δ/2),   ½s² + δ²/24 (s ≥ δ/2),
// so beyond δ/2 its gradient is exactly s (θ keeps its meaning); δ = 0 gives ½max(0, s)².
// Why: the plain form has a Hessian jump at its threshold, and equilibria often sit exactly on
// one (an agent at its speed limit, two agents at the preferred distance); the LQ models on the
// two sides then disagree and the iteration cycles (measured: double-integrator feedback games
// on `corridor` cycled between steps of 1.6 mm and 8.6 cm for 2000 iterations).
//
// θ = [v_max,0, d_0, v_max,1, d_1, ...]: one [speed limit, preferred distance] pair per agent,
// robot included (the human's belief about the robot). θ is an argument of every call, not
// state of this object, so one GameCosts serves every sigma point of the UKF.
//
// Quadraticisation. Q_i = ∂²ℓ_i/∂x² over the *joint* state (the proximity term couples agents),
// q_i = ∂ℓ_i/∂x; R_i = ∂²ℓ^u_i/∂u_i², r_i = ∂ℓ^u_i/∂u_i (no player has a cost on another's
// control). HessianMode::kGaussNewton drops the negative curvature of the distance terms
// (proximity, speed below its limit never contributes, obstacle curvature always dropped), which
// keeps every Q_i ⪰ 0; kExact keeps the proximity curvature (used to compare with ilqgames).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "atom/dynamics.h"
#include "atom/navigation.h"
#include "atom/types.h"

namespace atom {

enum class GoalCostShape : std::uint8_t { kQuadratic = 0, kDistance = 1 };
enum class HessianMode : std::uint8_t { kGaussNewton = 0, kExact = 1 };

// Defaults: the authors' weights (docs/authors-code.md §1.4) except the speed weight, 10× theirs.
// With their quadratic goal the pull on the first control grows with the distance to the goal
// (measured: 7 m/s against v_max = 0.6 with a goal 60 m away), so v_max loses its meaning and
// cannot be identified; the distance-shaped goal pulls with constant strength (≤ Σ_k w_g·ω_k ≈
// 5.5·w_g on u_0), and w_v = 10⁴ keeps the overshoot of v_max below 0.03 m/s.
// AuthorsGameCostParams() gives their exact model.
struct GameWeights {
  double goal = 50.0;        // w_g
  double control = 10.0;     // w_c
  double speed = 1e4;        // w_v (authors: 1000)
  double proximity = 600.0;  // w_s
  double obstacle = 1500.0;  // w_o
};

struct GameCostParams {
  GameWeights weights;
  GoalCostShape goal_shape = GoalCostShape::kDistance;  // authors: kQuadratic
  double goal_epsilon = 0.2;                            // m, smoothing of the distance-shaped goal near the goal
  bool goal_time_weighted = true;                       // ω_k = k/T
  double obstacle_margin = 0.1;                         // m, added to the agent radius
  double activation_smoothing = 0.1;   // δ of h, in the unit of each violation (m/s or m); 0 = exact hinge
  bool route_around_obstacles = true;  // goal distance around the walls (navigation.h) instead of straight
  HessianMode hessian = HessianMode::kGaussNewton;
};

// The authors' game: quadratic time-weighted goal, speed weight 1000, plain hinges. With feedback
// Nash the equilibrium reached depends on `hessian` (the feedback gains come from the Hessians):
// on `exchange` Gauss–Newton and exact Hessians can end on opposite passing sides (measured: single
// integrator from continued velocities; also the project's costs with a double integrator from
// zero controls), though not always (double integrator from zero controls: the same side).
GameCostParams AuthorsGameCostParams();

// Everything that defines one game except θ and the initial state.
struct GameSpec {
  std::vector<DynamicsKind> dynamics;  // per agent
  std::vector<Vec2> goals;             // per agent
  std::vector<double> radii;           // per agent (obstacle clearance)
  ObstacleMap obstacles;
  double dt = 1.0;
  int horizon = 10;  // T: knots 0..T
  GameCostParams costs;

  int num_agents() const { return static_cast<int>(dynamics.size()); }
};

absl::Status ValidateGameSpec(const GameSpec& spec);
// θ must have 2N finite entries; v_max > 0 and d >= 0 are not required here (the UKF keeps
// them physical), but NaN/Inf are rejected.
absl::Status ValidateTheta(const GameSpec& spec, const Eigen::VectorXd& theta);

inline double ThetaSpeed(const Eigen::VectorXd& theta, int agent) { return theta[2 * agent]; }
inline double ThetaDistance(const Eigen::VectorXd& theta, int agent) { return theta[2 * agent + 1]; }

class GameCosts {
 public:
  GameCosts(const GameSpec& spec, const JointDynamics& dynamics);

  // ℓ_i(x_k, k), k = 1..T.
  double StateCost(int player, int k, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::VectorXd& theta) const;
  // ℓ^u_i(x_k, u_k), k = 0..T-1 (depends on u_i only).
  double ControlCost(int player, const Eigen::Ref<const Eigen::VectorXd>& u, const Eigen::VectorXd& theta) const;

  // Adds ∂ℓ_i/∂x into q and (if Q != nullptr) ∂²ℓ_i/∂x² into Q. Q (n×n) and q (n) must be
  // sized by the caller; they are accumulated into, not overwritten.
  void AddStateDerivatives(int player, int k, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::VectorXd& theta,
                           Eigen::MatrixXd* Q, Eigen::Ref<Eigen::VectorXd> q) const;
  // Overwrites r (2) and, if R != nullptr, R (2×2) with the derivatives of ℓ^u_i w.r.t. u_i.
  void ControlDerivatives(int player, const Eigen::Ref<const Eigen::VectorXd>& u, const Eigen::VectorXd& theta,
                          Eigen::Matrix2d* R, Eigen::Vector2d* r) const;

  // Total cost of each player along a trajectory: states n×(T+1), controls M×T.
  void TrajectoryCosts(const Eigen::MatrixXd& states, const Eigen::MatrixXd& controls, const Eigen::VectorXd& theta,
                       Eigen::Ref<Eigen::VectorXd> costs) const;

  const GameSpec& spec() const { return spec_; }

 private:
  double GoalWeight(int k) const;
  ShortestPathField::Query GoalDistance(int agent, const Vec2& p) const;

  const GameSpec& spec_;
  const JointDynamics& dynamics_;
  std::vector<ShortestPathField> routes_;  // per agent, when routing around obstacles
};

}  // namespace atom
