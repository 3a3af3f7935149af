#include "atom/atom_predictor.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "atom/local_games.h"

namespace atom {
namespace {

using Clock = std::chrono::steady_clock;

absl::Status CheckPositive(double v, const char* name) {
  if (!(v > 0.0 && std::isfinite(v)))
    return absl::InvalidArgumentError(absl::StrCat("atom params: ", name, " must be > 0"));
  return absl::OkStatus();
}

}  // namespace

BehaviourParams PriorTheta(const SceneSpec& scene, const AtomPredictorParams& params, int agent) {
  if (!params.priors.empty()) return params.priors[agent];
  return scene.kinds[agent] == AgentKind::kRobot ? params.robot_prior : params.human_prior;
}

absl::StatusOr<std::unique_ptr<AtomPredictor>> AtomPredictor::Create(const SceneSpec& scene,
                                                                     const AtomPredictorParams& params) {
  if (absl::Status s = ValidateScene(scene); !s.ok()) return s;
  if (!params.priors.empty() && static_cast<int>(params.priors.size()) != scene.num_agents()) {
    return absl::InvalidArgumentError(
        absl::StrCat("atom params: ", params.priors.size(), " priors for ", scene.num_agents(), " agents"));
  }
  for (const auto& [value, name] : std::vector<std::pair<double, const char*>>{
           {params.prior_sd.v_max, "prior_sd.v_max"},
           {params.prior_sd.preferred_distance, "prior_sd.preferred_distance"},
           {params.process_sd.v_max, "process_sd.v_max"},
           {params.process_sd.preferred_distance, "process_sd.preferred_distance"},
           {params.position_noise_sd, "position_noise_sd"},
           {params.velocity_noise_sd, "velocity_noise_sd"},
           {params.theta_min.v_max, "theta_min.v_max"}}) {
    if (absl::Status s = CheckPositive(value, name); !s.ok()) return s;
  }
  if (!(params.theta_min.preferred_distance >= 0.0) || !(params.theta_max.v_max > params.theta_min.v_max) ||
      !(params.theta_max.preferred_distance > params.theta_min.preferred_distance)) {
    return absl::InvalidArgumentError("atom params: need 0 <= theta_min < theta_max");
  }
  if (params.threads < 1 || params.threads > 64)
    return absl::InvalidArgumentError("atom params: threads must be in 1..64");
  if (params.local_game_neighbours < 0 || params.local_game_neighbours >= kMaxSceneAgents) {
    return absl::InvalidArgumentError(
        absl::StrCat("atom params: local_game_neighbours must be in 0..", kMaxSceneAgents - 1));
  }
  // The joint game's workspaces grow as N³ and an iteration as N⁴ (cost_model.h): 16 agents.
  if (!UsesLocalGames(scene, params) && scene.num_agents() > kMaxAgents) {
    return absl::InvalidArgumentError(absl::StrCat("scene.agents: ", scene.num_agents(), " agents, need 1..",
                                                   kMaxAgents, " for the joint game (up to ", kMaxSceneAgents,
                                                   " with local games: local_game_neighbours)"));
  }
  auto predictor = std::unique_ptr<AtomPredictor>(new AtomPredictor(scene, params));
  if (absl::Status s = predictor->Initialize(); !s.ok()) return s;
  return predictor;
}

AtomPredictor::AtomPredictor(SceneSpec scene, AtomPredictorParams params)
    : scene_(std::move(scene)), params_(std::move(params)) {}

AtomPredictor::~AtomPredictor() = default;

const Eigen::VectorXd& AtomPredictor::theta() const { return local_ ? local_->theta() : filter_->mean(); }

const Eigen::MatrixXd& AtomPredictor::theta_covariance() const {
  return local_ ? local_->theta_covariance() : filter_->covariance();
}

absl::Status AtomPredictor::Initialize() {
  for (int i = 0; i < scene_.num_agents(); ++i) {
    const BehaviourParams b = PriorTheta(scene_, params_, i);
    if (b.v_max < params_.theta_min.v_max || b.v_max > params_.theta_max.v_max ||
        b.preferred_distance < params_.theta_min.preferred_distance ||
        b.preferred_distance > params_.theta_max.preferred_distance) {
      return absl::InvalidArgumentError("atom params: the prior θ lies outside [theta_min, theta_max]");
    }
  }
  if (UsesLocalGames(scene_, params_)) {
    absl::StatusOr<std::unique_ptr<LocalGames>> local = LocalGames::Create(scene_, params_);
    if (!local.ok()) return local.status();
    local_ = *std::move(local);
    return absl::OkStatus();
  }
  const int N = scene_.num_agents();
  GameSpec game;
  game.dynamics.assign(N, params_.dynamics);
  game.goals = scene_.goals;
  game.radii = scene_.radii;
  game.obstacles = scene_.obstacles;
  game.dt = scene_.dt;
  game.horizon = scene_.horizon;
  game.costs = params_.costs;
  absl::StatusOr<std::unique_ptr<IlqGameSolver>> solver = IlqGameSolver::Create(game, params_.solver);
  if (!solver.ok()) return solver.status();
  predictor_solver_ = *std::move(solver);
  IlqSolverParams sigma = params_.solver;
  sigma.tolerance = params_.sigma_tolerance;
  sigma.max_iterations = params_.sigma_max_iterations;
  const int workers = params_.adapt ? params_.threads : 0;
  for (int w = 0; w < workers; ++w) {
    absl::StatusOr<std::unique_ptr<IlqGameSolver>> s = IlqGameSolver::Create(game, sigma);
    if (!s.ok()) return s.status();
    sigma_solvers_.push_back(*std::move(s));
  }
  pool_ = std::make_unique<ThreadPool>(std::max(workers, 1));

  const int L = 2 * N;
  Eigen::VectorXd prior(L), lower(L), upper(L), p0(L), q(L);
  for (int i = 0; i < N; ++i) {
    const BehaviourParams b = PriorTheta(scene_, params_, i);
    prior.segment<2>(2 * i) << b.v_max, b.preferred_distance;
    lower.segment<2>(2 * i) << params_.theta_min.v_max, params_.theta_min.preferred_distance;
    upper.segment<2>(2 * i) << params_.theta_max.v_max, params_.theta_max.preferred_distance;
    p0.segment<2>(2 * i) << params_.prior_sd.v_max, params_.prior_sd.preferred_distance;
    q.segment<2>(2 * i) << params_.process_sd.v_max, params_.process_sd.preferred_distance;
  }
  P0_ = p0.array().square().matrix().asDiagonal();
  Q_ = q.array().square().matrix().asDiagonal();
  const int m = 4 * N;
  Eigen::VectorXd r(m);
  for (int i = 0; i < N; ++i) {
    r.segment<2>(2 * i).setConstant(params_.position_noise_sd);
    r.segment<2>(2 * N + 2 * i).setConstant(params_.velocity_noise_sd);
  }
  R_ = r.array().square().matrix().asDiagonal();

  UkfSpec spec;
  spec.state_dim = L;
  spec.measurement_dim = m;
  spec.params = params_.ukf;
  spec.lower_bound = lower;
  spec.upper_bound = upper;
  spec.project_mean = true;
  absl::StatusOr<UnscentedKalmanFilter> filter = UnscentedKalmanFilter::Create(spec, prior, P0_);
  if (!filter.ok()) return filter.status();
  filter_ = std::make_unique<UnscentedKalmanFilter>(*std::move(filter));

  sigma_measurements_ = Eigen::MatrixXd::Zero(m, filter_->num_sigma_points());
  z_ = Eigen::VectorXd::Zero(m);
  previous_measurement_ = Eigen::VectorXd::Zero(m);
  return absl::OkStatus();
}

void AtomPredictor::BeginRound() {
  if (local_) local_->BeginRound();
  has_previous_ = false;
  step_ = 0;
}

// z = [p_0, p_1, …, v_0, v_1, …] at knot 1 of a solution.
void AtomPredictor::MeasurementOf(const IlqGameSolver& solver, const GameSolution& solution,
                                  Eigen::Ref<Eigen::VectorXd> z) const {
  const JointDynamics& dyn = solver.dynamics();
  const int N = dyn.num_agents();
  for (int i = 0; i < N; ++i) {
    z.segment<2>(2 * i) = dyn.Position(solution.states.col(1), i);
    z.segment<2>(2 * N + 2 * i) = dyn.NextVelocity(solution.states.col(0), solution.controls.col(0), i);
  }
}

void AtomPredictor::RestoreBelief() {
  // Restores a state the filter held before: valid, so this cannot fail.
  const absl::Status s = filter_->set_state(saved_mean_, saved_covariance_);
  (void)s;
}

absl::Status AtomPredictor::UpdateBelief(const JointObservation& obs, const Interrupt& interrupt, int* unconverged,
                                         int* completed, int* iterations) {
  saved_mean_ = filter_->mean();
  saved_covariance_ = filter_->covariance();
  if (params_.reset_covariance_each_step) {
    if (absl::Status s = filter_->set_covariance(P0_); !s.ok()) return s;
  }
  if (absl::Status s = filter_->Predict(Q_); !s.ok()) return s;
  const Eigen::MatrixXd& sigmas = filter_->measurement_points();
  const int count = filter_->num_sigma_points();
  sigma_state_.assign(count, 0);
  sigma_iterations_.assign(count, 0);
  pool_->ParallelFor(count, [&](int j, int worker) {
    // The centre point is the θ the previous prediction was solved with: reuse that solve.
    if (j == 0 && (sigmas.col(0).array() == previous_theta_.array()).all()) {
      sigma_measurements_.col(0) = previous_measurement_;
      sigma_state_[0] = 1;
      return;
    }
    if (interrupt.Stopped()) return;  // skipped
    IlqGameSolver& solver = *sigma_solvers_[worker];
    const GameSolution& s = solver.Solve(previous_state_, sigmas.col(j), previous_controls_, &interrupt);
    sigma_iterations_[j] = s.iterations;
    if (s.status == SolveStatus::kCancelled ||
        (s.status == SolveStatus::kMaxTime && interrupt.reason() != StopReason::kNone)) {
      return;  // cut short
    }
    sigma_state_[j] = s.converged() ? 1 : 2;
    MeasurementOf(solver, s, sigma_measurements_.col(j));
  });
  *completed = 0;
  for (int state : sigma_state_) {
    *completed += state != 0;
    *unconverged += state != 1;
  }
  for (int n : sigma_iterations_) *iterations += n;
  if (interrupt.reason() != StopReason::kNone) {
    RestoreBelief();
    return absl::OkStatus();
  }
  for (int i = 0; i < scene_.num_agents(); ++i) {
    z_.segment<2>(2 * i) = obs.agents[i].position;
    z_.segment<2>(2 * scene_.num_agents() + 2 * i) = obs.agents[i].velocity;
  }
  if (!sigma_measurements_.allFinite()) return absl::InternalError("a sigma-point game solve was not finite");
  return filter_->UpdateFromSigmaMeasurements(sigma_measurements_, z_, R_);
}

absl::StatusOr<Prediction> AtomPredictor::Observe(const JointObservation& obs) {
  const Interrupt never;
  return ObserveInterruptible(obs, never);
}

absl::StatusOr<Prediction> AtomPredictor::ObserveInterruptible(const JointObservation& obs,
                                                               const Interrupt& interrupt) {
  const Clock::time_point start = Clock::now();
  if (absl::Status s = ValidateObservation(scene_, obs); !s.ok()) return s;
  if (local_) return local_->Observe(obs, interrupt);
  IlqGameSolver& solver = *predictor_solver_;
  int unconverged = 0;
  int completed = 0;
  int sigma_iterations = 0;
  const int sigma_count = filter_->num_sigma_points();
  std::string belief_error;
  bool updated = false;  // the filter moved: an interrupt of the prediction must undo it
  auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  if (has_previous_ && params_.adapt) {
    // A failed update leaves θ̂ and P as they were (the filter guarantees it) and is reported.
    const absl::Status s = UpdateBelief(obs, interrupt, &unconverged, &completed, &sigma_iterations);
    if (interrupt.reason() == StopReason::kCancelled) {
      return absl::CancelledError(absl::StrFormat(
          "atom: cancelled after %.3f s, in the belief update (%d of %d sigma-point solves done); nothing changed",
          elapsed(), completed, sigma_count));
    }
    if (interrupt.reason() == StopReason::kDeadline) {
      belief_error = absl::StrFormat(
          "the deadline passed with %d of %d sigma-point solves done (abandoned after %.3f s, θ̂ unchanged)", completed,
          sigma_count, elapsed());
    } else if (!s.ok()) {
      belief_error = std::string(s.message());
    } else {
      updated = true;
    }
  }

  solver.JointState(obs.agents, &x_);
  if (has_previous_) {
    solver.ShiftedControls(previous_controls_, 1, &warm_);
  } else {
    solver.ColdStartControls(obs.agents, &warm_);
  }
  theta_ = filter_->mean();
  const GameSolution& s = solver.Solve(x_, theta_, warm_, &interrupt);
  if (s.status == SolveStatus::kCancelled) {
    if (updated) RestoreBelief();
    return absl::CancelledError(absl::StrFormat(
        "atom: cancelled after %.3f s, in the prediction solve (after %d iterations%s); nothing changed", elapsed(),
        s.iterations, updated ? ", the belief update done and undone" : ""));
  }
  if (s.status == SolveStatus::kNumericalFailure && !s.states.allFinite()) {
    return absl::InternalError(absl::StrCat("atom: game solve failed: ", s.message));
  }
  const bool prediction_cut = s.status == SolveStatus::kMaxTime && interrupt.reason() == StopReason::kDeadline;

  Prediction prediction;
  prediction.step = step_++;
  const int N = scene_.num_agents();
  prediction.trajectories.assign(N, Path2(scene_.horizon + 1));
  for (int k = 0; k <= scene_.horizon; ++k) {
    for (int i = 0; i < N; ++i) prediction.trajectories[i][k] = solver.dynamics().Position(s.states.col(k), i);
  }
  prediction.theta_mean = filter_->mean();
  prediction.theta_cov = filter_->covariance();
  prediction.solver.status = s.status;
  prediction.solver.iterations = s.iterations;
  prediction.solver.residual = s.residual;
  prediction.solver.step_norm = s.step_norm;
  prediction.solver.unconverged_sigma_solves = unconverged;
  prediction.solver.total_iterations = sigma_iterations + s.iterations;
  std::string& message = prediction.solver.message;
  if (!belief_error.empty()) message = "belief update skipped: " + belief_error;
  if (prediction_cut) {
    absl::StrAppend(
        &message, message.empty() ? "" : "; ", "the deadline stopped the prediction solve after ", s.iterations,
        s.iterations == 0 ? " iterations (its warm start returned)" : " iteration(s) (the best iterate returned)");
  }
  if (!s.message.empty()) absl::StrAppend(&message, message.empty() ? "" : "; ", s.message);

  previous_state_ = x_;
  previous_controls_ = s.controls;
  previous_theta_ = theta_;
  MeasurementOf(solver, s, previous_measurement_);
  has_previous_ = true;
  prediction.wall_time_s = std::chrono::duration<double>(Clock::now() - start).count();
  return prediction;
}

}  // namespace atom
