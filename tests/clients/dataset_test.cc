// The pedestrian-data loaders, the ETH/UCY benchmark protocol and the open-loop evaluator.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "atom/cv_predictor.h"
#include "atom/sf_predictor.h"
#include "clients/dataset/dataset_eval.h"
#include "clients/dataset/pedestrian_data.h"
#include "tests/testing/golden.h"

namespace atom::dataset {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

std::string EthUcyDir() { return atom::testing::SharedPath("data/ethucy"); }

// ctest runs each test as its own process, several at once, in one TempDir: the pid keeps their
// files apart (a shared name let one test read another's half-written file).
std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path = absl::StrCat(::testing::TempDir(), "/", getpid(), "_", name);
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

PredictorFactory CvFactory() {
  return [](const SceneSpec& s, const TaskObservation&) -> absl::StatusOr<std::unique_ptr<Predictor>> {
    absl::StatusOr<std::unique_ptr<CvPredictor>> p = CvPredictor::Create(s);
    if (!p.ok()) return p.status();
    return std::unique_ptr<Predictor>(*std::move(p));
  };
}

PredictorFactory SfFactory() {
  return [](const SceneSpec& s, const TaskObservation&) -> absl::StatusOr<std::unique_ptr<Predictor>> {
    absl::StatusOr<std::unique_ptr<SfPredictor>> p = SfPredictor::Create(s);
    if (!p.ok()) return p.status();
    return std::unique_ptr<Predictor>(*std::move(p));
  };
}

// ---- test-set sizes on the real files ---------------------------------------------------------

TEST(EthUcyBenchmark, ReproducesTheStandardTestSetSizes) {
  const std::vector<BenchmarkScene>& scenes = EthUcyBenchmark();
  ASSERT_EQ(scenes.size(), 5u);
  const std::vector<std::pair<int, std::int64_t>> expected = {
      {70, 181}, {301, 1053}, {947, 24334}, {602, 2253}, {921, 5833}};
  for (size_t i = 0; i < scenes.size(); ++i) {
    absl::StatusOr<SceneWindows> w = LoadBenchmarkScene(EthUcyDir(), scenes[i]);
    ASSERT_TRUE(w.ok()) << w.status();
    EXPECT_EQ(w->name, scenes[i].name);
    EXPECT_EQ(static_cast<int>(w->windows.size()), expected[i].first) << scenes[i].name;
    EXPECT_EQ(w->num_samples(), expected[i].second) << scenes[i].name;
    EXPECT_EQ(scenes[i].expected_windows, expected[i].first);
    EXPECT_EQ(scenes[i].expected_samples, expected[i].second);
    for (const Window& win : w->windows) {
      ASSERT_GE(win.people.size(), 2u);
      for (size_t p = 0; p < win.people.size(); ++p) {
        ASSERT_EQ(win.people[p].positions.size(), 20u);
        if (p > 0) {
          ASSERT_LT(win.people[p - 1].ped_id, win.people[p].ped_id);
        }
      }
    }
  }
}

TEST(EthUcyBenchmark, UnivIsCutPerFileThenPooled) {
  absl::StatusOr<PedestrianScene> a = LoadSganFile(EthUcyDir() + "/univ_students001.txt");
  absl::StatusOr<PedestrianScene> b = LoadSganFile(EthUcyDir() + "/univ_students003.txt");
  ASSERT_TRUE(a.ok()) << a.status();
  ASSERT_TRUE(b.ok()) << b.status();
  EXPECT_EQ(a->num_observations(), 21813);
  EXPECT_EQ(b->num_observations(), 17953);
  EXPECT_EQ(a->frames.size(), 444u);
  EXPECT_EQ(b->frames.size(), 541u);
  absl::StatusOr<std::vector<Window>> wa = CutWindows(*a);
  absl::StatusOr<std::vector<Window>> wb = CutWindows(*b);
  ASSERT_TRUE(wa.ok() && wb.ok());
  EXPECT_EQ(wa->size(), 425u);
  EXPECT_EQ(wb->size(), 522u);
  absl::StatusOr<std::vector<SceneWindows>> all = LoadEthUcyBenchmark(EthUcyDir());
  ASSERT_TRUE(all.ok()) << all.status();
  ASSERT_EQ(all->size(), 5u);
  EXPECT_EQ((*all)[2].windows.front().source, EthUcyDir() + "/univ_students001.txt");
  EXPECT_EQ((*all)[2].windows.back().source, EthUcyDir() + "/univ_students003.txt");
}

// The two train-only recordings load and cut like the test sets; they are never a test scene.
TEST(EthUcyTrainOnly, LoadsBothRecordingsUnderTheirOwnNames) {
  absl::StatusOr<std::vector<SceneWindows>> train = LoadEthUcyTrainOnly(EthUcyDir());
  ASSERT_TRUE(train.ok()) << train.status();
  ASSERT_EQ(train->size(), 2u);
  EXPECT_EQ((*train)[0].name, "zara3_trainonly");
  EXPECT_EQ((*train)[1].name, "uni_examples_trainonly");
  for (const SceneWindows& s : *train) {
    EXPECT_GT(s.windows.size(), 100u) << s.name;
    EXPECT_EQ(s.windows.front().source, EthUcyDir() + "/" + s.name + ".txt");
    for (const BenchmarkScene& test : EthUcyBenchmark()) EXPECT_NE(s.name, test.name);
  }
}

// A person present in the first and last frame of a window but missing in between does not
// count, and one more counted person is what keeps a window.
TEST(CutWindows, RequiresPresenceInEveryFrameAndTwoPeople) {
  std::string text;
  for (int k = 0; k < 20; ++k) {
    absl::StrAppend(&text, k, "\t1\t", k, "\t0\n");
    if (k != 10) absl::StrAppend(&text, k, "\t2\t", k, "\t1\n");  // a hole at frame 10
  }
  absl::StatusOr<PedestrianScene> scene = ParseSganText(text, "holes");
  ASSERT_TRUE(scene.ok()) << scene.status();
  absl::StatusOr<std::vector<Window>> w = CutWindows(*scene);
  ASSERT_TRUE(w.ok());
  EXPECT_TRUE(w->empty());
  WindowSpec one;
  one.min_people = 1;
  w = CutWindows(*scene, one);
  ASSERT_TRUE(w.ok());
  ASSERT_EQ(w->size(), 1u);
  ASSERT_EQ((*w)[0].people.size(), 1u);
  EXPECT_EQ((*w)[0].people[0].ped_id, 1);
  EXPECT_FALSE((*w)[0].people[0].track_end.has_value());  // the track ends with the window
}

// ---- the hand-made dataset ---------------------------------------------------------------------
//
// 22 distinct frames, index k = 0..21, frame id 10k up to k = 10 and 10k + 500 after (a
// people-free gap that must count as one step). dt = 0.4 s.
//   ped 1: every frame, (0.4k, 0)                    — 1 m/s straight: CV is exact
//   ped 2: frames 0..20, (0.4·min(k, 7), 5)          — walks at 1 m/s, stops at k = 7
//   ped 3: frames 0..10, (10, 10 + 0.4k)             — never 20 frames: dropped
//   ped 4: frames 5..21, (−5, 0.4k)                  — never 20 frames: dropped
// Windows (start s covers k = s..s+19): s = 0 and s = 1 keep {1, 2}; s = 2 has only ped 1 in
// all its frames (ped 2 leaves at k = 20) and is dropped.
// CV at k = 7 (window 0): ped 2 moves at 1 m/s but stays: e_j = 0.4·j, ADE = 0.4·6.5 = 2.6,
// FDE = 0.4·12 = 4.8. Everything else is exact. Scene: ADE = 2.6/4 = 0.65, FDE = 4.8/4 = 1.2.
std::string HandMadeText() {
  std::string text;
  for (int k = 0; k <= 21; ++k) {
    const int frame = k <= 10 ? 10 * k : 10 * k + 500;
    auto row = [&](int ped, double x, double y) {
      absl::StrAppend(&text, frame, ".0\t", ped, ".0\t", x, "\t", y, "\n");
    };
    row(1, 0.4 * k, 0.0);
    if (k <= 20) row(2, 0.4 * std::min(k, 7), 5.0);
    if (k <= 10) row(3, 10.0, 10.0 + 0.4 * k);
    if (k >= 5) row(4, -5.0, 0.4 * k);
  }
  return text;
}

absl::StatusOr<SceneWindows> HandMadeScene() {
  absl::StatusOr<PedestrianScene> scene = LoadSganFile(WriteTemp("hand_made.txt", HandMadeText()));
  if (!scene.ok()) return scene.status();
  absl::StatusOr<std::vector<Window>> windows = CutWindows(*scene);
  if (!windows.ok()) return windows.status();
  return SceneWindows{"hand", *std::move(windows)};
}

TEST(HandMadeDataset, HasTheKnownWindows) {
  absl::StatusOr<SceneWindows> scene = HandMadeScene();
  ASSERT_TRUE(scene.ok()) << scene.status();
  ASSERT_EQ(scene->windows.size(), 2u);
  EXPECT_EQ(scene->num_samples(), 4);
  const Window& w0 = scene->windows[0];
  const Window& w1 = scene->windows[1];
  EXPECT_EQ(w0.first_frame, 0);
  EXPECT_EQ(w1.first_frame, 1);
  EXPECT_EQ(w0.first_frame_id, 0.0);
  EXPECT_EQ(w0.last_frame_id, 690.0);  // k = 19
  EXPECT_EQ(w1.last_frame_id, 700.0);  // k = 20
  ASSERT_EQ(w0.people.size(), 2u);
  ASSERT_EQ(w1.people.size(), 2u);
  EXPECT_EQ(w0.people[0].ped_id, 1);
  EXPECT_EQ(w0.people[1].ped_id, 2);
  EXPECT_TRUE(w0.people[0].positions[19].isApprox(Vec2(0.4 * 19, 0.0)));
  EXPECT_TRUE(w1.people[0].positions[0].isApprox(Vec2(0.4, 0.0)));
  // track_end: ped 1 leaves at k = 21, ped 2 at k = 20 — after window 0, but the last frame
  // of window 1, where it would be the answer itself.
  ASSERT_TRUE(w0.people[0].track_end.has_value());
  EXPECT_TRUE(w0.people[0].track_end->isApprox(Vec2(8.4, 0.0)));
  ASSERT_TRUE(w0.people[1].track_end.has_value());
  EXPECT_TRUE(w0.people[1].track_end->isApprox(Vec2(2.8, 5.0)));
  EXPECT_TRUE(w1.people[0].track_end.has_value());
  EXPECT_FALSE(w1.people[1].track_end.has_value());
}

TEST(HandMadeDataset, ConstantVelocityAdeFdeMatchTheHandComputedValues) {
  absl::StatusOr<SceneWindows> scene = HandMadeScene();
  ASSERT_TRUE(scene.ok()) << scene.status();
  EvalOptions options;
  options.num_threads = 1;
  absl::StatusOr<std::vector<SceneMetrics>> rows = EvaluateWindows({*scene}, CvFactory(), options);
  ASSERT_TRUE(rows.ok()) << rows.status();
  ASSERT_EQ(rows->size(), 2u);
  const SceneMetrics& m = (*rows)[0];
  EXPECT_EQ(m.scene, "hand");
  EXPECT_EQ(m.predictor, "cv");
  EXPECT_EQ(m.goal, "none");
  EXPECT_EQ(m.windows, 2);
  EXPECT_EQ(m.samples, 4);
  EXPECT_EQ(m.windows_total, 2);
  EXPECT_EQ(m.samples_total, 4);
  EXPECT_EQ(m.predictor_runs, 2);
  EXPECT_NEAR(m.ade, 0.65, 1e-12);
  EXPECT_NEAR(m.fde, 1.2, 1e-12);
  EXPECT_EQ((*rows)[1].scene, "mean");
  EXPECT_EQ((*rows)[1].ade, m.ade);
  EXPECT_EQ(DatasetMetricsCsv(*rows),
            "scene,predictor,goal,windows,samples,ade,fde\n"
            "hand,cv,none,2,4,0.650000,1.200000\n"
            "mean,cv,none,2,4,0.650000,1.200000\n");

  // One sub-scene per person (max_agents = 1) changes nothing for CV.
  options.max_agents = 1;
  absl::StatusOr<SceneMetrics> split = EvaluateScene(*scene, CvFactory(), options);
  ASSERT_TRUE(split.ok()) << split.status();
  EXPECT_EQ(split->predictor_runs, 4);
  EXPECT_NEAR(split->ade, 0.65, 1e-12);
  EXPECT_NEAR(split->fde, 1.2, 1e-12);

  // Subsampling to one window keeps the evenly spaced index floor(2/2) = 1: window 1 (all exact).
  options.max_agents = kMaxAgents;
  options.max_windows_per_scene = 1;
  absl::StatusOr<SceneMetrics> sub = EvaluateScene(*scene, CvFactory(), options);
  ASSERT_TRUE(sub.ok()) << sub.status();
  EXPECT_EQ(sub->windows, 1);
  EXPECT_EQ(sub->samples, 2);
  EXPECT_EQ(sub->windows_total, 2);
  EXPECT_EQ(sub->samples_total, 4);
  EXPECT_NEAR(sub->ade, 0.0, 1e-12);
}

TEST(HandMadeDataset, ZeroFirstVelocityOnlyChangesTheFirstObservation) {
  absl::StatusOr<SceneWindows> scene = HandMadeScene();
  ASSERT_TRUE(scene.ok());
  EvalOptions options;
  options.first_velocity = FirstVelocity::kZero;
  absl::StatusOr<SceneMetrics> m = EvaluateScene(*scene, CvFactory(), options);
  ASSERT_TRUE(m.ok());
  EXPECT_NEAR(m->ade, 0.65, 1e-12);  // CV uses only the last observation
}

TEST(SubsampleWindows, EvenlySpacedAndDeterministic) {
  EXPECT_THAT(SubsampleWindows(10, 0), ElementsAre(0, 1, 2, 3, 4, 5, 6, 7, 8, 9));
  EXPECT_THAT(SubsampleWindows(3, 5), ElementsAre(0, 1, 2));
  EXPECT_THAT(SubsampleWindows(10, 2), ElementsAre(2, 7));
  EXPECT_THAT(SubsampleWindows(10, 3), ElementsAre(1, 5, 8));
  EXPECT_THAT(SubsampleWindows(947, 1), ElementsAre(473));
  EXPECT_TRUE(SubsampleWindows(0, 3).empty());
}

// ---- malformed input -------------------------------------------------------------------------

void ExpectSganError(const std::string& text, const std::string& line_tag, const std::string& reason) {
  absl::StatusOr<PedestrianScene> scene = ParseSganText(text, "bad.txt");
  ASSERT_FALSE(scene.ok()) << "accepted: " << text;
  EXPECT_EQ(scene.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(scene.status().message()), HasSubstr("bad.txt:" + line_tag + ": "));
  EXPECT_THAT(std::string(scene.status().message()), HasSubstr(reason));
}

TEST(ParseSganText, AcceptsTabsSpacesBlankLinesAndCrLf) {
  absl::StatusOr<PedestrianScene> scene =
      ParseSganText("780\t1.0\t8.46\t3.59\r\n780  2.0 1 2\n\n790\t1.0\t9.57\t3.79\n", "ok.txt");
  ASSERT_TRUE(scene.ok()) << scene.status();
  EXPECT_EQ(scene->source, "ok.txt");
  ASSERT_EQ(scene->frames.size(), 2u);
  EXPECT_EQ(scene->frames[0].id, 780.0);
  ASSERT_EQ(scene->frames[0].people.size(), 2u);
  EXPECT_EQ(scene->frames[0].people[1].ped_id, 2);
  EXPECT_EQ(scene->frames[0].people[1].position, Vec2(1.0, 2.0));
  EXPECT_EQ(scene->frames[1].people[0].line, 4);
  EXPECT_FALSE(scene->frames[1].people[0].velocity.has_value());
  EXPECT_TRUE(scene->skipped.empty());
}

TEST(ParseSganText, BadLinesNameTheSourceAndLine) {
  const std::string ok = "0\t1\t0.0\t0.0\n";
  ExpectSganError(ok + "10\t1\t1.0\n", "2", "expected 4 columns (frame ped x y), got 3");
  ExpectSganError(ok + "10\t1\t1.0\t2.0\t3.0\n", "2", "got 5");
  ExpectSganError(ok + "0 2 0 0\n10\t1\tabc\t1.0\n", "3", "x 'abc' is not a number");
  ExpectSganError(ok + "10\t1\tnan\t1.0\n", "2", "x 'nan' is not finite");
  ExpectSganError(ok + "10\t1\t1.0\t-inf\n", "2", "y '-inf' is not finite");
  ExpectSganError(ok + "1e999\t1\t1.0\t1.0\n", "2", "frame '1e999'");
  ExpectSganError(ok + "10\t1.5\t1.0\t1.0\n", "2", "ped '1.5' is not an integer");
  ExpectSganError("10\t1\t1\t1\n\n0\t1\t1\t1\n", "3", "frame id 0 is smaller than the previous frame id 10");
  ExpectSganError(ok + "0\t2\t1\t1\n0\t1.0\t2\t2\n", "3", "ped 1 appears twice in frame 0 (first on line 1)");
}

TEST(LoadSganFile, ErrorsNameTheFile) {
  const std::string path = WriteTemp("bad_file.txt", "0\t1\t0\t0\n0\t2\tx\t0\n");
  absl::StatusOr<PedestrianScene> scene = LoadSganFile(path);
  ASSERT_FALSE(scene.ok());
  EXPECT_THAT(std::string(scene.status().message()), HasSubstr(path + ":2: x 'x' is not a number"));
  scene = LoadSganFile(::testing::TempDir() + "/does_not_exist.txt");
  EXPECT_EQ(scene.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(std::string(scene.status().message()), HasSubstr("does_not_exist.txt"));
}

TEST(ParseSganText, LenientSkipsAndReportsBadLines) {
  const std::string text =
      "0\t1\t0.0\t0.0\n"    // 1
      "0\t2\t1.0\n"         // 2 bad: columns
      "10\t1\t1.0\t0.0\n"   // 3
      "10\t2\tnan\t0.0\n"   // 4 bad: NaN
      "5\t2\t1.0\t0.0\n"    // 5 bad: frame decreases
      "10\t1\t9.0\t9.0\n"   // 6 bad: ped 1 twice in frame 10
      "20\t1\t2.0\t0.0\n";  // 7
  EXPECT_FALSE(ParseSganText(text, "x").ok());
  absl::StatusOr<PedestrianScene> scene = ParseSganText(text, "x", {.lenient = true});
  ASSERT_TRUE(scene.ok()) << scene.status();
  std::vector<int> lines;
  for (const BadLine& b : scene->skipped) lines.push_back(b.line);
  EXPECT_THAT(lines, ElementsAre(2, 4, 5, 6));
  EXPECT_THAT(scene->skipped[0].reason, HasSubstr("expected 4 columns"));
  EXPECT_THAT(scene->skipped[2].reason, HasSubstr("smaller than the previous frame id"));
  ASSERT_EQ(scene->frames.size(), 3u);
  EXPECT_EQ(scene->num_observations(), 3);
  EXPECT_EQ(scene->frames[1].people[0].position, Vec2(1.0, 0.0));
}

TEST(ParseTrajectoryCsv, HeaderOptionalVelocitiesOptional) {
  absl::StatusOr<PedestrianScene> a = ParseTrajectoryCsv("t,id,x,y\n0.0,1,1.5,2.5\n0.0,2,0,0\n0.4,1,2,3\n", "a.csv");
  ASSERT_TRUE(a.ok()) << a.status();
  ASSERT_EQ(a->frames.size(), 2u);
  EXPECT_EQ(a->frames[0].people.size(), 2u);
  EXPECT_EQ(a->frames[1].id, 0.4);
  EXPECT_EQ(a->frames[0].people[0].position, Vec2(1.5, 2.5));
  EXPECT_EQ(a->frames[1].people[0].line, 4);

  absl::StatusOr<PedestrianScene> b = ParseTrajectoryCsv(" T , ID , X , Y , VX , VY \n1, 7, 1, 2, 0.5, -0.5\n", "b");
  ASSERT_TRUE(b.ok()) << b.status();
  ASSERT_TRUE(b->frames[0].people[0].velocity.has_value());
  EXPECT_EQ(*b->frames[0].people[0].velocity, Vec2(0.5, -0.5));

  absl::StatusOr<PedestrianScene> c = ParseTrajectoryCsv("0,1,1,2\n0,2,1,2,3,4\n", "c");  // no header: 4 or 6
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_FALSE(c->frames[0].people[0].velocity.has_value());
  EXPECT_TRUE(c->frames[0].people[1].velocity.has_value());

  const std::string path = WriteTemp("traj.csv", "t,id,x,y\n0,1,0,0\n");
  absl::StatusOr<PedestrianScene> d = LoadTrajectoryCsv(path);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(d->source, path);
}

TEST(ParseTrajectoryCsv, BadLinesNameTheSourceAndLine) {
  auto error = [](const std::string& text) {
    absl::StatusOr<PedestrianScene> s = ParseTrajectoryCsv(text, "t.csv");
    return s.ok() ? std::string("OK") : std::string(s.status().message());
  };
  EXPECT_THAT(error("time,id,x,y\n0,1,0,0\n"), HasSubstr("t.csv:1: header must be"));
  EXPECT_THAT(error("t,id,x,y\n0,1,0,0\n0,1,0\n"), HasSubstr("t.csv:3: expected 4 columns (as the header), got 3"));
  EXPECT_THAT(error("t,id,x,y\n0,1,0,0,1,1\n"), HasSubstr("t.csv:2: expected 4 columns"));
  EXPECT_THAT(error("0,1,0,0\n0,2,0,0,1\n"), HasSubstr("t.csv:2: expected 4 or 6 columns"));
  EXPECT_THAT(error("0,1,0,0\n\n1,2,0,inf\n"), HasSubstr("t.csv:3: y 'inf' is not finite"));
  EXPECT_THAT(error("0,1,0,0\n1,2,0,0,zz,0\n"), HasSubstr("t.csv:2: vx 'zz' is not a number"));
  EXPECT_THAT(error("1,1,0,0\n0.5,2,0,0\n"), HasSubstr("t.csv:2: frame id 0.5 is smaller"));
  EXPECT_THAT(error("0,1,0,0\n0,1,1,1\n"), HasSubstr("t.csv:2: ped 1 appears twice"));

  absl::StatusOr<PedestrianScene> lenient =
      ParseTrajectoryCsv("t,id,x,y\n0,1,0,0\n0,2,x,0\n1,1,1,0\n", "t.csv", {.lenient = true});
  ASSERT_TRUE(lenient.ok());
  ASSERT_EQ(lenient->skipped.size(), 1u);
  EXPECT_EQ(lenient->skipped[0].line, 3);
  EXPECT_EQ(lenient->num_observations(), 2);
}

// ---- track roughness ---------------------------------------------------------------------------

// A straight walk at constant speed has none; a zigzag of ±a across a straight walk has second
// differences of ±4a; the median is over the walkers only; nobody walking gives NaN.
TEST(TrackRoughness, MeasuresTheSecondDifferencesOfTheWalkers) {
  const double dt = 0.4;
  std::vector<Vec2> straight, zigzag, small_zigzag, standing;
  for (int k = 0; k < 8; ++k) {
    straight.emplace_back(0.5 * k, 1.0);
    zigzag.emplace_back(0.5 * k, (k % 2 == 0 ? 0.05 : -0.05));
    small_zigzag.emplace_back(0.5 * k, (k % 2 == 0 ? 0.01 : -0.01));
    standing.emplace_back(3.0 + (k % 2 == 0 ? 0.02 : -0.02), 0.0);  // 0.1 m/s of jitter: not walking
  }
  using Tracks = std::vector<absl::Span<const Vec2>>;
  EXPECT_DOUBLE_EQ(TrackRoughness(Tracks{straight}, dt), 0.0);
  EXPECT_NEAR(TrackRoughness(Tracks{zigzag}, dt), 0.2, 1e-12);
  EXPECT_NEAR(TrackRoughness(Tracks{straight, zigzag, small_zigzag}, dt), 0.04, 1e-12);  // the median
  EXPECT_NEAR(TrackRoughness(Tracks{standing, small_zigzag}, dt), 0.04, 1e-12);          // the walker's
  EXPECT_TRUE(std::isnan(TrackRoughness(Tracks{standing}, dt)));
  EXPECT_TRUE(std::isnan(TrackRoughness(Tracks{absl::MakeConstSpan(straight).first(2)}, dt)));
  EXPECT_TRUE(std::isnan(TrackRoughness(Tracks{}, dt)));
}

// ---- no leakage --------------------------------------------------------------------------------

// Records everything the evaluator hands to a predictor; predicts constant velocity.
struct SpyLog {
  std::mutex mu;
  std::vector<SceneSpec> specs;
  std::vector<TaskObservation> seen;                        // per predictor: what its factory was told
  std::vector<std::vector<JointObservation>> observations;  // per predictor
};

class SpyPredictor final : public Predictor {
 public:
  SpyPredictor(const SceneSpec& scene, SpyLog* log, int index) : scene_(scene), log_(log), index_(index) {}
  std::string_view Kind() const override { return "spy"; }
  const SceneSpec& Scene() const override { return scene_; }
  void BeginRound() override {}
  absl::StatusOr<Prediction> Observe(const JointObservation& obs) override {
    {
      std::lock_guard<std::mutex> lock(log_->mu);
      log_->observations[index_].push_back(obs);
    }
    Prediction p;
    for (const AgentState& a : obs.agents) p.trajectories.push_back(ConstantVelocityPath(a, scene_.dt, scene_.horizon));
    return p;
  }

 private:
  SceneSpec scene_;
  SpyLog* log_;
  int index_;
};

PredictorFactory SpyFactory(SpyLog* log) {
  return [log](const SceneSpec& s, const TaskObservation& seen) -> absl::StatusOr<std::unique_ptr<Predictor>> {
    std::lock_guard<std::mutex> lock(log->mu);
    log->specs.push_back(s);
    log->seen.push_back(seen);
    log->observations.emplace_back();
    return std::unique_ptr<Predictor>(std::make_unique<SpyPredictor>(s, log, static_cast<int>(log->specs.size()) - 1));
  };
}

constexpr double kFuture = 1.0e6;  // every future position lies beyond this

// One window of 3 people walking in different directions; frames 8..19 (the prediction window)
// are far-away sentinels that move with `future_seed`. Ped 30's track ends with the window.
SceneWindows LeakWindow(double future_seed) {
  Window w;
  w.source = "synthetic";
  const std::vector<Vec2> velocity = {Vec2(1.0, 0.2), Vec2(-0.7, 0.7), Vec2(0.0, 0.0)};
  for (int p = 0; p < 3; ++p) {
    WindowPerson person;
    person.ped_id = 10 * (p + 1);
    for (int k = 0; k < 20; ++k) {
      person.positions.push_back(k < 8 ? Vec2(p, 2.0 * p) + 0.4 * k * velocity[p]
                                       : Vec2(kFuture + future_seed * (k + p), kFuture - future_seed * k));
    }
    if (p < 2) person.track_end = Vec2(-50.0 - p, 40.0 + p);  // after the window
    w.people.push_back(std::move(person));
  }
  return SceneWindows{"leak", {w}};
}

bool IsFuture(const Vec2& v) { return std::abs(v.x()) >= kFuture / 2 || std::abs(v.y()) >= kFuture / 2; }

TEST(EvaluateWindows, NeverShowsThePredictionWindowToThePredictor) {
  for (GoalSource goal : {GoalSource::kNone, GoalSource::kHeading, GoalSource::kTrackEnd}) {
    for (int max_agents : {kMaxAgents, 2}) {
      SCOPED_TRACE(absl::StrCat(std::string(GoalSourceName(goal)), " max_agents ", max_agents));
      SpyLog a;
      SpyLog b;
      EvalOptions options;
      options.goal = goal;
      options.max_agents = max_agents;
      options.num_threads = 1;
      const SceneWindows wa = LeakWindow(1.0);
      const SceneWindows wb = LeakWindow(7.0);  // a different future, the same past
      absl::StatusOr<SceneMetrics> ma = EvaluateScene(wa, SpyFactory(&a), options);
      absl::StatusOr<SceneMetrics> mb = EvaluateScene(wb, SpyFactory(&b), options);
      ASSERT_TRUE(ma.ok()) << ma.status();
      ASSERT_TRUE(mb.ok()) << mb.status();
      EXPECT_EQ(ma->predictor, "spy");
      EXPECT_GT(ma->ade, kFuture / 2);  // the futures were scored...
      EXPECT_EQ(ma->goal_fallbacks, goal == GoalSource::kTrackEnd ? 1 : 0);

      const size_t runs = max_agents == kMaxAgents ? 1 : 3;
      ASSERT_EQ(a.specs.size(), runs);
      ASSERT_EQ(b.specs.size(), runs);
      for (size_t r = 0; r < runs; ++r) {
        const SceneSpec& s = a.specs[r];
        EXPECT_EQ(s.num_agents(), std::min(3, max_agents));
        EXPECT_EQ(s.dt, 0.4);
        EXPECT_EQ(s.horizon, 12);
        EXPECT_TRUE(s.obstacles.empty());
        for (AgentKind kind : s.kinds) EXPECT_EQ(kind, AgentKind::kHuman);
        for (const Vec2& g : s.goals) EXPECT_FALSE(IsFuture(g)) << g.transpose();
        // ...but nothing the predictors saw depends on them.
        EXPECT_EQ(s.goals, b.specs[r].goals);
        EXPECT_TRUE(std::isfinite(a.seen[r].track_roughness));
        EXPECT_EQ(a.seen[r].track_roughness, b.seen[r].track_roughness);
        ASSERT_EQ(a.observations[r].size(), 8u);  // exactly the 8 observed frames
        ASSERT_EQ(b.observations[r].size(), 8u);
        for (int k = 0; k < 8; ++k) {
          const JointObservation& o = a.observations[r][k];
          EXPECT_DOUBLE_EQ(o.time, 0.4 * k);
          for (size_t i = 0; i < o.agents.size(); ++i) {
            EXPECT_FALSE(IsFuture(o.agents[i].position));
            EXPECT_LT(o.agents[i].velocity.norm(), 10.0);
            EXPECT_EQ(o.agents[i].position, b.observations[r][k].agents[i].position);
            EXPECT_EQ(o.agents[i].velocity, b.observations[r][k].agents[i].velocity);
          }
        }
      }
      // Goals: what each source promises, for the whole-window run.
      if (max_agents == kMaxAgents) {
        const Window& w = wa.windows[0];
        for (int p = 0; p < 3; ++p) {
          const std::vector<Vec2> observed(w.people[p].positions.begin(), w.people[p].positions.begin() + 8);
          const Vec2 heading = HeadingGoal(observed, 0.4);
          const Vec2& g = a.specs[0].goals[p];
          const Vec2 expected = goal == GoalSource::kNone      ? observed.back()
                                : goal == GoalSource::kHeading ? heading
                                : p < 2                        ? *w.people[p].track_end
                                                               : heading;
          EXPECT_EQ(g, expected) << "person " << p;
        }
      }
    }
  }
}

TEST(HeadingGoal, TenMetresAheadOrStay) {
  const std::vector<Vec2> walking = {Vec2(0, 0), Vec2(0.3, 0.4)};  // 1.25 m/s
  EXPECT_TRUE(HeadingGoal(walking, 0.4).isApprox(Vec2(0.3 + 6.0, 0.4 + 8.0)));
  const std::vector<Vec2> standing = {Vec2(1, 1), Vec2(1.01, 1.0)};  // 0.025 m/s
  EXPECT_EQ(HeadingGoal(standing, 0.4), Vec2(1.01, 1.0));
  EXPECT_EQ(HeadingGoal({Vec2(2, 2), Vec2(2, 2)}, 0.4), Vec2(2, 2));
}

TEST(HandMadeDataset, TrackEndFallsBackWhenTheTrackEndsWithTheWindow) {
  absl::StatusOr<SceneWindows> scene = HandMadeScene();
  ASSERT_TRUE(scene.ok());
  SpyLog log;
  EvalOptions options;
  options.goal = GoalSource::kTrackEnd;
  options.num_threads = 1;
  absl::StatusOr<SceneMetrics> m = EvaluateScene(*scene, SpyFactory(&log), options);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->goal, "track_end");
  EXPECT_EQ(m->goal_fallbacks, 1);
  ASSERT_EQ(log.specs.size(), 2u);
  EXPECT_TRUE(log.specs[0].goals[0].isApprox(Vec2(8.4, 0.0)));
  EXPECT_TRUE(log.specs[0].goals[1].isApprox(Vec2(2.8, 5.0)));
  EXPECT_TRUE(log.specs[1].goals[0].isApprox(Vec2(8.4, 0.0)));
  EXPECT_TRUE(log.specs[1].goals[1].isApprox(Vec2(2.8, 5.0)));  // heading of a standing person

  options.goal = GoalSource::kHeading;
  SpyLog heading;
  ASSERT_TRUE(EvaluateScene(*scene, SpyFactory(&heading), options).ok());
  EXPECT_TRUE(heading.specs[0].goals[0].isApprox(Vec2(12.8, 0.0)));
  EXPECT_TRUE(heading.specs[0].goals[1].isApprox(Vec2(12.8, 5.0)));
  EXPECT_TRUE(heading.specs[1].goals[0].isApprox(Vec2(13.2, 0.0)));
  EXPECT_TRUE(heading.specs[1].goals[1].isApprox(Vec2(2.8, 5.0)));
  // Observation 0's velocity is the next difference; the last one the backward difference.
  EXPECT_TRUE(heading.observations[0][0].agents[0].velocity.isApprox(Vec2(1.0, 0.0)));
  EXPECT_TRUE(heading.observations[1][7].agents[1].velocity.isZero(1e-12));
}

// ---- errors, options, output -------------------------------------------------------------------

TEST(EvaluateWindows, PredictorErrorsCarryTheWindow) {
  absl::StatusOr<SceneWindows> scene = HandMadeScene();
  ASSERT_TRUE(scene.ok());
  PredictorFactory failing = [](const SceneSpec&,
                                const TaskObservation&) -> absl::StatusOr<std::unique_ptr<Predictor>> {
    return absl::UnavailableError("no solver");
  };
  for (int threads : {1, 2}) {
    EvalOptions options;
    options.num_threads = threads;
    absl::StatusOr<SceneMetrics> m = EvaluateScene(*scene, failing, options);
    ASSERT_FALSE(m.ok());
    EXPECT_EQ(m.status().code(), absl::StatusCode::kUnavailable);
    EXPECT_THAT(std::string(m.status().message()), HasSubstr("scene hand, window 0"));
    EXPECT_THAT(std::string(m.status().message()), HasSubstr("no solver"));
  }
  EvalOptions bad;
  bad.max_agents = kMaxSceneAgents + 1;
  EXPECT_EQ(EvaluateScene(*scene, CvFactory(), bad).status().code(), absl::StatusCode::kInvalidArgument);
  bad = {};
  bad.dt = 0.0;
  EXPECT_EQ(EvaluateScene(*scene, CvFactory(), bad).status().code(), absl::StatusCode::kInvalidArgument);
  bad = {};
  bad.window.obs_len = 4;  // the windows were cut with 8 + 12
  EXPECT_EQ(EvaluateScene(*scene, CvFactory(), bad).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(GoalSource, NamesRoundTrip) {
  for (GoalSource g : {GoalSource::kNone, GoalSource::kHeading, GoalSource::kTrackEnd}) {
    absl::StatusOr<GoalSource> parsed = ParseGoalSource(GoalSourceName(g));
    ASSERT_TRUE(parsed.ok());
    EXPECT_EQ(*parsed, g);
  }
  EXPECT_EQ(ParseGoalSource("oracle").status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(DatasetMetricsCsv, WritesAtomicallyWithTheExactColumns) {
  SceneMetrics a;
  a.scene = "eth";
  a.predictor = "sf";
  a.goal = "heading";
  a.windows = 70;
  a.samples = 181;
  a.ade = 1.0 / 3.0;
  a.fde = 2.0;
  SceneMetrics b = a;
  b.scene = "hotel";
  b.ade = 0.5;
  b.fde = 1.0;
  std::vector<SceneMetrics> rows = {a, b, MeanRow({a, b})};
  EXPECT_EQ(rows[2].windows, 140);
  EXPECT_EQ(rows[2].samples, 362);
  const std::string dir = ::testing::TempDir() + "/dataset_csv_out";
  const std::string path = dir + "/dataset_metrics.csv";
  ASSERT_TRUE(WriteDatasetMetricsCsv(path, rows).ok());
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(),
            "scene,predictor,goal,windows,samples,ade,fde\n"
            "eth,sf,heading,70,181,0.333333,2.000000\n"
            "hotel,sf,heading,70,181,0.500000,1.000000\n"
            "mean,sf,heading,140,362,0.416667,1.500000\n");
  // No temporary file is left behind.
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) files += entry.is_regular_file();
  EXPECT_EQ(files, 1);
}

// ---- determinism and real-data sanity ----------------------------------------------------------

TEST(EvaluateWindows, BitIdenticalForAnyThreadCount) {
  std::vector<SceneWindows> scenes;
  for (const BenchmarkScene& s : EthUcyBenchmark()) {
    if (s.name != "zara1" && s.name != "univ") continue;
    absl::StatusOr<SceneWindows> w = LoadBenchmarkScene(EthUcyDir(), s);
    ASSERT_TRUE(w.ok()) << w.status();
    scenes.push_back(*std::move(w));
  }
  EvalOptions options;
  options.goal = GoalSource::kHeading;
  options.max_windows_per_scene = 6;  // UNIV's windows exceed max_agents: sub-scenes run too
  std::string reference;
  for (int threads : {1, 2, 3}) {
    options.num_threads = threads;
    absl::StatusOr<std::vector<SceneMetrics>> rows = EvaluateWindows(scenes, SfFactory(), options);
    ASSERT_TRUE(rows.ok()) << rows.status();
    ASSERT_EQ(rows->size(), 3u);
    EXPECT_EQ((*rows)[0].scene, "univ");
    EXPECT_GT((*rows)[0].predictor_runs, (*rows)[0].windows);
    std::string exact;
    for (const SceneMetrics& m : *rows) absl::StrAppend(&exact, absl::StrFormat("%a %a %d\n", m.ade, m.fde, m.samples));
    if (threads == 1) {
      reference = exact;
    } else {
      EXPECT_EQ(exact, reference) << threads << " threads";
    }
  }
}

TEST(EvaluateWindows, ConstantVelocityOnEthUcyIsInTheLiteratureRange) {
  absl::StatusOr<std::vector<SceneWindows>> scenes = LoadEthUcyBenchmark(EthUcyDir());
  ASSERT_TRUE(scenes.ok()) << scenes.status();
  absl::StatusOr<std::vector<SceneMetrics>> rows = EvaluateWindows(*scenes, CvFactory(), EvalOptions{});
  ASSERT_TRUE(rows.ok()) << rows.status();
  ASSERT_EQ(rows->size(), 6u);
  for (const SceneMetrics& m : *rows) {
    EXPECT_GT(m.ade, 0.2) << m.scene;
    EXPECT_LT(m.ade, 1.2) << m.scene;
    EXPECT_GT(m.fde, 1.5 * m.ade) << m.scene;  // CV errors grow with the horizon
    EXPECT_LT(m.fde, 2.5) << m.scene;
  }
}

// The numbers for the report: CV (goal none) and SF with both goal sources on all five scenes.
// Run with --gtest_also_run_disabled_tests; writes $ATOM_DATASET_METRICS (default
// <TempDir>/dataset_metrics.csv) and prints the table.
TEST(EvaluateWindows, DISABLED_MeasureBaselines) {
  absl::StatusOr<std::vector<SceneWindows>> scenes = LoadEthUcyBenchmark(EthUcyDir());
  ASSERT_TRUE(scenes.ok()) << scenes.status();
  std::vector<SceneMetrics> all;
  struct Run {
    std::string name;
    PredictorFactory factory;
    GoalSource goal;
  };
  for (const Run& run : {Run{"cv", CvFactory(), GoalSource::kNone}, Run{"sf", SfFactory(), GoalSource::kHeading},
                         Run{"sf", SfFactory(), GoalSource::kTrackEnd}}) {
    EvalOptions options;
    options.goal = run.goal;
    options.predictor = run.name;
    absl::StatusOr<std::vector<SceneMetrics>> rows = EvaluateWindows(*scenes, run.factory, options);
    ASSERT_TRUE(rows.ok()) << rows.status();
    for (const SceneMetrics& m : *rows) {
      std::cout << absl::StrFormat(
          "%-6s %-3s %-9s windows %4d/%4d samples %5d/%5d  ADE %.3f  FDE %.3f  fallbacks %4d  runs %5d  %.2f s\n",
          m.scene, m.predictor, m.goal, m.windows, m.windows_total, m.samples, m.samples_total, m.ade, m.fde,
          m.goal_fallbacks, m.predictor_runs, m.wall_time_s);
      all.push_back(m);
    }
  }
  const char* env = std::getenv("ATOM_DATASET_METRICS");
  const std::string path = env != nullptr ? std::string(env) : ::testing::TempDir() + "/dataset_metrics.csv";
  ASSERT_TRUE(WriteDatasetMetricsCsv(path, all).ok());
  std::cout << "wrote " << path << "\n";
}

}  // namespace
}  // namespace atom::dataset
