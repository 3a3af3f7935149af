// Cost model of game solves and AToM Observes; the model and its calibration are in cost_model.h.
#include "atom/cost_model.h"

#include "atom/local_games.h"

#include <algorithm>
#include <cmath>

namespace atom {
namespace {

// Fitted constants (cost_model.h): seconds per stage.
constexpr double kCubicOpenLoop = 1.2e-9;  // · N · n³
constexpr double kCubicFeedback = 2.2e-9;
constexpr double kQuadratic = 3e-9;  // · N · n²
constexpr double kConstant = 2e-6;

// Seconds of one solve of at most `iterations` iterations under a per-solve time budget.
double SolveSeconds(double iteration_s, int iterations, double max_time_s) {
  const double s = iteration_s * iterations;
  // The budget is checked between iterations: a solve may overrun it by one iteration.
  return max_time_s > 0.0 ? std::min(s, max_time_s + iteration_s) : s;
}

}  // namespace

double EstimateIterationSeconds(int agents, int horizon, DynamicsKind dynamics, NashKind nash) {
  const double N = std::max(agents, 0);
  const double n = N * StateDim(dynamics);
  const double cubic = nash == NashKind::kFeedback ? kCubicFeedback : kCubicOpenLoop;
  return std::max(horizon, 0) * (cubic * N * n * n * n + kQuadratic * N * n * n + kConstant);
}

ObserveCost EstimateAtomObserveCost(const SceneSpec& scene, const AtomPredictorParams& params) {
  ObserveCost cost;
  const int N = scene.num_agents();
  if (UsesLocalGames(scene, params)) {
    const int threads = std::max(params.threads, 1);
    const int egos_per_worker = (N + threads - 1) / threads;
    cost.iteration_s =
        EstimateIterationSeconds(params.local_game_neighbours + 1, scene.horizon, params.dynamics, params.solver.nash);
    cost.sigma_solves = params.adapt ? 4 * N : 0;
    cost.sigma_rounds = params.adapt ? 4 * egos_per_worker : 0;
    cost.prediction_rounds = egos_per_worker;
    cost.least_s = cost.iteration_s * (cost.sigma_rounds + cost.prediction_rounds);
    cost.worst_s =
        cost.sigma_rounds * SolveSeconds(cost.iteration_s, params.sigma_max_iterations, params.solver.max_time_s) +
        cost.prediction_rounds * SolveSeconds(cost.iteration_s, params.solver.max_iterations, params.solver.max_time_s);
    return cost;
  }
  cost.iteration_s = EstimateIterationSeconds(N, scene.horizon, params.dynamics, params.solver.nash);
  cost.sigma_solves = params.adapt ? 4 * N : 0;
  const int threads = std::max(params.threads, 1);
  cost.sigma_rounds = (cost.sigma_solves + threads - 1) / threads;
  cost.least_s = cost.iteration_s * (cost.sigma_rounds + 1);
  cost.worst_s =
      cost.sigma_rounds * SolveSeconds(cost.iteration_s, params.sigma_max_iterations, params.solver.max_time_s) +
      SolveSeconds(cost.iteration_s, params.solver.max_iterations, params.solver.max_time_s);
  return cost;
}

std::int64_t EstimateAtomSessionBytes(const SceneSpec& scene, const AtomPredictorParams& params) {
  const std::int64_t N = scene.num_agents();
  const std::int64_t knots = scene.horizon + 1;
  const std::int64_t overhead = 64 << 10;
  if (UsesLocalGames(scene, params)) {
    const std::int64_t n = params.local_game_neighbours + 1;
    const std::int64_t joint = n * StateDim(params.dynamics);
    return 4 * N * (32 * n * knots * joint * joint + 4096) + overhead;
  }
  const std::int64_t joint = N * StateDim(params.dynamics);
  const std::int64_t solvers = 1 + (params.adapt ? std::max(1, params.threads) : 0);
  return solvers * 32 * N * knots * joint * joint + overhead;
}

}  // namespace atom
