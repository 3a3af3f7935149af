#include "clients/bench/summary.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace atom::bench {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The Student-t quantile t_{0.975, dof} (two-sided 95%): tabulated for 1..30 degrees of freedom;
// beyond, the Cornish–Fisher expansion about the normal quantile z to 1/dof⁴ (error < 1e-7 for
// dof ≥ 30; the normal's 1.960 alone is 4% low at dof = 31).
double TQuantile975(int dof) {
  static const double t[] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
                             2.201,  2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
                             2.080,  2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  if (dof <= 30) return t[dof - 1];
  const double z = 1.959963984540054, z2 = z * z, n = dof;
  const double g1 = (z2 + 1) * z / 4;
  const double g2 = ((5 * z2 + 16) * z2 + 3) * z / 96;
  const double g3 = (((3 * z2 + 19) * z2 + 17) * z2 - 15) * z / 384;
  const double g4 = ((((79 * z2 + 776) * z2 + 1482) * z2 - 1920) * z2 - 945) * z / 92160;
  return z + (g1 + (g2 + (g3 + g4 / n) / n) / n) / n;
}

double Mean(const std::vector<double>& v) {
  double sum = 0.0;
  int n = 0;
  for (double x : v) {
    if (std::isfinite(x)) {
      sum += x;
      ++n;
    }
  }
  return n > 0 ? sum / n : kNaN;
}

nlohmann::json Number(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); }

// {"mean": m, "ci95": h} over the finite values.
nlohmann::json MeanCi(const std::vector<double>& values) {
  std::vector<double> v;
  for (double x : values) {
    if (std::isfinite(x)) v.push_back(x);
  }
  nlohmann::json out;
  out["n"] = v.size();
  out["mean"] = Number(Mean(v));
  if (v.size() < 2) {
    out["ci95"] = nullptr;
    return out;
  }
  const double m = Mean(v);
  double ss = 0.0;
  for (double x : v) ss += (x - m) * (x - m);
  const double sd = std::sqrt(ss / (v.size() - 1));
  out["ci95"] = TQuantile975(static_cast<int>(v.size()) - 1) * sd / std::sqrt(static_cast<double>(v.size()));
  return out;
}

// `stats` with "min": the smallest finite value (null if none).
nlohmann::json WithMin(nlohmann::json stats, const std::vector<double>& values) {
  double low = std::numeric_limits<double>::infinity();
  for (double x : values) {
    if (std::isfinite(x)) low = std::min(low, x);
  }
  stats["min"] = Number(low);
  return stats;
}

double Value(const nlohmann::json& j, const char* key) {
  return j.contains(key) && j[key].contains("mean") && j[key]["mean"].is_number() ? j[key]["mean"].get<double>() : kNaN;
}

// A mean over seeds and its 95% half-width (NaN with one seed).
struct Estimate {
  double mean = kNaN;
  double ci95 = kNaN;
};

Estimate EstimateOf(const nlohmann::json& p, const char* key) {
  Estimate e;
  e.mean = Value(p, key);
  if (p.contains(key) && p[key].contains("ci95") && p[key]["ci95"].is_number()) e.ci95 = p[key]["ci95"].get<double>();
  return e;
}

std::string Show(const Estimate& e) {
  return std::isfinite(e.ci95) ? absl::StrFormat("%.3f±%.3f", e.mean, e.ci95) : absl::StrFormat("%.3f", e.mean);
}

// "a < b". With intervals (two seeds or more) the claim is read on them: it holds when a's 95%
// interval lies wholly below b's (conservative: disjoint intervals of two means imply a difference
// well past the 5% level), and otherwise only on the means.
const char* LessVerdict(const Estimate& a, const Estimate& b) {
  if (!(a.mean < b.mean)) return "DOES NOT HOLD";
  if (!std::isfinite(a.ci95) || !std::isfinite(b.ci95)) return "holds";
  return a.mean + a.ci95 < b.mean - b.ci95 ? "holds (95% intervals apart)"
                                           : "holds on the means only (95% intervals overlap)";
}

int Seeds(const nlohmann::json& p) { return p.contains("seeds") && p["seeds"].is_number() ? p["seeds"].get<int>() : 1; }

struct RunStats {
  double ade, fde, belief_ade, detour, time_to_goal, min_dist, collisions, ade_first3, ade_last3;
};

RunStats StatsOf(const RunResult& run) {
  std::vector<double> ade, fde, belief, detour, ttg;
  double min_dist = std::numeric_limits<double>::infinity();
  double collisions = 0;
  for (const RoundResult& r : run.rounds) {
    const RoundMetrics& m = r.metrics;
    ade.push_back(m.human_error.valid() ? m.human_error.ade : kNaN);
    fde.push_back(m.human_error.valid() ? m.human_error.fde : kNaN);
    belief.push_back(m.belief_error.valid() && run.labels.models_belief ? m.belief_error.ade : kNaN);
    detour.push_back(m.detour);
    ttg.push_back(m.time_to_goal.seconds);
    min_dist = std::min(min_dist, m.min_distance_any);
    collisions += m.collisions;
  }
  const size_t n = ade.size(), k = std::min<size_t>(3, n);
  const std::vector<double> first(ade.begin(), ade.begin() + k), last(ade.end() - k, ade.end());
  return {Mean(ade), Mean(fde), Mean(belief), Mean(detour), Mean(ttg), min_dist, collisions, Mean(first), Mean(last)};
}

}  // namespace

nlohmann::json Summarize(const std::vector<RunResult>& runs) {
  // Group runs by (scenario, predictor), keeping first-seen order.
  std::vector<std::pair<std::string, std::string>> order;
  std::map<std::pair<std::string, std::string>, std::vector<const RunResult*>> groups;
  for (const RunResult& run : runs) {
    const auto key = std::make_pair(run.labels.scenario, run.labels.predictor);
    if (!groups.count(key)) order.push_back(key);
    groups[key].push_back(&run);
  }
  nlohmann::json summary;
  summary["scenarios"] = nlohmann::json::object();
  for (const auto& key : order) {
    const std::vector<const RunResult*>& group = groups[key];
    std::vector<double> ade, fde, belief, detour, ttg, min_dist, collisions, first3, last3;
    for (const RunResult* run : group) {
      const RunStats s = StatsOf(*run);
      ade.push_back(s.ade);
      fde.push_back(s.fde);
      belief.push_back(s.belief_ade);
      detour.push_back(s.detour);
      ttg.push_back(s.time_to_goal);
      min_dist.push_back(s.min_dist);
      collisions.push_back(s.collisions);
      first3.push_back(s.ade_first3);
      last3.push_back(s.ade_last3);
    }
    nlohmann::json p;
    p["planner"] = group.front()->labels.planner;
    p["seeds"] = group.size();
    p["ade"] = MeanCi(ade);
    p["fde"] = MeanCi(fde);
    p["belief_ade"] = MeanCi(belief);
    p["detour"] = MeanCi(detour);
    p["time_to_goal"] = MeanCi(ttg);
    p["min_dist"] = MeanCi(min_dist);
    p["collisions"] = MeanCi(collisions);
    p["ade_first3"] = MeanCi(first3);
    p["ade_last3"] = MeanCi(last3);
    // Per round, over seeds.
    nlohmann::json per_round = nlohmann::json::array();
    const size_t rounds = group.front()->rounds.size();
    for (size_t r = 0; r < rounds; ++r) {
      std::vector<double> a, b, d, m, t, c, reached;
      for (const RunResult* run : group) {
        const RoundMetrics& x = run->rounds[r].metrics;
        a.push_back(x.human_error.valid() ? x.human_error.ade : kNaN);
        b.push_back(x.belief_error.valid() && run->labels.models_belief ? x.belief_error.ade : kNaN);
        d.push_back(x.detour);
        m.push_back(x.min_distance_any);
        t.push_back(x.time_to_goal.seconds);
        c.push_back(x.collisions);
        reached.push_back(x.time_to_goal.reached ? 1.0 : 0.0);
      }
      per_round.push_back({{"round", r + 1},
                           {"label", group.front()->rounds[r].label},
                           {"ade", MeanCi(a)},
                           {"belief_ade", MeanCi(b)},
                           {"detour", MeanCi(d)},
                           {"min_dist", WithMin(MeanCi(m), m)},
                           {"time_to_goal", MeanCi(t)},
                           {"collisions", MeanCi(c)},
                           {"reached", MeanCi(reached)}});
    }
    p["rounds"] = std::move(per_round);
    summary["scenarios"][key.first][key.second] = std::move(p);
  }
  return summary;
}

std::string ComparisonTable(const nlohmann::json& summary) {
  std::string out;
  // The interval at the value's precision (an ADE of 0.221±0.008 must not read ±0.01).
  auto cell = [](const nlohmann::json& p, const char* key, int decimals) {
    const double v = Value(p, key);
    if (!std::isfinite(v)) return std::string("-");
    std::string s = absl::StrFormat("%.*f", decimals, v);
    if (p[key]["ci95"].is_number()) s += absl::StrFormat("±%.*f", decimals, p[key]["ci95"].get<double>());
    return s;
  };
  for (const auto& [scenario, predictors] : summary["scenarios"].items()) {
    absl::StrAppend(
        &out, "\n", scenario, "\n",
        absl::StrFormat("  %-12s %-12s %-12s %-12s %-16s %-12s %-12s %-12s %s\n", "predictor", "ADE [m]", "FDE [m]",
                        "belief ADE", "ADE r1-3→last3", "detour [m]", "min dist", "TTG [s]", "collisions"));
    for (const auto& [predictor, p] : predictors.items()) {
      const std::string trend = std::isfinite(Value(p, "ade_first3"))
                                    ? absl::StrFormat("%.3f→%.3f", Value(p, "ade_first3"), Value(p, "ade_last3"))
                                    : "-";
      absl::StrAppend(
          &out, absl::StrFormat("  %-12s %-12s %-12s %-12s %-16s %-12s %-12s %-12s %s\n", predictor, cell(p, "ade", 3),
                                cell(p, "fde", 3), cell(p, "belief_ade", 3), trend, cell(p, "detour", 3),
                                cell(p, "min_dist", 3), cell(p, "time_to_goal", 1), cell(p, "collisions", 1)));
    }
  }
  return out;
}

std::string ClaimsReport(const nlohmann::json& summary) {
  std::string out;
  const nlohmann::json& s = summary["scenarios"];
  auto verdict = [](bool ok) { return ok ? "holds" : "DOES NOT HOLD"; };
  for (const char* scenario : {"exchange", "corridor"}) {
    if (!s.contains(scenario) || !s[scenario].contains("atom")) continue;
    const nlohmann::json& sc = s[scenario];
    const Estimate atom_ade = EstimateOf(sc["atom"], "ade");
    for (const char* other : {"cv", "sf", "game_static"}) {
      if (!sc.contains(other)) continue;
      const Estimate v = EstimateOf(sc[other], "ade");
      absl::StrAppend(&out, absl::StrFormat("%-9s AToM mean ADE %s < %s %s: %s\n", scenario, Show(atom_ade), other,
                                            Show(v), LessVerdict(atom_ade, v)));
    }
    const Estimate first = EstimateOf(sc["atom"], "ade_first3"), last = EstimateOf(sc["atom"], "ade_last3");
    absl::StrAppend(&out, absl::StrFormat("%-9s AToM ADE last 3 rounds %s < first 3 %s: %s\n", scenario, Show(last),
                                          Show(first), LessVerdict(last, first)));
    // Over seeds: the closest approach of any seed (with one seed, the per-round value).
    double worst = std::numeric_limits<double>::infinity();
    for (const nlohmann::json& r : sc["atom"]["rounds"]) {
      const nlohmann::json& m = r["min_dist"];
      worst = std::min(worst, (m.contains("min") ? m["min"] : m["mean"]).get<double>());
    }
    absl::StrAppend(&out,
                    absl::StrFormat("%-9s AToM min distance >= 0.5 m in every round%s (worst %.3f): %s\n", scenario,
                                    Seeds(sc["atom"]) > 1 ? " and seed" : "", worst, verdict(worst >= 0.5)));
  }
  if (s.contains("doorway")) {
    const nlohmann::json& sc = s["doorway"];
    for (const auto& [predictor, p] : sc.items()) {
      std::string ttg, collided;
      for (const nlohmann::json& r : p["rounds"]) {
        absl::StrAppend(&ttg, ttg.empty() ? "" : " ", absl::StrFormat("%.0f", r["time_to_goal"]["mean"].get<double>()));
        if (r["collisions"]["mean"].get<double>() > 0)
          absl::StrAppend(&collided, collided.empty() ? "" : ",", r["round"].get<int>());
      }
      const double collisions = Value(p, "collisions");
      const int seeds = Seeds(p);
      absl::StrAppend(&out,
                      absl::StrFormat("doorway   %-11s collisions %g%s (rounds: %s); time to goal per round [s]%s: "
                                      "%s\n",
                                      predictor, collisions, seeds > 1 ? " per run" : "",
                                      collided.empty() ? "none" : collided, seeds > 1 ? ", mean" : "", ttg));
      if (predictor == "atom") {
        absl::StrAppend(&out, absl::StrFormat("doorway   no collision with AToM%s: %s\n",
                                              seeds > 1 ? absl::StrCat(" in any of ", seeds, " seeds") : "",
                                              verdict(collisions == 0)));
      }
    }
  }
  return out;
}

}  // namespace atom::bench
