#include "atom/metrics.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "atom/geometry.h"

namespace atom {

double Detour(const Path2& robot, const Vec2& start, const Vec2& goal) {
  if (robot.size() < 2) return 0.0;
  const Segment segment{start, goal};
  double sum = 0.0;
  for (size_t k = 1; k < robot.size(); ++k) sum += (robot[k] - ClosestPointOnSegment(segment, robot[k])).norm();
  return sum / static_cast<double>(robot.size() - 1);
}

double MinDistance(const Path2& a, const Path2& b) {
  double best = std::numeric_limits<double>::infinity();
  const size_t n = std::min(a.size(), b.size());
  for (size_t k = 0; k < n; ++k) best = std::min(best, (a[k] - b[k]).norm());
  return best;
}

int CountCollisions(const Path2& a, const Path2& b, double collision_distance) {
  int count = 0;
  bool was = false;
  const size_t n = std::min(a.size(), b.size());
  for (size_t k = 0; k < n; ++k) {
    const bool now = (a[k] - b[k]).norm() < collision_distance;
    if (now && !was) ++count;
    was = now;
  }
  return count;
}

TimeToGoal ComputeTimeToGoal(const Path2& robot, const Vec2& goal, double goal_tolerance, double dt) {
  TimeToGoal out;
  for (size_t k = 0; k < robot.size(); ++k) {
    if ((robot[k] - goal).norm() <= goal_tolerance) {
      out.step = static_cast<int>(k);
      out.seconds = k * dt;
      out.reached = true;
      return out;
    }
  }
  out.step = robot.empty() ? 0 : static_cast<int>(robot.size() - 1);
  out.seconds = out.step * dt;
  return out;
}

void DisplacementAccumulator::Add(const PredictedPath& prediction, const Path2& actual) {
  const int n = prediction.step;
  if (n < 0) return;
  double sum = 0.0;
  double last = 0.0;
  int count = 0;
  for (size_t k = 1; k < prediction.knots.size(); ++k) {
    const size_t t = static_cast<size_t>(n) + k;
    if (t >= actual.size()) break;
    last = (prediction.knots[k] - actual[t]).norm();
    sum += last;
    ++count;
  }
  if (count == 0) return;
  ade_sum_ += sum / count;
  fde_sum_ += last;
  ++predictions_;
  points_ += count;
}

DisplacementError DisplacementAccumulator::Result() const {
  DisplacementError out;
  out.num_predictions = predictions_;
  out.num_points = points_;
  if (predictions_ > 0) {
    out.ade = ade_sum_ / predictions_;
    out.fde = fde_sum_ / predictions_;
  }
  return out;
}

DisplacementError PredictionError(absl::Span<const PredictedPath> predictions, const Path2& actual) {
  DisplacementAccumulator acc;
  for (const PredictedPath& p : predictions) acc.Add(p, actual);
  return acc.Result();
}

DisplacementError PredictionError(absl::Span<const Prediction> predictions, int agent, const Path2& actual) {
  DisplacementAccumulator acc;
  PredictedPath path;
  for (const Prediction& p : predictions) {
    if (agent < 0 || agent >= static_cast<int>(p.trajectories.size())) continue;
    path.step = p.step;
    path.knots = p.trajectories[agent];
    acc.Add(path, actual);
  }
  return acc.Result();
}

absl::StatusOr<RoundMetrics> ComputeRoundMetrics(const RoundRecord& record, const MetricsParams& params) {
  const int n = static_cast<int>(record.kinds.size());
  if (static_cast<int>(record.positions.size()) != n) {
    return absl::InvalidArgumentError(
        absl::StrCat("round record: ", n, " agent kinds but ", record.positions.size(), " paths"));
  }
  if (!(params.dt > 0.0 && std::isfinite(params.dt))) return absl::InvalidArgumentError("metrics: dt must be > 0");
  int robot = -1;
  for (int i = 0; i < n; ++i) {
    if (record.kinds[i] != AgentKind::kRobot) continue;
    if (robot >= 0) return absl::InvalidArgumentError("round record: more than one robot");
    robot = i;
  }
  if (robot < 0) return absl::InvalidArgumentError("round record: no robot");
  const Path2& r = record.positions[robot];
  if (r.empty()) return absl::InvalidArgumentError("round record: the robot's path is empty");
  for (int i = 0; i < n; ++i) {
    if (record.positions[i].size() != r.size()) {
      return absl::InvalidArgumentError(absl::StrCat("round record: path of agent ", i, " has ",
                                                     record.positions[i].size(), " knots, the robot's ", r.size()));
    }
  }
  for (const Prediction& p : record.predictions) {
    if (static_cast<int>(p.trajectories.size()) != n) {
      return absl::InvalidArgumentError(absl::StrCat("round record: prediction at step ", p.step, " has ",
                                                     p.trajectories.size(), " trajectories for ", n, " agents"));
    }
  }

  RoundMetrics m;
  m.steps = static_cast<int>(r.size()) - 1;
  m.detour = Detour(r, r.front(), record.robot_goal);
  m.min_distance.assign(n, std::numeric_limits<double>::infinity());
  DisplacementAccumulator human_acc;
  for (int i = 0; i < n; ++i) {
    if (i == robot) continue;
    m.min_distance[i] = MinDistance(r, record.positions[i]);
    m.min_distance_any = std::min(m.min_distance_any, m.min_distance[i]);
    m.collisions += CountCollisions(r, record.positions[i], params.collision_distance);
    PredictedPath path;
    for (const Prediction& p : record.predictions) {
      path.step = p.step;
      path.knots = p.trajectories[i];
      human_acc.Add(path, record.positions[i]);
    }
  }
  m.time_to_goal = ComputeTimeToGoal(r, record.robot_goal, params.goal_tolerance, params.dt);
  m.human_error = human_acc.Result();
  m.belief_error = PredictionError(record.predictions, robot, r);
  return m;
}

}  // namespace atom
