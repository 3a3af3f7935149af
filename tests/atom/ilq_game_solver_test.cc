// The iterative-LQ game solver on the paper's games: convergence to 1e-4 from cold starts,
// numerical Nash checks, warm starts, budgets, bad input, and no heap allocation per solve.
#include "atom/ilq_game_solver.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <new>
#include <random>

#include <gtest/gtest.h>

#include "tests/atom/paper_games.h"
#include "tests/testing/allocation_counter.h"

namespace atom {
namespace {

using testing::PaperGame;
using testing::PaperGames;
using testing::SpecFor;
using testing::Theta;

struct Config {
  DynamicsKind dynamics;
  NashKind nash;
};

std::string ConfigName(const ::testing::TestParamInfo<Config>& info) {
  if (info.param.dynamics == DynamicsKind::kUnicycle) return "unicycle_open_loop";
  return std::string(DynamicsKindName(info.param.dynamics)) + "_" + std::string(NashKindName(info.param.nash));
}

class SolverOnPaperGames : public ::testing::TestWithParam<Config> {};

TEST_P(SolverOnPaperGames, ConvergesFromColdStartToTightTolerance) {
  for (const PaperGame& g : PaperGames()) {
    IlqSolverParams params;
    params.nash = GetParam().nash;
    auto solver = IlqGameSolver::Create(SpecFor(g, GetParam().dynamics), params).value();
    Eigen::VectorXd x0;
    Eigen::MatrixXd u0;
    solver->JointState(g.agents, &x0);
    solver->ColdStartControls(g.agents, &u0);
    const GameSolution& s = solver->Solve(x0, Theta(g), u0);
    EXPECT_EQ(s.status, SolveStatus::kConverged) << g.name << ": " << s.message << " step " << s.step_norm;
    EXPECT_LT(s.step_norm, 1e-4) << g.name;
    EXPECT_TRUE(s.states.allFinite());
    EXPECT_TRUE(s.states.col(0).isApprox(x0)) << "knot 0 is the initial state";
    EXPECT_EQ(static_cast<int>(s.log.size()), s.iterations);
  }
}

// No player lowers its own cost by a unilateral change: open-loop — the others' control
// sequences fixed; feedback — the others keep their feedback strategies u_j = ū_j − P_j(x − x̄).
TEST_P(SolverOnPaperGames, NoPlayerGainsByUnilateralDeviation) {
  for (const PaperGame& g : PaperGames()) {
    IlqSolverParams params;
    params.nash = GetParam().nash;
    auto solver = IlqGameSolver::Create(SpecFor(g, GetParam().dynamics), params).value();
    Eigen::VectorXd x0;
    Eigen::MatrixXd u0;
    solver->JointState(g.agents, &x0);
    solver->ColdStartControls(g.agents, &u0);
    ASSERT_TRUE(solver->Solve(x0, Theta(g), u0).converged()) << g.name;
    EXPECT_LE(testing::LargestUnilateralGain(*solver, x0, Theta(g)), 1e-6) << g.name;
  }
}

TEST_P(SolverOnPaperGames, WarmStartFromShiftedSolutionNeedsFewerIterations) {
  for (const PaperGame& g : PaperGames()) {
    IlqSolverParams params;
    params.nash = GetParam().nash;
    auto solver = IlqGameSolver::Create(SpecFor(g, GetParam().dynamics), params).value();
    Eigen::VectorXd x0;
    Eigen::MatrixXd u0;
    solver->JointState(g.agents, &x0);
    solver->ColdStartControls(g.agents, &u0);
    const GameSolution& first = solver->Solve(x0, Theta(g), u0);
    ASSERT_TRUE(first.converged()) << g.name;
    const int cold_iterations = first.iterations;
    // The agents follow the equilibrium for one step; re-solve from there.
    const Eigen::VectorXd x1 = first.states.col(1);
    Eigen::MatrixXd warm;
    solver->ShiftedControls(first.controls, 1, &warm);
    const GameSolution& second = solver->Solve(x1, Theta(g), warm);
    EXPECT_TRUE(second.converged()) << g.name << ": " << second.message;
    EXPECT_LT(second.iterations, cold_iterations) << g.name;
  }
}

TEST_P(SolverOnPaperGames, SolveDoesNotAllocate) {
  const PaperGame g = PaperGames()[1];  // corridor: three players, walls
  IlqSolverParams params;
  params.nash = GetParam().nash;
  auto solver = IlqGameSolver::Create(SpecFor(g, GetParam().dynamics), params).value();
  Eigen::VectorXd x0;
  Eigen::MatrixXd u0;
  solver->JointState(g.agents, &x0);
  solver->ColdStartControls(g.agents, &u0);
  const Eigen::VectorXd theta = Theta(g);
  solver->Solve(x0, theta, u0);  // first solve: lazily sized internals, if any
  const long before = testing::Allocations();
  const GameSolution& s = solver->Solve(x0, theta, u0);
  const long after = testing::Allocations();
  EXPECT_GT(s.iterations, 1);
  EXPECT_EQ(after - before, 0) << "heap allocations during Solve";
}

// The default configuration (the paper's: single integrator, open-loop Nash) is held to every
// guarantee above on every game.
INSTANTIATE_TEST_SUITE_P(Default, SolverOnPaperGames,
                         ::testing::Values(Config{DynamicsKind::kSingleIntegrator, NashKind::kOpenLoop}), ConfigName);

// The alternatives do not converge on every game (README "Solver convergence"): measured cold
// starts, double integrator on `doorway` and feedback Nash on `corridor` end in limit cycles of
// millimetre steps. What must hold for them is that the status tells the truth.
class SolverStatusIsHonest : public ::testing::TestWithParam<Config> {};

TEST_P(SolverStatusIsHonest, ConvergedMeansATinyStepAndFailureIsReported) {
  for (const PaperGame& g : PaperGames()) {
    IlqSolverParams params;
    params.nash = GetParam().nash;
    auto solver = IlqGameSolver::Create(SpecFor(g, GetParam().dynamics), params).value();
    Eigen::VectorXd x0;
    Eigen::MatrixXd u0;
    solver->JointState(g.agents, &x0);
    solver->ColdStartControls(g.agents, &u0);
    const GameSolution& s = solver->Solve(x0, Theta(g), u0);
    EXPECT_TRUE(s.states.allFinite() && s.costs.allFinite()) << g.name;
    if (s.converged()) {
      EXPECT_LT(s.step_norm, params.tolerance) << g.name;
    } else {
      EXPECT_EQ(s.status, SolveStatus::kMaxIterations) << g.name << ": " << s.message;
      EXPECT_GE(s.step_norm, params.tolerance) << g.name;
      EXPECT_EQ(s.iterations, params.max_iterations) << g.name;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Alternatives, SolverStatusIsHonest,
                         ::testing::Values(Config{DynamicsKind::kSingleIntegrator, NashKind::kFeedback},
                                           Config{DynamicsKind::kDoubleIntegrator, NashKind::kOpenLoop},
                                           Config{DynamicsKind::kDoubleIntegrator, NashKind::kFeedback},
                                           Config{DynamicsKind::kUnicycle, NashKind::kOpenLoop}),
                         [](const ::testing::TestParamInfo<Config>& info) { return ConfigName(info); });

// A game without interaction is an LQ game: one iteration solves it exactly.
TEST(IlqGameSolver, DecoupledQuadraticGameConvergesInOneStep) {
  PaperGame g = PaperGames()[0];
  GameSpec spec = SpecFor(g, DynamicsKind::kDoubleIntegrator);
  spec.costs = AuthorsGameCostParams();  // quadratic goal, plain hinges: an LQ game when inactive
  IlqSolverParams params;
  params.trust_region = 1e6;  // let the first (exact) step be taken in full
  auto solver = IlqGameSolver::Create(spec, params).value();
  Eigen::VectorXd x0;
  Eigen::MatrixXd u0;
  solver->JointState(g.agents, &x0);
  solver->ColdStartControls(g.agents, &u0);
  Eigen::VectorXd theta(4);
  theta << 100.0, 0.0, 100.0, 0.0;  // no speed limit reached, no preferred distance
  const GameSolution& s = solver->Solve(x0, theta, u0);
  ASSERT_TRUE(s.converged());
  EXPECT_EQ(s.iterations, 2);  // the step, then the check that the next step is zero
  EXPECT_LT(s.residual, 1e-8);
}

TEST(IlqGameSolver, BudgetsAreReportedAsSuch) {
  PaperGame g = PaperGames()[1];
  IlqSolverParams params;
  params.max_iterations = 2;
  auto solver = IlqGameSolver::Create(SpecFor(g, DynamicsKind::kSingleIntegrator), params).value();
  Eigen::VectorXd x0;
  Eigen::MatrixXd u0;
  solver->JointState(g.agents, &x0);
  solver->ColdStartControls(g.agents, &u0);
  EXPECT_EQ(solver->Solve(x0, Theta(g), u0).status, SolveStatus::kMaxIterations);
  EXPECT_TRUE(solver->Solve(x0, Theta(g), u0).states.allFinite());

  params.max_iterations = 100000;
  params.max_time_s = 1e-7;
  auto timed = IlqGameSolver::Create(SpecFor(g, DynamicsKind::kSingleIntegrator), params).value();
  const GameSolution& s = timed->Solve(x0, Theta(g), u0);
  EXPECT_EQ(s.status, SolveStatus::kMaxTime);
  EXPECT_EQ(s.iterations, 1);
}

TEST(IlqGameSolver, BadInputIsANumericalFailureWithAMessageNotNaN) {
  PaperGame g = PaperGames()[0];
  auto solver = IlqGameSolver::Create(SpecFor(g, DynamicsKind::kDoubleIntegrator), {}).value();
  Eigen::VectorXd x0;
  Eigen::MatrixXd u0;
  solver->JointState(g.agents, &x0);
  solver->ColdStartControls(g.agents, &u0);
  Eigen::VectorXd nan_theta = Theta(g);
  nan_theta[1] = std::numeric_limits<double>::quiet_NaN();
  const GameSolution& a = solver->Solve(x0, nan_theta, u0);
  EXPECT_EQ(a.status, SolveStatus::kNumericalFailure);
  EXPECT_NE(a.message.find("theta"), std::string::npos) << a.message;
  const GameSolution& b = solver->Solve(Eigen::VectorXd::Zero(3), Theta(g), u0);
  EXPECT_EQ(b.status, SolveStatus::kNumericalFailure);
  EXPECT_NE(b.message.find("x0"), std::string::npos) << b.message;
  Eigen::VectorXd inf_x = x0;
  inf_x[0] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(solver->Solve(inf_x, Theta(g), u0).status, SolveStatus::kNumericalFailure);
}

TEST(IlqGameSolver, InvalidSpecsAndParamsAreRejected) {
  PaperGame g = PaperGames()[0];
  GameSpec spec = SpecFor(g, DynamicsKind::kDoubleIntegrator);
  spec.goals.pop_back();
  EXPECT_EQ(IlqGameSolver::Create(spec, {}).status().code(), absl::StatusCode::kInvalidArgument);
  spec = SpecFor(g, DynamicsKind::kDoubleIntegrator);
  spec.costs.weights.control = 0.0;
  EXPECT_EQ(IlqGameSolver::Create(spec, {}).status().code(), absl::StatusCode::kInvalidArgument);
  IlqSolverParams params;
  params.tolerance = 0.0;
  EXPECT_EQ(IlqGameSolver::Create(SpecFor(g, DynamicsKind::kDoubleIntegrator), params).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace atom

namespace atom {
namespace {

// The Interrupt is checked before every iteration: a poll that answers true at its k-th call
// stops the solve after k − 1 LQ steps with kCancelled; a deadline already past stops it
// before the first, with kMaxTime and the finite roll-out of the initial controls.
TEST(IlqGameSolver, InterruptStopsBetweenIterations) {
  PaperGame g = PaperGames()[1];
  IlqSolverParams params;
  params.tolerance = 1e-14;  // never converges within the test's iterations
  auto solver = IlqGameSolver::Create(SpecFor(g, DynamicsKind::kSingleIntegrator), params).value();
  Eigen::VectorXd x0;
  Eigen::MatrixXd u0;
  solver->JointState(g.agents, &x0);
  solver->ColdStartControls(g.agents, &u0);

  for (int k : {1, 2, 5}) {
    int polls = 0;
    const Interrupt cancel_at_k(Interrupt::Clock::time_point::max(), [&] { return ++polls >= k; });
    const GameSolution& s = solver->Solve(x0, Theta(g), u0, &cancel_at_k);
    EXPECT_EQ(s.status, SolveStatus::kCancelled) << k;
    EXPECT_EQ(s.iterations, k - 1);
    EXPECT_EQ(polls, k) << "one poll per iteration, none after the first stop";
    EXPECT_EQ(cancel_at_k.reason(), StopReason::kCancelled);
    EXPECT_TRUE(s.states.allFinite());
    EXPECT_TRUE(std::isfinite(s.residual));
  }

  const Interrupt past(Interrupt::Clock::now() - std::chrono::seconds(1));
  const GameSolution& late = solver->Solve(x0, Theta(g), u0, &past);
  EXPECT_EQ(late.status, SolveStatus::kMaxTime);
  EXPECT_EQ(late.iterations, 0);
  EXPECT_EQ(SolveStatusName(late.status), "max_time");
  Eigen::MatrixXd rollout(late.states.rows(), late.states.cols());
  rollout.col(0) = x0;
  for (int k = 0; k < solver->horizon(); ++k) solver->dynamics().Step(rollout.col(k), u0.col(k), rollout.col(k + 1));
  EXPECT_TRUE(late.states.isApprox(rollout));
  EXPECT_GT(late.residual, 0.0) << "the cold start is no equilibrium";

  // Without a trip the Interrupt changes nothing: the same solution bit for bit.
  const Interrupt never;
  IlqSolverParams plain;
  auto a = IlqGameSolver::Create(SpecFor(g, DynamicsKind::kSingleIntegrator), plain).value();
  auto b = IlqGameSolver::Create(SpecFor(g, DynamicsKind::kSingleIntegrator), plain).value();
  const GameSolution& sa = a->Solve(x0, Theta(g), u0);
  const GameSolution& sb = b->Solve(x0, Theta(g), u0, &never);
  EXPECT_EQ(sa.status, sb.status);
  EXPECT_EQ(sa.iterations, sb.iterations);
  EXPECT_EQ(sa.states, sb.states);
}

}  // namespace
}  // namespace atom
