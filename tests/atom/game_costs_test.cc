// Finite-difference checks of every game cost term's gradient and Hessian and of every dynamics
// model's Jacobians.
#include "atom/game_costs.h"

#include <memory>
#include <random>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "atom/dynamics.h"
#include "atom/geometry.h"

namespace atom {
namespace {

constexpr double kH = 1e-6;

class DynamicsJacobians : public ::testing::TestWithParam<DynamicsKind> {};

TEST_P(DynamicsJacobians, MatchFiniteDifferencesOfTheDiscreteStep) {
  const JointDynamics dyn({GetParam(), GetParam()}, 0.7);
  const int n = dyn.state_dim(), m = dyn.control_dim();
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> uni(-2.0, 2.0);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd x(n), u(m);
    for (int i = 0; i < n; ++i) x[i] = uni(rng);
    for (int i = 0; i < m; ++i) u[i] = uni(rng);
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n), B = Eigen::MatrixXd::Zero(n, m);
    dyn.Linearize(x, u, A, B);
    Eigen::MatrixXd A_fd(n, n), B_fd(n, m);
    Eigen::VectorXd plus(n), minus(n);
    for (int j = 0; j < n; ++j) {
      Eigen::VectorXd e = Eigen::VectorXd::Zero(n);
      e[j] = kH;
      dyn.Step(x + e, u, plus);
      dyn.Step(x - e, u, minus);
      A_fd.col(j) = (plus - minus) / (2 * kH);
    }
    for (int j = 0; j < m; ++j) {
      Eigen::VectorXd e = Eigen::VectorXd::Zero(m);
      e[j] = kH;
      dyn.Step(x, u + e, plus);
      dyn.Step(x, u - e, minus);
      B_fd.col(j) = (plus - minus) / (2 * kH);
    }
    EXPECT_LT((A - A_fd).cwiseAbs().maxCoeff(), 1e-7);
    EXPECT_LT((B - B_fd).cwiseAbs().maxCoeff(), 1e-7);
    // NextVelocity is the velocity an observer sees at the next knot.
    Eigen::VectorXd next(n);
    dyn.Step(x, u, next);
    for (int i = 0; i < 2; ++i) {
      const Vec2 v = dyn.NextVelocity(x, u, i);
      if (GetParam() == DynamicsKind::kSingleIntegrator) {
        EXPECT_TRUE(v.isApprox((dyn.Position(next, i) - dyn.Position(x, i)) / 0.7));
      } else if (GetParam() == DynamicsKind::kDoubleIntegrator) {
        EXPECT_TRUE(v.isApprox(next.segment<2>(dyn.StateOffset(i) + 2)));
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllModels, DynamicsJacobians,
                         ::testing::Values(DynamicsKind::kSingleIntegrator, DynamicsKind::kDoubleIntegrator,
                                           DynamicsKind::kUnicycle),
                         [](const auto& info) { return std::string(DynamicsKindName(info.param)); });

TEST(DynamicsKind, ParsesItsNamesAndRejectsOthers) {
  EXPECT_EQ(ParseDynamicsKind("unicycle").value(), DynamicsKind::kUnicycle);
  EXPECT_EQ(ParseDynamicsKind("bicycle").status().code(), absl::StatusCode::kInvalidArgument);
}

struct CostCase {
  DynamicsKind dynamics;
  GoalCostShape goal;
  double smoothing;
};

class CostDerivatives : public ::testing::TestWithParam<CostCase> {
 protected:
  // Three agents near each other and near a wall block, so that goal, speed, proximity and
  // obstacle terms are all active for player 0.
  void SetUp() override {
    spec_.dynamics.assign(3, GetParam().dynamics);
    spec_.goals = {Vec2(5, 1), Vec2(-3, 0), Vec2(0, 4)};
    spec_.radii.assign(3, 0.25);
    spec_.obstacles.polygons = {Rectangle(-1.0, -3.0, 3.0, -0.3)};
    spec_.horizon = 10;
    spec_.costs.goal_shape = GetParam().goal;
    spec_.costs.activation_smoothing = GetParam().smoothing;
    spec_.costs.hessian = HessianMode::kExact;
    dyn_ = std::make_unique<JointDynamics>(spec_.dynamics, spec_.dt);
    costs_ = std::make_unique<GameCosts>(spec_, *dyn_);
    theta_.resize(6);
    theta_ << 0.6, 1.5, 0.8, 1.2, 0.7, 2.0;
  }

  Eigen::VectorXd RandomState(std::mt19937_64& rng) {
    std::uniform_real_distribution<double> jitter(-0.15, 0.15);
    Eigen::VectorXd x(dyn_->state_dim());
    const Vec2 p[3] = {Vec2(0.3, 0.0), Vec2(1.1, 0.35), Vec2(0.2, 0.9)};  // within d of each other
    for (int i = 0; i < 3; ++i) {
      const int o = dyn_->StateOffset(i);
      x.segment<2>(o) = p[i] + Vec2(jitter(rng), jitter(rng));
      if (GetParam().dynamics == DynamicsKind::kDoubleIntegrator) x.segment<2>(o + 2) << 0.9 + jitter(rng), 0.4;
      if (GetParam().dynamics == DynamicsKind::kUnicycle) x.segment<2>(o + 2) << 0.3 + jitter(rng), 1.1 + jitter(rng);
    }
    return x;
  }

  GameSpec spec_;
  std::unique_ptr<JointDynamics> dyn_;
  std::unique_ptr<GameCosts> costs_;
  Eigen::VectorXd theta_;
};

TEST_P(CostDerivatives, StateGradientAndHessianMatchFiniteDifferences) {
  std::mt19937_64 rng(11);
  const int n = dyn_->state_dim();
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd x = RandomState(rng);
    for (int i = 0; i < 3; ++i) {
      const int k = 4;
      Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(n, n);
      Eigen::VectorXd q = Eigen::VectorXd::Zero(n);
      costs_->AddStateDerivatives(i, k, x, theta_, &Q, q);
      Eigen::VectorXd q_fd(n);
      Eigen::MatrixXd Q_fd(n, n);
      for (int j = 0; j < n; ++j) {
        Eigen::VectorXd e = Eigen::VectorXd::Zero(n);
        e[j] = kH;
        q_fd[j] = (costs_->StateCost(i, k, x + e, theta_) - costs_->StateCost(i, k, x - e, theta_)) / (2 * kH);
        Eigen::VectorXd gp = Eigen::VectorXd::Zero(n), gm = Eigen::VectorXd::Zero(n);
        costs_->AddStateDerivatives(i, k, x + e, theta_, nullptr, gp);
        costs_->AddStateDerivatives(i, k, x - e, theta_, nullptr, gm);
        Q_fd.col(j) = (gp - gm) / (2 * kH);
      }
      EXPECT_LT((q - q_fd).cwiseAbs().maxCoeff(), 1e-5 * std::max(1.0, q.cwiseAbs().maxCoeff()))
          << "player " << i << "\n"
          << q.transpose() << "\n"
          << q_fd.transpose();
      EXPECT_LT((Q - Q_fd).cwiseAbs().maxCoeff(), 1e-4 * std::max(1.0, Q.cwiseAbs().maxCoeff()))
          << "player " << i << "\n"
          << Q << "\n\n"
          << Q_fd;
    }
  }
}

TEST_P(CostDerivatives, ControlGradientAndHessianMatchFiniteDifferences) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> uni(-1.5, 1.5);
  const int m = dyn_->control_dim();
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd u(m);
    for (int j = 0; j < m; ++j) u[j] = uni(rng);
    for (int i = 0; i < 3; ++i) {
      Eigen::Matrix2d R;
      Eigen::Vector2d r;
      costs_->ControlDerivatives(i, u, theta_, &R, &r);
      Eigen::Vector2d r_fd;
      Eigen::Matrix2d R_fd;
      for (int j = 0; j < 2; ++j) {
        Eigen::VectorXd e = Eigen::VectorXd::Zero(m);
        e[2 * i + j] = kH;
        r_fd[j] = (costs_->ControlCost(i, u + e, theta_) - costs_->ControlCost(i, u - e, theta_)) / (2 * kH);
        Eigen::Matrix2d unused;
        Eigen::Vector2d rp, rm;
        costs_->ControlDerivatives(i, u + e, theta_, &unused, &rp);
        costs_->ControlDerivatives(i, u - e, theta_, &unused, &rm);
        R_fd.col(j) = (rp - rm) / (2 * kH);
      }
      EXPECT_LT((r - r_fd).cwiseAbs().maxCoeff(), 1e-5 * std::max(1.0, r.cwiseAbs().maxCoeff()));
      EXPECT_LT((R - R_fd).cwiseAbs().maxCoeff(), 1e-4 * std::max(1.0, R.cwiseAbs().maxCoeff()));
    }
  }
}

// Gauss–Newton drops exactly the negative curvature and keeps every player's Q positive semidefinite.
TEST_P(CostDerivatives, GaussNewtonHessiansArePositiveSemidefinite) {
  spec_.costs.hessian = HessianMode::kGaussNewton;
  GameCosts gn(spec_, *dyn_);
  std::mt19937_64 rng(17);
  const int n = dyn_->state_dim();
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd x = RandomState(rng);
    for (int i = 0; i < 3; ++i) {
      Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(n, n);
      Eigen::VectorXd q = Eigen::VectorXd::Zero(n);
      gn.AddStateDerivatives(i, 5, x, theta_, &Q, q);
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Q);
      EXPECT_GE(eig.eigenvalues().minCoeff(), -1e-9 * std::max(1.0, eig.eigenvalues().maxCoeff()));
      Eigen::MatrixXd Q_exact = Eigen::MatrixXd::Zero(n, n);
      Eigen::VectorXd q_exact = Eigen::VectorXd::Zero(n);
      costs_->AddStateDerivatives(i, 5, x, theta_, &Q_exact, q_exact);
      EXPECT_TRUE(q.isApprox(q_exact)) << "the approximation changes curvature only";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Variants, CostDerivatives,
                         ::testing::Values(CostCase{DynamicsKind::kSingleIntegrator, GoalCostShape::kDistance, 0.1},
                                           CostCase{DynamicsKind::kDoubleIntegrator, GoalCostShape::kQuadratic, 0.1},
                                           CostCase{DynamicsKind::kDoubleIntegrator, GoalCostShape::kDistance, 0.0},
                                           CostCase{DynamicsKind::kUnicycle, GoalCostShape::kQuadratic, 0.2}),
                         [](const auto& info) {
                           return std::string(DynamicsKindName(info.param.dynamics)) +
                                  (info.param.goal == GoalCostShape::kQuadratic ? "_quadratic" : "_distance") +
                                  (info.param.smoothing > 0 ? "_smooth" : "_hinge");
                         });

// The smoothed hinge is exactly ilqgames' ½s² (plus a constant) beyond δ/2 and zero before −δ/2.
TEST(SmoothedHinge, MatchesTheOneSidedQuadraticAwayFromTheThreshold) {
  GameSpec spec;
  spec.dynamics = {DynamicsKind::kSingleIntegrator, DynamicsKind::kSingleIntegrator};
  spec.goals = {Vec2(0, 0), Vec2(0, 0)};
  spec.radii = {0.25, 0.25};
  spec.costs.weights.goal = 0.0;
  spec.costs.weights.control = 1e-9;
  spec.costs.activation_smoothing = 0.2;
  const JointDynamics dyn(spec.dynamics, spec.dt);
  const GameCosts costs(spec, dyn);
  Eigen::VectorXd theta(4);
  theta << 1.0, 2.0, 1.0, 2.0;
  auto prox_gradient = [&](double r) {
    Eigen::VectorXd x(4), q = Eigen::VectorXd::Zero(4);
    x << 0, 0, r, 0;
    costs.AddStateDerivatives(0, 1, x, theta, nullptr, q);
    return q[0];  // ∂/∂p_0x = w·h'(d − r) (pushes p_0 away from p_1)
  };
  EXPECT_NEAR(prox_gradient(1.5), 600.0 * 0.5, 1e-9);  // s = 0.5 ≥ δ/2: exact ½s² gradient
  EXPECT_DOUBLE_EQ(prox_gradient(2.11), 0.0);          // s = −0.11 < −δ/2: inactive
  EXPECT_GT(prox_gradient(2.05), 0.0);                 // inside the blend: already active
  EXPECT_LT(prox_gradient(2.05), 600.0 * 0.05);
}

}  // namespace
}  // namespace atom
