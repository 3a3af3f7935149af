// The scripted human recipe against the facts of docs/authors-code.md §1.2.
#include "env/scripted_path.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "env/scenario_loader.h"

namespace atom::env {
namespace {

const ScriptedPathParams& PathOf(const HumanBehaviorSpec& h) {
  if (const auto* d = std::get_if<DoorwayParams>(&h.model)) return d->path;
  return std::get<ScriptedPathParams>(h.model);
}

ScriptedTrajectory Generate(const ScenarioSpec& s, int round, int agent) {
  for (const HumanBehaviorSpec& h : s.rounds[round].humans) {
    if (h.agent == agent) return GenerateScriptedPath(s.agents[agent].start, s.agents[agent].goal, PathOf(h));
  }
  ADD_FAILURE() << "no behaviour for agent " << agent;
  return {};
}

TEST(ScriptedPathTest, EveryMovingStepHasLengthVThenTenWaits) {
  ScriptedPathParams p;
  p.v = 0.8;
  p.detour = 4.0;
  const ScriptedTrajectory t = GenerateScriptedPath({0, 6}, {10, 6}, p);
  ASSERT_EQ(t.points.size(), static_cast<size_t>(t.moving_steps + 1 + 10));
  EXPECT_EQ(t.points.front(), Vec2(0, 6));
  for (int k = 1; k <= t.moving_steps; ++k) EXPECT_NEAR((t.points[k] - t.points[k - 1]).norm(), 0.8, 1e-12);
  for (size_t k = t.moving_steps + 1; k < t.points.size(); ++k) EXPECT_EQ(t.points[k], t.points[t.moving_steps]);
  // Stops within one step of the goal without reaching it.
  EXPECT_LT((t.points.back() - Vec2(10, 6)).norm(), 0.8);
}

TEST(ScriptedPathTest, DegenerateStartEqualsGoalOnlyWaits) {
  ScriptedPathParams p;
  p.v = 0.5;
  const ScriptedTrajectory t = GenerateScriptedPath({1, 1}, {1, 1}, p);
  EXPECT_EQ(t.moving_steps, 0);
  EXPECT_EQ(t.points.size(), 11u);
}

TEST(ScriptedPathTest, ExchangeStepCountsAndPeakOffsets) {
  absl::StatusOr<ScenarioSpec> s = LoadScenario("exchange");
  ASSERT_TRUE(s.ok()) << s.status();
  const int kSteps[] = {13, 13, 11, 11, 10, 10, 9, 9};
  const double kPeak[] = {1.52, 1.30, 1.04, 0.82, 0.63, 0.39, 0.37, 0.37};
  ASSERT_EQ(s->num_rounds(), 8);
  for (int r = 0; r < 8; ++r) {
    const ScriptedTrajectory t = Generate(*s, r, 0);
    EXPECT_EQ(t.moving_steps, kSteps[r]) << "round " << r + 1;
    double peak = 0.0;
    for (const Vec2& p : t.points) peak = std::max(peak, p.y() - 6.0);  // positive detour = +y
    EXPECT_NEAR(peak, kPeak[r], 0.005) << "round " << r + 1;
  }
}

TEST(ScriptedPathTest, CorridorHumans) {
  absl::StatusOr<ScenarioSpec> s = LoadScenario("corridor");
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_EQ(s->num_rounds(), 8);
  const int kH1Steps[] = {16, 13, 11, 10, 8, 8, 7, 6};
  const int kH2Steps[] = {8, 9, 10, 10, 12, 13, 14, 17};
  for (int r = 0; r < 8; ++r) {
    const ScriptedTrajectory h1 = Generate(*s, r, 0);
    const ScriptedTrajectory h2 = Generate(*s, r, 1);
    EXPECT_EQ(h1.moving_steps, kH1Steps[r]) << "round " << r + 1;
    EXPECT_EQ(h2.moving_steps, kH2Steps[r]) << "round " << r + 1;
    double max_offset = 0.0;
    for (const Vec2& p : h2.points) max_offset = std::max(max_offset, std::abs(p.x() - 2.5));
    EXPECT_LE(max_offset, 0.1) << "round " << r + 1;
  }
  // H1 bends toward the left wall (−x: positive detour is right of its −y travel).
  auto min_x = [](const ScriptedTrajectory& t) {
    double m = 1e9;
    for (const Vec2& p : t.points) m = std::min(m, p.x());
    return m;
  };
  EXPECT_NEAR(min_x(Generate(*s, 0, 0)), 1.33, 0.005);
  EXPECT_NEAR(min_x(Generate(*s, 7, 0)), 1.73, 0.005);
  // H2's positive detour bends right of +y travel, i.e. +x.
  double h2_max_x = 0.0;
  for (const Vec2& p : Generate(*s, 3, 1).points) h2_max_x = std::max(h2_max_x, p.x());
  EXPECT_GT(h2_max_x, 2.5);
}

TEST(ScriptedPathTest, DoorwayCrossingHeightAndSteps) {
  absl::StatusOr<ScenarioSpec> s = LoadScenario("doorway");
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_EQ(s->num_rounds(), 15);
  // Height of the path where it crosses x = 2.5 (linear between the points around it).
  auto crossing = [](const ScriptedTrajectory& t) {
    for (size_t k = 1; k < t.points.size(); ++k) {
      const Vec2 a = t.points[k - 1], b = t.points[k];
      if (a.x() <= 2.5 && b.x() >= 2.5) return a.y() + (b.y() - a.y()) * (2.5 - a.x()) / (b.x() - a.x());
    }
    return -1.0;
  };
  const ScriptedTrajectory first = Generate(*s, 0, 0);
  const ScriptedTrajectory last = Generate(*s, 14, 0);
  EXPECT_NEAR(crossing(first), 2.97, 0.01);
  EXPECT_NEAR(crossing(last), 2.40, 0.015);
  EXPECT_EQ(first.moving_steps, 10);
  EXPECT_EQ(last.moving_steps, 7);
  // Negative detour with the left convention bends toward −y (the door), every round.
  for (int r = 0; r < 15; ++r) {
    const ScriptedTrajectory t = Generate(*s, r, 0);
    const double y = crossing(t);
    EXPECT_GT(y, 1.75 + 0.25) << "round " << r + 1;
    EXPECT_LT(y, 3.25 - 0.25) << "round " << r + 1;
  }
}

}  // namespace
}  // namespace atom::env
