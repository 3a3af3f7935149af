// Component oracle: the first iterative-LQ step of ilqgames on the paper's `exchange` and
// `corridor` games (../shared/golden/ilqgames_first_lq_step.json, float32, walls off): joint
// states of the zero-control roll-out, dynamics Jacobians, every player's cost derivatives and
// the feedback LQ solution with ilqgames' Gershgorin regularisation off.
#include <random>

#include <gtest/gtest.h>

#include "atom/dynamics.h"
#include "atom/game_costs.h"
#include "atom/lq_game.h"
#include "tests/testing/golden.h"

namespace atom {
namespace {

using testing::LoadGolden;
using testing::MaxRelError;
using testing::ToMatrix;
using testing::ToVector;

constexpr double kFloat32Tol = 2e-4;  // the oracle ran in float32

GameSpec PaperGame(const std::string& problem) {
  GameSpec spec;
  if (problem == "exchange") {
    spec.goals = {Vec2(10.0, 6.0), Vec2(0.0, 5.8)};
  } else {
    spec.goals = {Vec2(2.0, 0.0), Vec2(2.5, 7.0), Vec2(2.5, 8.0)};
  }
  spec.dynamics.assign(spec.goals.size(), DynamicsKind::kDoubleIntegrator);
  spec.radii.assign(spec.goals.size(), 0.25);
  spec.dt = 1.0;
  spec.horizon = 10;
  spec.costs = AuthorsGameCostParams();
  spec.costs.goal_time_weighted = false;  // upstream ilqgames: plain quadratic goal at every knot
  spec.costs.hessian = HessianMode::kExact;
  return spec;
}

Eigen::VectorXd PaperTheta(int agents) {
  Eigen::VectorXd theta(2 * agents);
  for (int i = 0; i < agents; ++i) theta.segment<2>(2 * i) << 0.8, 2.0;
  return theta;
}

// Fills an LqGame from the oracle's own matrices (knot k+1 costs weigh x_{k+1}).
LqGame GameFromKnots(const nlohmann::json& knots, int players) {
  const int n = knots[0]["x"].size();
  const int T = static_cast<int>(knots.size()) - 1;
  LqGame g;
  g.Resize(n, std::vector<int>(players, 2), T);
  for (int k = 0; k < T; ++k) {
    g.A[k] = ToMatrix(knots[k]["A"]);
    for (int j = 0; j < players; ++j) g.B[k].middleCols(2 * j, 2) = ToMatrix(knots[k]["B"][j]);
    for (int i = 0; i < players; ++i) {
      const nlohmann::json& next = knots[k + 1]["players"][i];
      const nlohmann::json& now = knots[k]["players"][i];
      g.Q[i][k] = ToMatrix(next["Q"]);
      g.q[i][k] = ToVector(next["q"]);
      g.R[i][k].block(2 * i, 2 * i, 2, 2) = ToMatrix(now["R"]);
      g.r[i][k].segment(2 * i, 2) = ToVector(now["r"]);
    }
  }
  return g;
}

class FirstLqStep : public ::testing::TestWithParam<int> {
 protected:
  void SetUp() override {
    const nlohmann::json all = LoadGolden("ilqgames_first_lq_step.json");
    c_ = all["cases"][GetParam()];
    knots_ = c_["data"]["knots"];
    players_ = knots_[0]["players"].size();
    zoh_ = c_["linearisation"].get<std::string>().rfind("exact_zoh", 0) == 0;
  }
  nlohmann::json c_, knots_;
  int players_ = 0;
  bool zoh_ = false;
};

// How far float32 rounding of the oracle's inputs alone moves the double-precision solution:
// a lower bound on the oracle's own error (it also rounds every intermediate result).
double Float32Sensitivity(const LqGame& g, const LqStrategy& reference) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  LqFeedbackSolver solver(g.n, g.m, g.T);
  LqStrategy s;
  s.Resize(g.n, g.M, g.T);
  double worst = 0.0;
  for (int trial = 0; trial < 10; ++trial) {
    LqGame h = g;
    for (int i = 0; i < h.num_players(); ++i) {
      for (int k = 0; k < h.T; ++k) {
        h.Q[i][k] = h.Q[i][k].unaryExpr([&](double v) { return v * (1.0 + 6e-8 * unit(rng)); });
        h.q[i][k] = h.q[i][k].unaryExpr([&](double v) { return v * (1.0 + 6e-8 * unit(rng)); });
      }
    }
    if (!solver.Solve(h, &s).ok()) return 1.0;
    for (int k = 0; k < g.T; ++k) {
      worst = std::max({worst, MaxRelError(s.P[k], reference.P[k]), MaxRelError(s.alpha[k], reference.alpha[k])});
    }
  }
  return worst;
}

// Our LQ solver on the oracle's matrices reproduces its gains and offsets, to float32 accuracy
// scaled by the problem's conditioning. With exact ZOH Jacobians the exchange game's exact
// (indefinite) proximity Hessians make the LQ game ill-conditioned: input rounding alone moves
// the solution ~1e-3 there, so the tolerance is 50x that measured sensitivity; the other three
// cases are well conditioned and are held to 2e-4.
TEST_P(FirstLqStep, FeedbackSolutionOfOracleMatricesMatches) {
  const LqGame g = GameFromKnots(knots_, players_);
  LqFeedbackSolver solver(g.n, g.m, g.T);
  LqStrategy s;
  s.Resize(g.n, g.M, g.T);
  ASSERT_TRUE(solver.Solve(g, &s).ok());
  const double sensitivity = Float32Sensitivity(g, s);
  const bool ill_conditioned = c_["problem"] == "exchange" && zoh_;
  if (!ill_conditioned) {
    EXPECT_LT(sensitivity, 2e-5);
  }
  const double tol = std::max(kFloat32Tol, 50.0 * sensitivity);
  RecordProperty("float32_sensitivity", std::to_string(sensitivity));
  for (int k = 0; k < g.T; ++k) {
    for (int i = 0; i < players_; ++i) {
      const nlohmann::json& p = knots_[k]["players"][i];
      EXPECT_LT(MaxRelError(s.P[k].middleRows(2 * i, 2), ToMatrix(p["P_gershgorin_off"])), tol)
          << c_["problem"] << " knot " << k << " player " << i << " sensitivity " << sensitivity;
      EXPECT_LT(MaxRelError(s.alpha[k].segment(2 * i, 2), ToVector(p["alpha_gershgorin_off"])), tol)
          << c_["problem"] << " knot " << k << " player " << i << " sensitivity " << sensitivity;
    }
  }
}

// Our roll-out, Jacobians (exact ZOH cases) and cost derivatives match the oracle at every knot.
TEST_P(FirstLqStep, RolloutJacobiansAndCostDerivativesMatch) {
  const GameSpec spec = PaperGame(c_["problem"]);
  const JointDynamics dynamics(spec.dynamics, spec.dt);
  const GameCosts costs(spec, dynamics);
  const Eigen::VectorXd theta = PaperTheta(players_);
  const int n = dynamics.state_dim(), M = dynamics.control_dim();
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(M);
  Eigen::VectorXd x = ToVector(knots_[0]["x"]);
  for (size_t k = 0; k < knots_.size(); ++k) {
    SCOPED_TRACE(::testing::Message() << c_["problem"] << " knot " << k);
    EXPECT_LT(MaxRelError(x, ToVector(knots_[k]["x"])), kFloat32Tol);
    if (zoh_) {
      Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n), B = Eigen::MatrixXd::Zero(n, M);
      dynamics.Linearize(x, u, A, B);
      EXPECT_LT(MaxRelError(A, ToMatrix(knots_[k]["A"])), 1e-12);
      for (int j = 0; j < players_; ++j) {
        EXPECT_LT(MaxRelError(B.middleCols(2 * j, 2), ToMatrix(knots_[k]["B"][j])), 1e-12);
      }
    }
    for (int i = 0; i < players_; ++i) {
      const nlohmann::json& p = knots_[k]["players"][i];
      if (k > 0) {  // x_0 carries no cost in our convention
        Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(n, n);
        Eigen::VectorXd q = Eigen::VectorXd::Zero(n);
        costs.AddStateDerivatives(i, static_cast<int>(k), x, theta, &Q, q);
        EXPECT_LT(MaxRelError(Q, ToMatrix(p["Q"])), kFloat32Tol) << "player " << i;
        EXPECT_LT(MaxRelError(q, ToVector(p["q"])), kFloat32Tol) << "player " << i;
      }
      Eigen::Matrix2d R;
      Eigen::Vector2d r;
      costs.ControlDerivatives(i, u, theta, &R, &r);
      EXPECT_LT(MaxRelError(R, ToMatrix(p["R"])), 1e-12);
      EXPECT_LT(MaxRelError(r, ToVector(p["r"])), 1e-12);
    }
    Eigen::VectorXd next(n);
    dynamics.Step(x, u, next);
    x = next;
  }
}

INSTANTIATE_TEST_SUITE_P(ExchangeAndCorridor, FirstLqStep, ::testing::Range(0, 4));

}  // namespace
}  // namespace atom
