// Unscented Kalman filter with Van der Merwe scaled sigma points, matching filterpy 1.4.5
// (MerweScaledSigmaPoints + UnscentedKalmanFilter; oracle: golden/filterpy_ukf_golden.json).
//
// State x ∈ Rⁿ, covariance P (n×n, symmetric positive definite), measurement z ∈ Rᵐ.
// Weights (α, β, κ):  λ = α²(n+κ) − n,  requires n + λ = α²(n+κ) > 0,
//   W_m[0] = λ/(n+λ),  W_c[0] = λ/(n+λ) + (1 − α² + β),  W_m[i] = W_c[i] = 1/(2(n+λ)), i = 1..2n.
// Sigma points: L = lower Cholesky factor of (n+λ)·P (L·Lᵀ = (n+λ)P), columns k = 0..n−1:
//   X[:,0] = x,  X[:,1+k] = x + L[:,k],  X[:,1+n+k] = x − L[:,k]        (n × (2n+1))
// Predict (process model f, noise Q):
//   X = sigma(x, P); F[:,i] = f(X[:,i]); x⁻ = Σ W_m[i] F[:,i];
//   P⁻ = Σ W_c[i] (F[:,i] − x⁻)(F[:,i] − x⁻)ᵀ + Q;  then X is RE-DRAWN as sigma(x⁻, P⁻).
// Update (measurement model h, noise R), with the current sigma points X (centre x):
//   Z[:,i] = h(Π(X[:,i]));  ẑ = Σ W_m Z;  S = Σ W_c (Z − ẑ)(Z − ẑ)ᵀ + R;
//   P_xz = Σ W_c (X − x)(Z − ẑ)ᵀ;  K = P_xz S⁻¹;  x ← x + K(z − ẑ);  P ← P − K S Kᵀ;
//   P is symmetrised ((P + Pᵀ)/2) and the sigma points are re-drawn from the new (x, P).
// The batch API exposes the same update for callers that evaluate h themselves (AToM solves
// one game per sigma point, in parallel): read measurement_points() (n × (2n+1)), write
// Z (m × (2n+1)) with Z[:,i] = h(measurement_points()[:,i]), call UpdateFromSigmaMeasurements.
//
// Bounds Π (keeping θ physical). With UkfSpec::lower_bound/upper_bound set, the measurement
// model is evaluated at Π(X[:,i]) = min(max(X[:,i], lower), upper) (coordinate-wise), i.e.
// the filter runs the unscented transform of the composite function h∘Π, exactly, with the
// unclamped sigma set. What this does: (1) the sigma set itself (hence x, P and the
// (X − x) terms of P_xz) is unchanged; (2) for a sigma point pushed past a bound, h is
// evaluated at the bound, so along that coordinate the transform sees a one-sided (flattened)
// response: ẑ is biased towards h at the bound, S and P_xz shrink in that direction, and the
// gain in that coordinate is reduced accordingly — no information is invented beyond the
// bound; (3) h never sees an unphysical input (v_max ≤ 0 or d < 0 in AToM). The mean itself
// may still leave the box; set UkfSpec::project_mean to clamp the posterior mean into it
// after every update (a projection: keeps it physical, leaves P unchanged, biased when the
// bound is active). For a strict bound (v_max > 0) give a small positive lower bound.
//
// Covariance hygiene: P is always symmetric positive definite. Every operation computes the
// new (x, P) into workspaces, checks the Cholesky factorisation (Eigen::LLT) of (n+λ)P and
// only then commits; on any failure it returns an error status naming what failed and leaves
// x, P and the sigma points exactly as they were.
//
// The authors' variant (a fresh filter every step: covariance reset to P0, α = 1, β = 2, κ = 0)
// is `set_covariance(P0)` before each Predict. Their library draws the update's sigma points
// before adding Q and never re-draws them (Q has no effect, docs/authors-code.md §1.6); to
// reproduce that exactly, also pass Q = 0 to Predict.
//
// Allocation: after Create, Predict/Update/UpdateFromSigmaMeasurements allocate nothing as
// long as the measurement dimension stays the one given in UkfSpec (a new dimension resizes
// the workspaces once). The callables are absl::FunctionRef (no allocation); inputs bind as
// Eigen::Ref, so pass plain matrices or blocks (an expression such as 0.1 * I makes a
// temporary). set_mean/set_covariance/set_state allocate nothing either. Not thread-safe:
// one filter per thread; the const accessors may be read concurrently with each other.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "absl/functional/function_ref.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace atom {

// Defaults: the authors' filter (α = 1, β = 2, κ = 0, docs/authors-code.md §1.6).
struct UkfParams {
  double alpha = 1.0;
  double beta = 2.0;
  double kappa = 0.0;
};

struct SigmaWeights {
  double lambda = 0.0;
  Eigen::VectorXd mean;        // W_m, 2n+1
  Eigen::VectorXd covariance;  // W_c, 2n+1
};

// InvalidArgument if n < 1, a parameter is not finite, or n + λ ≤ 0.
absl::StatusOr<SigmaWeights> MerweScaledWeights(int n, const UkfParams& params);
// The sigma points of (x, P) as an n × (2n+1) matrix (allocates; the filter has its own).
absl::StatusOr<Eigen::MatrixXd> MerweScaledSigmaPoints(const Eigen::VectorXd& x, const Eigen::MatrixXd& P,
                                                       const UkfParams& params);

struct UkfSpec {
  int state_dim = 0;
  int measurement_dim = 0;  // sizes the workspaces; other sizes work but resize once
  UkfParams params;
  // Optional box for Π, each empty (no bound) or of size state_dim; ±inf entries = unbounded.
  Eigen::VectorXd lower_bound;
  Eigen::VectorXd upper_bound;
  bool project_mean = false;  // clamp the posterior mean into the box after each update
};

class UnscentedKalmanFilter {
 public:
  // f(x, out): out = f(x), both of size n. h(x, out): out = h(x), of size m.
  using ProcessModel = absl::FunctionRef<void(const Eigen::Ref<const Eigen::VectorXd>&, Eigen::Ref<Eigen::VectorXd>)>;
  using MeasurementModel =
      absl::FunctionRef<void(const Eigen::Ref<const Eigen::VectorXd>&, Eigen::Ref<Eigen::VectorXd>)>;

  // Validates the spec and the initial state (sizes, finite, P symmetric positive definite).
  static absl::StatusOr<UnscentedKalmanFilter> Create(const UkfSpec& spec, const Eigen::VectorXd& x0,
                                                      const Eigen::MatrixXd& P0);

  int state_dim() const { return n_; }
  int num_sigma_points() const { return 2 * n_ + 1; }
  const UkfSpec& spec() const { return spec_; }
  const SigmaWeights& weights() const { return weights_; }

  const Eigen::VectorXd& mean() const { return x_; }
  const Eigen::MatrixXd& covariance() const { return P_; }
  // Replace the mean / covariance / both (validated as in Create; re-draws the sigma points).
  // On error nothing changes.
  absl::Status set_mean(const Eigen::Ref<const Eigen::VectorXd>& x);
  absl::Status set_covariance(const Eigen::Ref<const Eigen::MatrixXd>& P);
  absl::Status set_state(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::MatrixXd>& P);

  // Sigma points X of the current (x, P), n × (2n+1), and Π(X), where h must be evaluated.
  const Eigen::MatrixXd& sigma_points() const { return X_; }
  const Eigen::MatrixXd& measurement_points() const { return has_bounds_ ? X_projected_ : X_; }

  absl::Status Predict(ProcessModel f, const Eigen::Ref<const Eigen::MatrixXd>& Q);
  // Random walk: f(x) = x.
  absl::Status Predict(const Eigen::Ref<const Eigen::MatrixXd>& Q);

  // Evaluates h at measurement_points() and updates with z (size m) and R (m × m).
  absl::Status Update(MeasurementModel h, const Eigen::Ref<const Eigen::VectorXd>& z,
                      const Eigen::Ref<const Eigen::MatrixXd>& R);
  // Z (m × (2n+1)): Z[:,i] = h(measurement_points()[:,i]), computed by the caller.
  absl::Status UpdateFromSigmaMeasurements(const Eigen::Ref<const Eigen::MatrixXd>& Z,
                                           const Eigen::Ref<const Eigen::VectorXd>& z,
                                           const Eigen::Ref<const Eigen::MatrixXd>& R);

  // Diagnostics of the last update call: ẑ, S, K (meaningful only if it returned OK).
  const Eigen::VectorXd& predicted_measurement() const { return zp_; }
  const Eigen::MatrixXd& innovation_covariance() const { return S_; }
  const Eigen::MatrixXd& gain() const { return K_; }

 private:
  UnscentedKalmanFilter(const UkfSpec& spec, SigmaWeights weights);

  void ResizeMeasurementWorkspaces(int m);
  // Factorises (n+λ)·P into llt_; false if P is not positive definite.
  bool FactorScaled(const Eigen::MatrixXd& P);
  // X_ (and X_projected_) from x and the factor in llt_.
  void DrawFromFactor(const Eigen::VectorXd& x);
  void Project(Eigen::Ref<Eigen::VectorXd> v) const;

  UkfSpec spec_;
  int n_ = 0;
  SigmaWeights weights_;
  bool has_bounds_ = false;
  Eigen::VectorXd lower_, upper_;

  Eigen::VectorXd x_;
  Eigen::MatrixXd P_;

  // Workspaces (n: state, N = 2n+1 sigma points, m: measurement).
  Eigen::LLT<Eigen::MatrixXd> llt_;    // of (n+λ)P, n × n
  Eigen::MatrixXd scaled_P_;           // n × n
  Eigen::MatrixXd X_, X_projected_;    // n × N
  Eigen::MatrixXd F_;                  // n × N: f(X)
  Eigen::MatrixXd dX_, dXw_;           // n × N: deviations, and deviations · diag(W_c)
  Eigen::VectorXd x_new_;              // n
  Eigen::MatrixXd P_new_;              // n × n
  Eigen::MatrixXd Z_, dZ_, dZw_;       // m × N
  Eigen::VectorXd zp_, innovation_;    // m
  Eigen::MatrixXd S_, KS_;             // m × m, n × m
  Eigen::MatrixXd Pxz_, K_, Kt_;       // n × m, n × m, m × n
  Eigen::LLT<Eigen::MatrixXd> llt_S_;  // m × m
};

}  // namespace atom
