// Linear-quadratic N-player dynamic games over T stages, feedback and open-loop Nash.
//
// Stage k = 0..T-1:   x_{k+1} = A_k x_k + Σ_j B_{j,k} u_{j,k}      (B_k = [B_0,k … B_{N-1},k], n×M)
// Player i's cost:    Σ_k ½x_{k+1}ᵀ Q_{i,k} x_{k+1} + q_{i,k}ᵀ x_{k+1}
//                          + Σ_j (½u_{j,k}ᵀ R_{ij,k} u_{j,k}) + r_{i,k}ᵀ u_k
// so Q_{i,k}, q_{i,k} (index k) weigh x_{k+1} and there is no cost on x_0. R_{i,k} is M×M,
// block-diagonal with R_{ij,k} on block j; r_{i,k} ∈ R^M. Strategies u_{i,k} = −P_{i,k} x_k − α_{i,k}
// (P_k stacks the players' gains, M×n; α_k, M).
//
// Feedback Nash (coupled Riccati recursion, Başar & Olsder Cor. 6.1; ilqgames LQFeedbackSolver):
//   Z_{i,T} = Q_{i,T-1}, ζ_{i,T} = q_{i,T-1}; for k = T-1 … 0 with Z' = Z_{i,k+1}:
//   S [P_k α_k] = [Y_P Y_α],  row block i of S: B_iᵀZ_i'B + [R_ii on block i],
//                             Y_P,i = B_iᵀZ_i'A,  Y_α,i = B_iᵀζ_i' + r_i (own block)
//   F = A − B P,  β = −B α
//   Z_{i,k} = FᵀZ_i'F + PᵀR_iP + Q_{i,k-1},   ζ_{i,k} = Fᵀ(ζ_i' + Z_i'β) + PᵀR_iα − Pᵀr_i + q_{i,k-1}
//   (Q_{i,-1} = 0: x_0 carries no cost.)
// Open-loop Nash (costate form, λ_{i,k} = M_{i,k} x_k + m_{i,k}, R_ii ≻ 0):
//   Λ_k = I + Σ_j B_j R_jj⁻¹ B_jᵀ M_{j,k+1},  c_k = −Σ_j B_j R_jj⁻¹ (r_j + B_jᵀ m_{j,k+1})
//   x_{k+1} = Λ_k⁻¹(A x_k + c_k),  u_{i,k} = −R_ii⁻¹(r_i + B_iᵀ(M_{i,k+1} x_{k+1} + m_{i,k+1}))
//   M_{i,k} = Q_{i,k-1} + AᵀM_{i,k+1}Λ_k⁻¹A,  m_{i,k} = q_{i,k-1} + Aᵀ(M_{i,k+1}Λ_k⁻¹c_k + m_{i,k+1})
//   The solution is returned as a pure feed-forward strategy (P = 0, α_k = −u_k) for the given x_0.
//
// Solvers own their workspaces: construct once per (n, player control dims, T), then Solve
// allocates nothing.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "absl/status/status.h"

namespace atom {

struct LqGame {
  int n = 0;                                    // state dimension
  std::vector<int> m;                           // control dimension per player
  std::vector<int> offset;                      // control offset per player in the stacked control
  int M = 0;                                    // Σ m
  int T = 0;                                    // stages
  std::vector<Eigen::MatrixXd> A;               // [k] n×n
  std::vector<Eigen::MatrixXd> B;               // [k] n×M
  std::vector<std::vector<Eigen::MatrixXd>> Q;  // [i][k] n×n, on x_{k+1}
  std::vector<std::vector<Eigen::VectorXd>> q;  // [i][k] n
  std::vector<std::vector<Eigen::MatrixXd>> R;  // [i][k] M×M block-diagonal
  std::vector<std::vector<Eigen::VectorXd>> r;  // [i][k] M

  // Sizes every matrix and zeroes it.
  void Resize(int state_dim, const std::vector<int>& control_dims, int stages);
  int num_players() const { return static_cast<int>(m.size()); }
};

struct LqStrategy {
  std::vector<Eigen::MatrixXd> P;      // [k] M×n
  std::vector<Eigen::VectorXd> alpha;  // [k] M
  void Resize(int state_dim, int control_dim, int stages);
};

class LqFeedbackSolver {
 public:
  LqFeedbackSolver(int n, const std::vector<int>& control_dims, int stages);
  // Regularised stage systems: a near-singular S (rcond ≤ 1e-13) gets μI, μ growing ×100 from
  // 1e-8·‖S‖₁ until rcond > 1e-8; with set_regularize_own_blocks(true), before that, a player's
  // own block of S (m_i ≤ 2) whose smallest eigenvalue is below 0.1·λ_min(R_ii) is shifted up to
  // λ_min(R_ii) (with an indefinite Z_i the player's stage minimisation would be a saddle). Z, ζ
  // stay the cost-to-go of the gains returned. Neither acts when every Q ⪰ 0 and R_ii ≻ 0. Fails
  // (InternalError) only if S = 0, μ passes 10⁴‖S‖₁ or the result is not finite.
  absl::Status Solve(const LqGame& game, LqStrategy* strategy);
  int regularized_stages() const { return regularized_stages_; }  // shifts made by the last Solve
  void set_regularize_own_blocks(bool on) { regularize_own_blocks_ = on; }

 private:
  int n_, M_, T_;
  int regularized_stages_ = 0;
  bool regularize_own_blocks_ = false;
  std::vector<int> m_, offset_;
  std::vector<Eigen::MatrixXd> Z_;  // per player
  std::vector<Eigen::VectorXd> zeta_;
  Eigen::MatrixXd S_, Y_, X_, F_, ZB_, tmp_nn_, tmp_Mn_;
  Eigen::VectorXd beta_, tmp_n_, tmp_M_;
  Eigen::MatrixXd identity_, inverse_;  // the condition check's workspaces (M×M)
  Eigen::PartialPivLU<Eigen::MatrixXd> lu_;
};

class LqOpenLoopSolver {
 public:
  LqOpenLoopSolver(int n, const std::vector<int>& control_dims, int stages);
  // Open-loop Nash from x0; the strategy is feed-forward only (P = 0). Also fills the state
  // trajectory (n × (T+1)) if states != nullptr.
  absl::Status Solve(const LqGame& game, const Eigen::VectorXd& x0, LqStrategy* strategy,
                     Eigen::MatrixXd* states = nullptr);

 private:
  // Affine part (c_k, m_{i,k}) and the forward pass from x0_.
  absl::Status AffinePass(const LqGame& game, LqStrategy* strategy, Eigen::MatrixXd* states);

  int n_, M_, T_;
  std::vector<int> m_, offset_;
  std::vector<std::vector<Eigen::MatrixXd>> Mx_;  // [i][k] costate matrices, k = 0..T
  std::vector<std::vector<Eigen::VectorXd>> mx_;
  std::vector<Eigen::MatrixXd> LinvA_;                             // [k] Λ_k⁻¹ A_k
  std::vector<Eigen::VectorXd> Linvc_;                             // [k] Λ_k⁻¹ c_k
  std::vector<std::vector<Eigen::MatrixXd>> Rinv_;                 // [i][k] R_ii⁻¹ (m_i×m_i)
  std::vector<std::vector<Eigen::MatrixXd>> RinvBt_;               // [i][k] R_ii⁻¹ B_iᵀ (m_i×n)
  std::vector<Eigen::PartialPivLU<Eigen::MatrixXd>> lu_;           // [k] Λ_k
  Eigen::MatrixXd Lambda_, identity_, inverse_, tmp_nn_, tmp_mn_;  // identity_, inverse_: the condition check's
  Eigen::VectorXd c_, x0_, x_, xn_, tmp_n_, tmp_m_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
};

}  // namespace atom
