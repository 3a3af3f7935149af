// Local interaction games: AToM for large scenes (AtomPredictorParams::local_game_neighbours = k > 0
// and more than k + 1 agents; with N ≤ k + 1 every local game would be the whole scene and
// AtomPredictor runs the joint game itself, exactly).
//
// Every agent i (the robot too: its entry is the humans' belief of the robot) is the ego of its
// own game G_i over the members M_i = {i} ∪ nn_k(i), nn_k(i) = the k other agents nearest to i
// (centre distance at the current knot, ties by the lower index), members in ascending index
// order. θ_i = [v_max,i, d_i] has its own UKF (2 states, 4 measurements, 5 sigma points).
// Per Observe(x_t), t ≥ 1 of a round:
//   update   for every ego i, for each sigma point θ_i,j of (θ̂_i, P_i + Q_i): solve G_i as it
//            was built at t−1 (members M_i(t−1), from x_{t−1}, neighbours' θ at θ̂_{t−1}, warm
//            start its previous equilibrium) with θ_i replaced by θ_i,j and measure the ego only:
//            h_i(θ_i,j) = [p_i(t_1), v_i(t_1)] in G_i; the UKF update with the observed
//            [p_i(t), v_i(t)] and R = diag(σ_p², σ_p², σ_v², σ_v²). The centre point reuses the
//            previous prediction's solve (same game, same θ).
//   predict  for every ego i: M_i(t) from x_t; solve G_i from x_t with every member's θ̂_t;
//            the ego's trajectory is the prediction of agent i (the other members' are dropped).
// Egos are independent given θ̂_{t−1}: they run in parallel on the pool (one worker per ego at a
// time), each with its own solver, so results do not depend on the thread count.
//
// What is approximated, against the joint game over all N agents and one UKF over the stacked θ:
//  - agents outside M_i do not exist for i's game (not even as moving obstacles); the member
//    set is chosen at the current knot and held over the horizon;
//  - the games are not mutually consistent: j's path in G_i may differ from its own G_j;
//  - θ's covariance is block-diagonal (one 2×2 block per agent, no cross-covariance), each
//    block learns only from its own agent's motion, and the neighbours' θ enter a game at their
//    point estimates, with no uncertainty.
// Cost per Observe: N·(4 + 1) solves of (k+1)-agent games, i.e. linear in N for a fixed k.
//
// Warm starts: a member j of G_i(t) that was in G_i(t−1) starts from its controls there,
// shifted by one knot; a new member from its own game G_j(t−1), shifted; at a round's start,
// constant velocity. Solvers are rebuilt only when a member set changes.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "atom/atom_predictor.h"
#include "atom/ilq_game_solver.h"
#include "atom/interrupt.h"
#include "atom/predictor.h"
#include "atom/thread_pool.h"
#include "atom/ukf.h"

namespace atom {

// True if `params` run local games on `scene` (k > 0 and N > k + 1).
bool UsesLocalGames(const SceneSpec& scene, const AtomPredictorParams& params);

// The k nearest other agents of `ego` (centre distance, ties by the lower index) together with
// `ego`, in ascending index order, into *members (k + 1 entries; all agents if fewer).
void LocalGameMembers(const std::vector<AgentState>& agents, int ego, int k, std::vector<int>* members);

class LocalGames {
 public:
  // `scene`, `params` as validated by AtomPredictor::Create; UsesLocalGames(scene, params).
  static absl::StatusOr<std::unique_ptr<LocalGames>> Create(const SceneSpec& scene, const AtomPredictorParams& params);
  ~LocalGames();

  void BeginRound();
  // AtomPredictor::ObserveInterruptible's contract (atom_predictor.h "Interrupts"); obs validated.
  absl::StatusOr<Prediction> Observe(const JointObservation& obs, const Interrupt& interrupt);

  const Eigen::VectorXd& theta() const { return theta_; }
  const Eigen::MatrixXd& theta_covariance() const { return theta_cov_; }

 private:
  struct Ego;
  LocalGames(SceneSpec scene, AtomPredictorParams params);
  absl::Status Initialize();
  // The game of `members`; sigma: with the sigma-point solves' tolerance and budget.
  absl::StatusOr<std::unique_ptr<IlqGameSolver>> MakeSolver(const std::vector<int>& members, bool sigma) const;
  // The sigma-point solves of ego i (the UKF's predict already applied).
  void SigmaSolves(Ego& e, const Interrupt& interrupt);
  // The prediction of ego i from obs with the current θ̂.
  void Predict(int i, const JointObservation& obs, const Interrupt& interrupt);
  void GatherTheta();

  SceneSpec scene_;
  AtomPredictorParams params_;
  int k_ = 0;
  std::unique_ptr<ThreadPool> pool_;
  std::vector<std::unique_ptr<Ego>> egos_;
  Eigen::MatrixXd Q_, R_;
  bool has_previous_ = false;
  int step_ = 0;
  Eigen::VectorXd theta_;  // stacked θ̂ [v_0, d_0, v_1, d_1, …]
  Eigen::MatrixXd theta_cov_;
};

}  // namespace atom
