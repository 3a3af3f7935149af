// The AToM predictor: outputs, adaptation (identifiability of θ), persistence across rounds,
// determinism and input validation.
#include "atom/atom_predictor.h"

#include <gtest/gtest.h>

#include "atom/predictors.h"

namespace atom {
namespace {

SceneSpec TwoWalkers(double lateral) {
  SceneSpec scene;
  scene.kinds = {AgentKind::kHuman, AgentKind::kRobot};
  scene.goals = {Vec2(60, 0), Vec2(60, lateral)};
  scene.radii = {0.25, 0.25};
  scene.dt = 1.0;
  scene.horizon = 10;
  return scene;
}

// Agents that really play the predictor's game with θ_true(t): each step they move to knot 1
// of the equilibrium from the current joint state.
class GameWorld {
 public:
  GameWorld(const SceneSpec& scene, const AtomPredictorParams& params, std::vector<AgentState> start) : state_(start) {
    GameSpec game;
    game.dynamics.assign(scene.num_agents(), params.dynamics);
    game.goals = scene.goals;
    game.radii = scene.radii;
    game.dt = scene.dt;
    game.horizon = scene.horizon;
    game.costs = params.costs;
    solver_ = IlqGameSolver::Create(game, params.solver).value();
  }
  JointObservation Observe(double t) const { return {t, state_}; }
  void Step(const Eigen::VectorXd& theta_true) {
    Eigen::VectorXd x;
    Eigen::MatrixXd u;
    solver_->JointState(state_, &x);
    solver_->ColdStartControls(state_, &u);
    const GameSolution& s = solver_->Solve(x, theta_true, u);
    ASSERT_TRUE(s.converged()) << s.message;
    for (size_t i = 0; i < state_.size(); ++i) {
      state_[i].position = solver_->dynamics().Position(s.states.col(1), i);
      state_[i].velocity = solver_->dynamics().NextVelocity(s.states.col(0), s.controls.col(0), i);
    }
  }

 private:
  std::unique_ptr<IlqGameSolver> solver_;
  std::vector<AgentState> state_;
};

double MaxRelativeError(const Eigen::VectorXd& estimate, const Eigen::VectorXd& truth) {
  return ((estimate - truth).array().abs() / truth.array().abs()).maxCoeff();
}

// Repeated head-on encounters (the paper's `exchange` setting, rounds of 10 steps): while the
// agents pass each other both proximity terms are active, so every entry of θ is observable.
// From the paper's prior (0.8, 2.0) the estimate is within 10% of θ_true after 20 steps (two
// encounters); then θ_true changes and after 20 more steps the estimate is within 10% again.
// (Both preferred distances must stay comparable: if one agent keeps far more room than the
// other wants, the other's proximity term never activates and its d is not observable.)
TEST(AtomPredictor, IdentifiesAndTracksBehaviourParameters) {
  SceneSpec scene;
  scene.kinds = {AgentKind::kHuman, AgentKind::kRobot};
  scene.goals = {Vec2(12, 0), Vec2(0, 0.3)};
  scene.radii = {0.25, 0.25};
  AtomPredictorParams params;
  params.position_noise_sd = 0.02;  // the world is noise-free: only the solver's tolerance
  params.velocity_noise_sd = 0.05;
  auto predictor = AtomPredictor::Create(scene, params).value();
  Eigen::VectorXd truth(4);
  truth << 0.6, 1.5, 1.0, 1.2;  // [v_human, d_human, v_robot, d_robot]
  const std::vector<AgentState> start = {{Vec2(0, 0), Vec2(0, 0)}, {Vec2(12, 0.3), Vec2(0, 0)}};
  std::unique_ptr<GameWorld> world;
  for (int t = 0; t < 40; ++t) {
    if (t % 10 == 0) {  // a new encounter
      world = std::make_unique<GameWorld>(scene, params, start);
      predictor->BeginRound();
    }
    if (t == 20) {
      EXPECT_LT(MaxRelativeError(predictor->theta(), truth), 0.10) << "θ̂ = " << predictor->theta().transpose();
      truth << 1.0, 1.2, 0.7, 1.2;  // the human speeds up and accepts less room (the paper's story)
    }
    ASSERT_TRUE(predictor->Observe(world->Observe(t % 10)).ok());
    world->Step(truth);
  }
  EXPECT_LT(MaxRelativeError(predictor->theta(), truth), 0.10) << "θ̂ = " << predictor->theta().transpose();
}

TEST(AtomPredictor, PredictionHasEveryAgentFromTheObservedPositionOn) {
  const SceneSpec scene = TwoWalkers(1.0);
  auto predictor = AtomPredictor::Create(scene).value();
  const JointObservation obs{0.0, {{Vec2(0, 0), Vec2(0.8, 0)}, {Vec2(0, 1), Vec2(0.8, 0)}}};
  const Prediction p = predictor->Observe(obs).value();
  ASSERT_EQ(p.trajectories.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    ASSERT_EQ(static_cast<int>(p.trajectories[i].size()), scene.horizon + 1);
    EXPECT_TRUE(p.trajectories[i][0].isApprox(obs.agents[i].position));
    EXPECT_GT(p.trajectories[i].back().x(), 3.0) << "the agents head for their goals";
  }
  EXPECT_EQ(p.theta_mean.size(), 4);
  EXPECT_EQ(p.theta_cov.rows(), 4);
  EXPECT_EQ(p.solver.status, SolveStatus::kConverged);
  EXPECT_EQ(p.step, 0);
}

// SolverSummary.total_iterations: the prediction solve's alone on a round's first step; from
// the second on also the update's sigma-point solves, all but the reused centre (2L of them,
// L = 4), each at least one iteration and at most sigma_max_iterations; game_static has none.
TEST(AtomPredictor, TotalIterationsCountTheSigmaPointSolves) {
  const SceneSpec scene = TwoWalkers(1.0);
  for (bool adapt : {true, false}) {
    SCOPED_TRACE(adapt);
    AtomPredictorParams params;
    params.adapt = adapt;
    auto predictor = AtomPredictor::Create(scene, params).value();
    const Prediction first =
        predictor->Observe({0.0, {{Vec2(0, 0), Vec2(0.8, 0)}, {Vec2(0, 1), Vec2(0.8, 0)}}}).value();
    EXPECT_EQ(first.solver.total_iterations, first.solver.iterations);
    const Prediction second =
        predictor->Observe({1.0, {{Vec2(0.7, 0), Vec2(0.7, 0)}, {Vec2(0.9, 1.1), Vec2(0.9, 0.1)}}}).value();
    const int sigma = second.solver.total_iterations - second.solver.iterations;
    if (adapt) {
      EXPECT_GE(sigma, 8);
      EXPECT_LE(sigma, 8 * params.sigma_max_iterations);
    } else {
      EXPECT_EQ(sigma, 0);
    }
  }
}

TEST(AtomPredictor, GameStaticKeepsThePriorWhileAtomAdapts) {
  const SceneSpec scene = TwoWalkers(1.0);
  PredictorConfig config;
  auto atom = MakePredictor("atom", scene, config).value();
  auto frozen = MakePredictor("game_static", scene, config).value();
  EXPECT_EQ(frozen->Kind(), "game_static");
  GameWorld world(scene, config.atom, {{Vec2(0, 0), Vec2(0.6, 0)}, {Vec2(0, 1.0), Vec2(1.0, 0)}});
  Eigen::VectorXd truth(4);
  truth << 0.6, 1.5, 1.0, 1.3;
  Prediction a, f;
  for (int t = 0; t < 8; ++t) {
    a = atom->Observe(world.Observe(t)).value();
    f = frozen->Observe(world.Observe(t)).value();
    world.Step(truth);
  }
  Eigen::VectorXd prior(4);
  prior << 0.8, 2.0, 0.8, 2.0;
  EXPECT_TRUE(f.theta_mean.isApprox(prior));
  EXPECT_GT((a.theta_mean - prior).norm(), 0.1);
}

TEST(AtomPredictor, BeliefPersistsAcrossRoundsWithoutAFalseTransition) {
  const SceneSpec scene = TwoWalkers(1.0);
  auto predictor = AtomPredictor::Create(scene).value();
  GameWorld world(scene, predictor->params(), {{Vec2(0, 0), Vec2(0.6, 0)}, {Vec2(0, 1.0), Vec2(1.0, 0)}});
  Eigen::VectorXd truth(4);
  truth << 0.6, 1.5, 1.0, 1.3;
  for (int t = 0; t < 5; ++t) {
    ASSERT_TRUE(predictor->Observe(world.Observe(t)).ok());
    world.Step(truth);
  }
  const Eigen::VectorXd learned = predictor->theta();
  predictor->BeginRound();
  // The agents are back at their starts: no update may be made from that jump.
  const Prediction p = predictor->Observe({0.0, {{Vec2(0, 0), Vec2(0, 0)}, {Vec2(0, 1), Vec2(0, 0)}}}).value();
  EXPECT_EQ(p.step, 0);
  EXPECT_TRUE(p.theta_mean.isApprox(learned));
}

TEST(AtomPredictor, DeterministicAndIndependentOfThreadCount) {
  const SceneSpec scene = TwoWalkers(1.0);
  AtomPredictorParams one, two;
  two.threads = 2;
  auto a = AtomPredictor::Create(scene, one).value();
  auto b = AtomPredictor::Create(scene, two).value();
  auto c = AtomPredictor::Create(scene, one).value();
  GameWorld world(scene, one, {{Vec2(0, 0), Vec2(0.6, 0)}, {Vec2(0, 1.0), Vec2(1.0, 0)}});
  Eigen::VectorXd truth(4);
  truth << 0.6, 1.5, 1.0, 1.3;
  for (int t = 0; t < 6; ++t) {
    const JointObservation obs = world.Observe(t);
    const Prediction pa = a->Observe(obs).value(), pb = b->Observe(obs).value(), pc = c->Observe(obs).value();
    EXPECT_EQ(pa.theta_mean, pb.theta_mean);
    EXPECT_EQ(pa.theta_mean, pc.theta_mean);
    for (size_t i = 0; i < pa.trajectories.size(); ++i) {
      for (size_t k = 0; k < pa.trajectories[i].size(); ++k) EXPECT_EQ(pa.trajectories[i][k], pb.trajectories[i][k]);
    }
    world.Step(truth);
  }
}

TEST(AtomPredictor, RejectsBadInput) {
  const SceneSpec scene = TwoWalkers(1.0);
  auto predictor = AtomPredictor::Create(scene).value();
  JointObservation obs{0.0, {{Vec2(0, 0), Vec2(0, 0)}}};
  EXPECT_EQ(predictor->Observe(obs).status().code(), absl::StatusCode::kInvalidArgument);
  obs.agents.push_back({Vec2(std::numeric_limits<double>::quiet_NaN(), 0), Vec2(0, 0)});
  const absl::Status s = predictor->Observe(obs).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("agents[1]"), std::string_view::npos) << s.message();

  AtomPredictorParams params;
  params.priors = {{0.8, 2.0}};
  EXPECT_EQ(AtomPredictor::Create(scene, params).status().code(), absl::StatusCode::kInvalidArgument);
  params = {};
  params.human_prior.v_max = -1.0;
  EXPECT_EQ(AtomPredictor::Create(scene, params).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(MakePredictor("trajectron", scene).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace atom

namespace atom {
namespace {

// A cancelled Observe changes nothing: cancelled in the belief update or in the prediction
// solve, the predictor then continues exactly like a twin that never saw the cancelled calls.
TEST(AtomPredictor, CancelledObserveLeavesThePredictorUnchanged) {
  const SceneSpec scene = TwoWalkers(1.0);
  auto a = AtomPredictor::Create(scene).value();
  auto twin = AtomPredictor::Create(scene).value();
  GameWorld world(scene, a->params(), {{Vec2(0, 0), Vec2(0.6, 0)}, {Vec2(0, 1.0), Vec2(1.0, 0)}});
  Eigen::VectorXd truth(4);
  truth << 0.6, 1.5, 1.0, 1.3;
  for (int t = 0; t < 6; ++t) {
    const JointObservation obs = world.Observe(t);
    if (t >= 2) {
      // How many checks the full Observe makes (the twin's), then cancel `a` at the second
      // check (a sigma-point solve) and at the last one (the prediction solve's last iteration).
      int checks = 0;
      const Interrupt counting(Interrupt::Clock::time_point::max(), [&] { return ++checks, false; });
      const Prediction expected = twin->ObserveInterruptible(obs, counting).value();
      ASSERT_GT(checks, 2);
      for (int trip : {2, checks}) {
        int polls = 0;
        const Interrupt cancel(Interrupt::Clock::time_point::max(), [&] { return ++polls >= trip; });
        const absl::StatusOr<Prediction> cut = a->ObserveInterruptible(obs, cancel);
        ASSERT_EQ(cut.status().code(), absl::StatusCode::kCancelled) << trip;
        EXPECT_NE(cut.status().message().find(trip == 2 ? "belief update" : "prediction solve"), std::string::npos)
            << cut.status();
      }
      const Prediction p = a->Observe(obs).value();
      EXPECT_EQ(p.step, expected.step);
      EXPECT_EQ(p.theta_mean, expected.theta_mean);
      EXPECT_EQ(p.theta_cov, expected.theta_cov);
      for (size_t i = 0; i < p.trajectories.size(); ++i) EXPECT_EQ(p.trajectories[i], expected.trajectories[i]);
    } else {
      ASSERT_TRUE(a->Observe(obs).ok());
      ASSERT_TRUE(twin->Observe(obs).ok());
    }
    world.Step(truth);
  }
}

// The heavy Observe: 16 agents swapping places across a circle, horizon 200 (each
// Observe after the first solves 64 sigma-point games, each iteration ≈ 0.15 s on the reference
// VM). Under a 2 s deadline both the first Observe (a cut prediction) and the second (a cut
// update) answer a flagged prediction within 2.5 s, and the cut update leaves θ̂ at the prior.
// (Before the deadline existed, the server's per-solve cap of 2 s / 66 took 13.9 s here.)
TEST(AtomPredictor, DeadlineBoundsTheObserveOfSixteenAgentsOverHorizonTwoHundred) {
  SceneSpec scene;
  std::vector<AgentState> agents;
  const int n = 16;
  for (int i = 0; i < n; ++i) {
    const double angle = 2.0 * M_PI * i / n;
    const Vec2 p(5.0 * std::cos(angle), 5.0 * std::sin(angle));
    scene.kinds.push_back(i == 0 ? AgentKind::kRobot : AgentKind::kHuman);
    scene.goals.push_back(-p);
    scene.radii.push_back(0.25);
    agents.push_back({p, -0.8 * p.normalized()});
  }
  scene.dt = 0.4;
  scene.horizon = kMaxHorizon;
  AtomPredictorParams params;
  params.threads = 2;
  auto predictor = AtomPredictor::Create(scene, params).value();
  const Eigen::VectorXd prior = predictor->theta();
  for (int t = 0; t < 2; ++t) {
    const auto start = Interrupt::Clock::now();
    const Interrupt deadline(start + std::chrono::seconds(2));
    const absl::StatusOr<Prediction> p = predictor->ObserveInterruptible({0.4 * t, agents}, deadline);
    const double seconds = std::chrono::duration<double>(Interrupt::Clock::now() - start).count();
    ASSERT_TRUE(p.ok()) << p.status();
    EXPECT_LE(seconds, 2.5) << "observe " << t;
    EXPECT_GE(seconds, 2.0) << "observe " << t << ": the work is longer than the deadline";
    EXPECT_EQ(deadline.reason(), StopReason::kDeadline);
    EXPECT_EQ(p->solver.status, SolveStatus::kMaxTime);
    EXPECT_NE(p->solver.message.find(t == 0 ? "stopped the prediction solve" : "belief update skipped"),
              std::string::npos)
        << p->solver.message;
    EXPECT_EQ(p->step, t);
    EXPECT_EQ(p->theta_mean, prior);
    for (const Path2& path : p->trajectories) {
      ASSERT_EQ(static_cast<int>(path.size()), scene.horizon + 1);
      for (const Vec2& q : path) ASSERT_TRUE(q.allFinite());
    }
    for (AgentState& a : agents) a.position += scene.dt * a.velocity;
  }
}

}  // namespace
}  // namespace atom
