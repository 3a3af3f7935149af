// atom-bench's outputs: metrics.csv rows, episodes.jsonl lines, the console table, and
// atomic file writes. Formatting is fixed-precision and locale-independent, so two runs with
// the same arguments produce byte-identical files.
//
// metrics.csv columns (one row per scenario × round):
//   scenario,predictor,planner,seed,round,steps,ade,fde,belief_ade,detour,min_dist,time_to_goal,collisions
//   round is 1-based (as in the paper); ade/fde/belief_ade are empty when the round has no
//   prediction with ground truth (predictor "none"); belief_ade only for the predictors whose
//   robot trajectory is the human's belief (RunLabels::models_belief: atom, game_static);
//   distances in m with 6 decimals, time_to_goal in s with 3 decimals (the round's duration if
//   the goal was not reached; rounds.jsonl and the table flag it); min_dist is the minimum
//   robot–human centre distance over humans, at the Env's physics-substep resolution (as
//   collisions); collisions counts the Env's robot–human collision events.
// episodes.jsonl: one JSON object per knot (step 0 included) with every agent's state and the
//   prediction made there (every agent's trajectory, knot 0 = now; θ̂ and its σ for the game
//   predictors; the solver's status). No wall-clock values: the file is reproducible.
// rounds.jsonl: one JSON object per round with the details the CSV cannot hold.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "clients/bench/closed_loop.h"

namespace atom::bench {

struct RunLabels {
  std::string scenario;
  std::string predictor;
  std::string planner;
  std::uint64_t seed = 0;
  // The predictor's robot trajectory is the human's belief of the robot (PredictorTraits,
  // clients/bench/experiment.h): belief_ade is reported.
  bool models_belief = false;
};

std::string MetricsCsvHeader();
std::string MetricsCsvRow(const RunLabels& labels, const RoundResult& result);
// All knots of one round, one line each.
std::string EpisodeJsonLines(const RunLabels& labels, const env::EnvSpec& spec, const RoundResult& result);
std::string RoundJsonLine(const RunLabels& labels, const RoundResult& result);

std::string TableHeader();
std::string TableRow(const RunLabels& labels, const RoundResult& result);

// Writes to a temporary file next to `path`, then renames it over `path` (atomic on POSIX):
// an interrupted run leaves either the old file or the complete new one.
absl::Status WriteFileAtomically(const std::filesystem::path& path, std::string_view contents);

}  // namespace atom::bench
