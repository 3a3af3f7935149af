#include "clients/bench/render_frames.h"

#include <algorithm>
#include <cstdlib>
#include <system_error>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "clients/bench/output.h"

namespace atom::bench {
namespace {

// Single quotes for /bin/sh (paths come from --render).
std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

absl::StatusOr<std::filesystem::path> AssembleGif(const std::string& tool, const std::filesystem::path& frames_dir,
                                                  double dt) {
  const std::filesystem::path gif = frames_dir.string() + ".gif";
  const std::string tmp = gif.string() + ".tmp.gif";
  std::string command;
  if (tool == "/usr/bin/ffmpeg") {
    command = absl::StrFormat("%s -loglevel error -y -framerate %.6g -i %s -vf %s %s", tool, 1.0 / dt,
                              ShellQuote((frames_dir / "frame_%03d.png").string()),
                              ShellQuote("split[a][b];[a]palettegen[p];[b][p]paletteuse"), ShellQuote(tmp));
  } else {
    // A fixed palette without dithering: the default quantiser takes ~0.5 s per frame here.
    command =
        absl::StrFormat("%s -delay %d -loop 0 %s/frame_*.png +dither -colors 128 %s", tool,
                        std::max(1, static_cast<int>(100 * dt)), ShellQuote(frames_dir.string()), ShellQuote(tmp));
  }
  if (std::system(command.c_str()) != 0) return absl::InternalError(absl::StrCat("GIF assembly failed: ", command));
  std::error_code error;
  std::filesystem::rename(tmp, gif, error);
  if (error) return absl::InternalError(absl::StrCat("cannot rename ", tmp, ": ", error.message()));
  return gif;
}

}  // namespace

absl::StatusOr<std::vector<int>> ParseRenderRounds(const std::string& selection, int num_rounds) {
  std::vector<int> rounds;
  for (absl::string_view raw : absl::StrSplit(selection, ',', absl::SkipWhitespace())) {
    const std::string item(absl::StripAsciiWhitespace(raw));
    int one_based = 0;
    if (item == "all") {
      for (int r = 0; r < num_rounds; ++r) rounds.push_back(r);
    } else if (item == "first") {
      rounds.push_back(0);
    } else if (item == "middle") {
      rounds.push_back((num_rounds - 1) / 2);
    } else if (item == "last") {
      rounds.push_back(num_rounds - 1);
    } else if (absl::SimpleAtoi(item, &one_based) && one_based >= 1 && one_based <= num_rounds) {
      rounds.push_back(one_based - 1);
    } else {
      return absl::InvalidArgumentError(
          absl::StrCat("--render-rounds: '", item, "' is not first, middle, last, all or a round in 1..", num_rounds));
    }
  }
  if (rounds.empty()) return absl::InvalidArgumentError("--render-rounds: no round given");
  std::sort(rounds.begin(), rounds.end());
  rounds.erase(std::unique(rounds.begin(), rounds.end()), rounds.end());
  return rounds;
}

std::string GifTool() {
  for (const char* tool : {"/usr/bin/ffmpeg", "/usr/bin/convert"}) {
    if (std::filesystem::exists(tool)) return tool;
  }
  return "";
}

absl::StatusOr<std::vector<RenderedRound>> RenderRun(const RunResult& run, const env::ScenarioSpec& scenario,
                                                     const std::vector<int>& rounds, const env::RenderOptions& options,
                                                     const std::filesystem::path& dir) {
  const env::RenderScene scene = env::RenderSceneFromScenario(scenario);
  const std::string tool = GifTool();
  const std::filesystem::path run_dir =
      dir / run.labels.scenario / run.labels.predictor / absl::StrCat("seed", run.labels.seed);
  std::vector<RenderedRound> rendered;
  for (const RoundResult& round : run.rounds) {
    if (!std::binary_search(rounds.begin(), rounds.end(), round.round)) continue;
    RenderedRound out;
    out.frames_dir = run_dir / absl::StrFormat("round%02d", round.round + 1);
    std::error_code error;
    std::filesystem::create_directories(out.frames_dir, error);
    if (error)
      return absl::InternalError(absl::StrCat("cannot create ", out.frames_dir.string(), ": ", error.message()));

    const RoundRecord& record = round.record;
    for (size_t k = 0; k < round.observations.size(); ++k) {
      const Prediction* prediction = nullptr;
      for (const Prediction& p : record.predictions) {
        if (p.step == static_cast<int>(k)) prediction = &p;
      }
      env::RenderFrame frame = env::RenderFrameFromObservation(round.observations[k], prediction);
      frame.round = round.round + 1;  // 1-based, like the folder and the tables
      frame.predictor = run.labels.predictor;
      frame.trails.resize(record.positions.size());
      for (size_t i = 0; i < record.positions.size(); ++i) {
        const Path2& path = record.positions[i];
        frame.trails[i].assign(path.begin(), path.begin() + std::min(path.size(), k + 1));
      }
      absl::StatusOr<std::string> png = env::RenderPng(scene, frame, options);
      if (!png.ok()) return png.status();
      if (absl::Status s = WriteFileAtomically(out.frames_dir / absl::StrFormat("frame_%03d.png", k), *png); !s.ok()) {
        return s;
      }
      ++out.frames;
    }
    if (!tool.empty()) {
      absl::StatusOr<std::filesystem::path> gif = AssembleGif(tool, out.frames_dir, run.spec.dt);
      if (!gif.ok()) return gif.status();
      out.gif = *gif;
    }
    rendered.push_back(std::move(out));
  }
  return rendered;
}

}  // namespace atom::bench
