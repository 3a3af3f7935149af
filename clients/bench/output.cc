#include "clients/bench/output.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <system_error>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace atom::bench {
namespace {

// Empty for a missing value (NaN), fixed 6 decimals otherwise.
std::string Fixed6(double x) { return std::isfinite(x) ? absl::StrFormat("%.6f", x) : std::string(); }

std::string ValidOrEmpty(const DisplacementError& e, double x) { return e.valid() ? Fixed6(x) : std::string(); }

nlohmann::json Vec(const Vec2& v) { return nlohmann::json::array({v.x(), v.y()}); }

}  // namespace

std::string MetricsCsvHeader() {
  return "scenario,predictor,planner,seed,round,steps,ade,fde,belief_ade,detour,min_dist,time_to_goal,collisions\n";
}

std::string MetricsCsvRow(const RunLabels& labels, const RoundResult& r) {
  const RoundMetrics& m = r.metrics;
  return absl::StrCat(
      labels.scenario, ",", labels.predictor, ",", labels.planner, ",", labels.seed, ",", r.round + 1, ",", m.steps,
      ",", ValidOrEmpty(m.human_error, m.human_error.ade), ",", ValidOrEmpty(m.human_error, m.human_error.fde), ",",
      labels.models_belief ? ValidOrEmpty(m.belief_error, m.belief_error.ade) : std::string(), ",", Fixed6(m.detour),
      ",", Fixed6(m.min_distance_any), ",", absl::StrFormat("%.3f", m.time_to_goal.seconds), ",", m.collisions, "\n");
}

std::string EpisodeJsonLines(const RunLabels& labels, const env::EnvSpec& spec, const RoundResult& r) {
  std::string out;
  for (size_t k = 0; k < r.observations.size(); ++k) {
    const env::Observation& obs = r.observations[k];
    nlohmann::json line;
    line["scenario"] = labels.scenario;
    line["predictor"] = labels.predictor;
    line["planner"] = labels.planner;
    line["seed"] = labels.seed;
    line["round"] = r.round + 1;
    line["step"] = obs.step;
    line["time"] = obs.time;
    nlohmann::json agents = nlohmann::json::array();
    for (size_t i = 0; i < obs.agents.size(); ++i) {
      const env::AgentObservation& a = obs.agents[i];
      agents.push_back({{"name", spec.agents[i].name},
                        {"kind", std::string(AgentKindName(a.kind))},
                        {"x", a.position.x()},
                        {"y", a.position.y()},
                        {"vx", a.velocity.x()},
                        {"vy", a.velocity.y()}});
    }
    line["agents"] = std::move(agents);
    if (k < r.record.predictions.size()) {  // the prediction made at this knot
      const Prediction& p = r.record.predictions[k];
      nlohmann::json trajectories = nlohmann::json::array();
      for (const Path2& path : p.trajectories) {
        nlohmann::json points = nlohmann::json::array();
        for (const Vec2& q : path) points.push_back(Vec(q));
        trajectories.push_back(std::move(points));
      }
      nlohmann::json prediction{{"trajectories", std::move(trajectories)}};
      if (p.theta_mean.size() > 0) {
        prediction["theta"] = std::vector<double>(p.theta_mean.data(), p.theta_mean.data() + p.theta_mean.size());
        prediction["theta_sd"] = nlohmann::json::array();
        for (int j = 0; j < p.theta_cov.rows(); ++j) prediction["theta_sd"].push_back(std::sqrt(p.theta_cov(j, j)));
      }
      if (p.solver.status) {
        prediction["solver"] = {{"status", SolveStatusName(*p.solver.status)},
                                {"iterations", p.solver.iterations},
                                {"residual", p.solver.residual},
                                {"step_norm", p.solver.step_norm},
                                {"unconverged_sigma_solves", p.solver.unconverged_sigma_solves}};
      }
      line["prediction"] = std::move(prediction);
    }
    if (k > 0) {
      line["command"] = Vec(r.commands[k - 1]);
      line["reward"] = r.rewards[k - 1];
      nlohmann::json events = nlohmann::json::array();
      for (const env::CollisionEvent& e : r.collisions[k - 1]) {
        events.push_back({{"a", spec.agents[e.a].name},
                          {"b", spec.agents[e.b].name},
                          {"time", e.time},
                          {"distance", e.distance},
                          {"contact", e.contact}});
      }
      line["collisions"] = std::move(events);
    }
    const bool last = k + 1 == r.observations.size();
    line["terminated"] = last && r.terminated;
    line["truncated"] = last && r.truncated;
    absl::StrAppend(&out, line.dump(), "\n");
  }
  return out;
}

std::string RoundJsonLine(const RunLabels& labels, const RoundResult& r) {
  const RoundMetrics& m = r.metrics;
  nlohmann::json line;
  line["scenario"] = labels.scenario;
  line["predictor"] = labels.predictor;
  line["planner"] = labels.planner;
  line["seed"] = labels.seed;
  line["round"] = r.round + 1;
  line["label"] = r.label;
  line["round_seed"] = r.seed;
  line["steps"] = m.steps;
  line["terminated"] = r.terminated;
  line["truncated"] = r.truncated;
  line["reached_goal"] = m.time_to_goal.reached;
  line["time_to_goal"] = m.time_to_goal.seconds;
  line["detour"] = m.detour;
  nlohmann::json min_distance = nlohmann::json::object();
  for (size_t i = 0; i < m.min_distance.size(); ++i) {
    if (r.record.kinds[i] == AgentKind::kHuman) min_distance[std::to_string(i)] = m.min_distance[i];
  }
  line["min_distance_per_agent"] = std::move(min_distance);
  line["collisions"] = m.collisions;
  line["total_reward"] = [&] {
    double sum = 0.0;
    for (double x : r.rewards) sum += x;
    return sum;
  }();
  return line.dump() + "\n";
}

std::string TableHeader() {
  return absl::StrFormat("%-10s %5s  %-28s %5s %8s %8s %9s %5s\n", "scenario", "round", "label", "steps", "detour",
                         "min_dist", "ttg [s]", "coll");
}

std::string TableRow(const RunLabels& labels, const RoundResult& r) {
  const RoundMetrics& m = r.metrics;
  const std::string ttg = m.time_to_goal.reached ? absl::StrFormat("%.1f", m.time_to_goal.seconds)
                                                 : absl::StrFormat("%.1f*", m.time_to_goal.seconds);
  std::string label = r.label.size() > 28 ? r.label.substr(0, 27) + "~" : r.label;
  return absl::StrFormat("%-10s %5d  %-28s %5d %8.3f %8.3f %9s %5d\n", labels.scenario, r.round + 1, label, m.steps,
                         m.detour, m.min_distance_any, ttg, m.collisions);
}

absl::Status WriteFileAtomically(const std::filesystem::path& path, std::string_view contents) {
  std::error_code ec;
  if (path.has_parent_path()) {
    std::filesystem::create_directories(path.parent_path(), ec);
    if (ec) return absl::InternalError(absl::StrCat("cannot create ", path.parent_path().string(), ": ", ec.message()));
  }
  std::filesystem::path tmp = path;
  tmp += absl::StrCat(".tmp.", ::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return absl::InternalError(absl::StrCat("cannot write ", tmp.string()));
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.flush();
    if (!out) {
      out.close();
      std::filesystem::remove(tmp, ec);
      return absl::InternalError(absl::StrCat("write error on ", tmp.string()));
    }
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    return absl::InternalError(absl::StrCat("cannot rename ", tmp.string(), " to ", path.string(), ": ", ec.message()));
  }
  return absl::OkStatus();
}

}  // namespace atom::bench
