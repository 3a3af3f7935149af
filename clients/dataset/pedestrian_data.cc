#include "clients/dataset/pedestrian_data.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <unordered_map>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"

namespace atom::dataset {
namespace {

// Quoted for an error message; long fields are cut.
std::string Quote(absl::string_view field) {
  constexpr size_t kMax = 40;
  if (field.size() > kMax) return absl::StrCat("'", field.substr(0, kMax), "...'");
  return absl::StrCat("'", field, "'");
}

absl::Status ParseNumber(absl::string_view field, absl::string_view what, double* out) {
  if (!absl::SimpleAtod(field, out)) {
    return absl::InvalidArgumentError(absl::StrCat(std::string(what), " ", Quote(field), " is not a number"));
  }
  if (!std::isfinite(*out)) {
    return absl::InvalidArgumentError(absl::StrCat(std::string(what), " ", Quote(field), " is not finite"));
  }
  return absl::OkStatus();
}

absl::Status ParsePedId(absl::string_view field, absl::string_view what, std::int64_t* out) {
  double v = 0.0;
  if (absl::Status s = ParseNumber(field, what, &v); !s.ok()) return s;
  // 2^53: every integer below it is exact in a double.
  if (std::floor(v) != v || std::abs(v) >= 9007199254740992.0) {
    return absl::InvalidArgumentError(absl::StrCat(std::string(what), " ", Quote(field), " is not an integer"));
  }
  *out = static_cast<std::int64_t>(v);
  return absl::OkStatus();
}

// Accumulates rows into frames, enforcing sorted frame ids and one row per (frame, ped); turns
// a bad line into an error or, in lenient mode, a skipped-line record.
class SceneBuilder {
 public:
  SceneBuilder(absl::string_view source, bool lenient) : lenient_(lenient) { scene_.source = std::string(source); }

  // OK if the line was accepted or (lenient) skipped; the error otherwise.
  absl::Status Reject(int line, absl::string_view reason) {
    if (lenient_) {
      scene_.skipped.push_back({line, std::string(reason)});
      return absl::OkStatus();
    }
    return absl::InvalidArgumentError(absl::StrCat(scene_.source, ":", line, ": ", std::string(reason)));
  }
  absl::Status RejectStatus(int line, const absl::Status& status) { return Reject(line, status.message()); }

  absl::Status Add(double frame_id, PedestrianObservation obs) {
    if (!scene_.frames.empty()) {
      const double last = scene_.frames.back().id;
      if (frame_id < last) {
        return Reject(obs.line, absl::StrCat("frame id ", frame_id, " is smaller than the previous frame id ", last,
                                             " (rows must be sorted by frame)"));
      }
    }
    if (scene_.frames.empty() || frame_id > scene_.frames.back().id) {
      scene_.frames.push_back(Frame{frame_id, {}});
    }
    Frame& frame = scene_.frames.back();
    for (const PedestrianObservation& other : frame.people) {
      if (other.ped_id == obs.ped_id) {
        return Reject(obs.line, absl::StrCat("ped ", obs.ped_id, " appears twice in frame ", frame_id,
                                             " (first on line ", other.line, ")"));
      }
    }
    frame.people.push_back(std::move(obs));
    return absl::OkStatus();
  }

  PedestrianScene Finish() && { return std::move(scene_); }

 private:
  bool lenient_;
  PedestrianScene scene_;
};

// Calls fn(line_number, line) for every line of text (without its "\n" or "\r\n").
template <typename Fn>
absl::Status ForEachLine(absl::string_view text, Fn fn) {
  int number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (absl::Status s = fn(number, line); !s.ok()) return s;
  }
  return absl::OkStatus();
}

absl::StatusOr<std::string> ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot open ", path, ": ", std::strerror(errno)));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return absl::DataLossError(absl::StrCat("cannot read ", path));
  return text;
}

bool IsBlank(absl::string_view line) { return absl::StripAsciiWhitespace(line).empty(); }

}  // namespace

std::int64_t PedestrianScene::num_observations() const {
  std::int64_t n = 0;
  for (const Frame& f : frames) n += static_cast<std::int64_t>(f.people.size());
  return n;
}

absl::StatusOr<PedestrianScene> ParseSganText(absl::string_view text, absl::string_view source,
                                              const LoadOptions& options) {
  SceneBuilder builder(source, options.lenient);
  absl::Status status = ForEachLine(text, [&](int number, absl::string_view line) -> absl::Status {
    if (IsBlank(line)) return absl::OkStatus();
    std::vector<absl::string_view> fields = absl::StrSplit(line, absl::ByAnyChar(" \t\f\v"), absl::SkipEmpty());
    if (fields.size() != 4) {
      return builder.Reject(number, absl::StrCat("expected 4 columns (frame ped x y), got ", fields.size()));
    }
    double frame = 0.0;
    PedestrianObservation obs;
    obs.line = number;
    absl::Status s = ParseNumber(fields[0], "frame", &frame);
    if (s.ok()) s = ParsePedId(fields[1], "ped", &obs.ped_id);
    if (s.ok()) s = ParseNumber(fields[2], "x", &obs.position.x());
    if (s.ok()) s = ParseNumber(fields[3], "y", &obs.position.y());
    if (!s.ok()) return builder.RejectStatus(number, s);
    return builder.Add(frame, std::move(obs));
  });
  if (!status.ok()) return status;
  return std::move(builder).Finish();
}

absl::StatusOr<PedestrianScene> LoadSganFile(const std::string& path, const LoadOptions& options) {
  absl::StatusOr<std::string> text = ReadFile(path);
  if (!text.ok()) return text.status();
  return ParseSganText(*text, path, options);
}

absl::StatusOr<PedestrianScene> ParseTrajectoryCsv(absl::string_view text, absl::string_view source,
                                                   const LoadOptions& options) {
  static constexpr const char* kNames[] = {"t", "id", "x", "y", "vx", "vy"};
  SceneBuilder builder(source, options.lenient);
  bool first = true;
  size_t header_columns = 0;  // 0: no header, rows may have 4 or 6 columns
  absl::Status status = ForEachLine(text, [&](int number, absl::string_view line) -> absl::Status {
    if (IsBlank(line)) return absl::OkStatus();
    std::vector<absl::string_view> fields = absl::StrSplit(line, ',');
    for (absl::string_view& f : fields) f = absl::StripAsciiWhitespace(f);
    if (first) {
      first = false;
      double unused = 0.0;
      if (!absl::SimpleAtod(fields[0], &unused)) {  // not a number: a header
        bool ok = fields.size() == 4 || fields.size() == 6;
        for (size_t i = 0; ok && i < fields.size(); ++i) ok = absl::AsciiStrToLower(fields[i]) == kNames[i];
        if (!ok) {
          return builder.Reject(number,
                                absl::StrCat("header must be 't,id,x,y' or 't,id,x,y,vx,vy', got ", Quote(line)));
        }
        header_columns = fields.size();
        return absl::OkStatus();
      }
    }
    if (header_columns != 0 ? fields.size() != header_columns : fields.size() != 4 && fields.size() != 6) {
      return builder.Reject(
          number, header_columns != 0
                      ? absl::StrCat("expected ", header_columns, " columns (as the header), got ", fields.size())
                      : absl::StrCat("expected 4 or 6 columns (t,id,x,y[,vx,vy]), got ", fields.size()));
    }
    double t = 0.0;
    PedestrianObservation obs;
    obs.line = number;
    absl::Status s = ParseNumber(fields[0], kNames[0], &t);
    if (s.ok()) s = ParsePedId(fields[1], kNames[1], &obs.ped_id);
    if (s.ok()) s = ParseNumber(fields[2], kNames[2], &obs.position.x());
    if (s.ok()) s = ParseNumber(fields[3], kNames[3], &obs.position.y());
    if (s.ok() && fields.size() == 6) {
      Vec2 v;
      s = ParseNumber(fields[4], kNames[4], &v.x());
      if (s.ok()) s = ParseNumber(fields[5], kNames[5], &v.y());
      obs.velocity = v;
    }
    if (!s.ok()) return builder.RejectStatus(number, s);
    return builder.Add(t, std::move(obs));
  });
  if (!status.ok()) return status;
  return std::move(builder).Finish();
}

absl::StatusOr<PedestrianScene> LoadTrajectoryCsv(const std::string& path, const LoadOptions& options) {
  absl::StatusOr<std::string> text = ReadFile(path);
  if (!text.ok()) return text.status();
  return ParseTrajectoryCsv(*text, path, options);
}

// ---- protocol -------------------------------------------------------------------------------

absl::Status ValidateWindowSpec(const WindowSpec& spec) {
  if (spec.obs_len < 2) {
    return absl::InvalidArgumentError(absl::StrCat("window.obs_len: ", spec.obs_len, ", need >= 2"));
  }
  if (spec.pred_len < 1) {
    return absl::InvalidArgumentError(absl::StrCat("window.pred_len: ", spec.pred_len, ", need >= 1"));
  }
  if (spec.min_people < 1) {
    return absl::InvalidArgumentError(absl::StrCat("window.min_people: ", spec.min_people, ", need >= 1"));
  }
  if (spec.stride < 1) return absl::InvalidArgumentError(absl::StrCat("window.stride: ", spec.stride, ", need >= 1"));
  return absl::OkStatus();
}

absl::StatusOr<std::vector<Window>> CutWindows(const PedestrianScene& scene, const WindowSpec& spec) {
  if (absl::Status s = ValidateWindowSpec(spec); !s.ok()) return s;
  struct Knot {
    int frame;
    Vec2 position;
  };
  struct Track {
    std::int64_t ped_id;
    std::vector<Knot> knots;  // strictly increasing frame index (one row per frame and ped)
  };
  std::vector<Track> tracks;
  std::unordered_map<std::int64_t, int> track_of;
  // at[f][j] = (track, knot index) of frame f's j-th person.
  std::vector<std::vector<std::pair<int, int>>> at(scene.frames.size());
  for (size_t f = 0; f < scene.frames.size(); ++f) {
    for (const PedestrianObservation& obs : scene.frames[f].people) {
      auto [it, inserted] = track_of.try_emplace(obs.ped_id, static_cast<int>(tracks.size()));
      if (inserted) tracks.push_back(Track{obs.ped_id, {}});
      Track& track = tracks[it->second];
      at[f].emplace_back(it->second, static_cast<int>(track.knots.size()));
      track.knots.push_back(Knot{static_cast<int>(f), obs.position});
    }
  }

  const int len = spec.seq_len();
  const int num_frames = static_cast<int>(scene.frames.size());
  std::vector<Window> windows;
  for (int s = 0; s + len <= num_frames; s += spec.stride) {
    const int last = s + len - 1;
    Window w;
    for (const auto& [t, j] : at[s]) {
      const Track& track = tracks[t];
      // Frame indices strictly increase along a track, so the knot len-1 later lies in frame
      // `last` iff the person is in every frame in between.
      if (j + len - 1 >= static_cast<int>(track.knots.size()) || track.knots[j + len - 1].frame != last) continue;
      WindowPerson p;
      p.ped_id = track.ped_id;
      p.positions.reserve(len);
      for (int k = 0; k < len; ++k) p.positions.push_back(track.knots[j + k].position);
      if (track.knots.back().frame > last) p.track_end = track.knots.back().position;
      w.people.push_back(std::move(p));
    }
    if (static_cast<int>(w.people.size()) < spec.min_people) continue;
    std::sort(w.people.begin(), w.people.end(),
              [](const WindowPerson& a, const WindowPerson& b) { return a.ped_id < b.ped_id; });
    w.source = scene.source;
    w.first_frame = s;
    w.first_frame_id = scene.frames[s].id;
    w.last_frame_id = scene.frames[last].id;
    windows.push_back(std::move(w));
  }
  return windows;
}

std::int64_t SceneWindows::num_samples() const {
  std::int64_t n = 0;
  for (const Window& w : windows) n += static_cast<std::int64_t>(w.people.size());
  return n;
}

const std::vector<BenchmarkScene>& EthUcyBenchmark() {
  static const std::vector<BenchmarkScene> kScenes = {
      {"eth", {"eth.txt"}, 70, 181},
      {"hotel", {"hotel.txt"}, 301, 1053},
      {"univ", {"univ_students001.txt", "univ_students003.txt"}, 947, 24334},
      {"zara1", {"zara1.txt"}, 602, 2253},
      {"zara2", {"zara2.txt"}, 921, 5833},
  };
  return kScenes;
}

absl::StatusOr<SceneWindows> LoadBenchmarkScene(const std::string& data_dir, const BenchmarkScene& scene,
                                                const WindowSpec& spec) {
  SceneWindows out;
  out.name = scene.name;
  for (const std::string& file : scene.files) {
    absl::StatusOr<PedestrianScene> data = LoadSganFile(absl::StrCat(data_dir, "/", file));
    if (!data.ok()) return data.status();
    absl::StatusOr<std::vector<Window>> windows = CutWindows(*data, spec);
    if (!windows.ok()) return windows.status();
    for (Window& w : *windows) out.windows.push_back(std::move(w));
  }
  return out;
}

const std::vector<BenchmarkScene>& EthUcyTrainOnly() {
  static const std::vector<BenchmarkScene> kScenes = {
      {"zara3_trainonly", {"zara3_trainonly.txt"}, 0, 0},
      {"uni_examples_trainonly", {"uni_examples_trainonly.txt"}, 0, 0},
  };
  return kScenes;
}

namespace {

absl::StatusOr<std::vector<SceneWindows>> LoadScenes(const std::string& data_dir,
                                                     const std::vector<BenchmarkScene>& list, const WindowSpec& spec) {
  std::vector<SceneWindows> scenes;
  for (const BenchmarkScene& scene : list) {
    absl::StatusOr<SceneWindows> windows = LoadBenchmarkScene(data_dir, scene, spec);
    if (!windows.ok()) return windows.status();
    scenes.push_back(*std::move(windows));
  }
  return scenes;
}

}  // namespace

absl::StatusOr<std::vector<SceneWindows>> LoadEthUcyBenchmark(const std::string& data_dir, const WindowSpec& spec) {
  return LoadScenes(data_dir, EthUcyBenchmark(), spec);
}

absl::StatusOr<std::vector<SceneWindows>> LoadEthUcyTrainOnly(const std::string& data_dir, const WindowSpec& spec) {
  return LoadScenes(data_dir, EthUcyTrainOnly(), spec);
}

}  // namespace atom::dataset
