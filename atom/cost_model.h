// Cost model: how long a game solve and an AToM Observe take, estimated from their sizes before
// any work is done (for admission and scheduling; the deadline in atom/interrupt.h is what
// bounds the work itself).
//
// One iteration of IlqGameSolver (linearise, quadraticise, LQ game, roll-out) over T stages with
// N players and joint state dimension n (2N single integrator, 4N double integrator and
// unicycle) is dominated by the LQ recursion: per stage, every player's n×n costate or value
// matrix is propagated through n×n products (≈ 4n³ flops each), so
//   t_it(N, T) ≈ T · (a · N · n³ + b · N · n² + c)   seconds,
// with a = 1.2e-9 s (open-loop Nash) or 2.2e-9 s (feedback Nash), b = 3e-9 s, c = 2e-6 s: a
// least-squares fit (relative error) to single-solve timings over N ∈ {2, 4, 8, 12, 16},
// T ∈ {10, 50, 200}, both dynamics and both Nash kinds, release build, on the project's
// reference VM (2 shared AMD EPYC cores). Measured/estimated per-iteration time stays within
// ×0.2 … ×1.7 (worst at mid sizes, where the T matrices per player leave the cache); at the
// sizes that matter for admission (N ≥ 12, T ≥ 50) within ±30%. A faster machine divides all
// of it by its speed-up.
//
// An AToM Observe after the first of a round solves 4N sigma-point games (2L+1 = 4N+1 sigma
// points, L = 2N, the centre reusing the previous prediction) on `threads` workers, then the
// prediction; game_static (and the first Observe of a round) only the prediction. Iteration
// counts are bounded by sigma_max_iterations and solver.max_iterations; a solve converges in at
// least one iteration. Hence two bounds per Observe:
//   least = t_it · (⌈4N / threads⌉ + 1)                                 (every solve converges at once)
//   worst = t_it · (⌈4N / threads⌉ · sigma_max_iterations + max_iterations)   (every solve hits its cap)
// (solver.max_time_s, when set, also caps each solve: worst uses min(iterations · t_it, max_time_s)
// per solve). Real Observes lie in between: warm-started solves of a smooth scene converge in a
// few iterations, crowded ones (16 agents swapping places) run into their caps.
//
// Local games (atom/local_games.h: k = local_game_neighbours > 0, N > k + 1): t_it is that of a
// (k+1)-agent game; each of the N egos runs 4 sigma-point solves then its prediction on one
// worker, ⌈N / threads⌉ egos per worker:
//   least = t_it · ⌈N / threads⌉ · (4 + 1),   worst = t_it · ⌈N / threads⌉ · (4 · sigma_max_iterations +
//   max_iterations).
#pragma once

#include <cstdint>

#include "atom/atom_predictor.h"
#include "atom/dynamics.h"
#include "atom/ilq_game_solver.h"
#include "atom/predictor.h"

namespace atom {

// Estimated seconds of one IlqGameSolver iteration (all agents with `dynamics`).
double EstimateIterationSeconds(int agents, int horizon, DynamicsKind dynamics, NashKind nash);

struct ObserveCost {
  double iteration_s = 0.0;  // t_it of one game solve
  int sigma_solves = 0;      // game solves of the belief update (0 for game_static)
  int sigma_rounds = 0;      // how many of them one worker runs in turn (⌈sigma_solves / threads⌉ for a joint game)
  int prediction_rounds = 1;  // prediction solves one worker runs in turn (local games: one per ego)
  double least_s = 0.0;       // lower bound of an update Observe (see the banner)
  double worst_s = 0.0;       // upper bound: every solve runs to its budget
};

// The cost of one Observe of an AtomPredictor on `scene` with `params` (params.adapt false:
// game_static). Pure arithmetic, no allocation: callable anywhere, e.g. on a gRPC reactor thread.
ObserveCost EstimateAtomObserveCost(const SceneSpec& scene, const AtomPredictorParams& params);

// Bytes an AtomPredictor session on `scene` holds: the iterative-LQ workspaces hold a few
// joint-state matrices per player and knot (measured: 16 single-integrator agents over 200
// steps, 93 MB per solver). A joint game has one solver for the prediction and, filtering θ,
// one per thread; local games two per ego (prediction, sigma points), and two more while an
// ego's member set changes.
std::int64_t EstimateAtomSessionBytes(const SceneSpec& scene, const AtomPredictorParams& params);

}  // namespace atom
