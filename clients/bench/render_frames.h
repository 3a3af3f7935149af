// atom-bench --render DIR: the frames of finished rounds, drawn with the Cairo renderer
// (env/render.h) from what the closed loop recorded — positions, trails so far and the
// prediction made at each knot (the predicted humans, and the human-predicted robot for the
// game predictors). Layout:
//
//   DIR/<scenario>/<predictor>/seed<S>/round<RR>/frame_<KKK>.png   RR 1-based, KKK = knot 0..K
//   DIR/<scenario>/<predictor>/seed<S>/round<RR>.gif               if ffmpeg or ImageMagick is installed
//
// Rounds are chosen by a list ("first", "middle", "last", "all", or 1-based numbers) resolved
// per scenario, since scenarios differ in their number of rounds.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "clients/bench/experiment.h"
#include "env/render.h"
#include "env/scenario.h"

namespace atom::bench {

// 0-based, sorted, unique rounds of `selection` ("first,middle,last", "all", "1,8", ...) for a
// scenario of `num_rounds` rounds; InvalidArgument names a bad or out-of-range entry.
absl::StatusOr<std::vector<int>> ParseRenderRounds(const std::string& selection, int num_rounds);

// Which tool assembles GIFs: "/usr/bin/ffmpeg", "/usr/bin/convert" (ImageMagick), or "" (none).
std::string GifTool();

struct RenderedRound {
  std::filesystem::path frames_dir;
  int frames = 0;
  std::filesystem::path gif;  // empty if no GIF tool is installed
};

// Draws every knot of the chosen rounds of `run` (played on `scenario`).
absl::StatusOr<std::vector<RenderedRound>> RenderRun(const RunResult& run, const env::ScenarioSpec& scenario,
                                                     const std::vector<int>& rounds, const env::RenderOptions& options,
                                                     const std::filesystem::path& dir);

}  // namespace atom::bench
