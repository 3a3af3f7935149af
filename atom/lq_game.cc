#include "atom/lq_game.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"

namespace atom {
namespace {

std::vector<int> Offsets(const std::vector<int>& m) {
  std::vector<int> offset(m.size(), 0);
  for (size_t i = 1; i < m.size(); ++i) offset[i] = offset[i - 1] + m[i - 1];
  return offset;
}

int Sum(const std::vector<int>& m) {
  int s = 0;
  for (int v : m) s += v;
  return s;
}

// A stage system this badly conditioned yields a meaningless (if finite) strategy.
constexpr double kMinReciprocalCondition = 1e-13;
// A player's own block of the stage system with curvature below this fraction of its control
// cost's is shifted up to the control cost's (measured on the convergence matrix: 0.1 converges
// where 0, 0.01 and 0.5 leave two or three exact-Hessian feedback games cycling).
constexpr double kOwnCurvatureTrigger = 0.1;
// A regularised feedback stage system is shifted until it is at least this well conditioned.
constexpr double kRegularizedReciprocalCondition = 1e-8;

double L1Norm(const Eigen::MatrixXd& a) {
  double norm = 0.0;
  for (Eigen::Index j = 0; j < a.cols(); ++j) norm = std::max(norm, a.col(j).cwiseAbs().sum());
  return norm;
}

// 1 / (‖A‖₁ ‖A⁻¹‖₁), exactly, from A and its LU factors, into the preallocated workspaces
// `identity` (A's size, the identity) and `inverse`: Eigen's rcond() estimate allocates on
// every call, and these solves must not. 0 if A⁻¹ is not finite.
double ReciprocalCondition(const Eigen::MatrixXd& a, const Eigen::PartialPivLU<Eigen::MatrixXd>& lu,
                           const Eigen::MatrixXd& identity, Eigen::MatrixXd* inverse) {
  inverse->noalias() = lu.solve(identity);
  if (!inverse->allFinite()) return 0.0;
  const double product = L1Norm(a) * L1Norm(*inverse);
  return product > 0.0 ? 1.0 / product : 0.0;
}

// Smallest eigenvalue of the symmetric part of a 1×1 or 2×2 block.
double MinEigenvalue(const Eigen::Ref<const Eigen::MatrixXd>& a) {
  if (a.rows() == 1) return a(0, 0);
  const double b = 0.5 * (a(0, 1) + a(1, 0));
  return 0.5 * (a(0, 0) + a(1, 1)) - std::hypot(0.5 * (a(0, 0) - a(1, 1)), b);
}

}  // namespace

void LqGame::Resize(int state_dim, const std::vector<int>& control_dims, int stages) {
  n = state_dim;
  m = control_dims;
  offset = Offsets(m);
  M = Sum(m);
  T = stages;
  const int N = num_players();
  A.assign(T, Eigen::MatrixXd::Zero(n, n));
  B.assign(T, Eigen::MatrixXd::Zero(n, M));
  Q.assign(N, std::vector<Eigen::MatrixXd>(T, Eigen::MatrixXd::Zero(n, n)));
  q.assign(N, std::vector<Eigen::VectorXd>(T, Eigen::VectorXd::Zero(n)));
  R.assign(N, std::vector<Eigen::MatrixXd>(T, Eigen::MatrixXd::Zero(M, M)));
  r.assign(N, std::vector<Eigen::VectorXd>(T, Eigen::VectorXd::Zero(M)));
}

void LqStrategy::Resize(int state_dim, int control_dim, int stages) {
  P.assign(stages, Eigen::MatrixXd::Zero(control_dim, state_dim));
  alpha.assign(stages, Eigen::VectorXd::Zero(control_dim));
}

LqFeedbackSolver::LqFeedbackSolver(int n, const std::vector<int>& control_dims, int stages)
    : n_(n),
      M_(Sum(control_dims)),
      T_(stages),
      m_(control_dims),
      offset_(Offsets(control_dims)),
      Z_(control_dims.size(), Eigen::MatrixXd::Zero(n, n)),
      zeta_(control_dims.size(), Eigen::VectorXd::Zero(n)),
      S_(M_, M_),
      Y_(M_, n + 1),
      X_(M_, n + 1),
      F_(n, n),
      ZB_(n, M_),
      tmp_nn_(n, n),
      tmp_Mn_(M_, n),
      beta_(n),
      tmp_n_(n),
      tmp_M_(M_),
      identity_(Eigen::MatrixXd::Identity(M_, M_)),
      inverse_(M_, M_),
      lu_(M_) {}

absl::Status LqFeedbackSolver::Solve(const LqGame& g, LqStrategy* s) {
  const int N = static_cast<int>(m_.size());
  regularized_stages_ = 0;
  for (int i = 0; i < N; ++i) {
    Z_[i] = g.Q[i][T_ - 1];
    zeta_[i] = g.q[i][T_ - 1];
  }
  for (int k = T_ - 1; k >= 0; --k) {
    const Eigen::MatrixXd& A = g.A[k];
    const Eigen::MatrixXd& B = g.B[k];
    for (int i = 0; i < N; ++i) {
      const int o = offset_[i], mi = m_[i];
      const auto Bi = B.middleCols(o, mi);
      ZB_.noalias() = Z_[i] * B;
      S_.middleRows(o, mi).noalias() = Bi.transpose() * ZB_;
      S_.block(o, o, mi, mi) += g.R[i][k].block(o, o, mi, mi);
      tmp_nn_.noalias() = Z_[i] * A;
      Y_.block(o, 0, mi, n_).noalias() = Bi.transpose() * tmp_nn_;
      Y_.block(o, n_, mi, 1).noalias() = Bi.transpose() * zeta_[i];
      Y_.block(o, n_, mi, 1) += g.r[i][k].segment(o, mi);
    }
    for (int i = 0; regularize_own_blocks_ && i < N; ++i) {  // indefinite or nearly flat own curvature: see the header
      const int o = offset_[i], mi = m_[i];
      if (mi > 2) continue;
      const double floor = MinEigenvalue(g.R[i][k].block(o, o, mi, mi));
      const double own = MinEigenvalue(S_.block(o, o, mi, mi));
      const double shift = floor - own;
      if (own < kOwnCurvatureTrigger * floor) {
        S_.block(o, o, mi, mi).diagonal().array() += shift;
        ++regularized_stages_;
      }
    }
    lu_.compute(S_);
    double rcond = ReciprocalCondition(S_, lu_, identity_, &inverse_);
    if (!(rcond > kMinReciprocalCondition)) {
      // Near-singular (see the header): Z, ζ below stay the cost-to-go of the gains returned.
      const double norm = L1Norm(S_);
      for (double mu = 1e-8 * norm; !(rcond > kRegularizedReciprocalCondition); mu *= 100.0) {
        if (!(norm > 0.0 && std::isfinite(norm)) || mu > 1e4 * norm) {  // no curvature to scale against
          return absl::InternalError(
              absl::StrCat("feedback LQ game: coupled system singular at stage ", k, " (rcond ", rcond, ")"));
        }
        S_.diagonal().array() += mu;
        lu_.compute(S_);
        rcond = ReciprocalCondition(S_, lu_, identity_, &inverse_);
        S_.diagonal().array() -= mu;
      }
      ++regularized_stages_;
    }
    X_.noalias() = lu_.solve(Y_);
    if (!X_.allFinite()) return absl::InternalError(absl::StrCat("feedback LQ game: non-finite gains at stage ", k));
    Eigen::MatrixXd& P = s->P[k];
    Eigen::VectorXd& alpha = s->alpha[k];
    P = X_.leftCols(n_);
    alpha = X_.col(n_);
    Eigen::MatrixXd& F = F_;
    F = A;
    F.noalias() -= B * P;
    beta_.noalias() = -B * alpha;
    for (int i = 0; i < N; ++i) {
      tmp_n_ = zeta_[i];
      tmp_n_.noalias() += Z_[i] * beta_;
      tmp_M_.noalias() = g.R[i][k] * alpha;
      tmp_M_ -= g.r[i][k];
      zeta_[i].noalias() = F.transpose() * tmp_n_;
      zeta_[i].noalias() += P.transpose() * tmp_M_;
      tmp_nn_.noalias() = Z_[i] * F;
      Z_[i].noalias() = F.transpose() * tmp_nn_;
      tmp_Mn_.noalias() = g.R[i][k] * P;
      Z_[i].noalias() += P.transpose() * tmp_Mn_;
      if (k > 0) {
        Z_[i] += g.Q[i][k - 1];
        zeta_[i] += g.q[i][k - 1];
      }
    }
  }
  return absl::OkStatus();
}

LqOpenLoopSolver::LqOpenLoopSolver(int n, const std::vector<int>& control_dims, int stages)
    : n_(n),
      M_(Sum(control_dims)),
      T_(stages),
      m_(control_dims),
      offset_(Offsets(control_dims)),
      Mx_(control_dims.size(), std::vector<Eigen::MatrixXd>(stages + 1, Eigen::MatrixXd::Zero(n, n))),
      mx_(control_dims.size(), std::vector<Eigen::VectorXd>(stages + 1, Eigen::VectorXd::Zero(n))),
      LinvA_(stages, Eigen::MatrixXd::Zero(n, n)),
      Linvc_(stages, Eigen::VectorXd::Zero(n)),
      lu_(stages, Eigen::PartialPivLU<Eigen::MatrixXd>(n)),
      Lambda_(n, n),
      identity_(Eigen::MatrixXd::Identity(n, n)),
      inverse_(n, n),
      tmp_nn_(n, n),
      tmp_mn_(Sum(control_dims), n),
      c_(n),
      x0_(Eigen::VectorXd::Zero(n)),
      x_(n),
      xn_(n),
      tmp_n_(n),
      tmp_m_(Sum(control_dims)) {
  for (int mi : control_dims) {
    Rinv_.emplace_back(stages, Eigen::MatrixXd::Zero(mi, mi));
    RinvBt_.emplace_back(stages, Eigen::MatrixXd::Zero(mi, n));
  }
}

absl::Status LqOpenLoopSolver::Solve(const LqGame& g, const Eigen::VectorXd& x0, LqStrategy* s,
                                     Eigen::MatrixXd* states) {
  const int N = static_cast<int>(m_.size());
  // Linear part: R_ii⁻¹, Λ_k and the costate matrices M_{i,k} (independent of q, r and x0).
  for (int i = 0; i < N; ++i) Mx_[i][T_] = g.Q[i][T_ - 1];
  for (int k = T_ - 1; k >= 0; --k) {
    const Eigen::MatrixXd& A = g.A[k];
    const Eigen::MatrixXd& B = g.B[k];
    Lambda_.setIdentity();
    for (int j = 0; j < N; ++j) {
      const int o = offset_[j], mj = m_[j];
      const auto Bj = B.middleCols(o, mj);
      llt_.compute(g.R[j][k].block(o, o, mj, mj));
      if (llt_.info() != Eigen::Success) {
        return absl::InternalError(
            absl::StrCat("open-loop LQ game: R of player ", j, " not positive definite at stage ", k));
      }
      Rinv_[j][k].setIdentity();
      llt_.solveInPlace(Rinv_[j][k]);
      RinvBt_[j][k].noalias() = Rinv_[j][k] * Bj.transpose();
      tmp_mn_.topRows(mj).noalias() = RinvBt_[j][k] * Mx_[j][k + 1];
      Lambda_.noalias() += Bj * tmp_mn_.topRows(mj);
    }
    Eigen::PartialPivLU<Eigen::MatrixXd>& lu = lu_[k];
    lu.compute(Lambda_);
    if (const double rcond = ReciprocalCondition(Lambda_, lu, identity_, &inverse_);
        !(rcond > kMinReciprocalCondition)) {
      return absl::InternalError(absl::StrCat("open-loop LQ game: Λ singular at stage ", k, " (rcond ", rcond, ")"));
    }
    LinvA_[k].noalias() = lu.solve(A);
    for (int i = 0; i < N; ++i) {
      tmp_nn_.noalias() = Mx_[i][k + 1] * LinvA_[k];
      Mx_[i][k].noalias() = A.transpose() * tmp_nn_;
      if (k > 0) Mx_[i][k] += g.Q[i][k - 1];
    }
  }
  x0_ = x0;
  return AffinePass(g, s, states);
}

absl::Status LqOpenLoopSolver::AffinePass(const LqGame& g, LqStrategy* s, Eigen::MatrixXd* states) {
  const auto& q = g.q;
  const auto& r = g.r;
  const int N = static_cast<int>(m_.size());
  for (int i = 0; i < N; ++i) mx_[i][T_] = q[i][T_ - 1];
  for (int k = T_ - 1; k >= 0; --k) {
    const Eigen::MatrixXd& A = g.A[k];
    const Eigen::MatrixXd& B = g.B[k];
    c_.setZero();
    for (int j = 0; j < N; ++j) {  // c_k = −Σ_j B_j R_jj⁻¹ (r_j + B_jᵀ m_{j,k+1})
      const int o = offset_[j], mj = m_[j];
      tmp_m_.head(mj).noalias() = Rinv_[j][k] * r[j][k].segment(o, mj);
      tmp_m_.head(mj).noalias() += RinvBt_[j][k] * mx_[j][k + 1];
      c_.noalias() -= B.middleCols(o, mj) * tmp_m_.head(mj);
    }
    Linvc_[k].noalias() = lu_[k].solve(c_);
    for (int i = 0; i < N; ++i) {
      tmp_n_ = mx_[i][k + 1];
      tmp_n_.noalias() += Mx_[i][k + 1] * Linvc_[k];
      mx_[i][k].noalias() = A.transpose() * tmp_n_;
      if (k > 0) mx_[i][k] += q[i][k - 1];
    }
  }
  x_ = x0_;
  if (states) states->col(0) = x_;
  for (int k = 0; k < T_; ++k) {
    xn_.noalias() = LinvA_[k] * x_;
    xn_ += Linvc_[k];
    s->P[k].setZero();
    for (int i = 0; i < N; ++i) {  // α = −u = R⁻¹(r + Bᵀλ_{k+1})
      const int o = offset_[i], mi = m_[i];
      tmp_n_ = mx_[i][k + 1];
      tmp_n_.noalias() += Mx_[i][k + 1] * xn_;
      s->alpha[k].segment(o, mi).noalias() = Rinv_[i][k] * r[i][k].segment(o, mi);
      s->alpha[k].segment(o, mi).noalias() += RinvBt_[i][k] * tmp_n_;
    }
    if (!s->alpha[k].allFinite())
      return absl::InternalError(absl::StrCat("open-loop LQ game: non-finite control at stage ", k));
    x_ = xn_;
    if (states) states->col(k + 1) = x_;
  }
  return absl::OkStatus();
}

}  // namespace atom
