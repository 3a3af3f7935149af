// The paper's games for the solver tests (exchange, corridor, doorway: starts, goals, walls and
// the paper's θ priors, docs/authors-code.md §1.2), and the numerical Nash check.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "atom/geometry.h"
#include "atom/ilq_game_solver.h"

namespace atom::testing {

struct PaperGame {
  std::string name;
  std::vector<AgentState> agents;
  std::vector<Vec2> goals;
  ObstacleMap walls;
  std::vector<double> theta;
};

inline std::vector<PaperGame> PaperGames() {
  std::vector<PaperGame> games;
  games.push_back({"exchange",
                   {{Vec2(0, 6), Vec2(0.8, 0)}, {Vec2(10, 5.8), Vec2(-1, 0)}},
                   {Vec2(10, 6), Vec2(0, 5.8)},
                   {},
                   {0.8, 2.0, 0.8, 2.0}});
  ObstacleMap corridor;
  corridor.polygons = {Rectangle(0, -1, 1, 9), Rectangle(3, -1, 4, 9)};
  games.push_back({"corridor",
                   {{Vec2(2, 8), Vec2(0, -0.5)}, {Vec2(2.5, 1), Vec2(0, 0.5)}, {Vec2(2.5, 0), Vec2(0, 0)}},
                   {Vec2(2, 0), Vec2(2.5, 7), Vec2(2.5, 8)},
                   corridor,
                   {0.8, 2.0, 0.8, 2.0, 0.8, 2.0}});
  ObstacleMap door;
  door.polygons = {Rectangle(2, 3.25, 3, 5), Rectangle(2, 0, 3, 1.75)};
  games.push_back({"doorway",
                   {{Vec2(0, 4), Vec2(0, 0)}, {Vec2(0, 1), Vec2(0, 0)}},
                   {Vec2(5, 4), Vec2(5, 1)},
                   door,
                   {0.7, 0.8, 0.4, 2.0}});
  return games;
}

// dt = 1 s over 10 stages (11 knots), radius 0.25 m, the project's default costs.
inline GameSpec SpecFor(const PaperGame& g, DynamicsKind kind) {
  GameSpec spec;
  spec.dynamics.assign(g.goals.size(), kind);
  spec.goals = g.goals;
  spec.radii.assign(g.goals.size(), 0.25);
  spec.obstacles = g.walls;
  spec.dt = 1.0;
  spec.horizon = 10;
  return spec;
}

inline Eigen::VectorXd Theta(const PaperGame& g) {
  return Eigen::Map<const Eigen::VectorXd>(g.theta.data(), static_cast<Eigen::Index>(g.theta.size()));
}

// The largest cost decrease any player obtains in `trials` random unilateral changes of its
// controls of size `magnitude` (∞-norm) at `solver`'s last solution, relative to max(1, |J_i|);
// ≤ 0 up to rounding at a Nash equilibrium. Open-loop: the others' control sequences fixed;
// feedback: the others keep their strategies u_j = ū_j − P_j(x − x̄).
inline double LargestUnilateralGain(const IlqGameSolver& solver, const Eigen::VectorXd& x0,
                                    const Eigen::VectorXd& theta, int trials = 50, double magnitude = 0.05,
                                    unsigned seed = 42) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  const GameSolution& s = solver.solution();
  const Eigen::MatrixXd xs = s.states, us = s.controls;
  const Eigen::VectorXd costs = s.costs;
  const LqStrategy& strategy = solver.strategy();
  const JointDynamics& dyn = solver.dynamics();
  const bool feedback = solver.params().nash == NashKind::kFeedback;
  const int T = solver.horizon(), N = dyn.num_agents();
  double worst = -1.0;
  Eigen::MatrixXd x(dyn.state_dim(), T + 1), u(dyn.control_dim(), T);
  Eigen::VectorXd deviated(N);
  for (int i = 0; i < N; ++i) {
    for (int trial = 0; trial < trials; ++trial) {
      Eigen::MatrixXd delta = Eigen::MatrixXd::Zero(dyn.control_dim(), T);
      for (int k = 0; k < T; ++k) delta.col(k).segment<2>(2 * i) << normal(rng), normal(rng);
      delta *= magnitude / delta.cwiseAbs().maxCoeff();
      x.col(0) = x0;
      for (int k = 0; k < T; ++k) {
        u.col(k) = us.col(k);
        if (feedback) u.col(k) -= strategy.P[k] * (x.col(k) - xs.col(k));
        u.col(k).segment<2>(2 * i) = us.col(k).segment<2>(2 * i) + delta.col(k).segment<2>(2 * i);
        dyn.Step(x.col(k), u.col(k), x.col(k + 1));
      }
      solver.costs().TrajectoryCosts(x, u, theta, deviated);
      worst = std::max(worst, (costs[i] - deviated[i]) / std::max(1.0, std::abs(costs[i])));
    }
  }
  return worst;
}

}  // namespace atom::testing
