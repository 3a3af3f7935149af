// Aggregates of an experiment: summary.json, the comparison table and the paper's claims.
//
// Per run (scenario, predictor, seed), over its rounds: mean ADE, FDE, belief ADE (predictors
// whose robot trajectory is the human's belief only, RunLabels::models_belief), detour, time to goal; the
// minimum of min_dist; the sum of collisions; the mean ADE of the first three and of the last
// three rounds (does the predictor learn?). Per (scenario, predictor), over seeds: the mean and
// the 95% confidence half-width t_{0.975, K−1}·s/√K of each of those (null for K = 1), and the
// same per round (the curves of the paper's figures), the per-round min_dist also with its
// minimum over seeds ("min").
//
// Claims (paper §IV, issue "What must be shown"):
//   exchange, corridor  AToM's mean ADE is below CV's, SF's and game_static's; AToM's ADE over the
//                       last three rounds is below its first three; with AToM the minimum distance
//                       stays ≥ the collision distance in every round;
//   doorway             no collision with AToM (SF's collisions and both time-to-goal series are
//                       reported).
// With two seeds or more (noisy humans, atom-bench --human-noise) the comparisons are read on the
// 95% intervals: "holds (95% intervals apart)" when the smaller side's interval lies wholly below
// the other's, "holds on the means only" when the means are ordered but the intervals overlap; the
// minimum distance is the worst over rounds and seeds, collisions are counted over every seed.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clients/bench/experiment.h"

namespace atom::bench {

nlohmann::json Summarize(const std::vector<RunResult>& runs);
// The paper-style comparison, one block per scenario, one line per predictor.
std::string ComparisonTable(const nlohmann::json& summary);
// The claims that apply to the scenarios and predictors of this experiment, as lines of text.
std::string ClaimsReport(const nlohmann::json& summary);

}  // namespace atom::bench
