// Oracle tests of the LQ game solvers against ilqgames' reference solutions
// (../shared/golden/ilqgames_lq_nash_golden.json; conventions stated in that file).
#include "atom/lq_game.h"

#include <gtest/gtest.h>

#include "tests/testing/golden.h"

namespace atom {
namespace {

using testing::LoadGolden;
using testing::MaxRelError;
using testing::ToMatrix;
using testing::ToVector;

constexpr double kTol = 1e-6;

// A time-invariant two-player game from a golden case, over `stages` stages.
LqGame GameFromCase(const nlohmann::json& c, int stages) {
  const Eigen::MatrixXd A = ToMatrix(c["A"]), B1 = ToMatrix(c["B1"]), B2 = ToMatrix(c["B2"]);
  const int n = A.rows(), m1 = B1.cols(), m2 = B2.cols();
  LqGame g;
  g.Resize(n, {m1, m2}, stages);
  const Eigen::MatrixXd Q[2] = {ToMatrix(c["Q1"]), ToMatrix(c["Q2"])};
  const Eigen::VectorXd l[2] = {ToVector(c["l1"]), ToVector(c["l2"])};
  const char* r_names[2][2] = {{"R11", "R12"}, {"R21", "R22"}};
  for (int k = 0; k < stages; ++k) {
    g.A[k] = A;
    g.B[k] << B1, B2;
    for (int i = 0; i < 2; ++i) {
      g.Q[i][k] = Q[i];
      g.q[i][k] = l[i];
      if (c.contains(r_names[i][0])) {
        g.R[i][k].block(0, 0, m1, m1) = ToMatrix(c[r_names[i][0]]);
        g.R[i][k].block(m1, m1, m2, m2) = ToMatrix(c[r_names[i][1]]);
      } else {  // open-loop cases: only R_ii matters, and it is the identity
        g.R[i][k].block(i == 0 ? 0 : m1, i == 0 ? 0 : m1, i == 0 ? m1 : m2, i == 0 ? m1 : m2).setIdentity();
      }
    }
  }
  return g;
}

// Rolls the strategy out from x0; returns states (n×(T+1)), controls (M×T) and both costs.
struct Rollout {
  Eigen::MatrixXd x, u;
  double cost[2] = {0, 0};
};
Rollout Simulate(const LqGame& g, const LqStrategy& s, const Eigen::VectorXd& x0) {
  Rollout out;
  out.x.resize(g.n, g.T + 1);
  out.u.resize(g.M, g.T);
  out.x.col(0) = x0;
  for (int k = 0; k < g.T; ++k) {
    out.u.col(k) = -s.P[k] * out.x.col(k) - s.alpha[k];
    out.x.col(k + 1) = g.A[k] * out.x.col(k) + g.B[k] * out.u.col(k);
    for (int i = 0; i < 2; ++i) {
      const Eigen::VectorXd& xn = out.x.col(k + 1);
      out.cost[i] +=
          0.5 * (xn.dot(g.Q[i][k] * xn) + 2 * g.q[i][k].dot(xn) + out.u.col(k).dot(g.R[i][k] * out.u.col(k)));
    }
  }
  return out;
}

class FeedbackNashGolden : public ::testing::TestWithParam<int> {};

TEST_P(FeedbackNashGolden, GainsOffsetsTrajectoryAndCostsMatchIlqgames) {
  const nlohmann::json c = LoadGolden("ilqgames_lq_nash_golden.json")["cases"][GetParam()];
  SCOPED_TRACE(c["name"].get<std::string>());
  const int T = c["N_steps"];
  const LqGame g = GameFromCase(c, T);
  LqFeedbackSolver solver(g.n, g.m, T);
  LqStrategy s;
  s.Resize(g.n, g.M, T);
  ASSERT_TRUE(solver.Solve(g, &s).ok());

  const int m1 = g.m[0];
  EXPECT_LT(MaxRelError(s.P[0].topRows(m1), ToMatrix(c["P1_k0"])), kTol);
  EXPECT_LT(MaxRelError(s.P[0].bottomRows(g.m[1]), ToMatrix(c["P2_k0"])), kTol);
  EXPECT_LT(MaxRelError(s.P[T - 1].topRows(m1), ToMatrix(c["P1_last"])), kTol);
  EXPECT_LT(MaxRelError(s.P[T - 1].bottomRows(g.m[1]), ToMatrix(c["P2_last"])), kTol);
  EXPECT_LT(MaxRelError(s.alpha[0].head(m1), ToVector(c["alpha1_k0"])), kTol);
  EXPECT_LT(MaxRelError(s.alpha[0].tail(g.m[1]), ToVector(c["alpha2_k0"])), kTol);

  const Rollout r = Simulate(g, s, ToVector(c["x0"]));
  const Eigen::MatrixXd x5 = ToMatrix(c["x_traj_first5"]).transpose();
  EXPECT_LT(MaxRelError(r.x.leftCols(x5.cols()), x5), kTol);
  EXPECT_LT(MaxRelError(r.x.col(T), ToVector(c["x_final"])), kTol);
  Eigen::VectorXd u0(g.M);
  u0 << ToVector(c["u_k0"][0]), ToVector(c["u_k0"][1]);
  EXPECT_LT(MaxRelError(r.u.col(0), u0), kTol);
  EXPECT_NEAR(r.cost[0], c["cost1"].get<double>(), kTol * std::max(1.0, std::abs(c["cost1"].get<double>())));
  EXPECT_NEAR(r.cost[1], c["cost2"].get<double>(), kTol * std::max(1.0, std::abs(c["cost2"].get<double>())));

  if (c.contains("stationary_P1_lyapunov")) {  // the long-horizon gains approach the stationary ones
    const double gap = c["max_abs_diff_P_k0_vs_lyapunov"].get<double>();
    EXPECT_LT((s.P[0].topRows(m1) - ToMatrix(c["stationary_P1_lyapunov"])).cwiseAbs().maxCoeff(), 2 * gap + 1e-9);
    EXPECT_LT((s.P[0].bottomRows(g.m[1]) - ToMatrix(c["stationary_P2_lyapunov"])).cwiseAbs().maxCoeff(),
              2 * gap + 1e-9);
  }
}

INSTANTIATE_TEST_SUITE_P(AllCases, FeedbackNashGolden, ::testing::Range(0, 5));

struct OpenLoopCase {
  const char* name;
  int game_case;  // index into "cases" providing A, B, Q (l = 0, R_ii = I)
};

class OpenLoopNashGolden : public ::testing::TestWithParam<OpenLoopCase> {};

TEST_P(OpenLoopNashGolden, ControlsAndStatesMatch) {
  const nlohmann::json golden = LoadGolden("ilqgames_lq_nash_golden.json");
  const nlohmann::json c = golden["open_loop_nash"]["cases"][GetParam().name];
  nlohmann::json game_case = golden["cases"][GetParam().game_case];
  game_case.erase("R11");  // open-loop: R_ij (j != i) is irrelevant and R_ii = I
  const int T = c["N"];
  const LqGame g = GameFromCase(game_case, T);
  LqOpenLoopSolver solver(g.n, g.m, T);
  LqStrategy s;
  s.Resize(g.n, g.M, T);
  Eigen::MatrixXd states(g.n, T + 1);
  const Eigen::VectorXd x0 = ToVector(game_case["x0"]);
  ASSERT_TRUE(solver.Solve(g, x0, &s, &states).ok());
  const int shown = c["u1_first3"].size();
  for (int k = 0; k < shown; ++k) {
    EXPECT_NEAR(-s.alpha[k][0], c["u1_first3"][k].get<double>(), kTol) << "k=" << k;
    EXPECT_NEAR(-s.alpha[k][1], c["u2_first3"][k].get<double>(), kTol) << "k=" << k;
    EXPECT_LT(MaxRelError(states.col(k + 1), ToVector(c["x_first3"][k])), kTol) << "k=" << k;
    EXPECT_TRUE(s.P[k].isZero());
  }
  EXPECT_LT(MaxRelError(states.col(T), ToVector(c["x_final"])), kTol);
  // The feed-forward strategy reproduces the same trajectory.
  const Rollout r = Simulate(g, s, x0);
  EXPECT_LT(MaxRelError(r.x, states), 1e-12);
}

INSTANTIATE_TEST_SUITE_P(AllCases, OpenLoopNashGolden,
                         ::testing::Values(OpenLoopCase{"cpp_test_dynamics_OL_N100", 1},
                                           OpenLoopCase{"cpp_test_dynamics_OL_N10", 1},
                                           OpenLoopCase{"one_stage_scalar", 3}),
                         [](const auto& info) { return std::string(info.param.name); });

// Open-loop Nash satisfies every player's first-order conditions with open-loop costates:
// R_ii u_i + r_i + B_iᵀλ_{i,k+1} = 0 — checked on a game with linear terms and cross costs.
TEST(OpenLoopNash, SatisfiesStationarityWithAffineTerms) {
  nlohmann::json c = LoadGolden("ilqgames_lq_nash_golden.json")["cases"][2];
  const int T = 12;
  LqGame g = GameFromCase(c, T);
  for (int k = 0; k < T; ++k) g.r[0][k] << 0.3, 0.0;  // a linear control term for player 0
  LqOpenLoopSolver solver(g.n, g.m, T);
  LqStrategy s;
  s.Resize(g.n, g.M, T);
  Eigen::MatrixXd x(g.n, T + 1);
  ASSERT_TRUE(solver.Solve(g, ToVector(c["x0"]), &s, &x).ok());
  for (int i = 0; i < 2; ++i) {
    const int o = g.offset[i], mi = g.m[i];
    Eigen::VectorXd lambda = g.Q[i][T - 1] * x.col(T) + g.q[i][T - 1];
    for (int k = T - 1; k >= 0; --k) {
      const Eigen::VectorXd u = -s.alpha[k];
      const Eigen::VectorXd grad = g.R[i][k].block(o, o, mi, mi) * u.segment(o, mi) + g.r[i][k].segment(o, mi) +
                                   g.B[k].middleCols(o, mi).transpose() * lambda;
      EXPECT_LT(grad.cwiseAbs().maxCoeff(), 1e-9) << "player " << i << " stage " << k;
      if (k > 0) lambda = g.Q[i][k - 1] * x.col(k) + g.q[i][k - 1] + g.A[k].transpose() * lambda;
    }
  }
}

TEST(FeedbackNash, SingularStageSystemIsReported) {
  LqGame g;
  g.Resize(1, {1, 1}, 2);
  for (int k = 0; k < 2; ++k) {
    g.A[k] << 1.0;
    g.B[k] << 1.0, 1.0;
  }
  // R = 0 and Q = 0: S is the zero matrix.
  LqFeedbackSolver solver(1, {1, 1}, 2);
  LqStrategy s;
  s.Resize(1, 2, 2);
  const absl::Status status = solver.Solve(g, &s);
  EXPECT_EQ(status.code(), absl::StatusCode::kInternal);
  EXPECT_NE(status.message().find("singular"), std::string_view::npos) << status.message();
}

}  // namespace
}  // namespace atom
