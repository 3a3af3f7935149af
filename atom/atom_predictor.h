// AToM: Adaptive Theory-of-Mind prediction (Liao et al.). The human's internal model is the
// game of atom/game_costs.h with behavioural parameters θ = [v_max,i, d_i] for every agent,
// the robot included (the human's belief about the robot); an unscented Kalman filter tracks θ.
//
// Per Observe(x_t), t ≥ 1 of a round (Algorithm 1 of the paper, update before predict):
//   predict  θ⁻ = θ̂_{t-1},  P⁻ = P_{t-1} + Q                         (random walk)
//   measure  for every sigma point θ_j of (θ⁻, P⁻), clamped to [θ_min, θ_max]:
//              solve the game from x_{t-1} with θ_j (warm-started from the prediction made at
//              t-1) and take the predicted next joint state
//              h(θ_j) = [p_i(t_1), v_i(t_1)]_i   (positions, then velocities, agent-major)
//   update   UKF with the observed z = [p_i(t), v_i(t)]_i and noise R = diag(σ_p², σ_p², σ_v², σ_v²)…
//   predict  solve the game from x_t with θ̂_t (warm-started from the previous solution shifted
//            by one knot) → every agent's trajectory over the horizon.
// At t = 0 of a round there is no transition: only the prediction (cold start). θ̂ and P
// persist across rounds; BeginRound() only forgets x_{t-1}.
//
// Keeping θ physical: the sigma points are clamped to [θ_min, θ_max] before the game is solved
// (ukf.h "Bounds") and the posterior mean is projected into the box.
//
// game_static is this predictor with adapt = false: θ stays at the prior (the ablation).
//
// Large scenes: with local_game_neighbours = k > 0 and more than k + 1 agents, each agent's
// prediction and θ come from its own game with its k nearest neighbours and its own UKF
// (atom/local_games.h: the maths, and what it approximates); up to kMaxSceneAgents agents. With
// N ≤ k + 1 the predictor is the joint game above, exactly.
//
// Interrupts (ObserveInterruptible, atom/interrupt.h). Every game solve of the Observe — the
// sigma-point solves on all threads, then the prediction — checks the same Interrupt between
// iterations; sigma-point solves not yet started when it trips are skipped.
//  - Deadline during the update: the update is abandoned (θ̂ and P stay as before the call: the
//    filter's predict step is undone) and the prediction is the roll-out of its warm start
//    (the previous equilibrium shifted by one knot, or constant velocity at a round's start),
//    0 iterations. Deadline during the prediction: it stops at the next iteration with its best
//    iterate. Either way status "max_time", and the message says what was cut and how far each
//    phase got. The Observe answers within the deadline plus about one solver iteration.
//  - Cancellation: CANCELLED with how far it got; θ̂, P, the previous observation and the step
//    counter are exactly as before the call.
#pragma once

#include <memory>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "atom/dynamics.h"
#include "atom/game_costs.h"
#include "atom/ilq_game_solver.h"
#include "atom/predictor.h"
#include "atom/thread_pool.h"
#include "atom/ukf.h"

namespace atom {

struct AtomPredictorParams {
  DynamicsKind dynamics = DynamicsKind::kSingleIntegrator;
  GameCostParams costs;
  IlqSolverParams solver;  // the prediction's solve; solver.nash picks the equilibrium (open-loop default)
  // The sigma-point solves of the update only feed a measurement compared under noise R
  // (σ_p = 0.1 m): 1 mm is plenty, and a budget bounds the cost of the rare limit cycle.
  double sigma_tolerance = 1e-3;
  int sigma_max_iterations = 50;

  // Prior θ: per agent if `priors` is non-empty (one entry per agent), else by kind.
  BehaviourParams human_prior = {0.8, 2.0};
  BehaviourParams robot_prior = {0.8, 2.0};
  std::vector<BehaviourParams> priors;
  BehaviourParams prior_sd = {0.3, 0.5};      // initial covariance P0 = diag(sd²)
  BehaviourParams process_sd = {0.03, 0.05};  // per step: Q = diag(sd²)
  double position_noise_sd = 0.1;             // m,   measurement noise R
  double velocity_noise_sd = 0.2;             // m/s
  BehaviourParams theta_min = {0.05, 0.0};
  BehaviourParams theta_max = {3.0, 6.0};
  UkfParams ukf = {0.5, 2.0, 0.0};
  bool adapt = true;                        // false: game_static
  bool reset_covariance_each_step = false;  // the authors' variant: P ← P0 before every update
  int threads = 1;                          // sigma-point solves in parallel (1 = inline)
  // k > 0: local interaction games (atom/local_games.h) when the scene has more than k + 1
  // agents, each agent's prediction from a game with its k nearest neighbours; 0 (or N ≤ k + 1):
  // the joint game over all agents, which allows at most kMaxAgents of them.
  int local_game_neighbours = 0;
};

// The k of local games that the tools use (measured: README "Local interaction games").
inline constexpr int kDefaultLocalGameNeighbours = 2;

// Agent `agent`'s prior θ under `params` (per agent if params.priors is set, else by kind).
BehaviourParams PriorTheta(const SceneSpec& scene, const AtomPredictorParams& params, int agent);

class LocalGames;

class AtomPredictor final : public Predictor {
 public:
  static absl::StatusOr<std::unique_ptr<AtomPredictor>> Create(const SceneSpec& scene,
                                                               const AtomPredictorParams& params = {});

  std::string_view Kind() const override { return params_.adapt ? "atom" : "game_static"; }
  const SceneSpec& Scene() const override { return scene_; }
  void BeginRound() override;
  absl::StatusOr<Prediction> Observe(const JointObservation& obs) override;
  absl::StatusOr<Prediction> ObserveInterruptible(const JointObservation& obs, const Interrupt& interrupt) override;

  ~AtomPredictor() override;

  // θ̂ stacked over the agents and its covariance (block-diagonal with local games).
  const Eigen::VectorXd& theta() const;
  const Eigen::MatrixXd& theta_covariance() const;
  const AtomPredictorParams& params() const { return params_; }

 private:
  AtomPredictor(SceneSpec scene, AtomPredictorParams params);
  absl::Status Initialize();
  // UKF update from the transition previous_state_ → obs. If `interrupt` trips, the filter is
  // restored to its state before the call and OK is returned with *completed < the solves.
  // *iterations gets the sigma-point solves' iterations added.
  absl::Status UpdateBelief(const JointObservation& obs, const Interrupt& interrupt, int* unconverged, int* completed,
                            int* iterations);
  void RestoreBelief();
  void MeasurementOf(const IlqGameSolver& solver, const GameSolution& solution, Eigen::Ref<Eigen::VectorXd> z) const;

  SceneSpec scene_;
  AtomPredictorParams params_;
  std::unique_ptr<LocalGames> local_;  // set: local games (then none of the joint game's members below)
  std::unique_ptr<ThreadPool> pool_;
  std::unique_ptr<IlqGameSolver> predictor_solver_;
  std::vector<std::unique_ptr<IlqGameSolver>> sigma_solvers_;  // one per worker
  std::unique_ptr<UnscentedKalmanFilter> filter_;
  Eigen::MatrixXd P0_, Q_, R_;

  bool has_previous_ = false;
  int step_ = 0;
  Eigen::VectorXd previous_state_;        // joint game state x_{t-1}
  Eigen::MatrixXd previous_controls_;     // the equilibrium controls predicted from x_{t-1}
  Eigen::VectorXd previous_measurement_;  // h(θ̂_{t-1}) of that prediction: the centre sigma point's
  Eigen::VectorXd previous_theta_;        // the θ it was solved with
  Eigen::MatrixXd warm_, sigma_measurements_;
  Eigen::VectorXd saved_mean_;  // the filter's state before this Observe's update (interrupts undo it)
  Eigen::MatrixXd saved_covariance_;
  std::vector<int> sigma_state_;       // per sigma point: 0 skipped or cut, 1 converged, 2 done unconverged
  std::vector<int> sigma_iterations_;  // per sigma point: its solve's iterations (0 if reused or skipped)
  Eigen::VectorXd x_, z_, theta_;
};

}  // namespace atom
