// BM_PlannerStep/<scenario>: one SamplingMpcPlanner::PlanStepInto (all candidates rolled out,
// checked and costed) on a mid-round state of the scenario with constant-velocity predictions
// (11 knots, dt = 1 s), the paper's parameters for the scenario (env::BuiltinPlannerParams: the
// scenario file's planner preset).
//   exchange  49 headings × 4 speeds + stop, 1 human, no walls
//   corridor  49 headings × 4 speeds + stop, 2 humans, two wall blocks
//   doorway   99 headings × 4 speeds + stop, 1 human, two wall blocks
#include <benchmark/benchmark.h>

#include <memory>
#include <string>

#include "atom/geometry.h"
#include "atom/planner.h"
#include "env/scenario_loader.h"

namespace {

atom::PredictedHuman CvHuman(const atom::Vec2& p, const atom::Vec2& v) {
  atom::PredictedHuman human;
  human.radius = 0.25;
  for (int k = 0; k <= 10; ++k) human.path.push_back(p + k * v);
  return human;
}

atom::PlanningProblem Problem(const std::string& scenario) {
  atom::PlanningProblem problem;
  problem.robot_radius = 0.25;
  problem.max_speed = 1.0;
  problem.dt = 1.0;
  if (scenario == "exchange") {
    problem.robot = {atom::Vec2(7.0, 5.8), atom::Vec2(-1.0, 0.0)};
    problem.goal = atom::Vec2(0.0, 5.8);
    problem.humans.push_back(CvHuman(atom::Vec2(2.4, 6.2), atom::Vec2(0.8, 0.0)));
  } else if (scenario == "corridor") {
    problem.robot = {atom::Vec2(2.5, 0.6), atom::Vec2(0.0, 0.5)};
    problem.goal = atom::Vec2(2.5, 8.0);
    problem.obstacles.polygons = {atom::Rectangle(0, -1, 1, 9), atom::Rectangle(3, -1, 4, 9)};
    problem.humans.push_back(CvHuman(atom::Vec2(2.0, 5.5), atom::Vec2(0.0, -0.8)));
    problem.humans.push_back(CvHuman(atom::Vec2(2.5, 1.7), atom::Vec2(0.0, 0.5)));
  } else {  // doorway
    problem.max_speed = 0.6;
    problem.robot = {atom::Vec2(1.2, 1.6), atom::Vec2(0.4, 0.4)};
    problem.goal = atom::Vec2(5.0, 1.0);
    problem.obstacles.polygons = {atom::Rectangle(2, 3.25, 3, 5), atom::Rectangle(2, 0, 3, 1.75)};
    problem.humans.push_back(CvHuman(atom::Vec2(1.0, 3.4), atom::Vec2(0.5, -0.1)));
  }
  return problem;
}

void BM_PlannerStep(benchmark::State& state, const char* scenario) {
  absl::StatusOr<atom::SamplingMpcParams> params = atom::env::BuiltinPlannerParams(scenario);
  if (!params.ok()) {
    state.SkipWithError(std::string(params.status().message()).c_str());
    return;
  }
  absl::StatusOr<std::unique_ptr<atom::SamplingMpcPlanner>> planner = atom::SamplingMpcPlanner::Create(*params);
  if (!planner.ok()) {
    state.SkipWithError(std::string(planner.status().message()).c_str());
    return;
  }
  const atom::PlanningProblem problem = Problem(scenario);
  atom::Plan plan;
  if (absl::Status s = (*planner)->PlanStepInto(problem, &plan); !s.ok()) {
    state.SkipWithError(std::string(s.message()).c_str());
    return;
  }
  for (auto _ : state) {
    absl::Status s = (*planner)->PlanStepInto(problem, &plan);
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(plan.velocity);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["candidates"] = plan.num_candidates;
  state.counters["feasible"] = plan.num_feasible;
}

BENCHMARK_CAPTURE(BM_PlannerStep, exchange, "exchange");
BENCHMARK_CAPTURE(BM_PlannerStep, corridor, "corridor");
BENCHMARK_CAPTURE(BM_PlannerStep, doorway, "doorway");

}  // namespace
