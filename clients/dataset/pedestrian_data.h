// Recorded pedestrian trajectories: loaders (the SGAN text format of ETH/UCY, and CSV) and the
// standard benchmark protocol that cuts a recording into evaluation windows.
//
// Data model. A PedestrianScene is one recording: its frames in strictly increasing id order,
// each with the people observed in it (ped id, position in metres, world frame). A frame id is
// whatever the file's first column holds (SGAN: a video frame number written as a float;
// CSV: the time t in seconds); only its order matters here, never its value or spacing.
//
// Protocol (SGAN `TrajectoryDataset`, agrimgupta92/sgan sgan/data/trajectories.py; Trajectron++
// uses the same windows). With F = the list of distinct frame ids of ONE file, sorted:
//   window s = F[s .. s + L - 1],  L = obs_len + pred_len = 20,  s = 0, stride, 2·stride, ...
//   (a gap in the frame ids — ETH jumps by up to 600 ids — is one step like any other);
//   a person *counts* in window s iff present in every one of its L frames;
//   window s is kept iff at least min_people = 2 people count.
// People present in only part of the window are dropped: they are neither predicted nor
// neighbours (SGAN keeps them out of the sequence tensor). Window k-indices: positions[k] is
// the person in frame F[s + k]; k = 0..obs_len-1 observed, k = obs_len..L-1 to be predicted.
//
// How the ambiguous points were settled — the rule that reproduces the published test-set
// sizes (windows / person-samples) ETH 70/181, HOTEL 301/1053, UNIV 947/24334 (students001
// 425/14295 + students003 522/10039), ZARA1 602/2253, ZARA2 921/5833 exactly:
//  * "≥ 2 people" counts only people present in all 20 frames (SGAN: `num_peds_considered >
//    min_ped` with min_ped = 1). Counting people present anywhere in the window, or keeping
//    windows with ≥ 1 complete person, gives ETH 253/364, HOTEL 445/1197, ZARA1 705/2356,
//    ZARA2 998/5910 instead.
//  * SGAN tests "present in all frames" as first-to-last span == 20 frames; on these files no
//    track has a hole, so this equals "present in every frame" (which is what is checked here).
//  * SGAN's loop runs one start index past the last full window; that window has 19 frames and
//    can never be kept, so it changes nothing.
//  * Windows never cross files: UNIV's two files both start at frame 0 and are cut separately,
//    then pooled.
//  * SGAN rounds positions to 4 decimals (np.around); this loader keeps the file's values (the
//    difference is < 1e-4 m).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "atom/types.h"

namespace atom::dataset {

struct PedestrianObservation {
  std::int64_t ped_id = 0;
  Vec2 position = Vec2::Zero();
  std::optional<Vec2> velocity;  // CSV `vx,vy` when the line has them
  int line = 0;                  // 1-based line of the source it came from
};

struct Frame {
  double id = 0.0;
  std::vector<PedestrianObservation> people;  // in file order; a ped id at most once
};

// A line that lenient parsing skipped.
struct BadLine {
  int line = 0;  // 1-based
  std::string reason;
};

struct PedestrianScene {
  std::string source;            // file path or the name given to the parser
  std::vector<Frame> frames;     // ids strictly increasing
  std::vector<BadLine> skipped;  // lenient mode: every skipped line, in order; empty otherwise

  std::int64_t num_observations() const;
};

struct LoadOptions {
  // false: the first bad line is an InvalidArgument error "SOURCE:LINE: reason".
  // true: bad lines are skipped and listed in PedestrianScene::skipped (for atom-bridge).
  bool lenient = false;
};

// SGAN text format: one observation per line, `frame ped x y`, separated by tabs and/or
// spaces, all four written as numbers (ped ids must be integral: `1.0` is fine). Blank lines
// are ignored. Bad lines: a column count other than 4, a non-numeric field, NaN/Inf, a
// non-integral ped id, a frame id smaller than the previous line's (the file must be sorted
// by frame), and a ped id seen twice in one frame.
absl::StatusOr<PedestrianScene> ParseSganText(absl::string_view text, absl::string_view source,
                                              const LoadOptions& options = {});
// NotFound if the file cannot be opened; otherwise as ParseSganText with source = path.
absl::StatusOr<PedestrianScene> LoadSganFile(const std::string& path, const LoadOptions& options = {});

// CSV `t,id,x,y[,vx,vy]`: t (seconds) plays the frame id; rows with equal t form one frame.
// An optional header line (the first non-blank line) names exactly these columns, in this
// order (case and surrounding spaces ignored); with a header, every row has its column count;
// without one, each row has 4 or 6 columns. Fields may be padded with spaces. Bad lines as for
// the SGAN format; a first line that is neither a number row nor this header is a bad line too
// (lenient: skipped, and the rows are then read as header-less).
absl::StatusOr<PedestrianScene> ParseTrajectoryCsv(absl::string_view text, absl::string_view source,
                                                   const LoadOptions& options = {});
absl::StatusOr<PedestrianScene> LoadTrajectoryCsv(const std::string& path, const LoadOptions& options = {});

// ---- The benchmark protocol --------------------------------------------------------------

struct WindowSpec {
  int obs_len = 8;
  int pred_len = 12;
  int min_people = 2;  // counted people needed to keep a window
  int stride = 1;      // in the list of distinct frames

  int seq_len() const { return obs_len + pred_len; }
};

// InvalidArgument unless obs_len ≥ 2 (a velocity needs two positions), pred_len ≥ 1,
// min_people ≥ 1, stride ≥ 1.
absl::Status ValidateWindowSpec(const WindowSpec& spec);

struct WindowPerson {
  std::int64_t ped_id = 0;
  std::vector<Vec2> positions;  // seq_len entries, positions[k] in the window's frame k
  // The person's last position in the whole file (where they leave the scene) if that comes
  // after the window's last frame; nullopt if their track ends with the window, because then
  // it IS the final ground-truth position and must never be handed to a predictor.
  std::optional<Vec2> track_end;
};

struct Window {
  std::string source;   // the file it was cut from
  int first_frame = 0;  // index into PedestrianScene::frames
  double first_frame_id = 0.0;
  double last_frame_id = 0.0;
  std::vector<WindowPerson> people;  // the counted people, ascending ped id
};

// All kept windows of one recording, in increasing start order.
absl::StatusOr<std::vector<Window>> CutWindows(const PedestrianScene& scene, const WindowSpec& spec = {});

// The windows of one benchmark scene, pooled over its files.
struct SceneWindows {
  std::string name;
  std::vector<Window> windows;

  std::int64_t num_samples() const;  // Σ people over windows
};

// A scene of the standard ETH/UCY benchmark and its expected test-set size.
struct BenchmarkScene {
  std::string name;                // "eth", "hotel", "univ", "zara1", "zara2"
  std::vector<std::string> files;  // in data/ethucy/
  int expected_windows = 0;
  std::int64_t expected_samples = 0;
};

// ETH = eth.txt, HOTEL = hotel.txt, UNIV = univ_students001.txt + univ_students003.txt,
// ZARA1 = zara1.txt, ZARA2 = zara2.txt; expected sizes under the default WindowSpec.
const std::vector<BenchmarkScene>& EthUcyBenchmark();

// Loads (strictly) and cuts every file of `scene` from data_dir, pooling the windows in file order.
absl::StatusOr<SceneWindows> LoadBenchmarkScene(const std::string& data_dir, const BenchmarkScene& scene,
                                                const WindowSpec& spec = {});
// The five scenes of EthUcyBenchmark(), in its order.
absl::StatusOr<std::vector<SceneWindows>> LoadEthUcyBenchmark(const std::string& data_dir, const WindowSpec& spec = {});

// The two recordings that are never a test set, for choosing parameters without touching one:
// "zara3_trainonly" = zara3_trainonly.txt, "uni_examples_trainonly" = uni_examples_trainonly.txt
// (no published sizes: expected_windows and expected_samples are 0).
const std::vector<BenchmarkScene>& EthUcyTrainOnly();
absl::StatusOr<std::vector<SceneWindows>> LoadEthUcyTrainOnly(const std::string& data_dir, const WindowSpec& spec = {});

}  // namespace atom::dataset
