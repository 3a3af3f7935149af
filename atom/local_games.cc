// Local interaction games; the maths and what they approximate are in local_games.h.
#include "atom/local_games.h"

#include <algorithm>
#include <chrono>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace atom {
namespace {

using Clock = std::chrono::steady_clock;

// Worst first: the status an Observe reports when its egos' solves differ.
int Severity(SolveStatus s) {
  switch (s) {
    case SolveStatus::kConverged:
      return 0;
    case SolveStatus::kMaxIterations:
      return 1;
    case SolveStatus::kNumericalFailure:
      return 2;
    case SolveStatus::kMaxTime:
      return 3;
    case SolveStatus::kCancelled:
      return 4;
  }
  return 4;
}

}  // namespace

bool UsesLocalGames(const SceneSpec& scene, const AtomPredictorParams& params) {
  return params.local_game_neighbours > 0 && scene.num_agents() > params.local_game_neighbours + 1;
}

void LocalGameMembers(const std::vector<AgentState>& agents, int ego, int k, std::vector<int>* members) {
  const int n = static_cast<int>(agents.size());
  members->clear();
  for (int j = 0; j < n; ++j) {
    if (j != ego) members->push_back(j);
  }
  const Vec2 p = agents[ego].position;
  const auto nearer = [&](int a, int b) {
    const double da = (agents[a].position - p).squaredNorm();
    const double db = (agents[b].position - p).squaredNorm();
    return da < db || (da == db && a < b);
  };
  if (k < static_cast<int>(members->size())) {
    std::nth_element(members->begin(), members->begin() + k, members->end(), nearer);
    members->resize(k);
  }
  members->push_back(ego);
  std::sort(members->begin(), members->end());
}

struct LocalGames::Ego {
  std::unique_ptr<UnscentedKalmanFilter> filter;
  Eigen::Vector2d saved_mean;
  Eigen::Matrix2d saved_cov;
  bool update_ok = false;  // this Observe's UKF predict succeeded: its sigma solves ran

  // The game of the last prediction (the update's measurement model at the next Observe).
  std::vector<int> members;
  int self = 0;  // the ego's slot in members
  std::unique_ptr<IlqGameSolver> solver, sigma_solver;
  Eigen::VectorXd x, theta;
  Eigen::MatrixXd controls;
  Eigen::Vector4d z = Eigen::Vector4d::Zero();  // the ego's h at that prediction

  // This Observe's prediction, committed into the above once every ego is done.
  std::vector<int> next_members;
  int next_self = 0;
  std::unique_ptr<IlqGameSolver> next_solver, next_sigma_solver;  // null: the member set is unchanged
  Eigen::VectorXd next_x, next_theta;
  Eigen::MatrixXd next_controls;
  Eigen::Vector4d next_z = Eigen::Vector4d::Zero();
  Path2 path;
  SolveStatus status = SolveStatus::kConverged;
  int iterations = 0;
  double residual = 0.0, step_norm = 0.0;
  bool finite = true;
  std::string message, error;

  // Workspaces.
  Eigen::MatrixXd Z = Eigen::MatrixXd::Zero(4, 5);
  std::vector<int> sigma_state;  // per sigma point: 0 skipped or cut, 1 converged, 2 done unconverged
  int sigma_iterations = 0;      // of this update's sigma-point solves
  Eigen::VectorXd theta_j;
  std::vector<AgentState> member_obs;
  Eigen::MatrixXd mapped, warm;
};

LocalGames::LocalGames(SceneSpec scene, AtomPredictorParams params)
    : scene_(std::move(scene)), params_(std::move(params)), k_(params_.local_game_neighbours) {}

LocalGames::~LocalGames() = default;

absl::StatusOr<std::unique_ptr<LocalGames>> LocalGames::Create(const SceneSpec& scene,
                                                               const AtomPredictorParams& params) {
  auto games = std::unique_ptr<LocalGames>(new LocalGames(scene, params));
  if (absl::Status s = games->Initialize(); !s.ok()) return s;
  return games;
}

absl::Status LocalGames::Initialize() {
  const int N = scene_.num_agents();
  pool_ = std::make_unique<ThreadPool>(std::max(params_.threads, 1));
  Eigen::Vector2d lower(params_.theta_min.v_max, params_.theta_min.preferred_distance);
  Eigen::Vector2d upper(params_.theta_max.v_max, params_.theta_max.preferred_distance);
  const Eigen::Matrix2d P0 = Eigen::Vector2d(params_.prior_sd.v_max, params_.prior_sd.preferred_distance)
                                 .array()
                                 .square()
                                 .matrix()
                                 .asDiagonal();
  Q_ = Eigen::Vector2d(params_.process_sd.v_max, params_.process_sd.preferred_distance)
           .array()
           .square()
           .matrix()
           .asDiagonal();
  const double sp = params_.position_noise_sd * params_.position_noise_sd;
  const double sv = params_.velocity_noise_sd * params_.velocity_noise_sd;
  R_ = Eigen::Vector4d(sp, sp, sv, sv).asDiagonal();
  UkfSpec spec;
  spec.state_dim = 2;
  spec.measurement_dim = 4;
  spec.params = params_.ukf;
  spec.lower_bound = lower;
  spec.upper_bound = upper;
  spec.project_mean = true;
  theta_ = Eigen::VectorXd::Zero(2 * N);
  theta_cov_ = Eigen::MatrixXd::Zero(2 * N, 2 * N);
  for (int i = 0; i < N; ++i) {
    auto e = std::make_unique<Ego>();
    const BehaviourParams b = PriorTheta(scene_, params_, i);
    absl::StatusOr<UnscentedKalmanFilter> f =
        UnscentedKalmanFilter::Create(spec, Eigen::Vector2d(b.v_max, b.preferred_distance), P0);
    if (!f.ok()) return f.status();
    e->filter = std::make_unique<UnscentedKalmanFilter>(*std::move(f));
    e->path.resize(scene_.horizon + 1);
    egos_.push_back(std::move(e));
  }
  GatherTheta();
  return absl::OkStatus();
}

absl::StatusOr<std::unique_ptr<IlqGameSolver>> LocalGames::MakeSolver(const std::vector<int>& members,
                                                                      bool sigma) const {
  GameSpec game;
  game.dynamics.assign(members.size(), params_.dynamics);
  for (int m : members) {
    game.goals.push_back(scene_.goals[m]);
    game.radii.push_back(scene_.radii[m]);
  }
  game.obstacles = scene_.obstacles;
  game.dt = scene_.dt;
  game.horizon = scene_.horizon;
  game.costs = params_.costs;
  IlqSolverParams p = params_.solver;
  if (sigma) {
    p.tolerance = params_.sigma_tolerance;
    p.max_iterations = params_.sigma_max_iterations;
  }
  return IlqGameSolver::Create(std::move(game), p);
}

void LocalGames::BeginRound() {
  has_previous_ = false;
  step_ = 0;
}

void LocalGames::GatherTheta() {
  for (int i = 0; i < static_cast<int>(egos_.size()); ++i) {
    theta_.segment<2>(2 * i) = egos_[i]->filter->mean();
    theta_cov_.block<2, 2>(2 * i, 2 * i) = egos_[i]->filter->covariance();
  }
}

void LocalGames::SigmaSolves(Ego& e, const Interrupt& interrupt) {
  const Eigen::MatrixXd& sigmas = e.filter->measurement_points();
  const int count = e.filter->num_sigma_points();
  e.sigma_state.assign(count, 0);
  if (!e.update_ok) return;
  IlqGameSolver& solver = *e.sigma_solver;
  const JointDynamics& dyn = solver.dynamics();
  for (int j = 0; j < count; ++j) {
    // The centre point is the θ the previous prediction was solved with: reuse that solve.
    if (j == 0 && (sigmas.col(0).array() == e.theta.segment<2>(2 * e.self).array()).all()) {
      e.Z.col(0) = e.z;
      e.sigma_state[0] = 1;
      continue;
    }
    if (interrupt.Stopped()) return;
    e.theta_j = e.theta;
    e.theta_j.segment<2>(2 * e.self) = sigmas.col(j);
    const GameSolution& s = solver.Solve(e.x, e.theta_j, e.controls, &interrupt);
    e.sigma_iterations += s.iterations;
    if (s.status == SolveStatus::kCancelled ||
        (s.status == SolveStatus::kMaxTime && interrupt.reason() != StopReason::kNone)) {
      return;  // cut short
    }
    e.sigma_state[j] = s.converged() ? 1 : 2;
    e.Z.col(j).head<2>() = dyn.Position(s.states.col(1), e.self);
    e.Z.col(j).tail<2>() = dyn.NextVelocity(s.states.col(0), s.controls.col(0), e.self);
  }
}

void LocalGames::Predict(int i, const JointObservation& obs, const Interrupt& interrupt) {
  Ego& e = *egos_[i];
  e.error.clear();
  e.message.clear();
  LocalGameMembers(obs.agents, i, k_, &e.next_members);
  IlqGameSolver* solver = e.solver.get();
  e.next_solver.reset();
  e.next_sigma_solver.reset();
  if (solver == nullptr || e.next_members != e.members) {
    absl::StatusOr<std::unique_ptr<IlqGameSolver>> s = MakeSolver(e.next_members, false);
    absl::StatusOr<std::unique_ptr<IlqGameSolver>> sigma = MakeSolver(e.next_members, true);
    if (!s.ok() || !sigma.ok()) {
      e.error = std::string((s.ok() ? sigma.status() : s.status()).message());
      return;
    }
    e.next_solver = *std::move(s);
    e.next_sigma_solver = *std::move(sigma);
    solver = e.next_solver.get();
  }
  const int size = static_cast<int>(e.next_members.size());
  e.member_obs.resize(size);
  e.next_theta.resize(2 * size);
  for (int a = 0; a < size; ++a) {
    const int m = e.next_members[a];
    if (m == i) e.next_self = a;
    e.member_obs[a] = obs.agents[m];
    e.next_theta.segment<2>(2 * a) = theta_.segment<2>(2 * m);
  }
  solver->JointState(e.member_obs, &e.next_x);
  if (has_previous_) {
    e.mapped.resize(solver->dynamics().control_dim(), scene_.horizon);
    for (int a = 0; a < size; ++a) {
      const int m = e.next_members[a];
      const auto slot = std::find(e.members.begin(), e.members.end(), m);
      if (slot != e.members.end()) {
        e.mapped.middleRows<kControlDim>(kControlDim * a) =
            e.controls.middleRows<kControlDim>(kControlDim * static_cast<int>(slot - e.members.begin()));
      } else {
        const Ego& o = *egos_[m];  // read only: every ego writes its next_* fields
        e.mapped.middleRows<kControlDim>(kControlDim * a) = o.controls.middleRows<kControlDim>(kControlDim * o.self);
      }
    }
    solver->ShiftedControls(e.mapped, 1, &e.warm);
  } else {
    solver->ColdStartControls(e.member_obs, &e.warm);
  }
  const GameSolution& s = solver->Solve(e.next_x, e.next_theta, e.warm, &interrupt);
  e.status = s.status;
  e.iterations = s.iterations;
  e.residual = s.residual;
  e.step_norm = s.step_norm;
  e.message = s.message;
  e.finite = s.states.allFinite();
  const JointDynamics& dyn = solver->dynamics();
  for (int k = 0; k <= scene_.horizon; ++k) e.path[k] = dyn.Position(s.states.col(k), e.next_self);
  e.next_controls = s.controls;
  e.next_z.head<2>() = dyn.Position(s.states.col(1), e.next_self);
  e.next_z.tail<2>() = dyn.NextVelocity(s.states.col(0), s.controls.col(0), e.next_self);
}

absl::StatusOr<Prediction> LocalGames::Observe(const JointObservation& obs, const Interrupt& interrupt) {
  const Clock::time_point start = Clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  const int N = scene_.num_agents();
  int unconverged = 0;
  int completed = 0;
  int sigma_count = 0;
  std::string belief_error;
  int belief_failures = 0;
  bool updated = false;
  const auto restore = [&] {
    for (auto& e : egos_) {
      const absl::Status s = e->filter->set_state(e->saved_mean, e->saved_cov);  // a state it held: cannot fail
      (void)s;
    }
  };
  const auto note_failure = [&](int i, absl::string_view what) {
    if (belief_failures++ == 0) belief_error = absl::StrCat("agent ", i, ": ", what);
  };
  for (auto& e : egos_) e->sigma_iterations = 0;
  if (has_previous_ && params_.adapt) {
    for (int i = 0; i < N; ++i) {
      Ego& e = *egos_[i];
      e.saved_mean = e.filter->mean();
      e.saved_cov = e.filter->covariance();
      absl::Status s;
      if (params_.reset_covariance_each_step) {
        const Eigen::Matrix2d P0 = Eigen::Vector2d(params_.prior_sd.v_max, params_.prior_sd.preferred_distance)
                                       .array()
                                       .square()
                                       .matrix()
                                       .asDiagonal();
        s = e.filter->set_covariance(P0);
      }
      if (s.ok()) s = e.filter->Predict(Q_);
      e.update_ok = s.ok();
      if (!s.ok()) note_failure(i, s.message());
      sigma_count += e.filter->num_sigma_points();
    }
    pool_->ParallelFor(N, [&](int i, int) { SigmaSolves(*egos_[i], interrupt); });
    for (const auto& e : egos_) {
      for (int state : e->sigma_state) {
        completed += state != 0;
        unconverged += state != 1;
      }
    }
    if (interrupt.reason() == StopReason::kCancelled) {
      restore();
      return absl::CancelledError(absl::StrFormat(
          "atom: cancelled after %.3f s, in the belief update (%d of %d sigma-point solves done); nothing changed",
          elapsed(), completed, sigma_count));
    }
    if (interrupt.reason() == StopReason::kDeadline) {
      restore();
      belief_error = absl::StrFormat(
          "the deadline passed with %d of %d sigma-point solves done (abandoned after %.3f s, θ̂ unchanged)", completed,
          sigma_count, elapsed());
      belief_failures = 1;
    } else {
      updated = true;
      for (int i = 0; i < N; ++i) {
        Ego& e = *egos_[i];
        if (!e.update_ok) continue;
        if (!e.Z.allFinite()) {
          note_failure(i, "a sigma-point game solve was not finite");
          continue;
        }
        Eigen::Vector4d z;
        z << obs.agents[i].position, obs.agents[i].velocity;
        // A failed update leaves this agent's θ̂ and P as they were (the filter guarantees it).
        if (absl::Status s = e.filter->UpdateFromSigmaMeasurements(e.Z, z, R_); !s.ok()) note_failure(i, s.message());
      }
    }
  }
  GatherTheta();
  pool_->ParallelFor(N, [&](int i, int) { Predict(i, obs, interrupt); });

  Prediction prediction;
  int worst = -1, cut = 0;
  for (int i = 0; i < N; ++i) {
    const Ego& e = *egos_[i];
    if (!e.error.empty()) {
      if (updated) restore();
      GatherTheta();
      return absl::InternalError(absl::StrCat("atom: local game of agent ", i, ": ", e.error));
    }
    if (e.status == SolveStatus::kCancelled) {
      if (updated) restore();
      GatherTheta();
      return absl::CancelledError(
          absl::StrFormat("atom: cancelled after %.3f s, in the prediction solves%s; nothing changed", elapsed(),
                          updated ? " (the belief update done and undone)" : ""));
    }
    if (e.status == SolveStatus::kNumericalFailure && !e.finite) {
      return absl::InternalError(absl::StrCat("atom: game solve of agent ", i, " failed: ", e.message));
    }
    cut += e.status == SolveStatus::kMaxTime && interrupt.reason() == StopReason::kDeadline;
    if (Severity(e.status) > worst) {
      worst = Severity(e.status);
      prediction.solver.status = e.status;
    }
    prediction.solver.iterations = std::max(prediction.solver.iterations, e.iterations);
    prediction.solver.total_iterations += e.iterations + e.sigma_iterations;
    prediction.solver.residual = std::max(prediction.solver.residual, e.residual);
    prediction.solver.step_norm = std::max(prediction.solver.step_norm, e.step_norm);
  }
  prediction.step = step_++;
  prediction.trajectories.resize(N);
  for (int i = 0; i < N; ++i) prediction.trajectories[i] = egos_[i]->path;
  prediction.theta_mean = theta_;
  prediction.theta_cov = theta_cov_;
  prediction.solver.unconverged_sigma_solves = unconverged;
  std::string& message = prediction.solver.message;
  if (!belief_error.empty()) {
    message = absl::StrCat("belief update skipped: ", belief_error);
    if (belief_failures > 1) absl::StrAppend(&message, " (and ", belief_failures - 1, " more agents)");
  }
  if (cut > 0) {
    absl::StrAppend(&message, message.empty() ? "" : "; ", "the deadline stopped ", cut, " of ", N,
                    " local prediction solves (their best iterates, or warm starts, returned)");
  }
  for (int i = 0; i < N; ++i) {
    if (egos_[i]->message.empty()) continue;
    absl::StrAppend(&message, message.empty() ? "" : "; ", "agent ", i, ": ", egos_[i]->message);
    break;
  }

  for (auto& owned : egos_) {
    Ego& e = *owned;
    if (e.next_solver != nullptr) {
      e.solver = std::move(e.next_solver);
      e.sigma_solver = std::move(e.next_sigma_solver);
    }
    std::swap(e.members, e.next_members);
    e.self = e.next_self;
    std::swap(e.x, e.next_x);
    std::swap(e.theta, e.next_theta);
    std::swap(e.controls, e.next_controls);
    e.z = e.next_z;
  }
  has_previous_ = true;
  prediction.wall_time_s = elapsed();
  return prediction;
}

}  // namespace atom
