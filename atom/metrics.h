// Per-round metrics of docs/design.md ("Metrics"), as pure functions over recorded trajectories.
//
// Conventions: a round has knots k = 0..K (K = number of control steps); path[k] is a
// position at time k·dt, path[0] the start. All distances are between agent centres (m).
//
//   detour        (1/K)·Σ_{k=1..K} dist(r_k, segment[r_start, r_goal])     (0 if K = 0)
//   min distance  min_k |r_k − h_k| per human, over the knots both paths have
//   collisions    number of times a robot–human pair *enters* |r_k − h_k| < collision_distance
//                 (a knot closer than it, whose previous knot was not — or k = 0), summed over
//                 humans. The Env records the same at Box2D-substep resolution (env/env.h),
//                 which can only find more; atom-bench reports the Env's count.
//   time to goal  k*·dt for the first knot k* with |r_k − g| ≤ goal_tolerance; if none, K·dt
//                 (the round's duration) and reached = false
//   ADE / FDE     a prediction made at knot n, knots[k] = predicted position at n + k
//                 (k = 0..H, knot 0 is "now"), is compared at k = 1..H where n + k ≤ K (only
//                 where ground truth exists in the round). Its ADE is the mean error over
//                 those k, its FDE the error at the largest such k; predictions without any
//                 such k are skipped. The round's ADE/FDE are the means over predictions
//                 (pooled over humans); NaN with num_predictions = 0 if there are none.
//   belief ADE    the same for the human-predicted robot trajectory vs the robot's path.
#pragma once

#include <limits>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "atom/predictor.h"
#include "atom/types.h"

namespace atom {

double Detour(const Path2& robot, const Vec2& start, const Vec2& goal);
// +inf if the paths share no knot.
double MinDistance(const Path2& a, const Path2& b);
int CountCollisions(const Path2& a, const Path2& b, double collision_distance);

struct TimeToGoal {
  double seconds = 0.0;
  int step = 0;  // k* (or K on timeout)
  bool reached = false;
};
TimeToGoal ComputeTimeToGoal(const Path2& robot, const Vec2& goal, double goal_tolerance, double dt);

struct DisplacementError {
  double ade = std::numeric_limits<double>::quiet_NaN();
  double fde = std::numeric_limits<double>::quiet_NaN();
  int num_predictions = 0;  // predictions that had ground truth
  int num_points = 0;       // compared knots in total
  bool valid() const { return num_predictions > 0; }
};

// One predicted trajectory of one agent: knots[k] at knot step + k.
struct PredictedPath {
  int step = 0;
  Path2 knots;
};

// Accumulates ADE/FDE over any number of (prediction, ground truth) pairs.
class DisplacementAccumulator {
 public:
  void Add(const PredictedPath& prediction, const Path2& actual);
  DisplacementError Result() const;

 private:
  double ade_sum_ = 0.0;
  double fde_sum_ = 0.0;
  int predictions_ = 0;
  int points_ = 0;
};

DisplacementError PredictionError(absl::Span<const PredictedPath> predictions, const Path2& actual);
// From the predictor interface: agent `agent`'s entry of every Prediction (Prediction::step is
// the knot it was made at; trajectories[agent][k] at step + k).
DisplacementError PredictionError(absl::Span<const Prediction> predictions, int agent, const Path2& actual);

struct MetricsParams {
  double dt = 1.0;
  double goal_tolerance = 0.3;
  double collision_distance = 0.5;
};

// Everything recorded in one round.
struct RoundRecord {
  std::vector<AgentKind> kinds;  // per agent; exactly one robot
  std::vector<Path2> positions;  // positions[i][k], k = 0..K, the same length for all agents
  Vec2 robot_goal = Vec2::Zero();
  std::vector<Prediction> predictions;  // optional, one per knot it was made at
};

struct RoundMetrics {
  int steps = 0;  // K
  double detour = 0.0;
  std::vector<double> min_distance;  // per agent: robot–agent minimum (+inf for the robot)
  double min_distance_any = std::numeric_limits<double>::infinity();  // over humans
  int collisions = 0;
  TimeToGoal time_to_goal;
  DisplacementError human_error;   // ADE/FDE pooled over humans
  DisplacementError belief_error;  // belief ADE/FDE (robot entry of the predictions)
};

// InvalidArgument for inconsistent records (sizes, no or several robots, empty paths,
// non-positive dt, prediction trajectories of the wrong agent count).
absl::StatusOr<RoundMetrics> ComputeRoundMetrics(const RoundRecord& record, const MetricsParams& params);

}  // namespace atom
