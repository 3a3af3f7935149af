#include "atom/ilq_game_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>

#include "absl/strings/str_cat.h"

namespace atom {
namespace {

using Clock = std::chrono::steady_clock;

// Trust-region adaptation (see the banner of the header).
constexpr double kReversal = -0.5;    // cosine between consecutive full steps that counts as overshoot
constexpr double kProgress = 0.9;     // a step this much shorter than the best so far is progress
constexpr int kStallIterations = 10;  // iterations without progress before the ceiling moves (a limit cycle)

// Q's diagonal block at (o, o), D×D, projected onto the positive semidefinite cone.
template <int D>
void ClipNegativeCurvature(int o, Eigen::MatrixXd* Q) {
  using Block = Eigen::Matrix<double, D, D>;
  const Block block = 0.5 * (Q->block<D, D>(o, o) + Q->block<D, D>(o, o).transpose());
  const Eigen::SelfAdjointEigenSolver<Block> eig(block);
  if (eig.eigenvalues().minCoeff() >= 0.0) return;
  Q->block<D, D>(o, o) =
      eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).asDiagonal() * eig.eigenvectors().transpose();
}

double Seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }

}  // namespace

std::string_view NashKindName(NashKind kind) { return kind == NashKind::kFeedback ? "feedback" : "open_loop"; }

absl::StatusOr<std::unique_ptr<IlqGameSolver>> IlqGameSolver::Create(GameSpec spec, IlqSolverParams params) {
  if (absl::Status s = ValidateGameSpec(spec); !s.ok()) return s;
  if (params.max_iterations < 1) return absl::InvalidArgumentError("solver.max_iterations must be >= 1");
  if (!(params.tolerance > 0.0) || !(params.min_trust_region > 0.0) ||
      !(params.trust_region >= params.min_trust_region) || !(params.max_time_s >= 0.0)) {
    return absl::InvalidArgumentError(
        "solver params: need tolerance > 0, 0 < min_trust_region <= trust_region, max_time_s >= 0");
  }
  return std::unique_ptr<IlqGameSolver>(new IlqGameSolver(std::move(spec), params));
}

IlqGameSolver::IlqGameSolver(GameSpec spec, IlqSolverParams params)
    : spec_(std::move(spec)),
      params_(params),
      dynamics_(spec_.dynamics, spec_.dt),
      costs_(spec_, dynamics_),
      n_(dynamics_.state_dim()),
      M_(dynamics_.control_dim()),
      N_(dynamics_.num_agents()),
      T_(spec_.horizon),
      clip_own_curvature_(spec_.costs.hessian == HessianMode::kExact && params_.nash == NashKind::kOpenLoop),
      feedback_(n_, std::vector<int>(N_, kControlDim), T_),
      open_loop_(n_, std::vector<int>(N_, kControlDim), T_) {
  lq_.Resize(n_, std::vector<int>(N_, kControlDim), T_);
  feedback_.set_regularize_own_blocks(true);  // acts only with exact Hessians (Gauss–Newton keeps Z_i ⪰ 0)
  strategy_.Resize(n_, M_, T_);
  solution_.states = Eigen::MatrixXd::Zero(n_, T_ + 1);
  solution_.controls = Eigen::MatrixXd::Zero(M_, T_);
  solution_.costs = Eigen::VectorXd::Zero(N_);
  solution_.log.reserve(params_.max_iterations);
  solution_.message.reserve(256);
  trial_states_ = solution_.states;
  trial_controls_ = solution_.controls;
  grad_q_.assign(N_, std::vector<Eigen::VectorXd>(T_, Eigen::VectorXd::Zero(n_)));
  grad_r_.assign(N_, std::vector<Eigen::VectorXd>(T_, Eigen::VectorXd::Zero(M_)));
  dx_ = Eigen::VectorXd::Zero(n_);
  step_states_ = Eigen::MatrixXd::Zero(n_, T_);
  best_states_ = solution_.states;
  best_controls_ = solution_.controls;
  previous_step_states_ = Eigen::MatrixXd::Zero(n_, T_);
  lambda_ = Eigen::VectorXd::Zero(n_);
  tmp_n_ = Eigen::VectorXd::Zero(n_);
  tmp_M_ = Eigen::VectorXd::Zero(M_);
  zero_x_ = Eigen::VectorXd::Zero(n_);
  if (dynamics_.linear()) Linearize(solution_.states, solution_.controls);
}

void IlqGameSolver::JointState(const std::vector<AgentState>& agents, Eigen::VectorXd* x) const {
  x->resize(n_);
  for (int i = 0; i < N_; ++i) StateFromObservation(dynamics_.kind(i), agents[i], x->data() + dynamics_.StateOffset(i));
}

void IlqGameSolver::ColdStartControls(const std::vector<AgentState>& agents, Eigen::MatrixXd* controls) const {
  controls->resize(M_, T_);
  for (int k = 0; k < T_; ++k) {
    for (int i = 0; i < N_; ++i) {
      ConstantVelocityControl(dynamics_.kind(i), agents[i], controls->col(k).data() + dynamics_.ControlOffset(i));
    }
  }
}

void IlqGameSolver::ShiftedControls(const Eigen::MatrixXd& previous, int steps, Eigen::MatrixXd* controls) const {
  controls->resize(M_, T_);
  steps = std::clamp(steps, 0, T_);
  for (int k = 0; k < T_; ++k) {
    if (k + steps < T_) {
      controls->col(k) = previous.col(k + steps);
      continue;
    }
    for (int i = 0; i < N_; ++i) {
      auto u = controls->col(k).segment<2>(dynamics_.ControlOffset(i));
      if (dynamics_.kind(i) == DynamicsKind::kSingleIntegrator) {
        u = previous.col(T_ - 1).segment<2>(dynamics_.ControlOffset(i));
      } else {
        u.setZero();
      }
    }
  }
}

void IlqGameSolver::Linearize(const Eigen::MatrixXd& states, const Eigen::MatrixXd& controls) {
  for (int k = 0; k < T_; ++k) dynamics_.Linearize(states.col(k), controls.col(k), lq_.A[k], lq_.B[k]);
}

void IlqGameSolver::ClipOwnCurvature(int player, Eigen::MatrixXd* Q) const {
  const int o = dynamics_.StateOffset(player);
  switch (StateDim(dynamics_.kind(player))) {
    case 2:
      return ClipNegativeCurvature<2>(o, Q);
    case 3:
      return ClipNegativeCurvature<3>(o, Q);
    case 4:
      return ClipNegativeCurvature<4>(o, Q);
  }
}

void IlqGameSolver::Quadraticize(const Eigen::MatrixXd& states, const Eigen::MatrixXd& controls,
                                 const Eigen::VectorXd& theta) {
  for (int i = 0; i < N_; ++i) {
    const int o = dynamics_.ControlOffset(i);
    for (int k = 0; k < T_; ++k) {
      lq_.Q[i][k].setZero();
      lq_.q[i][k].setZero();
      costs_.AddStateDerivatives(i, k + 1, states.col(k + 1), theta, &lq_.Q[i][k], lq_.q[i][k]);
      if (clip_own_curvature_) ClipOwnCurvature(i, &lq_.Q[i][k]);
      costs_.ControlDerivatives(i, controls.col(k), theta, &R2_, &r2_);
      lq_.R[i][k].block<2, 2>(o, o) = R2_;
      lq_.r[i][k].segment<2>(o) = r2_;
    }
  }
}

void IlqGameSolver::Gradients(const Eigen::MatrixXd& states, const Eigen::MatrixXd& controls,
                              const Eigen::VectorXd& theta) {
  for (int i = 0; i < N_; ++i) {
    const int o = dynamics_.ControlOffset(i);
    for (int k = 0; k < T_; ++k) {
      grad_q_[i][k].setZero();
      costs_.AddStateDerivatives(i, k + 1, states.col(k + 1), theta, nullptr, grad_q_[i][k]);
      costs_.ControlDerivatives(i, controls.col(k), theta, nullptr, &r2_);
      grad_r_[i][k].segment<2>(o) = r2_;
    }
  }
}

double IlqGameSolver::Residual(const std::vector<std::vector<Eigen::VectorXd>>& q,
                               const std::vector<std::vector<Eigen::VectorXd>>& r) {
  double max_abs = 0.0;
  for (int i = 0; i < N_; ++i) {
    const int o = dynamics_.ControlOffset(i);
    lambda_ = q[i][T_ - 1];
    for (int k = T_ - 1; k >= 0; --k) {
      tmp_M_.noalias() = lq_.B[k].transpose() * lambda_;  // B_jᵀλ for every player j
      max_abs = std::max(max_abs, (r[i][k].segment<2>(o) + tmp_M_.segment<2>(o)).cwiseAbs().maxCoeff());
      if (k == 0) break;
      tmp_M_.segment<2>(o).setZero();  // the player's own gain drops out (envelope theorem)
      tmp_n_.noalias() = lq_.A[k].transpose() * lambda_;
      tmp_n_.noalias() -= strategy_.P[k].transpose() * tmp_M_;
      lambda_ = tmp_n_ + q[i][k - 1];
    }
  }
  return max_abs;
}

double IlqGameSolver::StepNorm(const LqStrategy& step) {
  dx_.setZero();
  double norm = 0.0;
  for (int k = 0; k < T_; ++k) {
    tmp_M_.noalias() = -step.P[k] * dx_;
    tmp_M_ -= step.alpha[k];
    tmp_n_.noalias() = lq_.A[k] * dx_;
    tmp_n_.noalias() += lq_.B[k] * tmp_M_;
    dx_ = tmp_n_;
    step_states_.col(k) = dx_;
    norm = std::max(norm, dx_.cwiseAbs().maxCoeff());
  }
  return norm;
}

void IlqGameSolver::Rollout(const Eigen::VectorXd& x0, double eta, Eigen::MatrixXd* states, Eigen::MatrixXd* controls) {
  states->col(0) = x0;
  for (int k = 0; k < T_; ++k) {
    dx_ = states->col(k) - solution_.states.col(k);
    controls->col(k) = solution_.controls.col(k) - eta * strategy_.alpha[k];
    controls->col(k).noalias() -= strategy_.P[k] * dx_;
    dynamics_.Step(states->col(k), controls->col(k), states->col(k + 1));
  }
}

const GameSolution& IlqGameSolver::Solve(const Eigen::VectorXd& x0, const Eigen::VectorXd& theta,
                                         const Eigen::MatrixXd& initial_controls, const Interrupt* interrupt) {
  const Clock::time_point start = Clock::now();
  GameSolution& sol = solution_;
  sol.log.clear();
  sol.message.clear();
  sol.iterations = 0;
  sol.residual = sol.step_norm = 0.0;
  auto fail = [&](std::string message) -> const GameSolution& {
    sol.status = SolveStatus::kNumericalFailure;
    sol.message = std::move(message);
    sol.solve_time_s = Seconds(start);
    return sol;
  };
  if (x0.size() != n_ || !x0.allFinite()) return fail(absl::StrCat("x0: need ", n_, " finite entries"));
  if (theta.size() != 2 * N_ || !theta.allFinite())
    return fail(absl::StrCat("theta: need ", 2 * N_, " finite entries"));
  if (initial_controls.rows() != M_ || initial_controls.cols() != T_ || !initial_controls.allFinite()) {
    return fail(absl::StrCat("initial_controls: need ", M_, "x", T_, " finite entries"));
  }

  sol.controls = initial_controls;
  sol.states.col(0) = x0;
  for (int k = 0; k < T_; ++k) dynamics_.Step(sol.states.col(k), sol.controls.col(k), sol.states.col(k + 1));

  const double wrap = std::max(params_.min_trust_region, params_.tolerance);  // the ceiling's lowest value
  double trust_region = params_.trust_region;
  double ceiling = params_.trust_region;
  double previous_step = std::numeric_limits<double>::infinity();
  double best_step = previous_step;       // the shortest LQ step since the last restart
  double best_kept_step = previous_step;  // the shortest LQ step of the solve (best_states_)
  int best_iteration = 0;
  bool quadraticized_here = false;  // lq_ holds the derivatives at the current operating point
  sol.status = SolveStatus::kMaxIterations;
  for (int it = 0; it < params_.max_iterations; ++it) {
    if (params_.max_time_s > 0.0 && it > 0 && Seconds(start) > params_.max_time_s) {
      sol.status = SolveStatus::kMaxTime;
      break;
    }
    if (interrupt != nullptr) {
      if (const StopReason stop = interrupt->Check(); stop != StopReason::kNone) {
        sol.status = stop == StopReason::kCancelled ? SolveStatus::kCancelled : SolveStatus::kMaxTime;
        break;
      }
    }
    if (!dynamics_.linear()) Linearize(sol.states, sol.controls);
    Quadraticize(sol.states, sol.controls, theta);
    quadraticized_here = true;
    const absl::Status lq = params_.nash == NashKind::kFeedback ? feedback_.Solve(lq_, &strategy_)
                                                                : open_loop_.Solve(lq_, zero_x_, &strategy_);
    ++sol.iterations;
    if (!lq.ok()) return fail(std::string(lq.message()));
    const double step_norm = StepNorm(strategy_);
    sol.step_norm = step_norm;
    if (!std::isfinite(step_norm)) return fail("LQ step is not finite");
    if (step_norm < params_.tolerance) {
      sol.status = SolveStatus::kConverged;
      sol.log.push_back({it, step_norm, trust_region, 0.0});
      break;
    }
    // Trust region (the header's rule): halve Δ when this step points back against the last one,
    // otherwise double it, under the ceiling C; a stall moves C one notch down its sawtooth.
    const double cosine = it == 0 ? 1.0
                                  : step_states_.cwiseProduct(previous_step_states_).sum() /
                                        (step_states_.norm() * previous_step_states_.norm());
    if (step_norm < best_kept_step) {  // the iterate closest to a fixed point so far
      best_kept_step = step_norm;
      best_states_ = sol.states;
      best_controls_ = sol.controls;
    }
    bool restart = false;
    if (step_norm < kProgress * best_step) {
      best_step = step_norm;
      best_iteration = it;
    } else if (it - best_iteration >= kStallIterations) {
      restart = true;
      best_step = step_norm;
      best_iteration = it;
    }
    if (restart) {
      ceiling = 0.5 * ceiling < wrap ? params_.trust_region : 0.5 * ceiling;
      trust_region = ceiling;
    } else {
      trust_region = cosine < kReversal ? 0.5 * std::min(trust_region, previous_step) : 2.0 * trust_region;
      trust_region = std::clamp(trust_region, params_.min_trust_region, ceiling);
    }
    previous_step = step_norm;
    previous_step_states_.swap(step_states_);
    double eta = std::min(1.0, trust_region / step_norm);
    Rollout(x0, eta, &trial_states_, &trial_controls_);
    // Only a step leaving the finite range is refused (shrink it; give up after 30 halvings).
    for (int halvings = 0; !(trial_states_.allFinite() && trial_controls_.allFinite()); ++halvings) {
      if (halvings == 30) return fail("no finite step along the LQ direction");
      eta *= 0.5;
      Rollout(x0, eta, &trial_states_, &trial_controls_);
    }
    sol.log.push_back({it, step_norm, trust_region, eta});
    sol.states.swap(trial_states_);
    sol.controls.swap(trial_controls_);
    quadraticized_here = false;
  }
  if (sol.status != SolveStatus::kConverged && best_kept_step < sol.step_norm) {
    // Out of budget in a limit cycle: return the iterate whose LQ step was the shortest.
    sol.states = best_states_;
    sol.controls = best_controls_;
    sol.step_norm = best_kept_step;
    quadraticized_here = false;
  }
  if (sol.iterations == 0) {  // interrupted before the first LQ step: no gains, nothing linearised here
    for (Eigen::MatrixXd& P : strategy_.P) P.setZero();
    if (!dynamics_.linear()) Linearize(sol.states, sol.controls);
  }
  if (quadraticized_here) {
    sol.residual = Residual(lq_.q, lq_.r);
  } else {  // the last step moved the trajectory: derivatives at the returned point
    Gradients(sol.states, sol.controls, theta);
    sol.residual = Residual(grad_q_, grad_r_);
  }
  costs_.TrajectoryCosts(sol.states, sol.controls, theta, sol.costs);
  if (!sol.states.allFinite() || !sol.costs.allFinite()) return fail("solution is not finite");
  sol.solve_time_s = Seconds(start);
  return sol;
}

}  // namespace atom
