// Unscented Kalman filter; the maths and conventions are in ukf.h.
#include "atom/ukf.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "absl/strings/str_cat.h"

namespace atom {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// Relative asymmetry accepted in user-given covariances (Q, R, P): rounding, not intent.
constexpr double kSymmetryTolerance = 1e-9;

template <typename Derived>
bool AllFinite(const Eigen::DenseBase<Derived>& m) {
  for (Eigen::Index c = 0; c < m.cols(); ++c)
    for (Eigen::Index r = 0; r < m.rows(); ++r)
      if (!std::isfinite(m(r, c))) return false;
  return true;
}

absl::Status CheckVector(const char* what, const Eigen::Ref<const VectorXd>& v, Eigen::Index size) {
  if (v.size() != size) return absl::InvalidArgumentError(absl::StrCat(what, ": size ", v.size(), ", expected ", size));
  if (!AllFinite(v)) return absl::InvalidArgumentError(absl::StrCat(what, " has a non-finite entry"));
  return absl::OkStatus();
}

// Square, finite and symmetric to kSymmetryTolerance (relative to its largest entry).
absl::Status CheckCovariance(const char* what, const Eigen::Ref<const MatrixXd>& M, Eigen::Index size) {
  if (M.rows() != size || M.cols() != size) {
    return absl::InvalidArgumentError(
        absl::StrCat(what, ": shape ", M.rows(), "x", M.cols(), ", expected ", size, "x", size));
  }
  if (!AllFinite(M)) return absl::InvalidArgumentError(absl::StrCat(what, " has a non-finite entry"));
  double scale = 1.0;
  double asym = 0.0;
  for (Eigen::Index c = 0; c < size; ++c) {
    for (Eigen::Index r = 0; r < size; ++r) {
      scale = std::max(scale, std::abs(M(r, c)));
      asym = std::max(asym, std::abs(M(r, c) - M(c, r)));
    }
  }
  if (asym > kSymmetryTolerance * scale) {
    return absl::InvalidArgumentError(absl::StrCat(what, " is not symmetric (max |M - M^T| = ", asym, ")"));
  }
  return absl::OkStatus();
}

void SymmetrizeInPlace(MatrixXd& M) {
  for (Eigen::Index c = 0; c < M.cols(); ++c) {
    for (Eigen::Index r = c + 1; r < M.rows(); ++r) {
      const double avg = 0.5 * (M(r, c) + M(c, r));
      M(r, c) = avg;
      M(c, r) = avg;
    }
  }
}

}  // namespace

absl::StatusOr<SigmaWeights> MerweScaledWeights(int n, const UkfParams& params) {
  if (n < 1) return absl::InvalidArgumentError(absl::StrCat("UKF: state dimension ", n, " < 1"));
  if (!std::isfinite(params.alpha) || !std::isfinite(params.beta) || !std::isfinite(params.kappa)) {
    return absl::InvalidArgumentError("UKF params: alpha, beta and kappa must be finite");
  }
  SigmaWeights w;
  w.lambda = params.alpha * params.alpha * (n + params.kappa) - n;
  const double n_plus_lambda = n + w.lambda;
  if (!(n_plus_lambda > 0.0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("UKF params: n + lambda = alpha^2 (n + kappa) = ", n_plus_lambda, " must be > 0 (n = ", n, ")"));
  }
  const double c = 0.5 / n_plus_lambda;
  w.mean = VectorXd::Constant(2 * n + 1, c);
  w.covariance = VectorXd::Constant(2 * n + 1, c);
  w.mean(0) = w.lambda / n_plus_lambda;
  w.covariance(0) = w.lambda / n_plus_lambda + (1.0 - params.alpha * params.alpha + params.beta);
  return w;
}

absl::StatusOr<MatrixXd> MerweScaledSigmaPoints(const VectorXd& x, const MatrixXd& P, const UkfParams& params) {
  const int n = static_cast<int>(x.size());
  absl::StatusOr<SigmaWeights> w = MerweScaledWeights(n, params);
  if (!w.ok()) return w.status();
  if (absl::Status s = CheckVector("UKF sigma points: x", x, n); !s.ok()) return s;
  if (absl::Status s = CheckCovariance("UKF sigma points: P", P, n); !s.ok()) return s;
  const Eigen::LLT<MatrixXd> llt((n + w->lambda) * P);
  if (llt.info() != Eigen::Success) {
    return absl::FailedPreconditionError("UKF sigma points: P is not positive definite (Cholesky failed)");
  }
  const MatrixXd L = llt.matrixL();
  MatrixXd X(n, 2 * n + 1);
  X.col(0) = x;
  for (int k = 0; k < n; ++k) {
    X.col(1 + k) = x + L.col(k);
    X.col(1 + n + k) = x - L.col(k);
  }
  return X;
}

UnscentedKalmanFilter::UnscentedKalmanFilter(const UkfSpec& spec, SigmaWeights weights)
    : spec_(spec), n_(spec.state_dim), weights_(std::move(weights)) {
  const int n = n_;
  const int num_points = 2 * n + 1;
  lower_ = spec.lower_bound.size() ? spec.lower_bound : VectorXd::Constant(n, -std::numeric_limits<double>::infinity());
  upper_ = spec.upper_bound.size() ? spec.upper_bound : VectorXd::Constant(n, std::numeric_limits<double>::infinity());
  has_bounds_ = spec.lower_bound.size() > 0 || spec.upper_bound.size() > 0;
  x_ = VectorXd::Zero(n);
  P_ = MatrixXd::Identity(n, n);
  llt_.compute(MatrixXd::Identity(n, n));  // sizes the factor (and sets its info, which LLT(n) leaves unset)
  scaled_P_.resize(n, n);
  X_.resize(n, num_points);
  X_projected_.resize(n, num_points);
  F_.resize(n, num_points);
  dX_.resize(n, num_points);
  dXw_.resize(n, num_points);
  x_new_.resize(n);
  P_new_.resize(n, n);
  ResizeMeasurementWorkspaces(spec.measurement_dim);
}

void UnscentedKalmanFilter::ResizeMeasurementWorkspaces(int m) {
  if (Z_.rows() == m && Z_.cols() == 2 * n_ + 1) return;
  const int num_points = 2 * n_ + 1;
  Z_.resize(m, num_points);
  dZ_.resize(m, num_points);
  dZw_.resize(m, num_points);
  zp_.resize(m);
  innovation_.resize(m);
  S_.resize(m, m);
  KS_.resize(n_, m);
  Pxz_.resize(n_, m);
  K_.resize(n_, m);
  Kt_.resize(m, n_);
  llt_S_.compute(MatrixXd::Identity(m, m));
}

absl::StatusOr<UnscentedKalmanFilter> UnscentedKalmanFilter::Create(const UkfSpec& spec, const VectorXd& x0,
                                                                    const MatrixXd& P0) {
  absl::StatusOr<SigmaWeights> weights = MerweScaledWeights(spec.state_dim, spec.params);
  if (!weights.ok()) return weights.status();
  if (spec.measurement_dim < 0) return absl::InvalidArgumentError("UkfSpec.measurement_dim must be >= 0");
  for (const auto& [name, bound] :
       {std::pair{"UkfSpec.lower_bound", &spec.lower_bound}, std::pair{"UkfSpec.upper_bound", &spec.upper_bound}}) {
    if (bound->size() != 0 && bound->size() != spec.state_dim) {
      return absl::InvalidArgumentError(
          absl::StrCat(name, ": size ", bound->size(), ", expected 0 or state_dim = ", spec.state_dim));
    }
    if (bound->hasNaN()) return absl::InvalidArgumentError(absl::StrCat(name, " has a NaN entry"));
  }
  if (spec.lower_bound.size() && spec.upper_bound.size() &&
      (spec.lower_bound.array() > spec.upper_bound.array()).any()) {
    return absl::InvalidArgumentError("UkfSpec: lower_bound > upper_bound in some coordinate");
  }
  UnscentedKalmanFilter filter(spec, *std::move(weights));
  if (absl::Status s = filter.set_state(x0, P0); !s.ok()) return s;
  return filter;
}

bool UnscentedKalmanFilter::FactorScaled(const MatrixXd& P) {
  scaled_P_ = (n_ + weights_.lambda) * P;
  llt_.compute(scaled_P_);
  return llt_.info() == Eigen::Success;
}

void UnscentedKalmanFilter::DrawFromFactor(const VectorXd& x) {
  // matrixLLT() holds L in its lower triangle; its strict upper triangle is not part of L.
  const MatrixXd& L = llt_.matrixLLT();
  X_.col(0) = x;
  for (int k = 0; k < n_; ++k) {
    for (int i = 0; i < n_; ++i) {
      const double l = i >= k ? L(i, k) : 0.0;
      X_(i, 1 + k) = x(i) + l;
      X_(i, 1 + n_ + k) = x(i) - l;
    }
  }
  if (has_bounds_) {
    X_projected_ = X_;
    for (int i = 0; i < X_projected_.cols(); ++i) Project(X_projected_.col(i));
  }
}

void UnscentedKalmanFilter::Project(Eigen::Ref<VectorXd> v) const { v = v.cwiseMax(lower_).cwiseMin(upper_); }

absl::Status UnscentedKalmanFilter::set_state(const Eigen::Ref<const VectorXd>& x,
                                              const Eigen::Ref<const MatrixXd>& P) {
  if (absl::Status s = CheckVector("UKF state mean", x, n_); !s.ok()) return s;
  if (absl::Status s = CheckCovariance("UKF state covariance", P, n_); !s.ok()) return s;
  P_new_ = P;
  SymmetrizeInPlace(P_new_);
  if (!FactorScaled(P_new_)) {
    FactorScaled(P_);  // restore the factor of the unchanged covariance
    return absl::FailedPreconditionError(
        "UKF state covariance is not positive definite (Cholesky of (n+lambda)P failed)");
  }
  x_ = x;
  P_ = P_new_;
  DrawFromFactor(x_);
  return absl::OkStatus();
}

absl::Status UnscentedKalmanFilter::set_mean(const Eigen::Ref<const VectorXd>& x) { return set_state(x, P_); }

absl::Status UnscentedKalmanFilter::set_covariance(const Eigen::Ref<const MatrixXd>& P) { return set_state(x_, P); }

absl::Status UnscentedKalmanFilter::Predict(const Eigen::Ref<const MatrixXd>& Q) {
  return Predict([](const Eigen::Ref<const VectorXd>& x, Eigen::Ref<VectorXd> out) { out = x; }, Q);
}

absl::Status UnscentedKalmanFilter::Predict(ProcessModel f, const Eigen::Ref<const MatrixXd>& Q) {
  if (absl::Status s = CheckCovariance("UKF predict: Q", Q, n_); !s.ok()) return s;
  for (int i = 0; i < X_.cols(); ++i) f(X_.col(i), F_.col(i));
  for (int i = 0; i < F_.cols(); ++i) {
    if (!AllFinite(F_.col(i))) {
      return absl::InvalidArgumentError(
          absl::StrCat("UKF predict: the process model returned a non-finite value for sigma point ", i));
    }
  }
  x_new_.noalias() = F_ * weights_.mean;
  dX_ = F_.colwise() - x_new_;
  dXw_ = dX_ * weights_.covariance.asDiagonal();
  P_new_.noalias() = dXw_ * dX_.transpose();
  P_new_ += Q;
  SymmetrizeInPlace(P_new_);
  if (!FactorScaled(P_new_)) {
    FactorScaled(P_);
    return absl::FailedPreconditionError(
        "UKF predict: the predicted covariance P- is not positive definite (Cholesky of (n+lambda)P- failed); "
        "state unchanged");
  }
  x_ = x_new_;
  P_ = P_new_;
  DrawFromFactor(x_);
  return absl::OkStatus();
}

absl::Status UnscentedKalmanFilter::Update(MeasurementModel h, const Eigen::Ref<const VectorXd>& z,
                                           const Eigen::Ref<const MatrixXd>& R) {
  if (z.size() < 1) return absl::InvalidArgumentError("UKF update: empty measurement z");
  ResizeMeasurementWorkspaces(static_cast<int>(z.size()));
  const MatrixXd& points = measurement_points();
  for (int i = 0; i < points.cols(); ++i) h(points.col(i), Z_.col(i));
  return UpdateFromSigmaMeasurements(Z_, z, R);
}

absl::Status UnscentedKalmanFilter::UpdateFromSigmaMeasurements(const Eigen::Ref<const MatrixXd>& Z,
                                                                const Eigen::Ref<const VectorXd>& z,
                                                                const Eigen::Ref<const MatrixXd>& R) {
  const Eigen::Index m = z.size();
  if (m < 1) return absl::InvalidArgumentError("UKF update: empty measurement z");
  if (absl::Status s = CheckVector("UKF update: z", z, m); !s.ok()) return s;
  if (absl::Status s = CheckCovariance("UKF update: R", R, m); !s.ok()) return s;
  if (Z.rows() != m || Z.cols() != num_sigma_points()) {
    return absl::InvalidArgumentError(absl::StrCat("UKF update: sigma measurements Z are ", Z.rows(), "x", Z.cols(),
                                                   ", expected ", m, "x", num_sigma_points()));
  }
  for (int i = 0; i < Z.cols(); ++i) {
    if (!AllFinite(Z.col(i))) {
      return absl::InvalidArgumentError(
          absl::StrCat("UKF update: the measurement of sigma point ", i, " is not finite"));
    }
  }
  ResizeMeasurementWorkspaces(static_cast<int>(m));

  zp_.noalias() = Z * weights_.mean;
  dZ_ = Z.colwise() - zp_;
  dZw_ = dZ_ * weights_.covariance.asDiagonal();
  S_.noalias() = dZw_ * dZ_.transpose();
  S_ += R;
  SymmetrizeInPlace(S_);
  dX_ = X_.colwise() - x_;
  dXw_ = dX_ * weights_.covariance.asDiagonal();
  Pxz_.noalias() = dXw_ * dZ_.transpose();

  llt_S_.compute(S_);
  if (llt_S_.info() != Eigen::Success) {
    return absl::FailedPreconditionError(
        "UKF update: the innovation covariance S is not positive definite (Cholesky failed; check R); "
        "state unchanged");
  }
  Kt_ = Pxz_.transpose();
  llt_S_.solveInPlace(Kt_);
  K_ = Kt_.transpose();

  innovation_ = z - zp_;
  x_new_ = x_;
  x_new_.noalias() += K_ * innovation_;
  KS_.noalias() = K_ * S_;
  P_new_ = P_;
  P_new_.noalias() -= KS_ * K_.transpose();
  SymmetrizeInPlace(P_new_);
  if (spec_.project_mean) Project(x_new_);
  if (!AllFinite(x_new_) || !FactorScaled(P_new_)) {
    FactorScaled(P_);
    return absl::InternalError(
        "UKF update: the posterior covariance P - K S K^T is not positive definite (Cholesky of (n+lambda)P "
        "failed); state unchanged");
  }
  x_ = x_new_;
  P_ = P_new_;
  DrawFromFactor(x_);
  return absl::OkStatus();
}

}  // namespace atom
