// The cost model (atom/cost_model.h): its structure, and its per-iteration estimate against a
// measured solve (a factor of 10 either way fails: the model is calibrated within ×0.2…×1.7 on
// the reference VM, the rest is slack for other machines and load).
#include "atom/cost_model.h"

#include <chrono>
#include <cmath>

#include <gtest/gtest.h>

namespace atom {
namespace {

SceneSpec Circle(int n, int horizon) {
  SceneSpec scene;
  for (int i = 0; i < n; ++i) {
    const double angle = 2.0 * M_PI * i / n;
    const Vec2 p(5.0 * std::cos(angle), 5.0 * std::sin(angle));
    scene.kinds.push_back(i == 0 ? AgentKind::kRobot : AgentKind::kHuman);
    scene.goals.push_back(-p);
    scene.radii.push_back(0.25);
  }
  scene.dt = 0.4;
  scene.horizon = horizon;
  return scene;
}

TEST(CostModel, BoundsFollowTheSolveCountsAndBudgets) {
  const SceneSpec scene = Circle(16, 200);
  AtomPredictorParams params;
  const ObserveCost one = EstimateAtomObserveCost(scene, params);
  EXPECT_EQ(one.sigma_solves, 64);
  EXPECT_EQ(one.sigma_rounds, 64);
  EXPECT_DOUBLE_EQ(one.least_s, 65 * one.iteration_s);
  EXPECT_DOUBLE_EQ(one.worst_s, (64 * 50 + 200) * one.iteration_s);
  params.threads = 4;
  const ObserveCost four = EstimateAtomObserveCost(scene, params);
  EXPECT_EQ(four.sigma_rounds, 16);
  EXPECT_DOUBLE_EQ(four.least_s, 17 * four.iteration_s);
  params.solver.max_time_s = 0.5;  // caps every solve at its budget plus one iteration
  const ObserveCost capped = EstimateAtomObserveCost(scene, params);
  EXPECT_NEAR(capped.worst_s, 17 * (0.5 + capped.iteration_s), 1e-9);
  params.adapt = false;
  const ObserveCost frozen = EstimateAtomObserveCost(scene, params);
  EXPECT_EQ(frozen.sigma_solves, 0);
  EXPECT_DOUBLE_EQ(frozen.least_s, frozen.iteration_s);
  // Bigger games cost more: agents, horizon, double integrator, feedback Nash.
  const double base = EstimateIterationSeconds(8, 50, DynamicsKind::kSingleIntegrator, NashKind::kOpenLoop);
  EXPECT_GT(EstimateIterationSeconds(16, 50, DynamicsKind::kSingleIntegrator, NashKind::kOpenLoop), 8 * base);
  EXPECT_NEAR(EstimateIterationSeconds(8, 100, DynamicsKind::kSingleIntegrator, NashKind::kOpenLoop), 2 * base, 1e-12);
  EXPECT_GT(EstimateIterationSeconds(8, 50, DynamicsKind::kDoubleIntegrator, NashKind::kOpenLoop), 4 * base);
  EXPECT_GT(EstimateIterationSeconds(8, 50, DynamicsKind::kSingleIntegrator, NashKind::kFeedback), base);
}

TEST(CostModel, IterationEstimateIsWithinAFactorOfTenOfAMeasuredSolve) {
  for (const auto& [n, horizon] : {std::pair{8, 50}, std::pair{12, 100}}) {
    const SceneSpec scene = Circle(n, horizon);
    GameSpec game;
    game.dynamics.assign(n, DynamicsKind::kSingleIntegrator);
    game.goals = scene.goals;
    game.radii = scene.radii;
    game.dt = scene.dt;
    game.horizon = horizon;
    IlqSolverParams params;
    params.max_iterations = 4;
    params.tolerance = 1e-14;
    auto solver = IlqGameSolver::Create(game, params).value();
    std::vector<AgentState> agents;
    Eigen::VectorXd theta(2 * n);
    for (int i = 0; i < n; ++i) {
      agents.push_back({-scene.goals[i], 0.16 * scene.goals[i]});
      theta.segment<2>(2 * i) << 0.8, 1.0;
    }
    Eigen::VectorXd x0;
    Eigen::MatrixXd u0;
    solver->JointState(agents, &x0);
    solver->ColdStartControls(agents, &u0);
    double best = 1e9;  // the least loaded of three runs
    for (int run = 0; run < 3; ++run) {
      const GameSolution& s = solver->Solve(x0, theta, u0);
      ASSERT_EQ(s.iterations, 4);
      best = std::min(best, s.solve_time_s / s.iterations);
    }
    const double estimate = EstimateIterationSeconds(n, horizon, DynamicsKind::kSingleIntegrator, NashKind::kOpenLoop);
    EXPECT_GT(estimate / best, 0.1) << n << " agents, horizon " << horizon << ": measured " << best << " s";
    EXPECT_LT(estimate / best, 10.0) << n << " agents, horizon " << horizon << ": measured " << best << " s";
  }
}

}  // namespace
}  // namespace atom
