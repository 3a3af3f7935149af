// UKF against filterpy 1.4.5 (golden/filterpy_ukf_golden.json), a linear Kalman filter, and
// the covariance / bounds / allocation guarantees of atom/ukf.h.
#include "atom/ukf.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <string>

#include "tests/testing/golden.h"

#include "tests/testing/allocation_counter.h"

namespace atom {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using testing::LoadGolden;
using testing::MaxRelError;
using testing::ToMatrix;
using testing::ToVector;

constexpr double kTol = 1e-9;

UkfParams ParamsOf(const nlohmann::json& j) {
  return UkfParams{j["alpha"].get<double>(), j["beta"].get<double>(), j["kappa"].get<double>()};
}

TEST(MerweWeightsTest, MatchFilterpyForAllParameterSets) {
  const nlohmann::json golden = LoadGolden("filterpy_ukf_golden.json");
  ASSERT_EQ(golden["weights"].size(), 6u);
  for (const auto& set : golden["weights"]) {
    const int n = set["n"].get<int>();
    SCOPED_TRACE("n=" + std::to_string(n) + " alpha=" + std::to_string(set["alpha"].get<double>()));
    absl::StatusOr<SigmaWeights> w = MerweScaledWeights(n, ParamsOf(set));
    ASSERT_TRUE(w.ok()) << w.status();
    EXPECT_NEAR(w->lambda, set["lambda"].get<double>(), kTol);
    EXPECT_LE(MaxRelError(w->mean, ToVector(set["Wm"])), kTol);
    EXPECT_LE(MaxRelError(w->covariance, ToVector(set["Wc"])), kTol);
    EXPECT_NEAR(w->mean.sum(), 1.0, 1e-9 * w->mean.cwiseAbs().maxCoeff());
  }
}

TEST(MerweWeightsTest, RejectsDegenerateScaling) {
  EXPECT_EQ(MerweScaledWeights(2, {1.0, 2.0, -2.0}).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(MerweScaledWeights(0, {}).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(MerweScaledWeights(2, {NAN, 2.0, 0.0}).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(MerweSigmaPointsTest, MatchFilterpy) {
  const nlohmann::json golden = LoadGolden("filterpy_ukf_golden.json");
  ASSERT_EQ(golden["sigma_points"].size(), 2u);
  for (const auto& set : golden["sigma_points"]) {
    const VectorXd x = ToVector(set["x"]);
    const MatrixXd P = ToMatrix(set["P"]);
    // Golden rows are sigma points; ours are columns.
    const MatrixXd expected = ToMatrix(set["sigmas"]).transpose();
    absl::StatusOr<MatrixXd> X = MerweScaledSigmaPoints(x, P, ParamsOf(set));
    ASSERT_TRUE(X.ok()) << X.status();
    EXPECT_LE(MaxRelError(*X, expected), kTol);

    UkfSpec spec;
    spec.state_dim = 2;
    spec.params = ParamsOf(set);
    absl::StatusOr<UnscentedKalmanFilter> ukf = UnscentedKalmanFilter::Create(spec, x, P);
    ASSERT_TRUE(ukf.ok()) << ukf.status();
    EXPECT_LE(MaxRelError(ukf->sigma_points(), expected), kTol);
  }
}

// The authors' filter (α = 1, β = 2, κ = 0, P = I, n = 4): sigma points θ ± 2·e_j
// (docs/authors-code.md §1.6).
TEST(MerweSigmaPointsTest, AuthorsFilterHasGammaTwo) {
  const VectorXd theta = (VectorXd(4) << 2.0, 2.0, 0.8, 0.8).finished();
  absl::StatusOr<MatrixXd> X = MerweScaledSigmaPoints(theta, MatrixXd::Identity(4, 4), UkfParams{});
  ASSERT_TRUE(X.ok());
  for (int j = 0; j < 4; ++j) {
    EXPECT_LE(MaxRelError(X->col(1 + j), theta + 2.0 * VectorXd::Unit(4, j)), 1e-15);
    EXPECT_LE(MaxRelError(X->col(5 + j), theta - 2.0 * VectorXd::Unit(4, j)), 1e-15);
  }
  EXPECT_NEAR((*X)(2, 7), -1.2, 1e-15);  // v = 0.8 → −1.2, as in the notes
}

// The models of the golden runs (recovered from the data; every step below checks them).
// rw2_*: random walk f(x) = x, h(x) = [x0 + x1²/2, x0·x1].
// cv4_linear: x = [px, vx, py, vy], f = constant velocity over dt, h = [px, py].
struct RunModels {
  std::function<void(const Eigen::Ref<const VectorXd>&, Eigen::Ref<VectorXd>)> f;
  std::function<void(const Eigen::Ref<const VectorXd>&, Eigen::Ref<VectorXd>)> h;
};

MatrixXd CvTransition(double dt) {
  MatrixXd F = MatrixXd::Identity(4, 4);
  F(0, 1) = dt;
  F(2, 3) = dt;
  return F;
}
MatrixXd CvObservation() {
  MatrixXd H = MatrixXd::Zero(2, 4);
  H(0, 0) = 1.0;
  H(1, 2) = 1.0;
  return H;
}

RunModels ModelsFor(const std::string& name, double dt) {
  if (name.rfind("rw2_", 0) == 0) {
    return {[](const Eigen::Ref<const VectorXd>& x, Eigen::Ref<VectorXd> out) { out = x; },
            [](const Eigen::Ref<const VectorXd>& x, Eigen::Ref<VectorXd> z) {
              z(0) = x(0) + 0.5 * x(1) * x(1);
              z(1) = x(0) * x(1);
            }};
  }
  const MatrixXd F = CvTransition(dt);
  const MatrixXd H = CvObservation();
  return {[F](const Eigen::Ref<const VectorXd>& x, Eigen::Ref<VectorXd> out) { out = F * x; },
          [H](const Eigen::Ref<const VectorXd>& x, Eigen::Ref<VectorXd> z) { z = H * x; }};
}

TEST(UkfGoldenTest, EveryStepOfEveryRunMatchesFilterpy) {
  const nlohmann::json golden = LoadGolden("filterpy_ukf_golden.json");
  ASSERT_EQ(golden["runs"].size(), 3u);
  for (const auto& run : golden["runs"]) {
    const std::string name = run["name"].get<std::string>();
    SCOPED_TRACE(name);
    const VectorXd x0 = ToVector(run["x0"]);
    const MatrixXd Q = ToMatrix(run["Q"]);
    const MatrixXd R = ToMatrix(run["R"]);
    const RunModels models = ModelsFor(name, run["dt"].get<double>());
    UkfSpec spec;
    spec.state_dim = static_cast<int>(x0.size());
    spec.measurement_dim = static_cast<int>(R.rows());
    spec.params = ParamsOf(run);
    absl::StatusOr<UnscentedKalmanFilter> ukf = UnscentedKalmanFilter::Create(spec, x0, ToMatrix(run["P0"]));
    ASSERT_TRUE(ukf.ok()) << ukf.status();
    double max_error = 0.0;
    int step_index = 0;
    ASSERT_GE(run["steps"].size(), 8u);
    for (const auto& step : run["steps"]) {
      SCOPED_TRACE("step " + std::to_string(step_index++));
      ASSERT_TRUE(ukf->Predict(models.f, Q).ok());
      const double e_prior = std::max(MaxRelError(ukf->mean(), ToVector(step["x_prior"])),
                                      MaxRelError(ukf->covariance(), ToMatrix(step["P_prior"])));
      ASSERT_TRUE(ukf->Update(models.h, ToVector(step["z"]), R).ok());
      const double e_update = std::max({MaxRelError(ukf->predicted_measurement(), ToVector(step["z_pred"])),
                                        MaxRelError(ukf->innovation_covariance(), ToMatrix(step["S"])),
                                        MaxRelError(ukf->gain(), ToMatrix(step["K"]))});
      const double e_post = std::max(MaxRelError(ukf->mean(), ToVector(step["x_post"])),
                                     MaxRelError(ukf->covariance(), ToMatrix(step["P_post"])));
      EXPECT_LE(e_prior, kTol);
      EXPECT_LE(e_update, kTol);
      EXPECT_LE(e_post, kTol);
      max_error = std::max({max_error, e_prior, e_update, e_post});
    }
    std::printf("[ golden   ] %s: max rel error %.3g over %zu steps\n", name.c_str(), max_error, run["steps"].size());
  }
}

// The batch API (caller evaluates h per sigma point) is the same update.
TEST(UkfGoldenTest, BatchUpdateEqualsCallableUpdate) {
  const nlohmann::json golden = LoadGolden("filterpy_ukf_golden.json");
  const auto& run = golden["runs"][0];
  const RunModels models = ModelsFor(run["name"].get<std::string>(), run["dt"].get<double>());
  UkfSpec spec;
  spec.state_dim = 2;
  spec.measurement_dim = 2;
  spec.params = ParamsOf(run);
  absl::StatusOr<UnscentedKalmanFilter> a =
      UnscentedKalmanFilter::Create(spec, ToVector(run["x0"]), ToMatrix(run["P0"]));
  absl::StatusOr<UnscentedKalmanFilter> b = a;
  ASSERT_TRUE(a.ok());
  const MatrixXd Q = ToMatrix(run["Q"]);
  const MatrixXd R = ToMatrix(run["R"]);
  MatrixXd Z(2, b->num_sigma_points());
  for (const auto& step : run["steps"]) {
    ASSERT_TRUE(a->Predict(models.f, Q).ok());
    ASSERT_TRUE(a->Update(models.h, ToVector(step["z"]), R).ok());
    ASSERT_TRUE(b->Predict(Q).ok());  // random walk
    for (int i = 0; i < Z.cols(); ++i) models.h(b->measurement_points().col(i), Z.col(i));
    ASSERT_TRUE(b->UpdateFromSigmaMeasurements(Z, ToVector(step["z"]), R).ok());
    EXPECT_EQ(a->mean(), b->mean());
    EXPECT_EQ(a->covariance(), b->covariance());
    EXPECT_LE(MaxRelError(b->mean(), ToVector(step["x_post"])), kTol);
  }
}

// On a linear-Gaussian model the UKF is exactly the Kalman filter.
TEST(UkfLinearTest, ConstantVelocityRunEqualsKalmanFilter) {
  const nlohmann::json golden = LoadGolden("filterpy_ukf_golden.json");
  const auto& run = golden["runs"][2];
  ASSERT_EQ(run["name"].get<std::string>(), "cv4_linear");
  const double dt = run["dt"].get<double>();
  const MatrixXd F = CvTransition(dt);
  const MatrixXd H = CvObservation();
  const MatrixXd Q = ToMatrix(run["Q"]);
  const MatrixXd R = ToMatrix(run["R"]);
  VectorXd x = ToVector(run["x0"]);
  MatrixXd P = ToMatrix(run["P0"]);
  const RunModels models = ModelsFor("cv4_linear", dt);
  UkfSpec spec;
  spec.state_dim = 4;
  spec.params = ParamsOf(run);
  absl::StatusOr<UnscentedKalmanFilter> ukf = UnscentedKalmanFilter::Create(spec, x, P);
  ASSERT_TRUE(ukf.ok());
  double max_error = 0.0;
  for (const auto& step : run["steps"]) {
    const VectorXd z = ToVector(step["z"]);
    x = F * x;
    P = F * P * F.transpose() + Q;
    const MatrixXd S = H * P * H.transpose() + R;
    const MatrixXd K = P * H.transpose() * S.inverse();
    x += K * (z - H * x);
    P = (MatrixXd::Identity(4, 4) - K * H) * P;
    ASSERT_TRUE(ukf->Predict(models.f, Q).ok());
    ASSERT_TRUE(ukf->Update(models.h, z, R).ok());
    EXPECT_LE(MaxRelError(ukf->gain(), K), kTol);
    EXPECT_LE(MaxRelError(ukf->mean(), x), kTol);
    EXPECT_LE(MaxRelError(ukf->covariance(), P), kTol);
    max_error = std::max({max_error, MaxRelError(ukf->mean(), x), MaxRelError(ukf->covariance(), P)});
  }
  std::printf("[ linear   ] UKF vs KF: max rel error %.3g\n", max_error);
}

UnscentedKalmanFilter MakeFilter(int n, const UkfSpec& base = {}) {
  UkfSpec spec = base;
  spec.state_dim = n;
  absl::StatusOr<UnscentedKalmanFilter> ukf =
      UnscentedKalmanFilter::Create(spec, VectorXd::LinSpaced(n, 0.5, 1.5), 0.2 * MatrixXd::Identity(n, n));
  EXPECT_TRUE(ukf.ok()) << ukf.status();
  return *std::move(ukf);
}

void ExpectUnchanged(const UnscentedKalmanFilter& ukf, const VectorXd& x, const MatrixXd& P, const MatrixXd& X) {
  EXPECT_EQ(ukf.mean(), x);
  EXPECT_EQ(ukf.covariance(), P);
  EXPECT_EQ(ukf.sigma_points(), X);
}

TEST(UkfCovarianceTest, NonPositiveDefiniteCovarianceIsAClearErrorAndChangesNothing) {
  UnscentedKalmanFilter ukf = MakeFilter(2);
  const VectorXd x = ukf.mean();
  const MatrixXd P = ukf.covariance();
  const MatrixXd X = ukf.sigma_points();

  const MatrixXd indefinite = (MatrixXd(2, 2) << 1.0, 2.0, 2.0, 1.0).finished();
  absl::Status s = ukf.set_covariance(indefinite);
  EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(s.message().find("not positive definite"), std::string::npos) << s;
  ExpectUnchanged(ukf, x, P, X);

  EXPECT_EQ(ukf.set_covariance((MatrixXd(2, 2) << 1.0, 0.5, 0.0, 1.0).finished()).code(),
            absl::StatusCode::kInvalidArgument);  // not symmetric
  EXPECT_EQ(ukf.set_covariance(MatrixXd::Identity(3, 3)).code(), absl::StatusCode::kInvalidArgument);
  ExpectUnchanged(ukf, x, P, X);

  // A process noise that makes P⁻ indefinite.
  s = ukf.Predict(-2.0 * P);
  EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(s.message().find("predicted covariance"), std::string::npos) << s;
  ExpectUnchanged(ukf, x, P, X);

  // A measurement noise that makes S indefinite.
  auto h = [](const Eigen::Ref<const VectorXd>& v, Eigen::Ref<VectorXd> z) { z = v; };
  s = ukf.Update(h, VectorXd::Zero(2), -10.0 * MatrixXd::Identity(2, 2));
  EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(s.message().find("innovation covariance"), std::string::npos) << s;
  ExpectUnchanged(ukf, x, P, X);

  // A negative-definite R that leaves S positive definite but makes P − K S Kᵀ indefinite.
  s = ukf.Update(h, VectorXd::Zero(2), -0.1 * MatrixXd::Identity(2, 2));
  EXPECT_EQ(s.code(), absl::StatusCode::kInternal);
  EXPECT_NE(s.message().find("posterior covariance"), std::string::npos) << s;
  ExpectUnchanged(ukf, x, P, X);

  // A measurement model producing NaN.
  auto bad_h = [](const Eigen::Ref<const VectorXd>& v, Eigen::Ref<VectorXd> z) { z.setConstant(NAN); };
  EXPECT_EQ(ukf.Update(bad_h, VectorXd::Zero(2), MatrixXd::Identity(2, 2)).code(), absl::StatusCode::kInvalidArgument);
  ExpectUnchanged(ukf, x, P, X);

  // The filter still works afterwards.
  EXPECT_TRUE(ukf.Update(h, VectorXd::Zero(2), MatrixXd::Identity(2, 2)).ok());
  EXPECT_LT(ukf.covariance().trace(), P.trace());

  UkfSpec spec;
  spec.state_dim = 2;
  EXPECT_EQ(UnscentedKalmanFilter::Create(spec, VectorXd::Zero(2), indefinite).status().code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(UnscentedKalmanFilter::Create(spec, VectorXd::Constant(2, NAN), MatrixXd::Identity(2, 2)).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(UkfCovarianceTest, CovarianceStaysSymmetric) {
  UnscentedKalmanFilter ukf = MakeFilter(3);
  auto h = [](const Eigen::Ref<const VectorXd>& v, Eigen::Ref<VectorXd> z) {
    z(0) = std::sin(v(0)) * v(1);
    z(1) = v(2) * v(2) + v(0);
  };
  for (int k = 0; k < 20; ++k) {
    ASSERT_TRUE(ukf.Predict(1e-3 * MatrixXd::Identity(3, 3)).ok());
    ASSERT_TRUE(ukf.Update(h, (Eigen::Vector2d() << 0.3, 1.1).finished(), 0.01 * MatrixXd::Identity(2, 2)).ok());
    EXPECT_EQ(ukf.covariance(), ukf.covariance().transpose());
  }
}

// The authors' variant: reset P to P0 before every step.
TEST(UkfCovarianceTest, ResetToPriorEveryStepIsSetCovariance) {
  UnscentedKalmanFilter ukf = MakeFilter(2);
  const MatrixXd P0 = MatrixXd::Identity(2, 2);
  auto h = [](const Eigen::Ref<const VectorXd>& v, Eigen::Ref<VectorXd> z) { z = v; };
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE(ukf.set_covariance(P0).ok());
    EXPECT_EQ(ukf.covariance(), P0);
    // γ = √n for α = 1, κ = 0.
    EXPECT_LE(MaxRelError(ukf.sigma_points().col(1) - ukf.mean(), std::sqrt(2.0) * VectorXd::Unit(2, 0)), 1e-15);
    ASSERT_TRUE(ukf.Predict(MatrixXd::Identity(2, 2)).ok());
    ASSERT_TRUE(ukf.Update(h, VectorXd::Ones(2), MatrixXd::Identity(2, 2)).ok());
  }
}

TEST(UkfBoundsTest, MeasurementModelOnlySeesProjectedSigmaPoints) {
  // θ = [v_max, d] with v_max ≥ 0.05 and d ≥ 0, near the bounds so that sigma points cross them.
  UkfSpec spec;
  spec.state_dim = 2;
  spec.lower_bound = (VectorXd(2) << 0.05, 0.0).finished();
  const VectorXd x0 = (VectorXd(2) << 0.3, 0.2).finished();
  const MatrixXd P0 = 0.25 * MatrixXd::Identity(2, 2);  // γ·σ = √2·0.5 ≈ 0.71 > x0
  absl::StatusOr<UnscentedKalmanFilter> bounded = UnscentedKalmanFilter::Create(spec, x0, P0);
  ASSERT_TRUE(bounded.ok());
  EXPECT_LT(bounded->sigma_points().row(0).minCoeff(), 0.05);  // the raw set crosses the bound
  EXPECT_GE(bounded->measurement_points().row(0).minCoeff(), 0.05);
  EXPECT_GE(bounded->measurement_points().row(1).minCoeff(), 0.0);
  EXPECT_EQ(bounded->measurement_points().col(0), x0);

  double min_seen_v = 1e9, min_seen_d = 1e9;
  auto h = [&](const Eigen::Ref<const VectorXd>& th, Eigen::Ref<VectorXd> z) {
    min_seen_v = std::min(min_seen_v, th(0));
    min_seen_d = std::min(min_seen_d, th(1));
    z(0) = std::log(th(0)) + th(1);  // undefined for v ≤ 0
    z(1) = th(0) * th(1);
  };
  // Reference: an unbounded filter whose measurement model is h∘Π.
  UkfSpec free_spec = spec;
  free_spec.lower_bound.resize(0);
  absl::StatusOr<UnscentedKalmanFilter> reference = UnscentedKalmanFilter::Create(free_spec, x0, P0);
  ASSERT_TRUE(reference.ok());
  auto h_projected = [&](const Eigen::Ref<const VectorXd>& th, Eigen::Ref<VectorXd> z) {
    const VectorXd p = th.cwiseMax(spec.lower_bound);
    z(0) = std::log(p(0)) + p(1);
    z(1) = p(0) * p(1);
  };
  const VectorXd z = (VectorXd(2) << -2.0, 0.01).finished();
  const MatrixXd R = 0.01 * MatrixXd::Identity(2, 2);
  for (int k = 0; k < 5; ++k) {
    ASSERT_TRUE(bounded->Predict(0.01 * MatrixXd::Identity(2, 2)).ok());
    ASSERT_TRUE(reference->Predict(0.01 * MatrixXd::Identity(2, 2)).ok());
    ASSERT_TRUE(bounded->Update(h, z, R).ok());
    ASSERT_TRUE(reference->Update(h_projected, z, R).ok());
    EXPECT_EQ(bounded->mean(), reference->mean());
    EXPECT_EQ(bounded->covariance(), reference->covariance());
  }
  EXPECT_GE(min_seen_v, 0.05);
  EXPECT_GE(min_seen_d, 0.0);
  EXPECT_TRUE(std::isfinite(bounded->mean().sum()));
}

TEST(UkfBoundsTest, ProjectMeanKeepsTheEstimateInsideTheBox) {
  UkfSpec spec;
  spec.state_dim = 2;
  spec.lower_bound = (VectorXd(2) << 0.05, 0.0).finished();
  spec.upper_bound = (VectorXd(2) << 3.0, 5.0).finished();
  spec.project_mean = true;
  absl::StatusOr<UnscentedKalmanFilter> ukf =
      UnscentedKalmanFilter::Create(spec, (VectorXd(2) << 0.3, 0.2).finished(), 0.25 * MatrixXd::Identity(2, 2));
  ASSERT_TRUE(ukf.ok());
  // A linear measurement pulling both coordinates far below the bounds.
  auto h = [](const Eigen::Ref<const VectorXd>& th, Eigen::Ref<VectorXd> z) { z = th; };
  spec.project_mean = false;
  absl::StatusOr<UnscentedKalmanFilter> unprojected =
      UnscentedKalmanFilter::Create(spec, (VectorXd(2) << 0.3, 0.2).finished(), 0.25 * MatrixXd::Identity(2, 2));
  ASSERT_TRUE(unprojected.ok());
  ASSERT_TRUE(unprojected->Update(h, VectorXd::Constant(2, -4.0), 0.01 * MatrixXd::Identity(2, 2)).ok());
  for (int k = 0; k < 4; ++k) {
    ASSERT_TRUE(ukf->Predict(0.01 * MatrixXd::Identity(2, 2)).ok());
    ASSERT_TRUE(ukf->Update(h, VectorXd::Constant(2, -4.0), 0.01 * MatrixXd::Identity(2, 2)).ok());
    EXPECT_GE(ukf->mean()(0), 0.05);
    EXPECT_GE(ukf->mean()(1), 0.0);
  }
  EXPECT_EQ(ukf->mean(), spec.lower_bound);
  EXPECT_LT(unprojected->mean()(1), 0.0);  // without the projection the mean leaves the box
}

TEST(UkfSpecTest, RejectsBadSpecs) {
  UkfSpec spec;
  spec.state_dim = 2;
  spec.lower_bound = VectorXd::Zero(3);
  EXPECT_EQ(UnscentedKalmanFilter::Create(spec, VectorXd::Zero(2), MatrixXd::Identity(2, 2)).status().code(),
            absl::StatusCode::kInvalidArgument);
  spec.lower_bound = VectorXd::Constant(2, 1.0);
  spec.upper_bound = VectorXd::Constant(2, 0.0);
  EXPECT_EQ(UnscentedKalmanFilter::Create(spec, VectorXd::Zero(2), MatrixXd::Identity(2, 2)).status().code(),
            absl::StatusCode::kInvalidArgument);
  UnscentedKalmanFilter ukf = MakeFilter(2);
  auto h = [](const Eigen::Ref<const VectorXd>& v, Eigen::Ref<VectorXd> z) { z = v; };
  EXPECT_EQ(ukf.Predict(MatrixXd::Identity(3, 3)).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ukf.UpdateFromSigmaMeasurements(MatrixXd::Zero(2, 4), VectorXd::Zero(2), MatrixXd::Identity(2, 2)).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ukf.Update(h, VectorXd::Constant(2, INFINITY), MatrixXd::Identity(2, 2)).code(),
            absl::StatusCode::kInvalidArgument);
}

// AToM sizes: θ of 2 and 3 agents (n = 4, 6), measurements of their joint states (m = 8, 12).
TEST(UkfAllocationTest, PredictAndUpdateDoNotAllocate) {
  for (const auto& [n, m] : {std::pair{4, 8}, std::pair{6, 12}}) {
    UkfSpec spec;
    spec.state_dim = n;
    spec.measurement_dim = m;
    spec.lower_bound = VectorXd::Constant(n, 0.05);
    absl::StatusOr<UnscentedKalmanFilter> ukf =
        UnscentedKalmanFilter::Create(spec, VectorXd::LinSpaced(n, 0.8, 2.0), 0.3 * MatrixXd::Identity(n, n));
    ASSERT_TRUE(ukf.ok());
    const MatrixXd Q = 0.01 * MatrixXd::Identity(n, n);
    const MatrixXd R = 0.1 * MatrixXd::Identity(m, m);
    const VectorXd z = VectorXd::LinSpaced(m, 0.0, 1.0);
    const MatrixXd P_reset = 0.3 * MatrixXd::Identity(n, n);
    MatrixXd Z(m, 2 * n + 1);
    auto h = [n, m](const Eigen::Ref<const VectorXd>& th, Eigen::Ref<VectorXd> out) {
      for (int i = 0; i < m; ++i) out(i) = std::tanh(th(i % n)) + 0.1 * th((i + 1) % n) * th(i % n);
    };
    auto f = [](const Eigen::Ref<const VectorXd>& x, Eigen::Ref<VectorXd> out) { out = 0.99 * x; };
    ASSERT_TRUE(ukf->Predict(Q).ok());
    ASSERT_TRUE(ukf->Update(h, z, R).ok());

    const long before = testing::Allocations();
    for (int k = 0; k < 5; ++k) {
      ASSERT_TRUE(ukf->Predict(Q).ok());
      ASSERT_TRUE(ukf->Update(h, z, R).ok());
      ASSERT_TRUE(ukf->Predict(f, Q).ok());
      for (int i = 0; i < Z.cols(); ++i) h(ukf->measurement_points().col(i), Z.col(i));
      ASSERT_TRUE(ukf->UpdateFromSigmaMeasurements(Z, z, R).ok());
      ASSERT_TRUE(ukf->set_covariance(P_reset).ok());
    }
    EXPECT_EQ(testing::Allocations() - before, 0) << "n=" << n << " m=" << m;
  }
  // The counter itself works.
  const long before = testing::Allocations();
  auto* p = new std::string(64, 'x');
  delete p;
  EXPECT_GT(testing::Allocations(), before);
}

}  // namespace
}  // namespace atom
