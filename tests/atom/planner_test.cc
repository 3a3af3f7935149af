// SamplingMpcPlanner: hard checks (walls, predicted humans, swept between knots), stopping,
// goal seeking, detours, the speed cap, the asymmetric social cost, determinism, input
// validation, the Prediction → PlanningProblem helper and allocation-free re-planning.
//
// This binary replaces the global operator new to count allocations (NoAllocationAfterWarmUp).
#include "atom/planner.h"

#include "atom/navigation.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <new>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "atom/geometry.h"
#include "atom/predictor.h"
#include "env/scenario_loader.h"

#include "tests/testing/allocation_counter.h"

namespace atom {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

PredictedHuman CvHuman(const Vec2& p, const Vec2& v, double dt = 1.0, int horizon = 10, double radius = 0.25) {
  PredictedHuman human;
  human.radius = radius;
  for (int k = 0; k <= horizon; ++k) human.path.push_back(p + (k * dt) * v);
  return human;
}

PlanningProblem FreeProblem(const Vec2& robot, const Vec2& goal, double max_speed = 1.0) {
  PlanningProblem problem;
  problem.robot.position = robot;
  problem.goal = goal;
  problem.robot_radius = 0.25;
  problem.max_speed = max_speed;
  problem.dt = 1.0;
  return problem;
}

// The corridor scenario mid-round: walls x ∈ [0,1] and [3,4], H1 coming down, H2 ahead.
PlanningProblem CorridorProblem() {
  PlanningProblem problem = FreeProblem(Vec2(2.5, 0.6), Vec2(2.5, 8.0));
  problem.robot.velocity = Vec2(0.0, 0.5);
  problem.obstacles.polygons = {Rectangle(0, -1, 1, 9), Rectangle(3, -1, 4, 9)};
  problem.humans.push_back(CvHuman(Vec2(2.0, 5.5), Vec2(0.0, -0.8)));
  problem.humans.push_back(CvHuman(Vec2(2.5, 1.7), Vec2(0.0, 0.5)));
  return problem;
}

std::unique_ptr<SamplingMpcPlanner> MakePlanner(const SamplingMpcParams& params = {}) {
  absl::StatusOr<std::unique_ptr<SamplingMpcPlanner>> planner = SamplingMpcPlanner::Create(params);
  if (!planner.ok()) {
    ADD_FAILURE() << planner.status();
    return nullptr;
  }
  return *std::move(planner);
}

Plan MustPlan(SamplingMpcPlanner& planner, const PlanningProblem& problem) {
  absl::StatusOr<Plan> plan = planner.PlanStep(problem);
  EXPECT_TRUE(plan.ok()) << plan.status();
  return plan.ok() ? *std::move(plan) : Plan{};
}

// The rollout of candidate c, rebuilt from the banner's formula (independent of the planner).
Path2 CandidateRollout(const SamplingMpcParams& params, const PlanningProblem& problem, int c) {
  const Vec2 r0 = problem.robot.position;
  const Vec2 to_goal = problem.goal - r0;
  const double d0 = to_goal.norm();
  Vec2 dir = Vec2::Zero();
  double speed = 0.0;
  const int per_family = static_cast<int>(params.speed_fractions.size()) * params.num_headings;
  const bool turns = c > per_family;  // the second family: the heading for turn_after knots, then at the goal
  if (c > 0) {
    const int i = (c - 1) % per_family;
    const int h = i % params.num_headings;
    const int s = i / params.num_headings;
    const double base =
        params.heading_frame == HeadingFrame::kGoal && d0 > 0 ? std::atan2(to_goal.y(), to_goal.x()) : 0.0;
    const double a = base + 2.0 * std::numbers::pi * h / params.num_headings;
    dir = Vec2(std::cos(a), std::sin(a));
    speed = params.speed_fractions[s] * problem.max_speed;
  }
  Path2 path(params.rollout_steps + 1);
  const int straight = turns ? std::min(params.turn_after, params.rollout_steps) : params.rollout_steps;
  for (int k = 0; k <= straight; ++k) path[k] = r0 + std::min(k * speed * problem.dt, d0) * dir;
  for (int k = straight + 1; k <= params.rollout_steps; ++k) {
    const Vec2 to = problem.goal - path[k - 1];
    const double d = to.norm();
    path[k] = d > 0 ? Vec2(path[k - 1] + std::min(speed * problem.dt, d) / d * to) : path[k - 1];
  }
  return path;
}

Vec2 HumanAt(const PredictedHuman& human, double t_steps) {
  const int last = static_cast<int>(human.path.size()) - 1;
  const int k = std::min(static_cast<int>(std::floor(t_steps)), last);
  if (k >= last) return human.path[last];
  const double f = t_steps - k;
  return (1.0 - f) * human.path[k] + f * human.path[k + 1];
}

// Minimum robot–human centre distance over the rollout, both moving linearly between knots,
// by dense sampling (independent of the planner's closed form).
double SampledMinDistance(const Path2& robot, const PredictedHuman& human) {
  double best = kInf;
  constexpr int kSamples = 400;
  for (size_t k = 1; k < robot.size(); ++k) {
    for (int i = 0; i <= kSamples; ++i) {
      const double f = static_cast<double>(i) / kSamples;
      const Vec2 r = (1.0 - f) * robot[k - 1] + f * robot[k];
      best = std::min(best, (r - HumanAt(human, k - 1 + f)).norm());
    }
  }
  return best;
}

// Minimum clearance (distance to the nearest obstacle) along a path, by dense sampling.
double SampledMinClearance(const ObstacleMap& map, const Path2& path) {
  double best = kInf;
  constexpr int kSamples = 400;
  for (size_t k = 1; k < path.size(); ++k) {
    for (int i = 0; i <= kSamples; ++i) {
      const double f = static_cast<double>(i) / kSamples;
      best = std::min(best, NearestObstacle(map, (1.0 - f) * path[k - 1] + f * path[k])->distance);
    }
  }
  return best;
}

// ---------------------------------------------------------------------------------------------

TEST(SamplingMpcPlannerTest, FreeSpaceGoesStraightToGoalAtFullSpeed) {
  auto planner = MakePlanner();
  const Plan plan = MustPlan(*planner, FreeProblem(Vec2(0, 0), Vec2(3, 4)));
  EXPECT_EQ(plan.status, PlanStatus::kOk);
  EXPECT_EQ(plan.heading_index, 0);
  EXPECT_EQ(plan.speed_index, 0);
  EXPECT_NEAR(plan.velocity.x(), 0.6, 1e-12);
  EXPECT_NEAR(plan.velocity.y(), 0.8, 1e-12);
  EXPECT_NEAR(plan.heading, std::atan2(4.0, 3.0), 1e-12);
  EXPECT_NEAR(plan.cost.goal, 0.0, 1e-20);
  EXPECT_EQ(plan.cost.social, 0.0);
  EXPECT_EQ(plan.cost.wall, 0.0);
  ASSERT_EQ(plan.trajectory.size(), 7u);
  EXPECT_EQ(plan.trajectory[0], Vec2(0, 0));
  // The rollout stops at the goal (5 m away) instead of overshooting.
  EXPECT_NEAR((plan.trajectory[6] - Vec2(3, 4)).norm(), 0.0, 1e-12);
  EXPECT_EQ(plan.num_candidates, 1 + 2 * 4 * 49);  // stop, then the straight and the turning families
  EXPECT_EQ(plan.num_feasible, plan.num_candidates);
}

TEST(SamplingMpcPlannerTest, ClosedLoopInFreeSpaceLandsOnTheGoal) {
  auto planner = MakePlanner();
  PlanningProblem problem = FreeProblem(Vec2(0, 0), Vec2(3.5, 0));
  std::vector<double> speeds;
  for (int step = 0; step < 6; ++step) {
    const Plan plan = MustPlan(*planner, problem);
    speeds.push_back(plan.speed);
    problem.robot.position += plan.velocity * problem.dt;
  }
  EXPECT_NEAR((problem.robot.position - Vec2(3.5, 0)).norm(), 0.0, 1e-12);
  ASSERT_EQ(speeds.size(), 6u);
  EXPECT_NEAR(speeds[0], 1.0, 1e-12);
  EXPECT_NEAR(speeds[2], 1.0, 1e-12);
  EXPECT_NEAR(speeds[3], 0.5, 1e-12);  // the last step lands exactly
  EXPECT_NEAR(speeds[4], 0.0, 1e-12);  // then it stays
}

TEST(SamplingMpcPlannerTest, AtTheGoalStopsAndTiesGoToStop) {
  auto planner = MakePlanner();
  const Plan plan = MustPlan(*planner, FreeProblem(Vec2(1, 2), Vec2(1, 2)));
  EXPECT_EQ(plan.status, PlanStatus::kOk);
  EXPECT_EQ(plan.heading_index, -1);  // every candidate stays put: equal costs, index 0 wins
  EXPECT_EQ(plan.speed_index, -1);
  EXPECT_EQ(plan.velocity, Vec2::Zero());
  EXPECT_TRUE(std::isfinite(plan.cost.total()));
}

TEST(SamplingMpcPlannerTest, NeverPicksARolloutIntoAWall) {
  // The goal is behind a wall block right ahead. With wall_weight 0 only the hard check
  // stands between the robot and the wall.
  for (double wall_weight : {0.0, 1.0}) {
    SamplingMpcParams params;
    params.wall_weight = wall_weight;
    auto planner = MakePlanner(params);
    PlanningProblem problem = FreeProblem(Vec2(5, 5), Vec2(8, 5));
    problem.obstacles.polygons = {Rectangle(5.6, 0, 6.0, 10)};
    const Plan plan = MustPlan(*planner, problem);
    ASSERT_EQ(plan.status, PlanStatus::kOk);
    EXPECT_GE(SampledMinClearance(problem.obstacles, plan.trajectory), problem.robot_radius - 1e-9);
    EXPECT_NE(plan.heading_index, 0);
    EXPECT_EQ(planner->candidates()[1].rejection, Rejection::kWall);  // straight at full speed
    // Every candidate: feasible ⇔ its rollout keeps the robot disc out of the wall.
    int rejected = 0;
    for (int c = 0; c < planner->num_candidates(); ++c) {
      const CandidateResult& result = planner->candidates()[c];
      const double clearance = SampledMinClearance(problem.obstacles, CandidateRollout(params, problem, c));
      if (result.feasible()) {
        EXPECT_GE(clearance, problem.robot_radius - 1e-9) << "candidate " << c;
      } else {
        ++rejected;
        EXPECT_EQ(result.rejection, Rejection::kWall) << "candidate " << c;
        EXPECT_LT(clearance, problem.robot_radius + 1e-3) << "candidate " << c;
        EXPECT_EQ(result.cost.total(), kInf);
      }
    }
    EXPECT_GT(rejected, 20);
  }
}

TEST(SamplingMpcPlannerTest, WallChecksAgreeWithTheGeometryLibrary) {
  // The planner prunes obstacles by bounding box; its verdicts and wall costs must be those of
  // SweptClearance / NearestObstacle on the whole map (up to the rounding of the rollout).
  SamplingMpcParams params;
  params.num_headings = 36;
  auto planner = MakePlanner(params);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 10.0), size(0.2, 3.0);
  int compared = 0, rejected = 0;
  for (int trial = 0; trial < 40; ++trial) {
    PlanningProblem problem = FreeProblem(Vec2(u(rng), u(rng)), Vec2(u(rng), u(rng)), 1.5);
    for (int i = 0; i < 6; ++i) {
      const double x = u(rng), y = u(rng);
      problem.obstacles.polygons.push_back(Rectangle(x, y, x + size(rng), y + size(rng)));
    }
    for (int i = 0; i < 3; ++i) problem.obstacles.segments.push_back({Vec2(u(rng), u(rng)), Vec2(u(rng), u(rng))});
    const Plan plan = MustPlan(*planner, problem);
    (void)plan;
    const double c0 = SweptClearance(problem.obstacles, problem.robot.position, problem.robot.position);
    const double limit = std::min(problem.robot_radius, c0);
    for (int c = 0; c < planner->num_candidates(); ++c) {
      const Path2 rollout = CandidateRollout(params, problem, c);
      double swept = kInf, wall = 0.0;
      bool arrived = false;  // knots after the first one within goal_tolerance cost nothing
      for (size_t k = 1; k < rollout.size(); ++k) {
        swept = std::min(swept, SweptClearance(problem.obstacles, rollout[k - 1], rollout[k]));
        if (arrived) continue;
        const double x = std::max(0.0, 0.3 - (NearestObstacle(problem.obstacles, rollout[k])->distance - 0.25)) / 0.3;
        wall += x * x;
        arrived = params.goal_tolerance > 0.0 && (problem.goal - rollout[k]).norm() <= params.goal_tolerance;
      }
      if (std::abs(swept - limit) < 1e-9) continue;  // too close to call
      const CandidateResult& result = planner->candidates()[c];
      ++compared;
      EXPECT_EQ(result.feasible(), swept >= limit) << "trial " << trial << " candidate " << c;
      if (result.feasible()) {
        EXPECT_NEAR(result.cost.wall, params.wall_weight * wall, 1e-9) << "trial " << trial << " candidate " << c;
      } else {
        ++rejected;
      }
    }
  }
  EXPECT_GT(compared, 5000);
  EXPECT_GT(rejected, 500);
  EXPECT_LT(rejected, compared - 500);
}

TEST(SamplingMpcPlannerTest, ThinWallBetweenKnotsIsCaughtBySweptCheck) {
  // A wall segment 0.6 m ahead: knot 1 (1 m ahead) is already past it, 0.4 m clear, so only
  // the swept check sees the collision.
  SamplingMpcParams params;
  params.wall_weight = 0.0;
  auto planner = MakePlanner(params);
  PlanningProblem problem = FreeProblem(Vec2(5, 5), Vec2(8, 5));
  problem.obstacles.segments = {Segment{Vec2(5.6, 0), Vec2(5.6, 10)}};
  const Plan plan = MustPlan(*planner, problem);
  ASSERT_EQ(plan.status, PlanStatus::kOk);
  EXPECT_EQ(planner->candidates()[1].rejection, Rejection::kWall);
  EXPECT_EQ(planner->candidates()[1].rejected_at_step, 1);
  for (const Vec2& p : plan.trajectory) EXPECT_LT(p.x(), 5.6 - problem.robot_radius + 1e-9);
  EXPECT_GE(SampledMinClearance(problem.obstacles, plan.trajectory), problem.robot_radius - 1e-9);
}

TEST(SamplingMpcPlannerTest, RobotAlreadyTouchingAWallMayMoveAwayButNotDeeper) {
  auto planner = MakePlanner();
  PlanningProblem problem = FreeProblem(Vec2(0.1, 5), Vec2(5, 5));  // 0.1 m from the wall, radius 0.25
  problem.obstacles.polygons = {Rectangle(-1, 0, 0, 10)};
  const Plan plan = MustPlan(*planner, problem);
  ASSERT_EQ(plan.status, PlanStatus::kOk);
  EXPECT_GT(plan.velocity.x(), 0.9);
  EXPECT_GE(SampledMinClearance(problem.obstacles, plan.trajectory), 0.1 - 1e-9);
  // A goal into the wall: stop (or slide along it), never deeper.
  problem.goal = Vec2(-5, 5);
  const Plan into = MustPlan(*planner, problem);
  ASSERT_EQ(into.status, PlanStatus::kOk);
  EXPECT_GE(SampledMinClearance(problem.obstacles, into.trajectory), 0.1 - 1e-9);
}

TEST(SamplingMpcPlannerTest, StopsWhenEveryMoveCollidesButStandingStillIsSafe) {
  // Four predicted humans standing 0.6 m away on the axes: every straight line out passes
  // within 0.6·sin 45° = 0.42 m of one of them. Paths of one knot: held for the whole rollout.
  auto planner = MakePlanner();
  PlanningProblem problem = FreeProblem(Vec2(0, 0), Vec2(5, 3));
  for (const Vec2& p : {Vec2(0.6, 0), Vec2(-0.6, 0), Vec2(0, 0.6), Vec2(0, -0.6)}) {
    problem.humans.push_back(PredictedHuman{Path2{p}, 0.25, -1});
  }
  const Plan plan = MustPlan(*planner, problem);
  EXPECT_EQ(plan.status, PlanStatus::kOk);
  EXPECT_EQ(plan.num_feasible, 1);
  EXPECT_TRUE(planner->candidates()[0].feasible());
  EXPECT_EQ(plan.heading_index, -1);
  EXPECT_EQ(plan.velocity, Vec2::Zero());
  for (const Vec2& p : plan.trajectory) EXPECT_EQ(p, Vec2(0, 0));
}

TEST(SamplingMpcPlannerTest, InfeasibleWhenHumansCloseInAndStopsWithZeroVelocity) {
  auto planner = MakePlanner();
  PlanningProblem problem = FreeProblem(Vec2(0, 0), Vec2(5, 3));
  for (const Vec2& p : {Vec2(0.6, 0), Vec2(-0.6, 0), Vec2(0, 0.6), Vec2(0, -0.6)}) {
    problem.humans.push_back(CvHuman(p, -0.1 * p.normalized()));
  }
  const Plan plan = MustPlan(*planner, problem);
  EXPECT_EQ(plan.status, PlanStatus::kInfeasible);
  EXPECT_TRUE(plan.infeasible());
  EXPECT_EQ(PlanStatusName(plan.status), "infeasible");
  EXPECT_EQ(plan.num_feasible, 0);
  EXPECT_EQ(plan.velocity, Vec2::Zero());
  EXPECT_EQ(plan.speed, 0.0);
  EXPECT_EQ(plan.heading_index, -1);
  ASSERT_EQ(plan.trajectory.size(), 7u);
  for (const Vec2& p : plan.trajectory) EXPECT_EQ(p, Vec2(0, 0));
  EXPECT_TRUE(std::isfinite(plan.cost.total()));
  EXPECT_EQ(planner->candidates()[0].rejection, Rejection::kHuman);
}

TEST(SamplingMpcPlannerTest, InfeasibleInADeadEndWithAHumanWalkingIn) {
  // Robot in a 0.6 m wide pocket open upwards (0.05 m of slack each side), a human walking
  // down into it: sideways and down hit walls, up and stop meet the human.
  auto planner = MakePlanner();
  PlanningProblem problem = FreeProblem(Vec2(0, 0), Vec2(0, 5));
  problem.obstacles.polygons = {Rectangle(-1, -1, -0.3, 3), Rectangle(0.3, -1, 1, 3), Rectangle(-0.3, -1, 0.3, -0.3)};
  problem.humans.push_back(CvHuman(Vec2(0, 1.5), Vec2(0, -0.5)));
  const Plan plan = MustPlan(*planner, problem);
  EXPECT_EQ(plan.status, PlanStatus::kInfeasible);
  EXPECT_EQ(plan.velocity, Vec2::Zero());
  int walls = 0, humans = 0;
  for (const CandidateResult& c : planner->candidates()) {
    walls += c.rejection == Rejection::kWall;
    humans += c.rejection == Rejection::kHuman;
  }
  EXPECT_GT(walls, 0);
  EXPECT_GT(humans, 0);
  EXPECT_EQ(walls + humans, planner->num_candidates());
  // Without the human the robot walks out.
  problem.humans.clear();
  const Plan out = MustPlan(*planner, problem);
  EXPECT_EQ(out.status, PlanStatus::kOk);
  EXPECT_GT(out.velocity.y(), 0.9);
}

TEST(SamplingMpcPlannerTest, DetoursAroundAStandingHumanOnTheStraightLine) {
  auto planner = MakePlanner();
  const PredictedHuman human = CvHuman(Vec2(3, 0), Vec2::Zero());
  PlanningProblem problem = FreeProblem(Vec2(0, 0), Vec2(10, 0));
  problem.humans = {human};
  const Plan first = MustPlan(*planner, problem);
  ASSERT_EQ(first.status, PlanStatus::kOk);
  EXPECT_EQ(planner->candidates()[1].rejection, Rejection::kHuman);
  EXPECT_NE(first.heading_index, 0);
  EXPECT_GT(first.speed, 0.0);
  EXPECT_GE(SampledMinDistance(first.trajectory, human), 0.5 - 1e-9);

  // Closed loop: re-plan every step, execute the first action.
  Path2 driven = {problem.robot.position};
  for (int step = 0; step < 20 && (problem.robot.position - problem.goal).norm() > 1e-9; ++step) {
    const Plan plan = MustPlan(*planner, problem);
    ASSERT_EQ(plan.status, PlanStatus::kOk) << "step " << step;
    problem.robot.position += plan.velocity * problem.dt;
    driven.push_back(problem.robot.position);
  }
  EXPECT_NEAR((problem.robot.position - problem.goal).norm(), 0.0, 1e-9);
  double max_lateral = 0.0;
  for (const Vec2& p : driven) max_lateral = std::max(max_lateral, std::abs(p.y()));
  EXPECT_GT(max_lateral, 0.5);
  EXPECT_GE(SampledMinDistance(driven, human), 0.5 - 1e-9);
}

TEST(SamplingMpcPlannerTest, HumanPassingThroughTheRobotBetweenKnotsIsRejected) {
  // Head-on: at the knots the human is 1.2 m then 0.8 m away, but they cross mid-step.
  auto planner = MakePlanner();
  PlanningProblem problem = FreeProblem(Vec2(0, 0), Vec2(10, 0));
  problem.humans = {CvHuman(Vec2(1.2, 0), Vec2(-1.0, 0))};
  const Plan plan = MustPlan(*planner, problem);
  EXPECT_EQ(planner->candidates()[1].rejection, Rejection::kHuman);
  EXPECT_EQ(planner->candidates()[1].rejected_at_step, 1);
  EXPECT_EQ(planner->candidates()[1].rejected_by, 0);
  if (plan.status == PlanStatus::kOk) {
    EXPECT_GE(SampledMinDistance(plan.trajectory, problem.humans[0]), 0.5 - 1e-9);
  }
}

TEST(SamplingMpcPlannerTest, CrossingWhereAHumanHasAlreadyBeenIsAllowed) {
  // The human leaves the spot (1, 0) upwards at 1.5 m/s as the robot heads for it: the paths
  // intersect (segment–segment distance 0) but the two are never closer than 0.83 m. (The check
  // against the human's current position is what this test isolates away.)
  SamplingMpcParams synchronised_only;
  synchronised_only.check_current_positions = false;
  auto planner = MakePlanner(synchronised_only);
  PlanningProblem problem = FreeProblem(Vec2(0, 0), Vec2(10, 0));
  problem.humans = {CvHuman(Vec2(1, 0), Vec2(0, 1.5))};
  const Plan plan = MustPlan(*planner, problem);
  ASSERT_TRUE(planner->candidates()[1].feasible());
  EXPECT_GE(SampledMinDistance(CandidateRollout(synchronised_only, problem, 1), problem.humans[0]), 0.8);
  EXPECT_EQ(plan.heading_index, 0);
  EXPECT_EQ(plan.speed_index, 0);
}

TEST(SamplingMpcPlannerTest, CheckCurrentPositionsKeepsTheFirstStepOffTheHumansSpot) {
  // The human is predicted to leave (1, 0) fast; the robot's first step lands on that spot.
  PlanningProblem problem = FreeProblem(Vec2(0, 0), Vec2(10, 0));
  problem.humans = {CvHuman(Vec2(1, 0), Vec2(2, 0))};
  SamplingMpcParams trust;
  trust.check_current_positions = false;
  auto trusting = MakePlanner(trust);
  const Plan plan = MustPlan(*trusting, problem);
  EXPECT_TRUE(trusting->candidates()[1].feasible());
  EXPECT_EQ(plan.heading_index, 0);
  SamplingMpcParams params;  // the default checks the current positions
  auto cautious = MakePlanner(params);
  const Plan careful = MustPlan(*cautious, problem);
  EXPECT_EQ(cautious->candidates()[1].rejection, Rejection::kHuman);
  EXPECT_EQ(cautious->candidates()[1].rejected_at_step, 1);
  ASSERT_EQ(careful.status, PlanStatus::kOk);
  EXPECT_GE((careful.trajectory[1] - problem.humans[0].path[0]).norm(), 0.5);
}

TEST(SamplingMpcPlannerTest, HumanAlreadyTooCloseTheRobotMayBackAwayButNotCloser) {
  // A standing human 0.4 m away (inside the 0.5 m limit): every candidate that gets no
  // closer stays feasible, so the robot is not frozen next to them.
  auto planner = MakePlanner();
  PlanningProblem problem = FreeProblem(Vec2(0, 0), Vec2(-5, 0));
  problem.humans = {CvHuman(Vec2(0.4, 0), Vec2::Zero())};
  const Plan plan = MustPlan(*planner, problem);
  ASSERT_EQ(plan.status, PlanStatus::kOk);
  EXPECT_EQ(plan.heading_index, 0);  // straight away from the human, towards the goal
  EXPECT_GT(plan.speed, 0.9);
  EXPECT_TRUE(planner->candidates()[0].feasible());  // standing still is not closer either
  problem.goal = Vec2(5, 0.3);                       // goal behind the human: nothing closer is allowed
  const Plan toward = MustPlan(*planner, problem);
  EXPECT_GE(SampledMinDistance(toward.trajectory, problem.humans[0]), 0.4 - 1e-9);
}

TEST(SamplingMpcPlannerTest, CollisionLimitUsesTheLargerOfDistanceAndRadii) {
  auto planner = MakePlanner();
  PlanningProblem problem = FreeProblem(Vec2(0, 0), Vec2(10, 0));
  problem.humans = {CvHuman(Vec2(3, 0.7), Vec2::Zero(), 1.0, 10, /*radius=*/0.6)};  // ρ = 0.85
  const Plan plan = MustPlan(*planner, problem);
  ASSERT_EQ(plan.status, PlanStatus::kOk);
  EXPECT_EQ(planner->candidates()[1].rejection, Rejection::kHuman);  // straight passes at 0.7 m
  EXPECT_GE(SampledMinDistance(plan.trajectory, problem.humans[0]), 0.85 - 1e-9);
}

TEST(SamplingMpcPlannerTest, RespectsTheSpeedCapAndTheProblemDt) {
  auto planner = MakePlanner();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-4.0, 4.0);
  std::uniform_real_distribution<double> speed(0.0, 2.0);
  for (int trial = 0; trial < 200; ++trial) {
    PlanningProblem problem = FreeProblem(Vec2(u(rng), u(rng)), Vec2(u(rng), u(rng)), speed(rng));
    problem.dt = trial % 2 == 0 ? 1.0 : 0.4;
    problem.obstacles.polygons = {Rectangle(4.5, -5, 5, 5)};
    for (int j = 0; j < 3; ++j) {
      problem.humans.push_back(CvHuman(Vec2(u(rng), u(rng)), 0.25 * Vec2(u(rng), u(rng)), problem.dt));
    }
    const Plan plan = MustPlan(*planner, problem);
    const double cap = problem.max_speed * (1.0 + 1e-12);
    EXPECT_LE(plan.velocity.norm(), cap) << "trial " << trial;
    for (size_t k = 1; k < plan.trajectory.size(); ++k) {
      EXPECT_LE((plan.trajectory[k] - plan.trajectory[k - 1]).norm(), cap * problem.dt + 1e-12) << "trial " << trial;
    }
    for (const CandidateResult& c : planner->candidates()) EXPECT_LE(c.velocity.norm(), cap);
  }
  // Free space, far goal: exactly the cap, one step of cap·dt.
  PlanningProblem problem = FreeProblem(Vec2(0, 0), Vec2(0, 20), 0.6);
  problem.dt = 0.5;
  const Plan plan = MustPlan(*planner, problem);
  EXPECT_NEAR(plan.velocity.norm(), 0.6, 1e-12);
  EXPECT_NEAR((plan.trajectory[1] - plan.trajectory[0]).norm(), 0.3, 1e-12);
  EXPECT_NEAR((plan.trajectory[6] - plan.trajectory[0]).norm(), 1.8, 1e-12);
  problem.max_speed = 0.0;
  EXPECT_EQ(MustPlan(*planner, problem).velocity, Vec2::Zero());
}

// Whether a rollout crosses the human's path line x = 3 behind the human (true), in front
// (false) or not within the rollout (nullopt). Human crossing upwards at x = 3.
std::optional<bool> PassesBehind(const Path2& rollout, const PredictedHuman& human) {
  for (size_t k = 1; k < rollout.size(); ++k) {
    const double x0 = rollout[k - 1].x() - 3.0, x1 = rollout[k].x() - 3.0;
    if (x0 < 0.0 && x1 >= 0.0) {
      const double f = -x0 / (x1 - x0);
      const double robot_y = (1.0 - f) * rollout[k - 1].y() + f * rollout[k].y();
      return HumanAt(human, k - 1 + f).y() > robot_y;
    }
  }
  return std::nullopt;
}

struct CrossingOutcome {
  std::optional<bool> chosen_behind;
  double best_behind = kInf;
  double best_front = kInf;
};

CrossingOutcome PlanCrossing(const SamplingMpcParams& params) {
  auto planner = MakePlanner(params);
  PlanningProblem problem = FreeProblem(Vec2(0, 0), Vec2(10, 0));
  problem.humans = {CvHuman(Vec2(3, -3), Vec2(0, 1))};  // meets the robot's straight line at t = 3
  const Plan plan = MustPlan(*planner, problem);
  CrossingOutcome out;
  out.chosen_behind = PassesBehind(plan.trajectory, problem.humans[0]);
  for (int c = 0; c < planner->num_candidates(); ++c) {
    const CandidateResult& result = planner->candidates()[c];
    if (!result.feasible()) continue;
    const std::optional<bool> behind = PassesBehind(CandidateRollout(params, problem, c), problem.humans[0]);
    if (!behind) continue;
    double& best = *behind ? out.best_behind : out.best_front;
    best = std::min(best, result.cost.total());
  }
  return out;
}

TEST(SamplingMpcPlannerTest, PrefersPassingBehindACrossingHuman) {
  const CrossingOutcome asymmetric = PlanCrossing(SamplingMpcParams());
  ASSERT_TRUE(asymmetric.chosen_behind.has_value());
  EXPECT_TRUE(*asymmetric.chosen_behind);
  ASSERT_LT(asymmetric.best_behind, kInf);
  ASSERT_LT(asymmetric.best_front, kInf);
  EXPECT_LT(asymmetric.best_behind, asymmetric.best_front);
  // The asymmetry is what favours the rear: with a symmetric Gaussian (rear = front) the
  // margin in favour of passing behind shrinks.
  SamplingMpcParams symmetric_params;
  symmetric_params.sigma_rear = symmetric_params.sigma_front;
  const CrossingOutcome symmetric = PlanCrossing(symmetric_params);
  EXPECT_GT(asymmetric.best_front - asymmetric.best_behind, symmetric.best_front - symmetric.best_behind);
}

TEST(SamplingMpcPlannerTest, SocialCostMatchesTheAsymmetricGaussian) {
  // One costed knot; the stop candidate keeps the robot at r_0, the human reaches (1, 0) at
  // knot 1. No collision limits, so every placement is feasible.
  SamplingMpcParams params;
  params.rollout_steps = 1;
  params.collision_distance = 0.0;
  auto planner = MakePlanner(params);
  auto stop_social = [&](const Vec2& robot, const Path2& human_path) {
    PlanningProblem problem = FreeProblem(robot, robot + Vec2(0, 50));
    problem.robot_radius = 0.0;
    problem.humans = {PredictedHuman{human_path, 0.0, -1}};
    MustPlan(*planner, problem);
    return planner->candidates()[0].cost.social;
  };
  auto expected = [](double along, double lateral, double sigma_along) {
    const double g = std::exp(-along * along / (2 * sigma_along * sigma_along) - lateral * lateral / (2 * 0.66 * 0.66));
    return 4.0 * g * g;
  };
  const Path2 walking_east = {Vec2(0, 0), Vec2(1, 0)};
  const Path2 walking_west = {Vec2(2, 0), Vec2(1, 0)};
  const Path2 standing = {Vec2(1, 0), Vec2(1, 0)};
  EXPECT_NEAR(stop_social(Vec2(1.8, 0), walking_east), expected(0.8, 0, 1.0), 1e-12);    // in front
  EXPECT_NEAR(stop_social(Vec2(0.2, 0), walking_east), expected(-0.8, 0, 0.33), 1e-12);  // behind
  EXPECT_NEAR(stop_social(Vec2(1, 0.8), walking_east), expected(0, 0.8, 1.0), 1e-12);    // beside
  EXPECT_NEAR(stop_social(Vec2(1.3, -0.4), walking_east), expected(0.3, 0.4, 1.0), 1e-12);
  EXPECT_NEAR(stop_social(Vec2(1.8, 0), walking_west), expected(-0.8, 0, 0.33), 1e-12);  // now behind
  EXPECT_NEAR(stop_social(Vec2(0.2, 0), walking_west), expected(0.8, 0, 1.0), 1e-12);
  const double isotropic = 4.0 * std::exp(-0.64);  // [exp(−0.8²/2)]²
  EXPECT_NEAR(stop_social(Vec2(1.8, 0), standing), isotropic, 1e-12);
  EXPECT_NEAR(stop_social(Vec2(1, 0.8), standing), isotropic, 1e-12);
  EXPECT_GT(stop_social(Vec2(1.8, 0), walking_east), 10 * stop_social(Vec2(0.2, 0), walking_east));
}

TEST(SamplingMpcPlannerTest, GoalCostIsTheNormalisedExtraDistanceSquared) {
  // Goal 10 m away along +x, 4 world headings (0°, 90°, 180°, 270°), v_max = 1, dt = 1:
  // s_k = k and the goal term is 1.8·[Σ_k (‖g − r_k‖ − (10 − k)) / (2k)]².
  SamplingMpcParams params;
  params.num_headings = 4;
  params.heading_frame = HeadingFrame::kWorld;
  params.speed_fractions = {1.0, 0.5};
  auto planner = MakePlanner(params);
  MustPlan(*planner, FreeProblem(Vec2(0, 0), Vec2(10, 0)));
  const std::vector<CandidateResult>& c = planner->candidates();
  auto goal_cost = [](auto distance_at) {
    double sum = 0.0;
    for (int k = 1; k <= 6; ++k) sum += (distance_at(k) - (10.0 - k)) / (2.0 * k);
    return 1.8 * sum * sum;
  };
  EXPECT_NEAR(c[0].cost.goal, 1.8 * 3.0 * 3.0, 1e-12);  // stop: every term 1/2
  EXPECT_NEAR(c[1].cost.goal, 0.0, 1e-20);              // straight, full speed
  EXPECT_NEAR(c[3].cost.goal, 1.8 * 6.0 * 6.0, 1e-12);  // straight away: every term 1
  EXPECT_NEAR(c[5].cost.goal, 1.8 * 1.5 * 1.5, 1e-12);  // straight, half speed: every term 1/4
  EXPECT_NEAR(c[2].cost.goal, goal_cost([](int k) { return std::hypot(10.0, k); }), 1e-12);  // 90°
  EXPECT_NEAR(c[6].cost.goal, goal_cost([](int k) { return std::hypot(10.0, 0.5 * k); }), 1e-12);
  for (const CandidateResult& r : c) {
    EXPECT_EQ(r.cost.social, 0.0);
    EXPECT_EQ(r.cost.wall, 0.0);
  }
}

TEST(SamplingMpcPlannerTest, WallCostIsASquaredClearanceHinge) {
  // Standing still 0.4 m from a wall with radius 0.25: clearance 0.15 of a 0.3 m margin, at
  // each of the 6 knots: 2.5·6·(0.15/0.3)².
  SamplingMpcParams params;
  params.wall_weight = 2.5;
  params.goal_tolerance = 0.0;  // every knot costed, even after arriving
  auto planner = MakePlanner(params);
  PlanningProblem problem = FreeProblem(Vec2(0.4, 5), Vec2(0.4, 9));
  problem.obstacles.polygons = {Rectangle(-1, 0, 0, 10)};
  const Plan plan = MustPlan(*planner, problem);
  EXPECT_NEAR(planner->candidates()[0].cost.wall, 2.5 * 6 * 0.25, 1e-12);
  // Straight up along the wall at the same clearance: the same wall cost.
  EXPECT_NEAR(planner->candidates()[1].cost.wall, 2.5 * 6 * 0.25, 1e-12);
  // Beyond the margin: no cost.
  problem.robot.position = Vec2(0.6, 5);
  problem.goal = Vec2(0.6, 9);
  MustPlan(*planner, problem);
  EXPECT_EQ(planner->candidates()[1].cost.wall, 0.0);
  EXPECT_EQ(plan.status, PlanStatus::kOk);
}

TEST(SamplingMpcPlannerTest, DeterministicAcrossInstancesAndHistory) {
  const PlanningProblem corridor = CorridorProblem();
  PlanningProblem other = FreeProblem(Vec2(7, 5.8), Vec2(0, 5.8));
  other.humans = {CvHuman(Vec2(2.4, 6.2), Vec2(0.8, 0))};
  auto a = MakePlanner();
  auto b = MakePlanner();
  const Plan first = MustPlan(*a, corridor);
  const std::vector<CandidateResult> table = a->candidates();
  MustPlan(*b, other);
  const Plan again = MustPlan(*b, corridor);
  MustPlan(*a, other);
  const Plan third = MustPlan(*a, corridor);
  EXPECT_TRUE(again == first);
  EXPECT_TRUE(third == first);
  ASSERT_EQ(b->candidates().size(), table.size());
  for (size_t c = 0; c < table.size(); ++c) {
    EXPECT_EQ(b->candidates()[c].velocity, table[c].velocity);
    EXPECT_EQ(b->candidates()[c].rejection, table[c].rejection);
    EXPECT_EQ(b->candidates()[c].cost.total(), table[c].cost.total());
  }
  EXPECT_EQ(first.status, PlanStatus::kOk);
  EXPECT_GT(first.cost.wall, 0.0);
  EXPECT_GT(first.cost.social, 0.0);
}

TEST(SamplingMpcPlannerTest, ClosedLoopExchangeWithExactPredictionsIsSafe) {
  // The exchange scenario with a constant-velocity human whose prediction is exact.
  auto planner = MakePlanner(*env::BuiltinPlannerParams("exchange"));
  PlanningProblem problem = FreeProblem(Vec2(10, 5.8), Vec2(0, 5.8));
  const Vec2 human_start(0, 6), human_velocity(0.8, 0);
  Path2 robot_path = {problem.robot.position};
  int steps = 0;
  for (; steps < 30 && (problem.robot.position - problem.goal).norm() > 0.3; ++steps) {
    problem.humans = {CvHuman(human_start + steps * human_velocity, human_velocity)};
    const Plan plan = MustPlan(*planner, problem);
    ASSERT_EQ(plan.status, PlanStatus::kOk) << "step " << steps;
    problem.robot.position += plan.velocity * problem.dt;
    problem.robot.velocity = plan.velocity;
    robot_path.push_back(problem.robot.position);
  }
  EXPECT_LT(steps, 20);
  EXPECT_LE((problem.robot.position - problem.goal).norm(), 0.3);
  EXPECT_GE(SampledMinDistance(robot_path, CvHuman(human_start, human_velocity, 1.0, 40)), 0.5 - 1e-9);
}

TEST(SamplingMpcPlannerTest, ClosedLoopCorridorStaysBetweenTheWallsAndClearOfHumans) {
  auto planner = MakePlanner(*env::BuiltinPlannerParams("corridor"));
  PlanningProblem problem = FreeProblem(Vec2(2.5, 0), Vec2(2.5, 8));
  problem.obstacles.polygons = {Rectangle(0, -1, 1, 9), Rectangle(3, -1, 4, 9)};
  const PredictedHuman h1 = CvHuman(Vec2(2.0, 8.0), Vec2(0, -0.8), 1.0, 40);
  const PredictedHuman h2 = CvHuman(Vec2(2.5, 1.0), Vec2(0, 0.5), 1.0, 40);
  Path2 robot_path = {problem.robot.position};
  int steps = 0;
  for (; steps < 30 && (problem.robot.position - problem.goal).norm() > 0.3; ++steps) {
    problem.humans.clear();
    for (const PredictedHuman* h : {&h1, &h2}) {
      PredictedHuman now = *h;
      now.path.erase(now.path.begin(), now.path.begin() + steps);  // knot 0 = now
      problem.humans.push_back(now);
    }
    const Plan plan = MustPlan(*planner, problem);
    ASSERT_FALSE(plan.trajectory.empty());
    problem.robot.position += plan.velocity * problem.dt;
    robot_path.push_back(problem.robot.position);
  }
  EXPECT_LE((problem.robot.position - problem.goal).norm(), 0.3) << "after " << steps << " steps";
  EXPECT_GE(SampledMinClearance(problem.obstacles, robot_path), problem.robot_radius - 1e-9);
  EXPECT_GE(SampledMinDistance(robot_path, h1), 0.5 - 1e-9);
  EXPECT_GE(SampledMinDistance(robot_path, h2), 0.5 - 1e-9);
}

TEST(SamplingMpcPlannerTest, RejectsBadProblemsNamingTheField) {
  auto planner = MakePlanner();
  const PlanningProblem good = CorridorProblem();
  ASSERT_TRUE(planner->PlanStep(good).ok());
  struct Case {
    const char* field;
    void (*mutate)(PlanningProblem&);
  };
  const Case cases[] = {
      {"problem.robot.position", [](PlanningProblem& p) { p.robot.position.x() = kNaN; }},
      {"problem.robot.velocity", [](PlanningProblem& p) { p.robot.velocity.y() = kInf; }},
      {"problem.goal", [](PlanningProblem& p) { p.goal.y() = kNaN; }},
      {"problem.robot_radius", [](PlanningProblem& p) { p.robot_radius = -0.1; }},
      {"problem.max_speed", [](PlanningProblem& p) { p.max_speed = -1.0; }},
      {"problem.max_speed", [](PlanningProblem& p) { p.max_speed = kInf; }},
      {"problem.dt", [](PlanningProblem& p) { p.dt = 0.0; }},
      {"problem.dt", [](PlanningProblem& p) { p.dt = kNaN; }},
      {"problem.humans[1].path is empty", [](PlanningProblem& p) { p.humans[1].path.clear(); }},
      {"problem.humans[0].path[2]", [](PlanningProblem& p) { p.humans[0].path[2].x() = kNaN; }},
      {"problem.humans[1].radius", [](PlanningProblem& p) { p.humans[1].radius = -0.25; }},
      {"problem.obstacles.polygons[1]",
       [](PlanningProblem& p) { std::swap(p.obstacles.polygons[1].vertices[0], p.obstacles.polygons[1].vertices[2]); }},
      {"problem.obstacles.polygons[0]", [](PlanningProblem& p) { p.obstacles.polygons[0].vertices[3].x() = kInf; }},
      {"problem.obstacles.segments[0]",
       [](PlanningProblem& p) {
         p.obstacles.segments.push_back({Vec2(0, 0), Vec2(kNaN, 1)});
       }},
  };
  for (const Case& c : cases) {
    PlanningProblem bad = good;
    c.mutate(bad);
    absl::StatusOr<Plan> plan = planner->PlanStep(bad);
    ASSERT_FALSE(plan.ok()) << c.field;
    EXPECT_EQ(plan.status().code(), absl::StatusCode::kInvalidArgument) << c.field;
    EXPECT_NE(std::string(plan.status().message()).find(c.field), std::string::npos)
        << "want '" << c.field << "' in: " << plan.status().message();
  }
  Plan plan;
  EXPECT_EQ(planner->PlanStepInto(good, nullptr).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(planner->PlanStepInto(good, &plan).ok());
}

TEST(SamplingMpcPlannerTest, RejectsBadParamsNamingTheField) {
  struct Case {
    const char* field;
    void (*mutate)(SamplingMpcParams&);
  };
  const Case cases[] = {
      {"params.num_headings", [](SamplingMpcParams& p) { p.num_headings = 0; }},
      {"params.num_headings", [](SamplingMpcParams& p) { p.num_headings = 100000; }},
      {"params.speed_fractions:", [](SamplingMpcParams& p) { p.speed_fractions.clear(); }},
      {"params.speed_fractions[1]", [](SamplingMpcParams& p) { p.speed_fractions[1] = 1.5; }},
      {"params.speed_fractions[2]", [](SamplingMpcParams& p) { p.speed_fractions[2] = 0.0; }},
      {"params.speed_fractions[0]", [](SamplingMpcParams& p) { p.speed_fractions[0] = kNaN; }},
      {"params.rollout_steps", [](SamplingMpcParams& p) { p.rollout_steps = 0; }},
      {"params.goal_weight", [](SamplingMpcParams& p) { p.goal_weight = -1.0; }},
      {"params.social_weight", [](SamplingMpcParams& p) { p.social_weight = kNaN; }},
      {"params.wall_weight", [](SamplingMpcParams& p) { p.wall_weight = kInf; }},
      {"params.sigma_rear", [](SamplingMpcParams& p) { p.sigma_rear = 0.0; }},
      {"params.sigma_side", [](SamplingMpcParams& p) { p.sigma_side = -0.5; }},
      {"params.wall_margin", [](SamplingMpcParams& p) { p.wall_margin = 0.0; }},
      {"params.collision_distance", [](SamplingMpcParams& p) { p.collision_distance = -0.5; }},
      {"params.static_speed", [](SamplingMpcParams& p) { p.static_speed = kNaN; }},
  };
  for (const Case& c : cases) {
    SamplingMpcParams params;
    c.mutate(params);
    absl::StatusOr<std::unique_ptr<SamplingMpcPlanner>> planner = SamplingMpcPlanner::Create(params);
    ASSERT_FALSE(planner.ok()) << c.field;
    EXPECT_EQ(planner.status().code(), absl::StatusCode::kInvalidArgument) << c.field;
    EXPECT_NE(std::string(planner.status().message()).find(c.field), std::string::npos)
        << "want '" << c.field << "' in: " << planner.status().message();
  }
}

// The paper's planner per scenario, carried by the scenario files (env/scenarios/*.textproto).
TEST(SamplingMpcPlannerTest, PaperParamsPerScenario) {
  for (const char* name : {"exchange", "corridor"}) {
    absl::StatusOr<SamplingMpcParams> p = env::BuiltinPlannerParams(name);
    ASSERT_TRUE(p.ok()) << name;
    EXPECT_EQ(p->num_headings, 49);
    EXPECT_EQ(p->wall_weight, 1.0);
    EXPECT_EQ(p->rollout_steps, 6);
    EXPECT_EQ(p->goal_weight, 1.8);
    EXPECT_EQ(p->social_weight, 4.0);
  }
  absl::StatusOr<SamplingMpcParams> door = env::BuiltinPlannerParams("doorway");
  ASSERT_TRUE(door.ok());
  EXPECT_EQ(door->num_headings, 99);
  EXPECT_EQ(door->wall_weight, 4.0);
  EXPECT_TRUE(door->check_current_positions);
  EXPECT_EQ(MakePlanner(*door)->num_candidates(), 1 + 2 * 4 * 99);  // stop, straight and turning families
  const absl::Status none = env::BuiltinPlannerParams("nowhere").status();
  EXPECT_EQ(none.code(), absl::StatusCode::kNotFound);
  EXPECT_NE(none.message().find("'nowhere' (built-in: exchange, corridor, doorway)"), std::string::npos) << none;
}

TEST(SamplingMpcPlannerTest, DoorwayPlansNeverEnterTheSafetyKeepOutBox) {
  // The env's doorway safety layer holds the robot if its next point is in x ∈ [1.8, 3],
  // y ≤ 1.95; env::BuiltinPlannerParams("doorway") keeps every feasible first step out of it.
  const SamplingMpcParams params = *env::BuiltinPlannerParams("doorway");
  auto planner = MakePlanner(params);
  for (const Vec2& start : {Vec2(1.5, 1.5), Vec2(1.4, 2.0), Vec2(1.6, 1.2), Vec2(1.55, 2.2)}) {
    PlanningProblem problem = FreeProblem(start, Vec2(5, 1), 0.6);
    problem.obstacles.polygons = {Rectangle(2, 3.25, 3, 5), Rectangle(2, 0, 3, 1.75)};
    MustPlan(*planner, problem);
    for (const CandidateResult& c : planner->candidates()) {
      if (!c.feasible()) continue;
      const Vec2 next = start + c.velocity * problem.dt;
      EXPECT_FALSE(next.x() >= 1.8 && next.x() <= 3.0 && next.y() <= 1.95)
          << "from " << start.transpose() << " to " << next.transpose();
    }
  }
}

// A planner written against the interface alone: full speed at the goal, nothing else.
class GoStraightPlanner final : public Planner {
 public:
  std::string_view Kind() const override { return "go_straight"; }
  absl::StatusOr<Plan> PlanStep(const PlanningProblem& problem) override {
    if (absl::Status s = ValidatePlanningProblem(problem); !s.ok()) return s;
    Plan plan;
    const Vec2 d = problem.goal - problem.robot.position;
    plan.velocity =
        d.norm() > 0 ? Vec2(d.normalized() * std::min(problem.max_speed, d.norm() / problem.dt)) : Vec2(0, 0);
    plan.trajectory = {problem.robot.position, problem.robot.position + plan.velocity * problem.dt};
    plan.speed = plan.velocity.norm();
    return plan;
  }
};

TEST(PlannerInterfaceTest, AnotherPlannerPlugsInThroughTheDefaultPlanStepInto) {
  std::vector<std::unique_ptr<Planner>> planners;
  planners.push_back(std::make_unique<GoStraightPlanner>());
  planners.push_back(MakePlanner());
  for (const auto& planner : planners) {
    Plan plan;
    plan.trajectory.assign(50, Vec2(9, 9));  // stale content must be replaced
    ASSERT_TRUE(planner->PlanStepInto(FreeProblem(Vec2(0, 0), Vec2(0, 3)), &plan).ok()) << planner->Kind();
    EXPECT_NEAR((plan.velocity - Vec2(0, 1)).norm(), 0.0, 1e-12) << planner->Kind();
    EXPECT_EQ(plan.trajectory.front(), Vec2(0, 0)) << planner->Kind();
    EXPECT_NE(plan.trajectory.back(), Vec2(9, 9)) << planner->Kind();
    PlanningProblem bad = FreeProblem(Vec2(0, 0), Vec2(0, 3));
    bad.dt = -1;
    EXPECT_EQ(planner->PlanStepInto(bad, &plan).code(), absl::StatusCode::kInvalidArgument) << planner->Kind();
  }
}

// ---------------------------------------------------------------------------------------------
// Prediction → PlanningProblem

SceneSpec CorridorScene() {
  SceneSpec scene;
  scene.kinds = {AgentKind::kHuman, AgentKind::kHuman, AgentKind::kRobot};
  scene.goals = {Vec2(2, 0), Vec2(2.5, 7), Vec2(2.5, 8)};
  scene.radii = {0.2, 0.3, 0.25};
  scene.obstacles.polygons = {Rectangle(0, -1, 1, 9), Rectangle(3, -1, 4, 9)};
  scene.dt = 1.0;
  scene.horizon = 10;
  return scene;
}

Prediction CvPrediction(const SceneSpec& scene, const std::vector<AgentState>& agents) {
  Prediction prediction;
  for (const AgentState& a : agents) {
    Path2 path;
    for (int k = 0; k <= scene.horizon; ++k) path.push_back(a.position + (k * scene.dt) * a.velocity);
    prediction.trajectories.push_back(path);
  }
  return prediction;
}

TEST(PlanningProblemTest, BuiltFromAPredictionWithEveryOtherAgentAsAHuman) {
  const SceneSpec scene = CorridorScene();
  const std::vector<AgentState> agents = {
      {Vec2(2, 8), Vec2(0, -1)}, {Vec2(2.5, 1), Vec2(0, 0.5)}, {Vec2(2.5, 0), Vec2(0, 0.2)}};
  const Prediction prediction = CvPrediction(scene, agents);
  absl::StatusOr<PlanningProblem> problem = MakePlanningProblem(scene, prediction, 2, agents[2], 1.0);
  ASSERT_TRUE(problem.ok()) << problem.status();
  EXPECT_EQ(problem->robot.position, Vec2(2.5, 0));
  EXPECT_EQ(problem->robot.velocity, Vec2(0, 0.2));
  EXPECT_EQ(problem->goal, Vec2(2.5, 8));
  EXPECT_EQ(problem->robot_radius, 0.25);
  EXPECT_EQ(problem->max_speed, 1.0);
  EXPECT_EQ(problem->dt, 1.0);
  EXPECT_EQ(problem->obstacles.polygons.size(), 2u);
  ASSERT_EQ(problem->humans.size(), 2u);
  EXPECT_EQ(problem->humans[0].agent, 0);
  EXPECT_EQ(problem->humans[1].agent, 1);
  EXPECT_EQ(problem->humans[0].radius, 0.2);
  EXPECT_EQ(problem->humans[1].radius, 0.3);
  EXPECT_EQ(problem->humans[0].path, prediction.trajectories[0]);
  EXPECT_EQ(problem->humans[1].path, prediction.trajectories[1]);

  // Robot in the middle of the agent list.
  absl::StatusOr<PlanningProblem> middle = MakePlanningProblem(scene, prediction, 1, agents[1], 0.5);
  ASSERT_TRUE(middle.ok());
  ASSERT_EQ(middle->humans.size(), 2u);
  EXPECT_EQ(middle->humans[0].agent, 0);
  EXPECT_EQ(middle->humans[1].agent, 2);
  EXPECT_EQ(middle->goal, Vec2(2.5, 7));

  EXPECT_EQ(MakePlanningProblem(scene, prediction, 3, agents[2], 1.0).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(MakePlanningProblem(scene, prediction, 2, agents[2], -1.0).status().code(),
            absl::StatusCode::kInvalidArgument);
  Prediction short_prediction = prediction;
  short_prediction.trajectories.pop_back();
  absl::StatusOr<PlanningProblem> bad = MakePlanningProblem(scene, short_prediction, 2, agents[2], 1.0);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(std::string(bad.status().message()).find("prediction.trajectories"), std::string::npos);
  Prediction nan_prediction = prediction;
  nan_prediction.trajectories[1][4].y() = kNaN;
  EXPECT_EQ(MakePlanningProblem(scene, nan_prediction, 2, agents[2], 1.0).status().code(),
            absl::StatusCode::kInvalidArgument);
  AgentState nan_robot = agents[2];
  nan_robot.position.x() = kNaN;
  EXPECT_EQ(MakePlanningProblem(scene, prediction, 2, nan_robot, 1.0).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(PlanningProblemTest, NoAllocationAfterWarmUp) {
  const SceneSpec scene = CorridorScene();
  std::vector<AgentState> agents = {
      {Vec2(2, 8), Vec2(0, -1)}, {Vec2(2.5, 1), Vec2(0, 0.5)}, {Vec2(2.5, 0), Vec2(0, 0.2)}};
  std::vector<Prediction> predictions;
  for (int step = 0; step < 8; ++step) {
    for (AgentState& a : agents) a.position += a.velocity;
    predictions.push_back(CvPrediction(scene, agents));
  }
  auto planner = MakePlanner(*env::BuiltinPlannerParams("corridor"));
  PlanningProblem problem;
  Plan plan;
  ASSERT_TRUE(FillPlanningProblem(scene, predictions[0], 2, agents[2], 1.0, &problem).ok());
  ASSERT_TRUE(planner->PlanStepInto(problem, &plan).ok());
  const long before = testing::Allocations();
  bool ok = true;
  for (int step = 1; step < 8; ++step) {
    AgentState robot{predictions[step].trajectories[2][0], Vec2(0, 0.2)};
    ok &= FillPlanningProblem(scene, predictions[step], 2, robot, 1.0, &problem).ok();
    ok &= planner->PlanStepInto(problem, &plan).ok();
  }
  const long allocations = testing::Allocations() - before;
  EXPECT_TRUE(ok);
  EXPECT_EQ(allocations, 0);
}

// The episode ends at the goal: knots after the first one within goal_tolerance cost nothing.
// Without that, a robot 0.6 m short of its goal could prefer standing still to arriving 1.4 m
// from a human waiting beside the goal (the knots at the goal kept paying social cost).
TEST(SamplingMpcPlannerTest, KnotsAfterArrivingCostNothing) {
  PlanningProblem problem = FreeProblem(Vec2(2.4, 8.63), Vec2(2.5, 8.0));
  problem.humans = {CvHuman(Vec2(2.5, 6.6), Vec2(0, 0))};
  auto planner = MakePlanner();
  const Plan plan = MustPlan(*planner, problem);
  // Candidate 1 (straight at the goal, full speed) is at the goal from knot 1 on.
  const double g1 = std::exp(-(Vec2(2.5, 8.0) - Vec2(2.5, 6.6)).squaredNorm() / 2.0);  // σ_static = 1
  EXPECT_NEAR(planner->candidates()[1].cost.social, 4.0 * g1 * g1, 1e-12) << "only knot 1 is costed";
  EXPECT_GT(plan.speed, 0.0);
  EXPECT_LE((plan.trajectory[1] - problem.goal).norm(), 0.3) << "arrives in one step";
  SamplingMpcParams every_knot;
  every_knot.goal_tolerance = 0.0;
  auto old_rule = MakePlanner(every_knot);
  MustPlan(*old_rule, problem);
  EXPECT_NEAR(old_rule->candidates()[1].cost.social, 4.0 * 36.0 * g1 * g1, 1e-12) << "all six knots at the goal";
}

// Goal progress is measured along the shortest path around walls. Below the doorway (solid
// bounds at y = 0 and y = 5, as in the scenario), moving up towards the door shortens the route,
// which straight-line progress undervalues for a goal behind the lower wall block.
TEST(SamplingMpcPlannerTest, GoalProgressFollowsTheRouteThroughTheDoor) {
  PlanningProblem problem = FreeProblem(Vec2(1.39, 1.23), Vec2(5.0, 1.0));
  problem.max_speed = 0.6;
  problem.obstacles.polygons = {Rectangle(2, 3.25, 3, 5), Rectangle(2, 0, 3, 1.75)};
  problem.obstacles.segments = {{Vec2(-1, 0), Vec2(6, 0)}, {Vec2(-1, 5), Vec2(6, 5)}};
  const SamplingMpcParams routed = env::BuiltinPlannerParams("doorway").value();
  auto planner = MakePlanner(routed);
  const Plan plan = MustPlan(*planner, problem);
  const ShortestPathField route(problem.obstacles, problem.goal, problem.robot_radius + routed.wall_margin);
  EXPECT_LT(route.At(plan.trajectory[1]).distance, route.At(problem.robot.position).distance)
      << "progress along the route";
  EXPECT_GT(plan.velocity.y(), 0.0) << "heads up towards the door";
  SamplingMpcParams straight = routed;
  straight.route_around_obstacles = false;
  auto straight_line = MakePlanner(straight);
  const Plan naive = MustPlan(*straight_line, problem);
  const double d0 = route.At(problem.robot.position).distance;
  EXPECT_GT(d0 - route.At(plan.trajectory[1]).distance, 2.0 * (d0 - route.At(naive.trajectory[1]).distance))
      << "routing makes more than twice the progress along the way through the door";
}

// Behind a human standing in the paper's 2 m corridor, no straight rollout passes the human and
// still makes progress without touching a wall; a candidate that sidesteps for two knots and
// then heads for the goal does.
TEST(SamplingMpcPlannerTest, SidestepsAHumanStandingInTheCorridor) {
  PlanningProblem problem = FreeProblem(Vec2(2.29, 5.86), Vec2(2.5, 8.0));
  problem.obstacles.polygons = {Rectangle(0, -1, 1, 9), Rectangle(3, -1, 4, 9)};
  problem.humans = {CvHuman(Vec2(2.5, 6.6), Vec2(0, 0))};
  auto planner = MakePlanner(env::BuiltinPlannerParams("corridor").value());
  const Plan plan = MustPlan(*planner, problem);
  EXPECT_GT(plan.speed, 0.0);
  EXPECT_LT(plan.velocity.x(), 0.0) << "passes on the free (left) side";
  int best = -1;
  for (int c = 0; c < planner->num_candidates(); ++c) {
    if (planner->candidates()[c].feasible() &&
        (best < 0 || planner->candidates()[c].cost.total() < planner->candidates()[best].cost.total())) {
      best = c;
    }
  }
  EXPECT_TRUE(planner->candidates()[best].turns);
  SamplingMpcParams straight = env::BuiltinPlannerParams("corridor").value();
  straight.turn_after = 0;
  auto straight_only = MakePlanner(straight);
  const Plan crawl = MustPlan(*straight_only, problem);
  EXPECT_LT((plan.trajectory.back() - problem.goal).norm() + 1.0, (crawl.trajectory.back() - problem.goal).norm())
      << "the sidestep plans to get past the human; straight rollouts only crawl";
}

}  // namespace
}  // namespace atom
