// The real atom-bench binary as a subprocess (issue 12 items 17–19): the plot script runs without
// a shell (an --out full of quotes injects nothing), the output folder is checked before the run
// and replaced as one set (a SIGKILLed run leaves the previous set; leftovers are cleaned by the
// next run; manifest.json lists the set), stdout on /dev/full is an error, and every numeric
// flag's range is checked under its own name.
#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_split.h"
#include "tests/testing/golden.h"
#include "tests/testing/subprocess.h"

namespace atom {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using std::chrono::seconds;
using testing::Spawn;
using testing::WaitExit;

// The quickest closed loop: one round of `exchange` with CV predictions.
const std::vector<std::string> kQuickRun = {"--scenario", "exchange", "--predictors", "cv", "--rounds", "1"};

std::string ReadAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::int64_t Lines(const std::string& text) { return std::count(text.begin(), text.end(), '\n'); }

// Entries of `dir` whose names contain `part`.
std::vector<std::string> Matching(const fs::path& dir, const std::string& part) {
  std::vector<std::string> names;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (absl::StrContains(name, part)) names.push_back(name);
  }
  return names;
}

// A pid that no process has any more.
pid_t DeadPid() {
  const pid_t pid = fork();
  if (pid == 0) _exit(0);
  waitpid(pid, nullptr, 0);
  return pid;
}

class BenchCliTest : public ::testing::Test {
 protected:
  // Runs atom-bench with `args` to its exit (stdout into a file, or `stdout_path`).
  int Run(std::vector<std::string> args, fs::path stdout_path = {}, seconds timeout = seconds(300)) {
    args.insert(args.begin(), ATOM_BENCH_PATH);
    if (stdout_path.empty()) stdout_path = dir_ / "stdout";
    testing::Child child = Spawn(args, dir_ / "stderr", {.stdout_path = stdout_path});
    if (child.pid < 0) return -2;
    close(child.stdout_fd);
    return WaitExit(child.pid, timeout);
  }
  std::string Stderr() const { return dir_.Read("stderr"); }
  // A Python plot script in the scratch folder.
  std::string Script(const std::string& name, const std::string& body) const {
    std::ofstream(dir_ / name) << "import json, os, sys, time\nhere = os.path.dirname(os.path.abspath(__file__))\n"
                               << body;
    return (dir_ / name).string();
  }
  static std::vector<std::string> With(std::vector<std::string> a, const std::vector<std::string>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
  }
  // The manifest's file list of `mode` (name → bytes).
  static std::map<std::string, std::int64_t> Listed(const fs::path& out, const std::string& mode) {
    std::map<std::string, std::int64_t> files;
    const json manifest = json::parse(ReadAll(out / "manifest.json"), nullptr, false);
    if (manifest.is_discarded()) return files;
    for (const auto& [name, bytes] : manifest["sets"][mode]["files"].items()) files[name] = bytes.get<std::int64_t>();
    return files;
  }

  testing::ScratchDir dir_{"atom-bench-cli-test"};
};

// Item 17: the plot command was built as shell text with bare quotes; an --out holding
// `'; touch INJECTED; echo '` ran the touch. Now the script gets the folder as one argv element.
TEST_F(BenchCliTest, AnOutFolderFullOfQuotesReachesThePlotScriptAsOneArgumentAndRunsNothing) {
  const fs::path injected = dir_ / "INJECTED";
  const fs::path out = dir_.path() / absl::StrCat("X'; touch ", injected.string(), "; echo '");
  const std::string script = Script("plot.py", R"(
with open(os.path.join(here, "argv.json"), "w") as f:
    json.dump(sys.argv, f)
assert os.path.exists(os.path.join(sys.argv[1], "summary.json"))
with open(os.path.join(sys.argv[1], "fake_plot.png"), "w") as f:
    f.write("not really a PNG")
)");
  ASSERT_EQ(Run(With(kQuickRun, {"--out", out.string(), "--plot-script", script})), 0) << Stderr();
  EXPECT_FALSE(fs::exists(injected)) << "the shell ran the injected command";
  EXPECT_FALSE(fs::exists("INJECTED"));
  const json argv = json::parse(ReadAll(dir_ / "argv.json"));
  ASSERT_EQ(argv.size(), 2u) << argv;
  const std::string staging = argv[1].get<std::string>();
  EXPECT_TRUE(absl::StartsWith(staging, (fs::absolute(out) / ".atom-bench-staging.").string())) << staging;
  // The plot joined the set: in the folder and in the manifest, the staging folder gone.
  EXPECT_EQ(ReadAll(out / "fake_plot.png"), "not really a PNG");
  const std::map<std::string, std::int64_t> listed = Listed(out, "closed_loop");
  EXPECT_EQ(listed.size(), 5u);
  EXPECT_EQ(listed.count("fake_plot.png"), 1u);
  EXPECT_TRUE(Matching(out, ".atom-bench-staging.").empty());
}

TEST_F(BenchCliTest, AFailingPlotScriptIsReportedWithItsExitStatusAndTheDataStillCommitted) {
  const fs::path out = dir_ / "out";
  const std::string script = Script("plot.py", R"(
with open(os.path.join(sys.argv[1], "half_drawn.png"), "w") as f:
    f.write("partial")
sys.exit(3)
)");
  EXPECT_EQ(Run(With(kQuickRun, {"--out", out.string(), "--plot-script", script})), 1);
  EXPECT_TRUE(absl::StrContains(Stderr(), "exited with status 3")) << Stderr();
  EXPECT_TRUE(absl::StrContains(Stderr(), "plotting failed")) << Stderr();
  EXPECT_EQ(Lines(ReadAll(out / "metrics.csv")), 2) << "header + 1 round";
  EXPECT_FALSE(fs::exists(out / "half_drawn.png")) << "a failed plot is not part of the set";
  const std::map<std::string, std::int64_t> listed = Listed(out, "closed_loop");
  EXPECT_EQ(listed.size(), 4u);
  EXPECT_EQ(listed.count("half_drawn.png"), 0u);
}

// dataset_metrics.csv as predictor/scene → ADE, in file order of the scenes.
std::vector<std::pair<std::string, double>> AdeRows(const std::string& csv) {
  std::vector<std::pair<std::string, double>> rows;
  for (absl::string_view line : absl::StrSplit(csv, '\n', absl::SkipEmpty())) {
    const std::vector<std::string> f = absl::StrSplit(line, ',');
    double ade = 0.0;
    if (f.size() == 7 && absl::SimpleAtod(f[5], &ade)) rows.emplace_back(f[1] + "/" + f[0], ade);
  }
  return rows;
}

// --train-scenes adds the two train-only recordings after each predictor's mean row and leaves
// them out of it; --process-sd-vmax reaches AToM's filter (its numbers change, CV's do not).
TEST_F(BenchCliTest, TrainScenesAreRowsOutsideTheMeanAndProcessNoiseReachesAtom) {
  const std::vector<std::string> base = {"--dataset",     atom::testing::SharedPath("data/ethucy"),
                                         "--predictors",  "cv,atom",
                                         "--goals",       "heading",
                                         "--max-windows", "1",
                                         "--no-plots"};
  ASSERT_EQ(Run(With(base, {"--train-scenes", "--process-sd-vmax", "0.3", "--out", (dir_ / "a").string()})), 0)
      << Stderr();
  ASSERT_EQ(Run(With(base, {"--out", (dir_ / "b").string()})), 0) << Stderr();
  const auto a = AdeRows(ReadAll(dir_ / "a" / "dataset_metrics.csv"));
  const auto b = AdeRows(ReadAll(dir_ / "b" / "dataset_metrics.csv"));
  std::vector<std::string> names;
  for (const auto& [name, ade] : a) names.push_back(name);
  const std::vector<std::string> expected = {"cv/eth",
                                             "cv/hotel",
                                             "cv/univ",
                                             "cv/zara1",
                                             "cv/zara2",
                                             "cv/mean",
                                             "cv/zara3_trainonly",
                                             "cv/uni_examples_trainonly",
                                             "atom/eth",
                                             "atom/hotel",
                                             "atom/univ",
                                             "atom/zara1",
                                             "atom/zara2",
                                             "atom/mean",
                                             "atom/zara3_trainonly",
                                             "atom/uni_examples_trainonly"};
  ASSERT_EQ(names, expected);
  ASSERT_EQ(b.size(), 12u) << "without the flag: the five scenes and the mean, per predictor";
  for (int p = 0; p < 2; ++p) {
    double sum = 0.0;
    for (int s = 0; s < 5; ++s) sum += a[8 * p + s].second;
    EXPECT_NEAR(a[8 * p + 5].second, sum / 5, 1e-6) << a[8 * p + 5].first << " is the mean of the five test scenes";
  }
  for (int s = 0; s < 6; ++s) EXPECT_EQ(a[s].second, b[s].second) << a[s].first;
  bool atom_changed = false;
  for (int s = 0; s < 5; ++s) atom_changed = atom_changed || a[8 + s].second != b[6 + s].second;
  EXPECT_TRUE(atom_changed) << "--process-sd-vmax 0.3 left every AToM row as the default's";
}

// One window per scene of `cv,<other>` with `flag value`, with `flag 0` and without the flag:
// CV's rows are the same in all three, `other`'s change with the value, and 0 is the default bit
// for bit.
class BenchCliDatasetFlagTest : public BenchCliTest {
 protected:
  void ExpectChangesOnly(const std::string& other, const std::string& flag, const std::string& value) {
    const std::vector<std::string> base = {"--dataset",     atom::testing::SharedPath("data/ethucy"),
                                           "--predictors",  "cv," + other,
                                           "--goals",       "heading",
                                           "--max-windows", "1",
                                           "--no-plots"};
    ASSERT_EQ(Run(With(base, {flag, value, "--out", (dir_ / "a").string()})), 0) << Stderr();
    ASSERT_EQ(Run(With(base, {flag, "0", "--out", (dir_ / "b").string()})), 0) << Stderr();
    ASSERT_EQ(Run(With(base, {"--out", (dir_ / "c").string()})), 0) << Stderr();
    const auto a = AdeRows(ReadAll(dir_ / "a" / "dataset_metrics.csv"));
    const auto b = AdeRows(ReadAll(dir_ / "b" / "dataset_metrics.csv"));
    EXPECT_EQ(ReadAll(dir_ / "b" / "dataset_metrics.csv"), ReadAll(dir_ / "c" / "dataset_metrics.csv"));
    ASSERT_EQ(a.size(), 12u);
    ASSERT_EQ(b.size(), 12u);
    for (int s = 0; s < 6; ++s) EXPECT_EQ(a[s].second, b[s].second) << a[s].first;
    bool changed = false;
    for (int s = 6; s < 11; ++s) changed = changed || a[s].second != b[s].second;
    EXPECT_TRUE(changed) << flag << " " << value << " left every " << other << " row as the default's";
  }
};

// --noise-from-tracks C reaches AToM's filter; C = 0 is the fixed default.
TEST_F(BenchCliDatasetFlagTest, NoiseFromTracksReachesAtomAndZeroIsTheDefault) {
  ExpectChangesOnly("atom", "--noise-from-tracks", "0.5");
}

// --extrapolate-below S changes a goal-driven predictor's rows (one window per scene holds people
// slower than 0.1 m/s); 0 is off.
TEST_F(BenchCliDatasetFlagTest, ExtrapolateBelowReachesTheGoalDrivenPredictorsAndZeroIsTheDefault) {
  ExpectChangesOnly("sf", "--extrapolate-below", "0.1");
}

// A --dataset flag in a closed-loop run would do nothing: it is refused, naming every such flag,
// before any work.
TEST_F(BenchCliTest, DatasetFlagsInTheClosedLoopAreRefused) {
  const fs::path out = dir_ / "out";
  EXPECT_EQ(Run(With(kQuickRun, {"--out", out.string(), "--max-windows", "3"})), 2);
  EXPECT_TRUE(absl::StrContains(Stderr(), "--max-windows applies to --dataset, not to the closed loop")) << Stderr();
  EXPECT_EQ(Run(With(kQuickRun, {"--out", out.string(), "--train-scenes", "--noise-from-tracks", "0.3"})), 2);
  EXPECT_TRUE(absl::StrContains(Stderr(), "--noise-from-tracks, --train-scenes apply to --dataset")) << Stderr();
  EXPECT_EQ(Run(With(kQuickRun, {"--out", out.string(), "--extrapolate-below", "0.1"})), 2);
  EXPECT_TRUE(absl::StrContains(Stderr(), "--extrapolate-below applies to --dataset")) << Stderr();
  EXPECT_FALSE(fs::exists(out));
}

// Item 18: an unwritable --out was found only after the whole run. The default run (every
// scenario, every predictor) takes minutes; the refusal must come at once.
TEST_F(BenchCliTest, AnUnwritableOutFolderIsRefusedBeforeTheRun) {
  std::ofstream(dir_ / "a_file") << "x";
  for (const fs::path& out : {dir_ / "a_file" / "out", dir_ / "a_file", fs::path("/proc/atom-bench-out")}) {
    SCOPED_TRACE(out.string());
    const auto start = std::chrono::steady_clock::now();
    EXPECT_EQ(Run({"--out", out.string(), "--no-plots"}, {}, seconds(60)), 2) << Stderr();
    EXPECT_LT(std::chrono::steady_clock::now() - start, seconds(20));
    EXPECT_TRUE(absl::StrContains(Stderr(), "--out")) << Stderr();
    EXPECT_FALSE(absl::StrContains(Stderr(), "rounds")) << "no round ran:\n" << Stderr();
  }
}

TEST_F(BenchCliTest, ASecondRunIntoALockedFolderIsRefused) {
  const fs::path out = dir_ / "out";
  fs::create_directories(out);
  const int fd = open((out / ".atom-bench.lock").c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(flock(fd, LOCK_EX | LOCK_NB), 0);
  EXPECT_EQ(Run(With(kQuickRun, {"--out", out.string(), "--no-plots"})), 2);
  EXPECT_TRUE(absl::StrContains(Stderr(), "another atom-bench")) << Stderr();
  EXPECT_FALSE(fs::exists(out / "metrics.csv"));
  close(fd);
  EXPECT_EQ(Run(With(kQuickRun, {"--out", out.string(), "--no-plots"})), 0) << Stderr();
  EXPECT_TRUE(fs::exists(out / "metrics.csv"));
}

// Item 18: after a SIGKILL the folder mixed a new metrics.csv with an old summary.json, and
// *.tmp.<pid> files stayed. Now a killed run leaves the previous set untouched, and the next run
// removes what the killed one (and dead writers before it) left.
TEST_F(BenchCliTest, AKilledRunLeavesThePreviousSetAndTheNextRunRemovesTheLeftovers) {
  const fs::path out = dir_ / "out";
  const std::string plot_a = Script("plot_a.py", R"(
with open(os.path.join(sys.argv[1], "a.png"), "w") as f:
    f.write("a")
)");
  ASSERT_EQ(Run(With(kQuickRun, {"--out", out.string(), "--plot-script", plot_a})), 0) << Stderr();
  const std::string metrics1 = ReadAll(out / "metrics.csv"), summary1 = ReadAll(out / "summary.json");
  const std::string manifest1 = ReadAll(out / "manifest.json");
  ASSERT_EQ(Lines(metrics1), 2);

  // Leftovers of others: a temporary file of a dead process (removed), one of a live process
  // (this test: kept), and the user's own file (kept).
  const std::string dead_tmp = absl::StrCat("metrics.csv.tmp.", DeadPid());
  const std::string live_tmp = absl::StrCat("summary.json.tmp.", getpid());
  std::ofstream(out / dead_tmp) << "stale";
  std::ofstream(out / live_tmp) << "in use";
  std::ofstream(out / "notes.txt") << "mine";

  // Run 2 (2 rounds) is killed while its plot script runs, i.e. after all its data is written.
  const std::string plot_slow = Script("plot_slow.py", R"(
parent = os.getppid()
open(os.path.join(here, "plot_started"), "w").close()
while os.getppid() == parent:
    time.sleep(0.05)
)");
  std::vector<std::string> args = {ATOM_BENCH_PATH, "--scenario", "exchange", "--predictors", "cv",
                                   "--rounds",      "2",          "--out",    out.string(),   "--plot-script",
                                   plot_slow};
  testing::Child child = Spawn(args, dir_ / "stderr2", {.stdout_path = dir_ / "stdout2"});
  ASSERT_GT(child.pid, 0);
  close(child.stdout_fd);
  const auto deadline = std::chrono::steady_clock::now() + seconds(240);
  while (!fs::exists(dir_ / "plot_started") && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(fs::exists(dir_ / "plot_started")) << dir_.Read("stderr2");
  kill(child.pid, SIGKILL);
  EXPECT_EQ(WaitExit(child.pid, seconds(20)), 128 + SIGKILL);

  EXPECT_EQ(ReadAll(out / "metrics.csv"), metrics1) << "the killed run's metrics must not be in the folder";
  EXPECT_EQ(ReadAll(out / "summary.json"), summary1);
  EXPECT_EQ(ReadAll(out / "manifest.json"), manifest1);
  EXPECT_TRUE(fs::exists(out / "a.png"));
  const fs::path killed_staging = out / absl::StrCat(".atom-bench-staging.", child.pid);
  ASSERT_TRUE(fs::is_directory(killed_staging));
  EXPECT_EQ(Lines(ReadAll(killed_staging / "metrics.csv")), 3) << "run 2's data stayed in its staging folder";
  EXPECT_FALSE(fs::exists(out / dead_tmp)) << "run 2 removed the dead writer's temporary file";
  EXPECT_TRUE(fs::exists(out / live_tmp));

  // Run 3 completes: the killed run's staging folder goes, the set is run 3's alone.
  ASSERT_EQ(Run({"--scenario", "exchange", "--predictors", "cv", "--rounds", "2", "--out", out.string(), "--no-plots"}),
            0)
      << Stderr();
  EXPECT_TRUE(absl::StrContains(Stderr(), killed_staging.filename().string())) << Stderr();
  EXPECT_TRUE(Matching(out, ".atom-bench-staging.").empty());
  EXPECT_EQ(Lines(ReadAll(out / "metrics.csv")), 3);
  EXPECT_FALSE(fs::exists(out / "a.png")) << "run 1's plot is not part of run 3's set";
  const std::map<std::string, std::int64_t> listed = Listed(out, "closed_loop");
  ASSERT_EQ(listed.size(), 4u);
  for (const auto& [name, bytes] : listed) {
    EXPECT_EQ(static_cast<std::int64_t>(fs::file_size(out / name)), bytes) << name;
  }
  EXPECT_EQ(ReadAll(out / "notes.txt"), "mine");
  EXPECT_TRUE(fs::exists(out / live_tmp));
  const json manifest = json::parse(ReadAll(out / "manifest.json"));
  EXPECT_EQ(manifest["sets"]["closed_loop"]["command"].back(), "--no-plots");
}

// Item 18: stdout on /dev/full exited 0.
TEST_F(BenchCliTest, StdoutOnAFullDeviceIsAnError) {
  const fs::path out = dir_ / "out";
  const int rc = Run(With(kQuickRun, {"--out", out.string(), "--no-plots"}), "/dev/full");
  EXPECT_NE(rc, 0);
  EXPECT_EQ(rc, 1) << Stderr();
  EXPECT_TRUE(absl::StrContains(Stderr(), "stdout")) << Stderr();
}

// Item 19: `--prior-vmax nan` was accepted and then blamed on --predictors. Every numeric flag
// is checked under its own name, before any work.
TEST_F(BenchCliTest, EveryOutOfRangeNumberIsAFlagErrorNamingTheFlag) {
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--prior-vmax", "nan"}, "--prior-vmax"},
      {{"--dataset", "/nonexistent", "--prior-vmax", "nan"}, "--prior-vmax"},
      {{"--prior-vmax", "inf"}, "--prior-vmax"},
      {{"--prior-vmax", "1e400"}, "--prior-vmax"},
      {{"--prior-vmax", "0"}, "--prior-vmax"},
      {{"--prior-vmax", "-1"}, "--prior-vmax"},
      {{"--prior-distance", "nan"}, "--prior-distance"},
      {{"--prior-distance", "-0.1"}, "--prior-distance"},
      {{"--dataset", "/nonexistent", "--process-sd-vmax", "nan"}, "--process-sd-vmax"},
      {{"--dataset", "/nonexistent", "--process-sd-vmax", "-0.1"}, "--process-sd-vmax"},
      {{"--dataset", "/nonexistent", "--process-sd-distance", "6"}, "--process-sd-distance"},
      {{"--dataset", "/nonexistent", "--noise-from-tracks", "-1"}, "--noise-from-tracks"},
      {{"--dataset", "/nonexistent", "--noise-from-tracks", "inf"}, "--noise-from-tracks"},
      {{"--dataset", "/nonexistent", "--extrapolate-below", "-0.1"}, "--extrapolate-below"},
      {{"--dataset", "/nonexistent", "--extrapolate-below", "nan"}, "--extrapolate-below"},
      {{"--dataset", "/nonexistent", "--extrapolate-below", "3"}, "--extrapolate-below"},
      {{"--seeds", "0"}, "--seeds"},
      {{"--seeds", "99999999999"}, "--seeds"},
      {{"--seeds", "10001"}, "--seeds"},
      {{"--seed", "-1"}, "--seed"},
      {{"--seed", "18446744073709551615", "--seeds", "2"}, "--seed"},
      {{"--human-noise", "-0.01"}, "--human-noise"},
      {{"--human-noise", "nan"}, "--human-noise"},
      {{"--human-noise", "inf"}, "--human-noise"},
      {{"--human-noise", "1.5"}, "--human-noise"},
      {{"--dataset", "/nonexistent", "--human-noise", "0.05"}, "--human-noise"},
      {{"--rounds", "-1"}, "--rounds"},
      {{"--rounds", "nan"}, "--rounds"},
      {{"--jobs", "0"}, "--jobs"},
      {{"--jobs", "65"}, "--jobs"},
      {{"--max-windows", "-1"}, "--max-windows"},
      {{"--render-width", "1e9"}, "--render-width"},
      {{"--out", ""}, "--out"},
      {{"--plot-script", "/nonexistent/plots.py"}, "--plot-script"},
  };
  for (const auto& [args, flag] : cases) {
    SCOPED_TRACE(absl::StrCat(args[0], " ", args.size() > 1 ? args[1] : ""));
    std::vector<std::string> full = args;
    full.insert(full.end(), {"--out", (dir_ / "never").string()});
    if (args[0] == "--out") full = args;
    EXPECT_EQ(Run(full, {}, seconds(60)), 2) << Stderr();
    const std::string err = Stderr();
    EXPECT_TRUE(absl::StrContains(err, flag)) << err;
    if (flag == "--prior-vmax") {
      EXPECT_FALSE(absl::StrContains(err, "--predictors")) << err;
    }
    EXPECT_FALSE(fs::exists(dir_ / "never" / "metrics.csv"));
  }
  EXPECT_FALSE(fs::exists(dir_ / "never")) << "a refused run leaves no output folder behind";
}

}  // namespace
}  // namespace atom
