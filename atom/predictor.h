// The predictor interface: every human-motion predictor (AToM, the static game, CV, SF, and
// external ones behind the gRPC service) answers the same question.
//
// Timing convention. Observe(x_t) is called once per control step with the joint state at
// time t. A predictor may first learn from the transition x_{t-1} → x_t (AToM's UKF update),
// then predicts from x_t: Prediction::trajectories[i][k] is agent i's position at t + k·dt for
// k = 0..horizon, so knot 0 is the observed position itself. BeginRound() forgets x_{t-1} (the
// agents jump back to their starts between rounds) but keeps whatever was learned (θ̂).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "atom/interrupt.h"
#include "atom/solve_status.h"
#include "atom/types.h"

namespace atom {

// What a predictor is told once, before the first observation.
struct SceneSpec {
  std::vector<AgentKind> kinds;  // per agent; at least one human
  std::vector<Vec2> goals;       // per agent (goals are known, as in the paper)
  std::vector<double> radii;     // per agent, metres
  ObstacleMap obstacles;
  double dt = 1.0;   // seconds between observations = seconds per predicted step
  int horizon = 10;  // predicted steps after knot 0

  int num_agents() const { return static_cast<int>(kinds.size()); }

  bool operator==(const SceneSpec&) const = default;
};

// Joint observation at one instant.
struct JointObservation {
  double time = 0.0;
  std::vector<AgentState> agents;  // same order as SceneSpec
};

// Summary of the game solve behind a prediction (empty for predictors without one).
struct SolverSummary {
  std::optional<SolveStatus> status;  // nullopt if no solve (CV, SF)
  int iterations = 0;                 // the prediction solve's (with local games: the largest of them)
  double residual = 0.0;              // first-order (Nash stationarity) residual at the returned solution
  double step_norm = 0.0;             // the last LQ step's largest state change: the distance to the fixed point
  int unconverged_sigma_solves = 0;   // AToM: sigma-point solves of this step's update that did not converge
  int total_iterations = 0;           // AToM: iterations of every solve of this step (sigma points and prediction)
  std::string message;                // why a solve or the belief update failed; "" if nothing did

  bool operator==(const SolverSummary&) const = default;
};

struct Prediction {
  int step = 0;  // index of the observation this prediction was made from (0-based within the round)
  // trajectories[i][k]: agent i at t + k·dt, k = 0..horizon. For game predictors the robot's
  // entry is the *human-predicted* robot trajectory; predictors that do not model the robot
  // fill it with a constant-velocity extrapolation of the robot.
  std::vector<Path2> trajectories;
  // θ̂ = [v_max_0, d_0, v_max_1, d_1, ...] and its covariance; empty for CV and SF.
  Eigen::VectorXd theta_mean;
  Eigen::MatrixXd theta_cov;
  SolverSummary solver;
  double wall_time_s = 0.0;
};

class Predictor {
 public:
  virtual ~Predictor() = default;
  virtual std::string_view Kind() const = 0;
  virtual const SceneSpec& Scene() const = 0;
  // Forget the previous observation (start of a new round); learned parameters persist.
  virtual void BeginRound() = 0;
  // Validates obs (size, finite values) and returns the prediction from it.
  virtual absl::StatusOr<Prediction> Observe(const JointObservation& obs) = 0;
  // Observe under an Interrupt (atom/interrupt.h), for predictors whose Observe can take long:
  //  - its deadline passing ends the work within about one solver iteration and still answers a
  //    prediction, whose SolverSummary says honestly what was cut (status "max_time", the
  //    message); learning from work that was cut short is skipped, never applied half-done;
  //  - its cancellation answers CANCELLED (message: how far the work got) and leaves the
  //    predictor exactly as before the call, so that a retry is safe.
  // The default (predictors that take microseconds, e.g. CV and SF) ignores the Interrupt:
  // finishing costs less than stopping, and a graceful shutdown lets such calls complete.
  virtual absl::StatusOr<Prediction> ObserveInterruptible(const JointObservation& obs, const Interrupt& interrupt);
};

// Validates a scene (1..kMaxSceneAgents agents, sizes agree, finite numbers, dt > 0, horizon in [1, kMaxHorizon], ...).
// The magnitude bounds keep the solvers' arithmetic well-conditioned: a finite but absurd input
// (a velocity of 1e308 m/s) is refused here instead of failing inside a game solve.
// kMaxAgents bounds a joint game (and the env's scenarios); other predictors, and AToM with
// local games (atom_predictor.h), take scenes of up to kMaxSceneAgents agents.
inline constexpr int kMaxAgents = 16;
inline constexpr int kMaxSceneAgents = 64;
inline constexpr int kMaxHorizon = 200;
inline constexpr double kMaxCoordinate = 1e6;     // m: |x|, |y| of positions, goals, obstacles
inline constexpr double kMaxObservedSpeed = 1e2;  // m/s: |vx|, |vy| of an observation
inline constexpr double kMaxRadius = 1e2;         // m
absl::Status ValidateScene(const SceneSpec& scene);
// Validates an observation against a scene: agent count, finite values within the bounds above.
absl::Status ValidateObservation(const SceneSpec& scene, const JointObservation& obs);

}  // namespace atom
