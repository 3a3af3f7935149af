#include "clients/dataset/dataset_eval.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <numeric>
#include <system_error>
#include <thread>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace atom::dataset {
namespace {

// One predictor run: a whole window (target < 0, every person scored) or one target's sub-scene.
struct Task {
  int window = 0;  // index into the evaluated windows
  int target = -1;
};

// Per-person results of one window; each slot is written by exactly one task.
struct WindowResult {
  std::vector<double> ade;
  std::vector<double> fde;
  std::vector<char> fallback;
};

absl::Status ValidateOptions(const EvalOptions& o) {
  if (absl::Status s = ValidateWindowSpec(o.window); !s.ok()) return s;
  if (!(o.dt > 0.0 && std::isfinite(o.dt))) return absl::InvalidArgumentError("options.dt must be finite and > 0");
  if (!(o.radius >= 0.0 && std::isfinite(o.radius))) {
    return absl::InvalidArgumentError("options.radius must be finite and >= 0");
  }
  if (o.max_agents < 1 || o.max_agents > kMaxSceneAgents) {
    return absl::InvalidArgumentError(
        absl::StrCat("options.max_agents: ", o.max_agents, ", need 1..", kMaxSceneAgents));
  }
  if (!(o.goal_params.heading_distance >= 0.0 && std::isfinite(o.goal_params.heading_distance))) {
    return absl::InvalidArgumentError("options.goal_params.heading_distance must be finite and >= 0");
  }
  if (!(o.goal_params.standing_speed >= 0.0 && std::isfinite(o.goal_params.standing_speed))) {
    return absl::InvalidArgumentError("options.goal_params.standing_speed must be finite and >= 0");
  }
  if (o.num_threads < 0) return absl::InvalidArgumentError("options.num_threads must be >= 0");
  return absl::OkStatus();
}

std::string Describe(const std::string& scene, int index, const Window& w) {
  return absl::StrCat("scene ", scene, ", window ", index, " (", w.source, ", frames ", w.first_frame_id, "..",
                      w.last_frame_id, ")");
}

// The goal of person p; *fallback set when track_end had to give way to heading.
Vec2 GoalOf(const WindowPerson& p, const EvalOptions& o, bool* fallback) {
  const absl::Span<const Vec2> observed(p.positions.data(), o.window.obs_len);
  *fallback = false;
  switch (o.goal) {
    case GoalSource::kNone:
      return observed.back();
    case GoalSource::kHeading:
      return HeadingGoal(observed, o.dt, o.goal_params);
    case GoalSource::kTrackEnd:
      if (p.track_end.has_value()) return *p.track_end;
      *fallback = true;
      return HeadingGoal(observed, o.dt, o.goal_params);
  }
  return observed.back();
}

// The people of task t (indices into the window's people): all of them, or the target first
// and then its nearest neighbours.
std::vector<int> Members(const Window& w, const Task& t, const EvalOptions& o) {
  const int n = static_cast<int>(w.people.size());
  std::vector<int> members(n);
  std::iota(members.begin(), members.end(), 0);
  if (t.target < 0) return members;
  const int last = o.window.obs_len - 1;
  const Vec2 centre = w.people[t.target].positions[last];
  members.erase(members.begin() + t.target);
  std::vector<double> dist(n);
  for (int i = 0; i < n; ++i) dist[i] = (w.people[i].positions[last] - centre).norm();
  // People are in ped id order, so index order breaks distance ties by ped id.
  std::stable_sort(members.begin(), members.end(), [&](int a, int b) { return dist[a] < dist[b]; });
  members.resize(o.max_agents - 1);
  members.insert(members.begin(), t.target);
  return members;
}

// Runs one task and writes its samples into *result. *kind gets the predictor's Kind().
absl::Status RunTask(const std::string& scene_name, int window_index, const Window& w, const Task& task,
                     const PredictorFactory& factory, const EvalOptions& o, WindowResult* result, std::string* kind) {
  const int n_o = o.window.obs_len;
  const int n_p = o.window.pred_len;
  const std::vector<int> members = Members(w, task, o);
  const int n = static_cast<int>(members.size());

  SceneSpec spec;
  spec.kinds.assign(n, AgentKind::kHuman);
  spec.radii.assign(n, o.radius);
  spec.dt = o.dt;
  spec.horizon = n_p;
  std::vector<char> fallback(n, 0);
  for (int a = 0; a < n; ++a) {
    bool fb = false;
    spec.goals.push_back(GoalOf(w.people[members[a]], o, &fb));
    fallback[a] = fb;
  }
  auto context = [&](absl::string_view what, const absl::Status& s) {
    std::string target = task.target < 0 ? std::string() : absl::StrCat(", target ped ", w.people[task.target].ped_id);
    return absl::Status(s.code(), absl::StrCat(Describe(scene_name, window_index, w), target, ": ", std::string(what),
                                               ": ", s.message()));
  };

  std::vector<absl::Span<const Vec2>> observed(n);
  for (int a = 0; a < n; ++a) observed[a] = absl::MakeConstSpan(w.people[members[a]].positions).first(n_o);
  const TaskObservation seen{.track_roughness = TrackRoughness(observed, o.dt)};
  absl::StatusOr<std::unique_ptr<Predictor>> predictor = factory(spec, seen);
  if (!predictor.ok()) return context("creating the predictor", predictor.status());
  if (*predictor == nullptr) {
    return absl::InternalError(absl::StrCat(Describe(scene_name, window_index, w), ": the factory returned null"));
  }
  *kind = std::string((*predictor)->Kind());

  JointObservation obs;
  obs.agents.resize(n);
  absl::StatusOr<Prediction> prediction;
  for (int k = 0; k < n_o; ++k) {
    obs.time = k * o.dt;
    for (int a = 0; a < n; ++a) {
      const std::vector<Vec2>& p = w.people[members[a]].positions;
      obs.agents[a].position = p[k];
      if (k > 0) {
        obs.agents[a].velocity = (p[k] - p[k - 1]) / o.dt;
      } else {
        obs.agents[a].velocity = o.first_velocity == FirstVelocity::kZero ? Vec2::Zero() : Vec2((p[1] - p[0]) / o.dt);
      }
    }
    prediction = (*predictor)->Observe(obs);
    if (!prediction.ok()) return context(absl::StrCat("observation ", k), prediction.status());
  }

  const int scored = task.target < 0 ? n : 1;
  if (static_cast<int>(prediction->trajectories.size()) != n) {
    return context("prediction", absl::InvalidArgumentError(absl::StrCat(prediction->trajectories.size(),
                                                                         " trajectories for ", n, " agents")));
  }
  for (int a = 0; a < scored; ++a) {
    const Path2& path = prediction->trajectories[a];
    if (static_cast<int>(path.size()) < n_p + 1) {
      return context("prediction", absl::InvalidArgumentError(
                                       absl::StrCat("agent ", a, " has ", path.size(), " knots, need ", n_p + 1)));
    }
    const std::vector<Vec2>& truth = w.people[members[a]].positions;
    double sum = 0.0;
    double final_error = 0.0;
    for (int j = 1; j <= n_p; ++j) {
      const double e = (path[j] - truth[n_o - 1 + j]).norm();
      sum += e;
      final_error = e;
    }
    if (!std::isfinite(sum)) {
      return context("prediction", absl::InvalidArgumentError(absl::StrCat("agent ", a, " has non-finite knots")));
    }
    result->ade[members[a]] = sum / n_p;
    result->fde[members[a]] = final_error;
    result->fallback[members[a]] = fallback[a];
  }
  return absl::OkStatus();
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

}  // namespace

std::string_view GoalSourceName(GoalSource source) {
  switch (source) {
    case GoalSource::kNone:
      return "none";
    case GoalSource::kHeading:
      return "heading";
    case GoalSource::kTrackEnd:
      return "track_end";
  }
  return "none";
}

absl::StatusOr<GoalSource> ParseGoalSource(std::string_view name) {
  for (GoalSource s : {GoalSource::kNone, GoalSource::kHeading, GoalSource::kTrackEnd}) {
    if (name == GoalSourceName(s)) return s;
  }
  return absl::InvalidArgumentError(
      absl::StrCat("unknown goal source '", std::string(name), "' (available: none, heading, track_end)"));
}

Vec2 HeadingGoal(absl::Span<const Vec2> observed, double dt, const GoalParams& params) {
  if (observed.size() < 2) return observed.empty() ? Vec2::Zero() : observed.back();
  const Vec2& p = observed[observed.size() - 1];
  const Vec2 v = (p - observed[observed.size() - 2]) / dt;
  const double speed = v.norm();
  if (!(speed >= params.standing_speed) || speed == 0.0) return p;
  return p + params.heading_distance * (v / speed);
}

double TrackRoughness(absl::Span<const absl::Span<const Vec2>> observed, double dt, double walking_speed) {
  std::vector<double> rough;
  for (absl::Span<const Vec2> p : observed) {
    const int n = static_cast<int>(p.size());
    if (n < 3) continue;
    double path = 0.0, sum = 0.0;
    for (int k = 1; k < n; ++k) path += (p[k] - p[k - 1]).norm();
    if (!(path >= walking_speed * dt * (n - 1))) continue;
    for (int k = 2; k < n; ++k) sum += (p[k] - 2.0 * p[k - 1] + p[k - 2]).squaredNorm();
    rough.push_back(std::sqrt(sum / (n - 2)));
  }
  if (rough.empty()) return std::numeric_limits<double>::quiet_NaN();
  const auto middle = rough.begin() + static_cast<std::ptrdiff_t>(rough.size() / 2);
  std::nth_element(rough.begin(), middle, rough.end());
  return *middle;
}

std::vector<int> SubsampleWindows(int n, int max) {
  std::vector<int> out;
  if (max <= 0 || max >= n) {
    out.resize(std::max(n, 0));
    std::iota(out.begin(), out.end(), 0);
    return out;
  }
  out.reserve(max);
  for (int i = 0; i < max; ++i) {
    out.push_back(static_cast<int>((2 * static_cast<std::int64_t>(i) + 1) * n / (2 * static_cast<std::int64_t>(max))));
  }
  return out;
}

absl::StatusOr<SceneMetrics> EvaluateScene(const SceneWindows& scene, const PredictorFactory& factory,
                                           const EvalOptions& options) {
  if (absl::Status s = ValidateOptions(options); !s.ok()) return s;
  if (!factory) return absl::InvalidArgumentError("no predictor factory");
  const auto start_time = std::chrono::steady_clock::now();
  const int seq_len = options.window.seq_len();

  SceneMetrics m;
  m.scene = scene.name;
  m.goal = std::string(GoalSourceName(options.goal));
  m.windows_total = static_cast<int>(scene.windows.size());
  m.samples_total = scene.num_samples();

  const std::vector<int> selected = SubsampleWindows(m.windows_total, options.max_windows_per_scene);
  std::vector<Task> tasks;
  std::vector<WindowResult> results(selected.size());
  std::vector<std::int64_t> task_samples;
  for (size_t i = 0; i < selected.size(); ++i) {
    const Window& w = scene.windows[selected[i]];
    const int n = static_cast<int>(w.people.size());
    if (n == 0) return absl::InvalidArgumentError(absl::StrCat(Describe(scene.name, selected[i], w), ": no people"));
    for (const WindowPerson& p : w.people) {
      if (static_cast<int>(p.positions.size()) != seq_len) {
        return absl::InvalidArgumentError(absl::StrCat(Describe(scene.name, selected[i], w), ": ped ", p.ped_id,
                                                       " has ", p.positions.size(),
                                                       " positions, the window spec needs ", seq_len));
      }
    }
    results[i].ade.assign(n, 0.0);
    results[i].fde.assign(n, 0.0);
    results[i].fallback.assign(n, 0);
    if (n <= options.max_agents) {
      tasks.push_back({static_cast<int>(i), -1});
      task_samples.push_back(n);
    } else {
      for (int t = 0; t < n; ++t) {
        tasks.push_back({static_cast<int>(i), t});
        task_samples.push_back(1);
      }
    }
  }

  const int num_tasks = static_cast<int>(tasks.size());
  std::vector<absl::Status> errors(num_tasks);
  std::vector<std::string> kinds(num_tasks);
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  std::mutex progress_mutex;
  std::int64_t samples_done = 0;
  const std::int64_t samples_all = std::accumulate(task_samples.begin(), task_samples.end(), std::int64_t{0});

  // Tasks are claimed in increasing order and a claimed task always runs to completion, so
  // the lowest failing task is always run: the reported error does not depend on timing.
  auto worker = [&] {
    for (;;) {
      if (failed.load(std::memory_order_relaxed)) return;
      const int t = next.fetch_add(1);
      if (t >= num_tasks) return;
      const int wi = tasks[t].window;
      errors[t] = RunTask(scene.name, selected[wi], scene.windows[selected[wi]], tasks[t], factory, options,
                          &results[wi], &kinds[t]);
      if (!errors[t].ok()) failed.store(true);
      if (options.progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        samples_done += task_samples[t];
        options.progress(samples_done, samples_all);
      }
    }
  };
  int threads = options.num_threads > 0 ? options.num_threads : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::clamp(threads, 1, std::max(num_tasks, 1));
  if (threads == 1) {
    worker();
  } else {
    std::vector<std::thread> pool;
    pool.reserve(threads);
    for (int i = 0; i < threads; ++i) pool.emplace_back(worker);
    for (std::thread& th : pool) th.join();
  }
  for (const absl::Status& s : errors) {
    if (!s.ok()) return s;
  }

  double ade_sum = 0.0;
  double fde_sum = 0.0;
  for (const WindowResult& r : results) {
    for (size_t p = 0; p < r.ade.size(); ++p) {
      ade_sum += r.ade[p];
      fde_sum += r.fde[p];
      m.goal_fallbacks += r.fallback[p];
    }
    m.samples += static_cast<std::int64_t>(r.ade.size());
  }
  m.windows = static_cast<int>(selected.size());
  m.predictor_runs = num_tasks;
  m.ade = m.samples > 0 ? ade_sum / m.samples : std::nan("");
  m.fde = m.samples > 0 ? fde_sum / m.samples : std::nan("");
  m.predictor = !options.predictor.empty() ? options.predictor : (num_tasks > 0 ? kinds[0] : std::string("unknown"));
  m.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  return m;
}

absl::StatusOr<std::vector<SceneMetrics>> EvaluateWindows(absl::Span<const SceneWindows> scenes,
                                                          const PredictorFactory& factory, const EvalOptions& options) {
  std::vector<SceneMetrics> rows;
  for (const SceneWindows& scene : scenes) {
    absl::StatusOr<SceneMetrics> row = EvaluateScene(scene, factory, options);
    if (!row.ok()) return row.status();
    rows.push_back(*std::move(row));
  }
  if (!rows.empty()) rows.push_back(MeanRow(rows));
  return rows;
}

SceneMetrics MeanRow(absl::Span<const SceneMetrics> rows) {
  SceneMetrics mean;
  mean.scene = "mean";
  int count = 0;
  for (const SceneMetrics& r : rows) {
    if (r.scene == "mean") continue;
    if (count == 0) {
      mean.predictor = r.predictor;
      mean.goal = r.goal;
    }
    ++count;
    mean.windows += r.windows;
    mean.samples += r.samples;
    mean.ade += r.ade;
    mean.fde += r.fde;
    mean.windows_total += r.windows_total;
    mean.samples_total += r.samples_total;
    mean.goal_fallbacks += r.goal_fallbacks;
    mean.predictor_runs += r.predictor_runs;
    mean.wall_time_s += r.wall_time_s;
  }
  mean.ade = count > 0 ? mean.ade / count : std::nan("");
  mean.fde = count > 0 ? mean.fde / count : std::nan("");
  return mean;
}

std::string DatasetMetricsCsv(absl::Span<const SceneMetrics> rows) {
  std::string out = "scene,predictor,goal,windows,samples,ade,fde\n";
  for (const SceneMetrics& r : rows) {
    absl::StrAppend(&out, CsvField(r.scene), ",", CsvField(r.predictor), ",", CsvField(r.goal), ",", r.windows, ",",
                    r.samples, ",", absl::StrFormat("%.6f", r.ade), ",", absl::StrFormat("%.6f", r.fde), "\n");
  }
  return out;
}

absl::Status WriteDatasetMetricsCsv(const std::string& path, absl::Span<const SceneMetrics> rows) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  std::error_code ec;
  if (target.has_parent_path()) {
    fs::create_directories(target.parent_path(), ec);
    if (ec)
      return absl::InternalError(absl::StrCat("cannot create ", target.parent_path().string(), ": ", ec.message()));
  }
  const fs::path tmp = fs::path(absl::StrCat(path, ".tmp.", ::getpid()));
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return absl::InternalError(absl::StrCat("cannot open ", tmp.string(), " for writing"));
    out << DatasetMetricsCsv(rows);
    out.flush();
    if (!out) {
      fs::remove(tmp, ec);
      return absl::InternalError(absl::StrCat("cannot write ", tmp.string()));
    }
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    return absl::InternalError(absl::StrCat("cannot rename ", tmp.string(), " to ", path, ": ", ec.message()));
  }
  return absl::OkStatus();
}

}  // namespace atom::dataset
