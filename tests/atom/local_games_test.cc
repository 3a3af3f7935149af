// AToM's local interaction games (atom/local_games.h): the joint game exactly when the scene fits
// one local game, each agent's own group's game when groups are far apart, neighbour selection,
// 64-agent crowds, thread-count independence, cancellation, and the joint game's cap.
#include "atom/local_games.h"

#include <cmath>

#include <gtest/gtest.h>

#include "absl/strings/match.h"

#include "atom/atom_predictor.h"
#include "atom/cost_model.h"

namespace atom {
namespace {

// Two streams crossing at the origin: even agents walk east, odd ones north, on a 1.5 m grid
// (4 abreast); agent 0 is the robot. `offset` shifts the whole crowd.
SceneSpec CrossingScene(int n, double dt = 1.0, int horizon = 8, Vec2 offset = Vec2(0, 0)) {
  SceneSpec scene;
  for (int i = 0; i < n; ++i) {
    scene.kinds.push_back(i == 0 ? AgentKind::kRobot : AgentKind::kHuman);
    const int row = (i / 2) % 4;
    const double lateral = -2.25 + 1.5 * row;
    scene.goals.push_back(offset + (i % 2 == 0 ? Vec2(14, lateral) : Vec2(lateral, 14)));
    scene.radii.push_back(0.25);
  }
  scene.dt = dt;
  scene.horizon = horizon;
  return scene;
}

std::vector<AgentState> CrossingStart(int n, Vec2 offset = Vec2(0, 0)) {
  std::vector<AgentState> agents(n);
  for (int i = 0; i < n; ++i) {
    const int row = (i / 2) % 4;
    const int col = (i / 2) / 4;
    const double lateral = -2.25 + 1.5 * row;
    const double back = -6.0 - 1.5 * col;
    agents[i].position = offset + (i % 2 == 0 ? Vec2(back, lateral) : Vec2(lateral, back));
    agents[i].velocity = i % 2 == 0 ? Vec2(1.0, 0.0) : Vec2(0.0, 1.0);
  }
  return agents;
}

// Scripted motion: each agent walks at `speed` with a per-agent sideways sway, so that the
// filters have something to learn from.
void Advance(std::vector<AgentState>* agents, double dt, int t) {
  for (size_t i = 0; i < agents->size(); ++i) {
    AgentState& a = (*agents)[i];
    const double speed = 0.8 + 0.05 * static_cast<double>(i % 5);
    const Vec2 dir = i % 2 == 0 ? Vec2(1, 0) : Vec2(0, 1);
    const Vec2 side(-dir.y(), dir.x());
    a.velocity = speed * dir + 0.1 * std::sin(0.7 * t + static_cast<double>(i)) * side;
    a.position += dt * a.velocity;
  }
}

AtomPredictorParams Params(int k, int threads = 1) {
  AtomPredictorParams p;
  p.local_game_neighbours = k;
  p.threads = threads;
  return p;
}

TEST(LocalGameMembers, NearestWithTiesByIndexInAscendingOrder) {
  std::vector<AgentState> agents(6);
  const double xs[] = {0.0, 3.0, -1.0, 1.0, 5.0, -3.0};  // 2 and 3 tie at distance 1 from agent 0
  for (int i = 0; i < 6; ++i) agents[i].position = Vec2(xs[i], 0.0);
  std::vector<int> members;
  LocalGameMembers(agents, 0, 1, &members);
  EXPECT_EQ(members, (std::vector<int>{0, 2}));
  LocalGameMembers(agents, 0, 3, &members);
  EXPECT_EQ(members, (std::vector<int>{0, 1, 2, 3}));  // 1 and 5 tie at 3: the lower index
  LocalGameMembers(agents, 4, 2, &members);
  EXPECT_EQ(members, (std::vector<int>{1, 3, 4}));
  LocalGameMembers(agents, 4, 10, &members);
  EXPECT_EQ(members, (std::vector<int>{0, 1, 2, 3, 4, 5}));
}

// N ≤ k + 1: the joint game's predictions, θ and covariance, bit for bit, over two rounds.
TEST(LocalGames, SceneWithinOneLocalGameIsTheJointGame) {
  const int n = 4;
  const SceneSpec scene = CrossingScene(n);
  for (int k : {3, 5, 20}) {
    SCOPED_TRACE(k);
    auto joint = AtomPredictor::Create(scene, Params(0)).value();
    auto local = AtomPredictor::Create(scene, Params(k, 2)).value();
    EXPECT_FALSE(UsesLocalGames(scene, local->params()));
    const Eigen::VectorXd prior = joint->theta();
    for (int round = 0; round < 2; ++round) {
      joint->BeginRound();
      local->BeginRound();
      std::vector<AgentState> agents = CrossingStart(n);
      for (int t = 0; t < 6; ++t) {
        const Prediction a = joint->Observe({t * scene.dt, agents}).value();
        const Prediction b = local->Observe({t * scene.dt, agents}).value();
        for (int i = 0; i < n; ++i) {
          for (int kk = 0; kk <= scene.horizon; ++kk) ASSERT_EQ(a.trajectories[i][kk], b.trajectories[i][kk]);
        }
        ASSERT_EQ(a.theta_mean, b.theta_mean);
        ASSERT_EQ(a.theta_cov, b.theta_cov);
        Advance(&agents, scene.dt, t);
      }
    }
    EXPECT_GT((joint->theta() - prior).cwiseAbs().maxCoeff(), 1e-3);  // the compared updates did something
  }
}

// Two groups of three 100 m apart, k = 2: every local game is the agent's own group, so the
// first prediction of each agent equals that of a joint game over its group alone.
TEST(LocalGames, FarApartGroupsPlayTheirOwnGroupsGame) {
  const SceneSpec a = CrossingScene(3);
  SceneSpec b = CrossingScene(3, a.dt, a.horizon, Vec2(100, 0));
  b.kinds[0] = AgentKind::kHuman;
  SceneSpec both = a;
  for (int i = 0; i < 3; ++i) {
    both.kinds.push_back(b.kinds[i]);
    both.goals.push_back(b.goals[i]);
    both.radii.push_back(b.radii[i]);
  }
  std::vector<AgentState> start = CrossingStart(3);
  const std::vector<AgentState> start_b = CrossingStart(3, Vec2(100, 0));
  std::vector<AgentState> start_both = start;
  start_both.insert(start_both.end(), start_b.begin(), start_b.end());

  auto local = AtomPredictor::Create(both, Params(2)).value();
  ASSERT_TRUE(UsesLocalGames(both, local->params()));
  auto group_a = AtomPredictor::Create(a, Params(0)).value();
  auto group_b = AtomPredictor::Create(b, Params(0)).value();
  const Prediction p = local->Observe({0.0, start_both}).value();
  const Prediction pa = group_a->Observe({0.0, start}).value();
  const Prediction pb = group_b->Observe({0.0, start_b}).value();
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k <= both.horizon; ++k) {
      EXPECT_LT((p.trajectories[i][k] - pa.trajectories[i][k]).norm(), 1e-9) << i << " " << k;
      EXPECT_LT((p.trajectories[3 + i][k] - pb.trajectories[i][k]).norm(), 1e-9) << i << " " << k;
    }
  }
  // Each of the six egos solved its group's game: total_iterations sums those six solves.
  EXPECT_EQ(p.solver.total_iterations, 3 * pa.solver.iterations + 3 * pb.solver.iterations);
  EXPECT_EQ(p.solver.iterations, std::max(pa.solver.iterations, pb.solver.iterations));
  // The groups' paths cross: the game's interaction terms shaped them (not constant velocity).
  double bend = 0.0;
  for (int i = 0; i < 3; ++i) {
    const Vec2 cv = start[i].position + both.horizon * both.dt * start[i].velocity;
    bend = std::max(bend, (pa.trajectories[i][both.horizon] - cv).norm());
  }
  EXPECT_GT(bend, 0.05);
}

// A 64-agent crossing with k = 4: runs, learns, keeps θ in its box and its covariance
// block-diagonal, and gives the same answers with 1 and 2 threads.
TEST(LocalGames, SixtyFourAgentCrowd) {
  const int n = kMaxSceneAgents;
  const SceneSpec scene = CrossingScene(n, 0.4, 12);
  auto one = AtomPredictor::Create(scene, Params(4, 1)).value();
  auto two = AtomPredictor::Create(scene, Params(4, 2)).value();
  std::vector<AgentState> agents = CrossingStart(n);
  const Eigen::VectorXd prior = one->theta();
  ASSERT_EQ(prior.size(), 2 * n);
  for (int t = 0; t < 3; ++t) {
    const Prediction a = one->Observe({t * scene.dt, agents}).value();
    const Prediction b = two->Observe({t * scene.dt, agents}).value();
    ASSERT_EQ(a.trajectories.size(), static_cast<size_t>(n));
    EXPECT_NE(a.solver.status, SolveStatus::kNumericalFailure) << a.solver.message;
    for (int i = 0; i < n; ++i) {
      EXPECT_EQ(a.trajectories[i][0], agents[i].position);
      for (int k = 0; k <= scene.horizon; ++k) {
        ASSERT_TRUE(a.trajectories[i][k].allFinite());
        ASSERT_EQ(a.trajectories[i][k], b.trajectories[i][k]);
      }
    }
    ASSERT_EQ(a.theta_mean, b.theta_mean);
    for (int i = 0; i < n; ++i) {
      EXPECT_GE(a.theta_mean[2 * i], 0.05);
      EXPECT_LE(a.theta_mean[2 * i], 3.0);
      EXPECT_GE(a.theta_mean[2 * i + 1], 0.0);
      EXPECT_LE(a.theta_mean[2 * i + 1], 6.0);
    }
    Eigen::MatrixXd off = a.theta_cov;
    for (int i = 0; i < n; ++i) off.block<2, 2>(2 * i, 2 * i).setZero();
    EXPECT_EQ(off.cwiseAbs().maxCoeff(), 0.0);
    if (t > 0) EXPECT_GT(a.theta_cov(0, 0), 0.0);
    Advance(&agents, scene.dt, t);
  }
  EXPECT_GT((one->theta() - prior).cwiseAbs().maxCoeff(), 1e-3);  // the filters learned
}

TEST(LocalGames, CancellationChangesNothing) {
  const int n = 12;
  const SceneSpec scene = CrossingScene(n);
  auto a = AtomPredictor::Create(scene, Params(3)).value();
  auto twin = AtomPredictor::Create(scene, Params(3)).value();
  std::vector<AgentState> agents = CrossingStart(n);
  ASSERT_TRUE(a->Observe({0.0, agents}).ok());
  ASSERT_TRUE(twin->Observe({0.0, agents}).ok());
  Advance(&agents, scene.dt, 0);
  for (int trip : {1, 20, 60}) {
    int polls = 0;
    const Interrupt cancel(Interrupt::Clock::time_point::max(), [&] { return ++polls >= trip; });
    const absl::StatusOr<Prediction> cut = a->ObserveInterruptible({1.0, agents}, cancel);
    ASSERT_EQ(cut.status().code(), absl::StatusCode::kCancelled) << trip;
    EXPECT_EQ(a->theta(), twin->theta());
    EXPECT_EQ(a->theta_covariance(), twin->theta_covariance());
  }
  const Prediction p = a->Observe({1.0, agents}).value();
  const Prediction q = twin->Observe({1.0, agents}).value();
  EXPECT_EQ(p.theta_mean, q.theta_mean);
  for (int i = 0; i < n; ++i) EXPECT_EQ(p.trajectories[i], q.trajectories[i]);
}

TEST(LocalGames, JointGameKeepsItsCapAndTheEstimatesFollowTheMode) {
  const SceneSpec scene = CrossingScene(kMaxAgents + 1);
  const absl::StatusOr<std::unique_ptr<AtomPredictor>> joint = AtomPredictor::Create(scene, Params(0));
  ASSERT_EQ(joint.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(joint.status().message(), "scene.agents: 17 agents, need 1..16"))
      << joint.status().message();
  EXPECT_FALSE(AtomPredictor::Create(scene, Params(kMaxAgents)).ok());  // N ≤ k + 1: the joint game
  EXPECT_TRUE(AtomPredictor::Create(scene, Params(kMaxAgents - 1)).ok());
  EXPECT_FALSE(AtomPredictor::Create(scene, Params(kMaxSceneAgents)).ok());
  EXPECT_FALSE(AtomPredictor::Create(CrossingScene(kMaxSceneAgents + 1), Params(4)).ok());

  // Local games: the cost and memory grow linearly in N;
  const SceneSpec s32 = CrossingScene(32, 0.4, 12), s64 = CrossingScene(64, 0.4, 12);
  const ObserveCost c32 = EstimateAtomObserveCost(s32, Params(4, 2));
  const ObserveCost c64 = EstimateAtomObserveCost(s64, Params(4, 2));
  EXPECT_EQ(c32.sigma_solves, 4 * 32);
  EXPECT_EQ(c32.sigma_rounds, 4 * 16);
  EXPECT_EQ(c32.prediction_rounds, 16);
  EXPECT_DOUBLE_EQ(c32.iteration_s,
                   EstimateIterationSeconds(5, 12, DynamicsKind::kSingleIntegrator, NashKind::kOpenLoop));
  EXPECT_DOUBLE_EQ(c64.least_s, 2 * c32.least_s);
  EXPECT_EQ(EstimateAtomSessionBytes(s64, Params(4)) - (64 << 10),
            2 * (EstimateAtomSessionBytes(s32, Params(4)) - (64 << 10)));
}

}  // namespace
}  // namespace atom
