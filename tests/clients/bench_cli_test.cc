// The real atom-bench binary as a subprocess (issue 12 item 17): the plot script runs without a
// shell (an --out full of quotes injects nothing) and its exit status is reported.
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
with open(os.path.join(sys.argv[1], "fake_plot.png"), "w") as f:
    f.write("not really a PNG")
)");
  ASSERT_EQ(Run(With(kQuickRun, {"--out", out.string(), "--plot-script", script})), 0) << Stderr();
  EXPECT_FALSE(fs::exists(injected)) << "the shell ran the injected command";
  EXPECT_FALSE(fs::exists("INJECTED"));
  const json argv = json::parse(ReadAll(dir_ / "argv.json"));
  ASSERT_EQ(argv.size(), 2u) << argv;
  EXPECT_EQ(argv[1].get<std::string>(), fs::absolute(out).string());
  EXPECT_EQ(ReadAll(out / "fake_plot.png"), "not really a PNG");
}

TEST_F(BenchCliTest, AFailingPlotScriptIsReportedWithItsExitStatus) {
  const fs::path out = dir_ / "out";
  const std::string script = Script("plot.py", "sys.exit(3)\n");
  EXPECT_EQ(Run(With(kQuickRun, {"--out", out.string(), "--plot-script", script})), 1);
  EXPECT_TRUE(absl::StrContains(Stderr(), "exited with status 3")) << Stderr();
  EXPECT_EQ(Lines(ReadAll(out / "metrics.csv")), 2) << "header + 1 round";
}

}  // namespace
}  // namespace atom
