// Open-loop evaluation of a Predictor on recorded pedestrians: the standard ETH/UCY ADE/FDE
// over the benchmark windows of pedestrian_data.h.
//
// Per window (or per target sub-scene, see "Agent cap"), with n_o = obs_len, n_p = pred_len and
// positions[k] the person in the window's frame k:
//   SceneSpec: one kHuman agent per counted person (no robot), goals from the goal source,
//     radii = EvalOptions::radius, no obstacles, dt = 0.4 s, horizon = n_p.
//   A fresh predictor from the factory (told the TaskObservation of the task's people: the
//     roughness of their observed tracks), then Observe(x_k) for k = 0..n_o−1 (the predictor sees
//     every observed frame, so AToM can update θ over them) with time = k·dt and
//       position_k = positions[k],
//       velocity_k = (positions[k] − positions[k−1]) / dt           for k ≥ 1,
//       velocity_0 = (positions[1] − positions[0]) / dt  (FirstVelocity::kNextDifference, the
//                    default: position 1 is observed data too, and a zero first velocity would
//                    look like a sudden start to a filter) or 0 (kZero).
//   Only the prediction returned by the last Observe (k = n_o−1) is scored, knot j against
//   frame n_o−1+j (knot 0 = the observed position):
//     e_j = |trajectories[i][j] − positions[n_o−1+j]|,  j = 1..n_p;   ADE = mean_j e_j,  FDE = e_{n_p}.
//   Scene ADE/FDE = means over its (window, person) samples. The mean row is the unweighted
//   mean of the scene values (the literature's "AVG"), with windows and samples summed.
//
// Neighbours are the other *counted* people of the window: people present in only part of the
// window are dropped, as in SGAN (pedestrian_data.h).
//
// No leakage. The predictor is given positions[0..n_o−1] and nothing later — neither in an
// observation, nor in the TaskObservation, nor in a goal:
//   none      → the last observed position (a "no information" goal: CV ignores goals; do not
//               run goal-seeking predictors with it);
//   heading   → p + heading_distance·v/|v| with p, v the last observed position and velocity;
//               p itself if |v| < standing_speed (a person standing still);
//   track_end → (oracle, like the true goals the paper fed MemoNet) the person's last position
//               in the whole file, WindowPerson::track_end, which lies after the window; when
//               the track ends with the window that position is the final ground truth, so the
//               heading goal is used instead and the sample is counted in goal_fallbacks.
//
// Agent cap. ValidateScene allows kMaxSceneAgents (64) agents, a joint game kMaxAgents (16), and
// UNIV windows have up to 57 people (a joint game's solve grows fast with N; AToM's local games,
// AtomPredictorParams::local_game_neighbours, take whole windows). A window with n ≤ max_agents people is one scene,
// every person scored; with n > max_agents every person is predicted in its own sub-scene — itself as agent 0 plus its
// max_agents−1 nearest other counted people at the last observed frame (ties: lower ped id) — and only agent 0 is
// scored. Predictors without interactions (CV) give identical numbers either way.
//
// Parallelism and determinism. Tasks (a window, or one target of a window) run on num_threads
// std::threads pulling from a shared counter; each task writes only its own result slots, and
// the slots are summed in window/person order after the join, so every number is bit-identical
// for any thread count. The factory is called concurrently and must be thread-safe; each
// predictor is used by one thread only. On errors, the one of the lowest task is returned.
//
// Subsampling. max_windows_per_scene = M > 0 evaluates, of a scene's N windows, those with
// index floor((2i+1)·N / (2M)), i = 0..M−1 (evenly spaced, deterministic); rows report the
// evaluated and the available counts.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "atom/predictor.h"
#include "atom/types.h"
#include "clients/dataset/pedestrian_data.h"

namespace atom::dataset {

enum class GoalSource { kNone, kHeading, kTrackEnd };

// "none", "heading", "track_end".
std::string_view GoalSourceName(GoalSource source);
absl::StatusOr<GoalSource> ParseGoalSource(std::string_view name);

enum class FirstVelocity { kNextDifference, kZero };

struct GoalParams {
  double heading_distance = 10.0;  // m ahead along the last observed velocity
  double standing_speed = 0.1;     // m/s; below it the person is taken as standing
};

// The `heading` goal from observed positions only (at least two), as described above.
Vec2 HeadingGoal(absl::Span<const Vec2> observed, double dt, const GoalParams& params = {});

// What a predictor factory is told of a task besides its SceneSpec; observed data only.
struct TaskObservation {
  // How rough the task's observed tracks are: TrackRoughness over its people (m; NaN if
  // nobody walks). ETH/UCY's two sources differ about threefold (medians over the walkers of
  // the test sets: ETH 0.14 m, HOTEL 0.09 m; UNIV 0.045 m, ZARA1 0.033 m, ZARA2 0.038 m).
  double track_roughness = std::numeric_limits<double>::quiet_NaN();
};

// The median, over the tracks whose mean observed speed is at least `walking_speed`, of each
// track's RMS second difference sqrt(mean_k ‖p_k − 2p_{k−1} + p_{k−2}‖²), k = 2..n−1, over its
// observed positions p_0..p_{n−1} (m; the upper median for an even count). It measures
// the annotation noise plus the real changes of velocity. NaN if no track walks or has fewer than
// 3 positions.
double TrackRoughness(absl::Span<const absl::Span<const Vec2>> observed, double dt, double walking_speed = 0.3);

using PredictorFactory =
    std::function<absl::StatusOr<std::unique_ptr<Predictor>>(const SceneSpec&, const TaskObservation&)>;

struct EvalOptions {
  GoalSource goal = GoalSource::kNone;
  std::string predictor;  // label of the rows; empty: Kind() of the predictors
  WindowSpec window;      // obs_len / pred_len of the windows (must match how they were cut)
  double dt = 0.4;        // s per step; the benchmark's value for every scene (ETH caveat: README)
  double radius = 0.25;   // m, SceneSpec::radii of every person
  GoalParams goal_params;
  FirstVelocity first_velocity = FirstVelocity::kNextDifference;
  int max_agents = kMaxAgents;    // agents per predictor scene, 1..kMaxSceneAgents
  int max_windows_per_scene = 0;  // 0: all
  int num_threads = 0;            // 0: std::thread::hardware_concurrency()
  // Called after each task with (samples done, samples in total) of the scene being evaluated;
  // calls are serialised, but come from the worker threads.
  std::function<void(std::int64_t, std::int64_t)> progress;
};

// One row of dataset_metrics.csv, plus what the CSV leaves out.
struct SceneMetrics {
  std::string scene;
  std::string predictor;
  std::string goal;
  int windows = 0;           // evaluated
  std::int64_t samples = 0;  // evaluated (window, person) pairs
  double ade = 0.0;          // m
  double fde = 0.0;          // m
  int windows_total = 0;     // available before subsampling
  std::int64_t samples_total = 0;
  std::int64_t goal_fallbacks = 0;  // track_end samples that got the heading goal
  std::int64_t predictor_runs = 0;  // predictors created (windows + sub-scenes)
  double wall_time_s = 0.0;         // not deterministic; not in the CSV
};

// The window indices max_windows_per_scene selects (all of 0..n−1 if max ≤ 0 or max ≥ n).
std::vector<int> SubsampleWindows(int n, int max);

// InvalidArgument for bad options (dt, radius, max_agents, window spec, goal parameters) or
// windows that do not fit the window spec; otherwise the factory's or a predictor's error
// (with the scene, window and frame ids), or InvalidArgument for a malformed prediction.
absl::StatusOr<SceneMetrics> EvaluateScene(const SceneWindows& scene, const PredictorFactory& factory,
                                           const EvalOptions& options);

// One row per scene, in order, then the mean row (scene "mean") if there is any scene.
absl::StatusOr<std::vector<SceneMetrics>> EvaluateWindows(absl::Span<const SceneWindows> scenes,
                                                          const PredictorFactory& factory, const EvalOptions& options);

// The mean row over per-scene rows (rows named "mean" are ignored).
SceneMetrics MeanRow(absl::Span<const SceneMetrics> rows);

// dataset_metrics.csv: header `scene,predictor,goal,windows,samples,ade,fde`, one line per row,
// ade/fde with 6 decimals, "\n" line ends; fields with a comma, quote or newline are quoted.
std::string DatasetMetricsCsv(absl::Span<const SceneMetrics> rows);
// Writes DatasetMetricsCsv(rows) to path atomically (a temporary file beside it, then rename);
// creates the parent directory if needed.
absl::Status WriteDatasetMetricsCsv(const std::string& path, absl::Span<const SceneMetrics> rows);

}  // namespace atom::dataset
