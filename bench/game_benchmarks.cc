// The game solver and the AToM predictor (release build, one core unless stated):
//   BM_GameSolve/exchange, /corridor   a warm-started solve: the paper's game one step after a
//                                      cold solve, from the shifted previous equilibrium
//   BM_GameSolve/agents:N              N agents swapping places across a circle (N = 2..8)
//   BM_GameSolveCold/*_authors         a cold solve of the authors' model (below); s_per_iteration
//   BM_AtomObserve/exchange, /corridor one Observe: UKF update (2L+1 sigma-point solves) and the
//                                      prediction, cycling through a recorded round
//   BM_AtomObserve/crowd/agents:N      the same with local games (k = kDefaultLocalGameNeighbours)
//                                      on N people in two crossing streams at 2.5 Hz, horizon 12
//                                      (ETH/UCY's), scripted walks, one round of 30 Observes;
//                                      counters per Observe: the iterations of its slowest
//                                      prediction solve, the iterations of all its solves per
//                                      agent, wall time per iteration, unconverged sigma-point solves
//   BM_AtomObserve/plaza/agents:N      the same on N people at constant density (one per 4 m²),
//                                      walking in all directions: the cost of N at fixed difficulty
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <vector>

#include "atom/atom_predictor.h"
#include "atom/ilq_game_solver.h"
#include "clients/bench/closed_loop.h"
#include "clients/bench/experiment.h"
#include "env/env.h"
#include "env/scenario_loader.h"

namespace atom {
namespace {

GameSpec SceneGame(const SceneSpec& scene) {
  GameSpec game;
  game.dynamics.assign(scene.num_agents(), DynamicsKind::kSingleIntegrator);
  game.goals = scene.goals;
  game.radii = scene.radii;
  game.obstacles = scene.obstacles;
  game.dt = scene.dt;
  game.horizon = scene.horizon;
  return game;
}

// A warm solve of `game` from `agents`: cold solve, advance one knot along the equilibrium, then
// time re-solving from there with the shifted controls.
void RunWarmSolve(benchmark::State& state, const GameSpec& game, const std::vector<AgentState>& agents,
                  const Eigen::VectorXd& theta) {
  auto solver = IlqGameSolver::Create(game, {}).value();
  Eigen::VectorXd x0;
  Eigen::MatrixXd u0;
  solver->JointState(agents, &x0);
  solver->ColdStartControls(agents, &u0);
  const GameSolution& cold = solver->Solve(x0, theta, u0);
  const Eigen::VectorXd x1 = cold.states.col(1);
  Eigen::MatrixXd warm;
  solver->ShiftedControls(cold.controls, 1, &warm);
  int iterations = 0, converged = 0;
  for (auto _ : state) {
    const GameSolution& s = solver->Solve(x1, theta, warm);
    iterations += s.iterations;
    converged += s.converged();
    benchmark::DoNotOptimize(s.states.data());
  }
  state.counters["iterations"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
  state.counters["converged"] = benchmark::Counter(converged, benchmark::Counter::kAvgIterations);
}

void BM_GameSolveScenario(benchmark::State& state, const char* name) {
  const env::ScenarioSpec scenario = env::LoadScenario(name).value();
  const SceneSpec scene = env::MakeSceneSpec(scenario, 10);
  std::vector<AgentState> agents;
  Eigen::VectorXd theta(2 * scene.num_agents());
  for (size_t i = 0; i < scenario.agents.size(); ++i) {
    const env::AgentSpec& a = scenario.agents[i];
    const Vec2 toward = (a.goal - a.start).normalized() * 0.8;
    agents.push_back({a.start, a.kind == AgentKind::kRobot ? a.initial_velocity : toward});
    theta.segment<2>(2 * i) << a.belief_prior->v_max, a.belief_prior->preferred_distance;
  }
  RunWarmSolve(state, SceneGame(scene), agents, theta);
}
BENCHMARK_CAPTURE(BM_GameSolveScenario, exchange, "exchange")
    ->Name("BM_GameSolve/exchange")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_GameSolveScenario, corridor, "corridor")
    ->Name("BM_GameSolve/corridor")
    ->Unit(benchmark::kMicrosecond);

// A cold solve on the authors' model (AuthorsGameCostParams, double integrator, feedback Nash,
// exact Hessians) from zero controls, as ilqgames is run: the time to converge and per iteration.
void BM_GameSolveCold(benchmark::State& state, const char* name) {
  const env::ScenarioSpec scenario = env::LoadScenario(name).value();
  const SceneSpec scene = env::MakeSceneSpec(scenario, 10);
  GameSpec game = SceneGame(scene);
  game.dynamics.assign(scene.num_agents(), DynamicsKind::kDoubleIntegrator);
  game.costs = AuthorsGameCostParams();
  game.costs.hessian = HessianMode::kExact;
  std::vector<AgentState> agents;
  Eigen::VectorXd theta(2 * scene.num_agents());
  for (size_t i = 0; i < scenario.agents.size(); ++i) {
    const env::AgentSpec& a = scenario.agents[i];
    agents.push_back({a.start, Vec2::Zero()});
    theta.segment<2>(2 * i) << a.belief_prior->v_max, a.belief_prior->preferred_distance;
  }
  IlqSolverParams params;
  params.nash = NashKind::kFeedback;
  params.max_iterations = 2000;
  auto solver = IlqGameSolver::Create(game, params).value();
  Eigen::VectorXd x0;
  solver->JointState(agents, &x0);
  const Eigen::MatrixXd zero = Eigen::MatrixXd::Zero(solver->dynamics().control_dim(), game.horizon);
  int iterations = 0, converged = 0;
  for (auto _ : state) {
    const GameSolution& s = solver->Solve(x0, theta, zero);
    iterations += s.iterations;
    converged += s.converged();
    benchmark::DoNotOptimize(s.states.data());
  }
  state.counters["iterations"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
  state.counters["converged"] = benchmark::Counter(converged, benchmark::Counter::kAvgIterations);
  state.counters["s_per_iteration"] =
      benchmark::Counter(iterations, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK_CAPTURE(BM_GameSolveCold, exchange, "exchange")
    ->Name("BM_GameSolveCold/exchange_authors")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_GameSolveCold, corridor, "corridor")
    ->Name("BM_GameSolveCold/corridor_authors")
    ->Unit(benchmark::kMillisecond);

void BM_GameSolveAgents(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  SceneSpec scene;
  std::vector<AgentState> agents;
  Eigen::VectorXd theta(2 * n);
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * i / n;
    const Vec2 p(5.0 * std::cos(a), 5.0 * std::sin(a));
    scene.kinds.push_back(i == 0 ? AgentKind::kRobot : AgentKind::kHuman);
    scene.goals.push_back(-p);
    scene.radii.push_back(0.25);
    agents.push_back({p, -0.8 * p.normalized()});
    theta.segment<2>(2 * i) << 0.8, 1.0;
  }
  RunWarmSolve(state, SceneGame(scene), agents, theta);
}
BENCHMARK(BM_GameSolveAgents)
    ->Name("BM_GameSolve/agents")
    ->ArgName("agents")
    ->DenseRange(2, 8, 2)
    ->Unit(benchmark::kMicrosecond);

// One recorded round of a scenario (go-to-goal robot): the observations AToM will see.
std::vector<JointObservation> RecordedRound(const char* name, SceneSpec* scene) {
  env::Env env = env::MakeEnv(name).value();
  *scene = env.MakeScene(10);
  bench::GoToGoalPolicy policy;
  const bench::RoundResult round = bench::RunRound(env, 0, 0, nullptr, policy).value();
  std::vector<JointObservation> out;
  for (const env::Observation& o : round.observations) {
    JointObservation j{o.time, {}};
    for (const env::AgentObservation& a : o.agents) j.agents.push_back({a.position, a.velocity});
    out.push_back(std::move(j));
  }
  return out;
}

void BM_AtomObserve(benchmark::State& state, const char* name) {
  SceneSpec scene;
  const std::vector<JointObservation> round = RecordedRound(name, &scene);
  const env::ScenarioSpec scenario = env::LoadScenario(name).value();
  AtomPredictorParams params = bench::PredictorConfigFor(scenario, {}).atom;
  params.threads = static_cast<int>(state.range(0));
  auto predictor = AtomPredictor::Create(scene, params).value();
  size_t k = 0;
  for (auto _ : state) {
    if (k == round.size()) {
      k = 0;
      predictor->BeginRound();
    }
    benchmark::DoNotOptimize(predictor->Observe(round[k++]));
  }
}
BENCHMARK_CAPTURE(BM_AtomObserve, exchange, "exchange")
    ->Name("BM_AtomObserve/exchange")
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_AtomObserve, corridor, "corridor")
    ->Name("BM_AtomObserve/corridor")
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

// One round of 30 observations at 2.5 Hz (horizon 12, ETH/UCY's) of people walking straight at
// 0.8–1.0 m/s along `headings` from `starts` with a sideways sway, towards goals 14 m ahead;
// agent 0 is the robot.
std::vector<JointObservation> WalkingRound(const std::vector<Vec2>& starts, const std::vector<Vec2>& headings,
                                           SceneSpec* scene) {
  const int n = static_cast<int>(starts.size());
  scene->kinds.clear();
  scene->goals.clear();
  scene->radii.clear();
  std::vector<AgentState> agents(n);
  for (int i = 0; i < n; ++i) {
    scene->kinds.push_back(i == 0 ? AgentKind::kRobot : AgentKind::kHuman);
    scene->goals.push_back(starts[i] + 14.0 * headings[i]);
    scene->radii.push_back(0.25);
    agents[i].position = starts[i];
  }
  scene->dt = 0.4;
  scene->horizon = 12;
  std::vector<JointObservation> round;
  for (int t = 0; t < 30; ++t) {
    for (int i = 0; i < n; ++i) {
      const Vec2& dir = headings[i];
      agents[i].velocity = (0.8 + 0.05 * (i % 5)) * dir + 0.1 * std::sin(0.7 * t + i) * Vec2(-dir.y(), dir.x());
      if (t > 0) agents[i].position += scene->dt * agents[i].velocity;
    }
    round.push_back({t * scene->dt, agents});
  }
  return round;
}

// Two streams crossing at the origin: even agents east, odd ones north, 4 abreast on a 1.5 m
// grid. The streams get longer with N, so more people are in the crossing at once.
std::vector<JointObservation> CrowdRound(int n, SceneSpec* scene) {
  std::vector<Vec2> starts, headings;
  for (int i = 0; i < n; ++i) {
    const double lateral = -2.25 + 1.5 * ((i / 2) % 4);
    const double back = -6.0 - 1.5 * ((i / 2) / 4);
    const bool east = i % 2 == 0;
    starts.push_back(east ? Vec2(back, lateral) : Vec2(lateral, back));
    headings.push_back(east ? Vec2(1, 0) : Vec2(0, 1));
  }
  return WalkingRound(starts, headings, scene);
}

// A plaza at constant density whatever N: people on a square grid of 2 m (one per 4 m², with a
// 0.3 m jitter), each walking its own way (headings spread by the golden angle), so a person
// meets about as many others in a round at every N; only the edge, where people have fewer
// neighbours, is relatively larger for small N.
std::vector<JointObservation> PlazaRound(int n, SceneSpec* scene) {
  const int columns = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
  std::vector<Vec2> starts, headings;
  for (int i = 0; i < n; ++i) {
    starts.push_back(2.0 * Vec2(i % columns, i / columns) + 0.3 * Vec2(std::sin(1.3 * i), std::cos(1.7 * i)));
    const double angle = 2.39996323 * i;  // the golden angle, rad
    headings.push_back(Vec2(std::cos(angle), std::sin(angle)));
  }
  return WalkingRound(starts, headings, scene);
}

void RunCrowdObserve(benchmark::State& state, std::vector<JointObservation> (*make_round)(int, SceneSpec*)) {
  SceneSpec scene;
  const std::vector<JointObservation> round = make_round(static_cast<int>(state.range(0)), &scene);
  AtomPredictorParams params;
  params.local_game_neighbours = kDefaultLocalGameNeighbours;
  params.threads = static_cast<int>(state.range(1));
  auto predictor = AtomPredictor::Create(scene, params).value();
  size_t k = 0;
  double iterations = 0, total = 0, unconverged = 0;
  for (auto _ : state) {
    if (k == round.size()) {
      k = 0;
      predictor->BeginRound();
    }
    const Prediction p = predictor->Observe(round[k++]).value();
    iterations += p.solver.iterations;
    total += p.solver.total_iterations;
    unconverged += p.solver.unconverged_sigma_solves;
  }
  const double n = static_cast<double>(scene.num_agents());
  state.counters["iterations"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
  state.counters["iterations_per_agent"] = benchmark::Counter(total / n, benchmark::Counter::kAvgIterations);
  state.counters["s_per_iteration"] =  // wall time per solver iteration
      benchmark::Counter(total, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["unconverged"] = benchmark::Counter(unconverged, benchmark::Counter::kAvgIterations);
}
BENCHMARK_CAPTURE(RunCrowdObserve, crowd, CrowdRound)
    ->Name("BM_AtomObserve/crowd")
    ->ArgNames({"agents", "threads"})
    ->ArgsProduct({{8, 16, 32, 64}, {1, 2}})
    ->Iterations(30)  // exactly one round: every step weighs the same for every N
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(RunCrowdObserve, plaza, PlazaRound)
    ->Name("BM_AtomObserve/plaza")
    ->ArgNames({"agents", "threads"})
    ->ArgsProduct({{8, 16, 32, 64}, {1, 2}})
    ->Iterations(30)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace atom
