// The convergence matrix (issue 11 §1): cold starts from zero controls, tolerance 1e-4, on
// `exchange` and `corridor` at dt = 1 s (11 knots) and `exchange` at dt = 0.1 s (101 knots), for
// every combination of {project, authors'} costs × {single, double} integrator × {open-loop,
// feedback} Nash × {Gauss–Newton, exact} Hessians: 48 solves, 44 of which converge to a point
// that passes the numerical Nash check. The four exceptions are listed in Exception() with what
// was measured; the test holds them to what they are (an honest max_iterations, or a converged
// saddle), so a change that fixes or breaks one shows here. Runs in about 1 s (release).
// Fragile entries: the corridor double-integrator feedback exact-Hessian solves converge after
// 193 (authors') and 697 (project) iterations, but depend on rounding — evaluating the feedback
// recursion's products coefficient-wise (Eigen lazyProduct) instead made both cycle for 1000.
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "atom/ilq_game_solver.h"
#include "tests/atom/paper_games.h"

namespace atom {
namespace {

enum class Game { kExchange, kCorridor, kExchangeFine };

struct Case {
  Game game;
  bool authors;  // AuthorsGameCostParams() instead of the project's defaults
  DynamicsKind dynamics;
  NashKind nash;
  HessianMode hessian;
};

std::string CaseName(const Case& c) {
  const char* game = c.game == Game::kExchange ? "exchange" : c.game == Game::kCorridor ? "corridor" : "exchange_fine";
  return std::string(game) + (c.authors ? "_authors_" : "_project_") +
         (c.dynamics == DynamicsKind::kSingleIntegrator ? "single_" : "double_") + std::string(NashKindName(c.nash)) +
         (c.hessian == HessianMode::kExact ? "_exact" : "_gauss_newton");
}

enum class Outcome { kNash, kLimitCycle, kSaddle };

// Measured with the rule of atom/ilq_game_solver.h (1000 iterations).
Outcome Exception(const std::string& name) {
  // Double integrator, feedback Nash, Gauss–Newton Hessians, walled corridor: a limit cycle
  // (steps of 0.7–1.4 mm between larger ones, a period of 5–10 iterations) at every trust-region
  // scale the sawtooth visits; the exact-Hessian variants of both converge (193 and 697 iterations).
  if (name == "corridor_project_double_feedback_gauss_newton" ||
      name == "corridor_authors_double_feedback_gauss_newton") {
    return Outcome::kLimitCycle;
  }
  // Exact Hessians, open-loop: converged to a stationary point at which one player gains 1.4e-3
  // (exchange) and 1.0e-3 (exchange at dt = 0.1) of its cost by a 5 cm unilateral change: a
  // saddle of its own cost. Every stationary point is a fixed point whatever Hessian the LQ model
  // uses; from this start the exact model leads to this one. The Gauss–Newton variants of both
  // games reach a Nash equilibrium.
  if (name == "exchange_authors_single_open_loop_exact" || name == "exchange_fine_authors_double_open_loop_exact") {
    return Outcome::kSaddle;
  }
  return Outcome::kNash;
}

std::vector<Case> AllCases() {
  std::vector<Case> cases;
  for (Game game : {Game::kExchange, Game::kCorridor, Game::kExchangeFine}) {
    for (bool authors : {false, true}) {
      for (DynamicsKind d : {DynamicsKind::kSingleIntegrator, DynamicsKind::kDoubleIntegrator}) {
        for (NashKind nash : {NashKind::kOpenLoop, NashKind::kFeedback}) {
          for (HessianMode h : {HessianMode::kGaussNewton, HessianMode::kExact})
            cases.push_back({game, authors, d, nash, h});
        }
      }
    }
  }
  return cases;
}

class ConvergenceMatrix : public ::testing::TestWithParam<Case> {};

TEST_P(ConvergenceMatrix, ColdStartFromZeroControls) {
  const Case& c = GetParam();
  const testing::PaperGame g = testing::PaperGames()[c.game == Game::kCorridor ? 1 : 0];
  GameSpec spec = testing::SpecFor(g, c.dynamics);
  if (c.authors) spec.costs = AuthorsGameCostParams();
  spec.costs.hessian = c.hessian;
  if (c.game == Game::kExchangeFine) {
    spec.dt = 0.1;
    spec.horizon = 100;
  }
  IlqSolverParams params;
  params.nash = c.nash;
  params.max_iterations = 1000;
  auto solver = IlqGameSolver::Create(spec, params).value();
  Eigen::VectorXd x0;
  solver->JointState(g.agents, &x0);
  const Eigen::MatrixXd zero = Eigen::MatrixXd::Zero(solver->dynamics().control_dim(), spec.horizon);
  const GameSolution& s = solver->Solve(x0, testing::Theta(g), zero);
  const double gain = s.converged() ? testing::LargestUnilateralGain(*solver, x0, testing::Theta(g)) : 0.0;
  std::printf("%-50s %-15s %4d iterations  step %.1e  gain %+.1e  %.2f ms\n", CaseName(c).c_str(),
              SolveStatusName(s.status).data(), s.iterations, s.step_norm, gain, 1e3 * s.solve_time_s);
  ASSERT_TRUE(s.states.allFinite() && s.costs.allFinite());
  switch (Exception(CaseName(c))) {
    case Outcome::kNash:
      ASSERT_EQ(s.status, SolveStatus::kConverged) << s.message << " step " << s.step_norm;
      EXPECT_LT(s.step_norm, params.tolerance);
      EXPECT_LE(gain, 1e-6) << "a player gains by a unilateral change";
      break;
    case Outcome::kLimitCycle:
      EXPECT_EQ(s.status, SolveStatus::kMaxIterations) << s.message;
      EXPECT_GE(s.step_norm, params.tolerance);
      break;
    case Outcome::kSaddle:
      ASSERT_EQ(s.status, SolveStatus::kConverged) << s.message;
      EXPECT_GT(gain, 1e-6) << "documented as a saddle: update Exception()";
      break;
  }
}

INSTANTIATE_TEST_SUITE_P(AllCombinations, ConvergenceMatrix, ::testing::ValuesIn(AllCases()),
                         [](const ::testing::TestParamInfo<Case>& info) { return CaseName(info.param); });

}  // namespace
}  // namespace atom
