// Iterative linear-quadratic game solver (Fridovich-Keil et al., ICRA 2020, "ilqgames").
//
// Operating point z̄ = (x̄_{0..T}, ū_{0..T-1}); one iteration:
//   1. linearise the dynamics along z̄ (A_k, B_k; once for linear models) and quadraticise every
//      player's cost (Q_{i,k}, q_{i,k} on x_{k+1}; R_{i,k}, r_{i,k} on u_{i,k});
//   2. solve the LQ game for δu_{i,k} = −P_{i,k} δx_k − α_{i,k} (feedback Nash, or open-loop Nash
//      returned as a feed-forward step);
//   3. the full step δz* is the LQ solution's trajectory from δx_0 = 0; if max_k ‖δx*_k‖∞ is below
//      `tolerance` the operating point is a fixed point: converged;
//   4. step along the roll-out of the true dynamics u_k = ū_k − P_k(x_k − x̄_k) − η α_k with
//      η = min(1, Δ / ‖δx*‖∞): a trust region Δ on the largest state change.
//
// Globalisation: an adaptive trust region, not a merit line search or a ratio test. Armijo on
// ilqgames' merit (½Σ‖∂ℓ_i/∂u_i‖² + ‖∂ℓ_i/∂x‖², costates dropped) stalls because that merit is
// not zero at an equilibrium (docs/solver-notes.md); Armijo on the Nash stationarity
// residual ½Σ‖g‖² (below), Deuflhard's natural monotonicity test, and a classical ratio update
// on the merit ‖δx*‖∞ (achieved over predicted decrease η‖δx*‖∞, with or without rejection)
// fail on most cold starts, because the LQ step is a Newton step for none of them (Gauss–Newton
// cost Hessians; feedback gains held fixed). Bounded steps nevertheless converge. Rule:
//   Δ ← Δ/2 (and ≤ ½‖δx*_prev‖∞) when a step points back against the previous one (cosine < −½:
//   an overshoot), Δ ← 2Δ otherwise, within [min_trust_region, C];
//   after kStallIterations without a step 10% shorter than the best since the last such event
//   (a limit cycle), C ← C/2 — back to `trust_region` once below max(tolerance, min_trust_region)
//   — and Δ ← C.
// C starts at `trust_region`. The sawtooth on C tries every scale in turn: a cycle of full steps
// needs a smaller ceiling, a radius collapsed by reversals needs to grow back (a C that only
// halves froze the solve for good). Measured in tests/atom/solver_convergence_matrix_test.cc.
// A solve that runs out of budget returns the iterate whose LQ step was the shortest (the
// closest to a fixed point), with status kMaxIterations. Convergence is judged on ‖δx*‖∞
// (metres, m/s); the first-order residual is reported with the solution.
// Regularisation. The feedback LQ solver shifts indefinite or near-singular stage systems
// (atom/lq_game.h) instead of failing. With exact Hessians and open-loop Nash each player's own
// diagonal state block of Q_i is projected onto the PSD cone, which makes every player's LQ
// subproblem convex (the agents' dynamics are decoupled); open-loop fixed points do not depend
// on the Hessians, so the equilibria are unchanged. Feedback equilibria do depend on them (the
// gains): Gauss–Newton and exact Hessians can reach different feedback equilibria.
//
// Residual. Nash stationarity with the other players' feedback gains P_j (P = 0 open-loop):
//   λ_{i,T} = ∂ℓ_i/∂x_T,   λ_{i,k} = ∂ℓ_i/∂x_k + (A_k − Σ_{j≠i} B_{j,k} P_{j,k})ᵀ λ_{i,k+1},
//   g_{i,k} = ∂ℓ^u_i/∂u_{i,k} + B_{i,k}ᵀ λ_{i,k+1};   backward induction through the LQ recursion
// shows α ≡ 0 ⇔ g ≡ 0, so max|g| is zero exactly at the solver's fixed points.
//
// Budgets. `max_iterations` and `max_time_s` (this solve's wall time) are the solver's own; an
// optional Interrupt (atom/interrupt.h) adds an absolute deadline and a cancellation poll shared
// by every solve of one call. All are checked between iterations, so a solve ends within one
// iteration of its budget, with the best iterate. max_time_s is checked from the second
// iteration on (a solve within its own budget always performs one LQ step) and ends the solve
// with kMaxTime; the Interrupt before every iteration, the first included: its deadline ends the
// solve with kMaxTime, its cancellation with kCancelled. Stopped before the first LQ step, the
// solution is the roll-out of the initial controls, its residual the stationarity residual there
// without feedback gains (no LQ game has been solved yet).
//
// All workspaces are sized in the constructor: Solve() performs no heap allocation.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "atom/dynamics.h"
#include "atom/game_costs.h"
#include "atom/interrupt.h"
#include "atom/lq_game.h"
#include "atom/solve_status.h"

namespace atom {

enum class NashKind : std::uint8_t { kFeedback = 0, kOpenLoop = 1 };
std::string_view NashKindName(NashKind kind);

struct IlqSolverParams {
  NashKind nash = NashKind::kOpenLoop;  // the paper's; kFeedback is the authors' code
  int max_iterations = 200;
  double max_time_s = 0.0;         // wall-time budget per Solve; 0 = none
  double tolerance = 1e-4;         // converged when the full step moves no state entry by more (m, m/s)
  double trust_region = 1.0;       // initial and largest Δ: state change (∞-norm) a step may make
  double min_trust_region = 1e-6;  // Δ is never halved below this
};

struct IterationRecord {
  int iteration = 0;
  double step_norm = 0.0;     // ‖δx*‖∞ of the full LQ step
  double trust_region = 0.0;  // Δ used for this step
  double step_size = 0.0;     // η taken (0 on the converged iteration)
};

struct GameSolution {
  Eigen::MatrixXd states;    // n × (T+1); column k = joint state at knot k (column 0 = x_0)
  Eigen::MatrixXd controls;  // M × T;     column k = joint control over [t_k, t_{k+1})
  Eigen::VectorXd costs;     // J_i per player at the returned trajectory
  SolveStatus status = SolveStatus::kMaxIterations;
  int iterations = 0;      // LQ solves performed
  double residual = 0.0;   // max |g| (Nash stationarity) at the returned trajectory
  double step_norm = 0.0;  // ‖δx*‖∞ of the last LQ step: how far from the fixed point
  double solve_time_s = 0.0;
  std::string message;  // what failed, for kNumericalFailure
  std::vector<IterationRecord> log;

  bool converged() const { return status == SolveStatus::kConverged; }
};

class IlqGameSolver {
 public:
  static absl::StatusOr<std::unique_ptr<IlqGameSolver>> Create(GameSpec spec, IlqSolverParams params);

  // Solves from joint state x0 with parameters θ, starting the iteration at the roll-out of
  // `initial_controls` (M×T). Returns a reference to this solver's solution buffer, valid until
  // the next Solve. Invalid sizes or non-finite inputs give kNumericalFailure with a message.
  // `interrupt` (optional, may be shared with other threads' solves): see "Budgets" above.
  const GameSolution& Solve(const Eigen::VectorXd& x0, const Eigen::VectorXd& theta,
                            const Eigen::MatrixXd& initial_controls, const Interrupt* interrupt = nullptr);

  // Joint state and cold-start controls (continue the observed velocities) from observations.
  void JointState(const std::vector<AgentState>& agents, Eigen::VectorXd* x) const;
  void ColdStartControls(const std::vector<AgentState>& agents, Eigen::MatrixXd* controls) const;
  // Warm start: the previous solution's controls advanced by `steps` knots, the tail padded by
  // holding the last control (single integrator) or zero acceleration (others).
  void ShiftedControls(const Eigen::MatrixXd& previous, int steps, Eigen::MatrixXd* controls) const;

  // The LQ strategy (δu = −P δx − α) of the last iteration: at a converged solution P are the
  // feedback gains of the equilibrium (zero for open-loop Nash).
  const LqStrategy& strategy() const { return strategy_; }
  const GameSolution& solution() const { return solution_; }  // the last Solve's
  const GameSpec& spec() const { return spec_; }
  const JointDynamics& dynamics() const { return dynamics_; }
  const GameCosts& costs() const { return costs_; }
  const IlqSolverParams& params() const { return params_; }
  int horizon() const { return spec_.horizon; }

 private:
  IlqGameSolver(GameSpec spec, IlqSolverParams params);

  void Rollout(const Eigen::VectorXd& x0, double eta, Eigen::MatrixXd* states, Eigen::MatrixXd* controls);
  void Linearize(const Eigen::MatrixXd& states, const Eigen::MatrixXd& controls);
  void Quadraticize(const Eigen::MatrixXd& states, const Eigen::MatrixXd& controls, const Eigen::VectorXd& theta);
  // Projects player's own diagonal state block of Q (n×n) onto the positive semidefinite cone.
  void ClipOwnCurvature(int player, Eigen::MatrixXd* Q) const;
  // Gradients only, into grad_q_/grad_r_.
  void Gradients(const Eigen::MatrixXd& states, const Eigen::MatrixXd& controls, const Eigen::VectorXd& theta);
  // max |g| of the stationarity residual from gradients q ([i][k], at x_{k+1}) and r.
  double Residual(const std::vector<std::vector<Eigen::VectorXd>>& q,
                  const std::vector<std::vector<Eigen::VectorXd>>& r);
  // ‖δx‖∞ of the linear roll-out of δu = −P δx − α from δx_0 = 0.
  double StepNorm(const LqStrategy& step);

  GameSpec spec_;
  IlqSolverParams params_;
  JointDynamics dynamics_;
  GameCosts costs_;
  int n_, M_, N_, T_;
  bool clip_own_curvature_;  // exact Hessians with open-loop Nash: see the banner

  LqGame lq_;
  LqStrategy strategy_;
  LqFeedbackSolver feedback_;
  LqOpenLoopSolver open_loop_;

  GameSolution solution_;
  Eigen::MatrixXd trial_states_, trial_controls_;
  Eigen::MatrixXd step_states_, previous_step_states_;  // δx*_{1..T} of this and the last LQ step
  Eigen::MatrixXd best_states_, best_controls_;         // the iterate with the shortest LQ step
  std::vector<std::vector<Eigen::VectorXd>> grad_q_, grad_r_;
  Eigen::VectorXd dx_, lambda_, tmp_n_, tmp_M_, zero_x_;
  Eigen::Matrix2d R2_;
  Eigen::Vector2d r2_;
};

}  // namespace atom
