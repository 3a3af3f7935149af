// The real atom-bridge binary as a subprocess against an in-process atomd on a loopback port:
// a slice of ETH replayed (ids, horizon, finite numbers, times, CV's first point = p + v·dt;
// AToM's θ̂ and solver status), a CSV file with bad lines, JSON lines on stdin, a server restart
// in the middle of a live stream (every observation still gets exactly one line, in order), bad
// JSON lines that used to abort the process (numbers beyond double's range, deep nesting, huge
// lines, invalid UTF-8: each reported and skipped), and bad flags (exit 2 naming the flag,
// including out-of-range numbers and an --input that is a directory).
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "tests/server/test_server.h"
#include "tests/testing/subprocess.h"

namespace atom {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using std::chrono::milliseconds;
using std::chrono::seconds;

using testing::Child;
using testing::LineReader;
using testing::Spawn;
using testing::WaitExit;

void WriteLine(int fd, const std::string& line) {
  const std::string text = line + "\n";
  ASSERT_EQ(write(fd, text.data(), text.size()), static_cast<ssize_t>(text.size()));
}

// Every line until EOF (each parsed; a line that is not JSON fails the test).
std::vector<json> RestAsJson(LineReader& reader, milliseconds timeout) {
  std::vector<json> lines;
  while (std::optional<std::string> line = reader.Next(timeout)) {
    json j = json::parse(*line, nullptr, false);
    EXPECT_FALSE(j.is_discarded()) << *line;
    lines.push_back(std::move(j));
  }
  EXPECT_TRUE(reader.eof()) << "no EOF within the timeout";
  return lines;
}

// Runs the bridge with `stdin_lines` on its stdin (then closed): exit code, stdout lines.
struct BridgeRun {
  int exit_code = -2;
  std::vector<json> lines;
};

bool Finite(const json& v) { return v.is_number() && std::isfinite(v.get<double>()); }

class BridgeTest : public ::testing::Test {
 protected:
  std::string Stderr() const { return dir_.Read("stderr"); }
  BridgeRun RunBridge(std::vector<std::string> args, const std::vector<std::string>& stdin_lines = {}) {
    args.insert(args.begin(), ATOM_BRIDGE_PATH);
    Child child = Spawn(args, dir_ / "stderr", {.pipe_stdin = true});
    BridgeRun run;
    if (child.pid < 0) return run;
    for (const std::string& line : stdin_lines) WriteLine(child.stdin_fd, line);
    close(child.stdin_fd);
    LineReader reader(child.stdout_fd);
    run.lines = RestAsJson(reader, seconds(60));
    close(child.stdout_fd);
    run.exit_code = WaitExit(child.pid, seconds(20));
    return run;
  }
  testing::ScratchDir dir_{"atom-bridge-test"};
};

// One ETH row.
struct Row {
  double frame = 0.0;
  std::int64_t id = 0;
  double x = 0.0, y = 0.0;
};

// The rows of the first `frames` frame ids of eth.txt, written to `path` unchanged.
std::vector<std::vector<Row>> EthSlice(int frames, const fs::path& path) {
  std::ifstream in(std::string(ATOM_SHARED_DIR) + "/data/ethucy/eth.txt");
  EXPECT_TRUE(in) << "cannot open eth.txt under " << ATOM_SHARED_DIR;
  std::ofstream out(path);
  std::vector<std::vector<Row>> by_frame;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    Row row;
    double id = 0.0;
    if (!(fields >> row.frame >> id >> row.x >> row.y)) continue;
    row.id = static_cast<std::int64_t>(id);
    if (by_frame.empty() || by_frame.back().front().frame != row.frame) {
      if (static_cast<int>(by_frame.size()) == frames) break;
      by_frame.emplace_back();
    }
    by_frame.back().push_back(row);
    out << line << "\n";
  }
  return by_frame;
}

TEST_F(BridgeTest, ReplaysAnEthSliceOneLinePerFrameWithCvFirstPointAtPositionPlusVelocityTimesDt) {
  constexpr int kFrames = 30, kHorizon = 12;
  constexpr double kDt = 0.4;
  const std::vector<std::vector<Row>> frames = EthSlice(kFrames, dir_ / "eth_slice.txt");
  ASSERT_EQ(frames.size(), static_cast<std::size_t>(kFrames));
  auto server = testing::TestServer::Start();
  ASSERT_NE(server, nullptr);

  const BridgeRun run = RunBridge({"--input", (dir_ / "eth_slice.txt").string(), "--server", server->server->address(),
                                   "--predictor", "cv", "--horizon", std::to_string(kHorizon)});
  ASSERT_EQ(run.exit_code, 0) << Stderr();
  ASSERT_EQ(run.lines.size(), frames.size()) << Stderr();
  double previous_t = -1e300;
  std::set<std::int64_t> previous_ids;
  int previous_session = 0;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const json& line = run.lines[k];
    SCOPED_TRACE(line.dump());
    ASSERT_FALSE(line.contains("skipped") || line.contains("error"));
    EXPECT_EQ(line["step"], static_cast<int>(k));
    const double t = line["t"].get<double>();
    EXPECT_NEAR(t, frames[k].front().frame * kDt / 10.0, 1e-9);  // 10 frame ids per 0.4 s step
    EXPECT_GT(t, previous_t);
    previous_t = t;
    EXPECT_EQ(line["predictor"], "cv");
    EXPECT_TRUE(line["solver"].is_null());

    std::map<std::int64_t, const Row*> expected;
    for (const Row& r : frames[k]) expected[r.id] = &r;
    const json& agents = line["agents"];
    ASSERT_EQ(agents.size(), expected.size());
    std::set<std::int64_t> ids;
    auto row = expected.begin();
    for (const json& a : agents) {
      const std::int64_t id = a["id"].get<std::int64_t>();
      ids.insert(id);
      ASSERT_EQ(id, row->first);  // ascending ids, the frame's people exactly
      EXPECT_EQ(a["kind"], "human");
      const Row& r = *row->second;
      ++row;
      EXPECT_DOUBLE_EQ(a["x"].get<double>(), r.x);
      EXPECT_DOUBLE_EQ(a["y"].get<double>(), r.y);
      // Velocity: backward difference to the previous frame if the person was in it, else 0.
      double vx = 0.0, vy = 0.0;
      if (k > 0) {
        for (const Row& p : frames[k - 1]) {
          if (p.id == id) {
            vx = (r.x - p.x) / kDt;
            vy = (r.y - p.y) / kDt;
          }
        }
      }
      EXPECT_NEAR(a["vx"].get<double>(), vx, 1e-9);
      EXPECT_NEAR(a["vy"].get<double>(), vy, 1e-9);
      const json& trajectory = a["trajectory"];
      ASSERT_EQ(trajectory.size(), static_cast<std::size_t>(kHorizon));
      for (const json& point : trajectory) {
        ASSERT_EQ(point.size(), 2u);
        EXPECT_TRUE(Finite(point[0]) && Finite(point[1])) << point;
      }
      EXPECT_NEAR(trajectory[0][0].get<double>(), r.x + vx * kDt, 1e-9);
      EXPECT_NEAR(trajectory[0][1].get<double>(), r.y + vy * kDt, 1e-9);
      EXPECT_NEAR(trajectory[kHorizon - 1][0].get<double>(), r.x + vx * kDt * kHorizon, 1e-9);
    }
    // A new session exactly when the set of people changes.
    const int session = line["session"].get<int>();
    EXPECT_EQ(session, ids == previous_ids ? previous_session : previous_session + 1);
    previous_ids = ids;
    previous_session = session;
  }
}

TEST_F(BridgeTest, AtomWithFixedHumansGivesThetaCovarianceAndSolverStatusAndSkipsFramesMissingOne) {
  EthSlice(30, dir_ / "eth_slice.txt");  // people 2 and 3 are both present from frame 5 (id 830) on
  auto server = testing::TestServer::Start();
  ASSERT_NE(server, nullptr);
  const BridgeRun run = RunBridge({"--input", (dir_ / "eth_slice.txt").string(), "--server", server->server->address(),
                                   "--predictor", "atom", "--humans", "2,3", "--oracle-goals", "--max-steps", "9"});
  ASSERT_EQ(run.exit_code, 0) << Stderr();
  ASSERT_EQ(run.lines.size(), 9u) << Stderr();
  for (int k = 0; k < 9; ++k) {
    const json& line = run.lines[k];
    SCOPED_TRACE(line.dump());
    EXPECT_EQ(line["step"], k);
    if (k < 5) {
      ASSERT_TRUE(line.contains("skipped"));
      EXPECT_TRUE(absl::StrContains(line["skipped"].get<std::string>(), "3")) << "names the missing agent";
      continue;
    }
    ASSERT_TRUE(line.contains("agents"));
    EXPECT_EQ(line["session"], 1);  // one fixed set: one session
    ASSERT_EQ(line["agents"].size(), 2u);
    EXPECT_EQ(line["agents"][0]["id"], 2);
    EXPECT_EQ(line["agents"][1]["id"], 3);
    for (const json& a : line["agents"]) {
      ASSERT_EQ(a["theta"].size(), 2u);
      EXPECT_GT(a["theta"][0].get<double>(), 0.0);  // v_max
      EXPECT_EQ(a["trajectory"].size(), 12u);       // the default horizon
    }
    ASSERT_EQ(line["theta_cov"].size(), 4u);
    for (const json& row : line["theta_cov"]) {
      ASSERT_EQ(row.size(), 4u);
      for (const json& v : row) EXPECT_TRUE(Finite(v));
    }
    ASSERT_TRUE(line["solver"].is_object());
    EXPECT_FALSE(line["solver"]["status"].get<std::string>().empty());
  }
}

TEST_F(BridgeTest, CsvBadLinesAreNamedOnStderrAndTheGoodStepsStillCome) {
  std::ofstream(dir_ / "data.csv") << "t,id,x,y,vx,vy\n"    // 1
                                      "0.0,1,0,0,1,0\n"     // 2
                                      "0.0,2,5,5,0,-1\n"    // 3
                                      "oops,1,2,3,4,5\n"    // 4: not a number
                                      "0.5,1,0.5,0,1,0\n"   // 5
                                      "0.5,2,5,4.5,0,-1\n"  // 6
                                      "0.5,3,1,2\n"         // 7: 4 columns under a 6-column header
                                      "1.0,1,1.0,0,1,0\n"   // 8
                                      "1.0,2,5,4,0,-1\n";   // 9
  auto server = testing::TestServer::Start();
  ASSERT_NE(server, nullptr);
  const BridgeRun run = RunBridge({"--input", (dir_ / "data.csv").string(), "--server", server->server->address(),
                                   "--predictor", "cv", "--horizon", "4"});
  ASSERT_EQ(run.exit_code, 0) << Stderr();
  const std::string err = Stderr();
  EXPECT_TRUE(absl::StrContains(err, "data.csv:4:")) << err;
  EXPECT_TRUE(absl::StrContains(err, "data.csv:7:")) << err;
  EXPECT_FALSE(absl::StrContains(err, "data.csv:5:")) << err;
  ASSERT_EQ(run.lines.size(), 3u) << err;
  for (int k = 0; k < 3; ++k) {
    const json& line = run.lines[k];
    SCOPED_TRACE(line.dump());
    EXPECT_NEAR(line["t"].get<double>(), 0.5 * k, 1e-12);
    ASSERT_EQ(line["agents"].size(), 2u);
    // The file's velocities, and dt = its median step 0.5 s.
    const json& a1 = line["agents"][0];
    EXPECT_NEAR(a1["trajectory"][0][0].get<double>(), 0.5 * k + 1.0 * 0.5, 1e-12);
    const json& a2 = line["agents"][1];
    EXPECT_NEAR(a2["trajectory"][0][1].get<double>(), 5.0 - 0.5 * k - 0.5, 1e-12);
    EXPECT_EQ(a2["trajectory"].size(), 4u);
  }
}

TEST_F(BridgeTest, JsonLinesOnStdinWithARobotAndBadLines) {
  auto server = testing::TestServer::Start();
  ASSERT_NE(server, nullptr);
  const BridgeRun run = RunBridge(
      {"--server", server->server->address(), "--predictor", "cv", "--dt", "0.2", "--horizon", "3", "--robot", "9",
       "--humans", "1"},
      {
          R"({"t":0,"agents":[{"id":1,"x":0,"y":0},{"id":9,"x":3,"y":0,"vx":-1,"vy":0},{"id":4,"x":9,"y":9}]})",
          R"({"t":0.2,"agents":[{"id":1,"x":0.2,"y":0},{"id":9,"x":2.8,"y":0,"vx":-1,"vy":0}]})",
          R"(this is not json)",                                    // 3
          R"({"t":0.1,"agents":[]})",                               // 4: t goes back
          R"({"t":0.4,"agents":[{"id":1,"x":0.4,"y":0}]})",         // 5: the robot is missing
          R"({"t":0.6,"agents":[{"id":1,"x":0.6,"y":0,"vx":1}]})",  // 6: vx without vy
          "",                                                       // 7: blank, ignored
          R"({"t":0.8,"agents":[{"id":"a","x":0,"y":0}]})",         // 8: id not a number
          R"({"t":1.0,"agents":[{"id":9,"x":2.0,"y":0,"vx":-1,"vy":0},{"id":1,"x":1.0,"y":0}]})",
      });
  ASSERT_EQ(run.exit_code, 0) << Stderr();
  const std::string err = Stderr();
  for (const char* where : {"<stdin>:3:", "<stdin>:4:", "<stdin>:6:", "<stdin>:8:"}) {
    EXPECT_TRUE(absl::StrContains(err, where)) << where << "\n" << err;
  }
  EXPECT_FALSE(absl::StrContains(err, "<stdin>:7:")) << err;
  ASSERT_EQ(run.lines.size(), 4u) << err;
  EXPECT_EQ(run.lines[0]["step"], 0);
  // Line 2: person 1's velocity from the backward difference (0.2 m in 0.2 s), the robot's given.
  const json& second = run.lines[1];
  ASSERT_EQ(second["agents"].size(), 2u) << second;
  EXPECT_EQ(second["agents"][0]["id"], 1);
  EXPECT_EQ(second["agents"][0]["kind"], "human");
  EXPECT_NEAR(second["agents"][0]["trajectory"][0][0].get<double>(), 0.2 + 1.0 * 0.2, 1e-12);
  EXPECT_EQ(second["agents"][1]["id"], 9);
  EXPECT_EQ(second["agents"][1]["kind"], "robot");
  EXPECT_NEAR(second["agents"][1]["trajectory"][0][0].get<double>(), 2.8 - 0.2, 1e-12);
  // Line 5: skipped, naming the robot.
  EXPECT_NEAR(run.lines[2]["t"].get<double>(), 0.4, 1e-12);
  ASSERT_TRUE(run.lines[2].contains("skipped")) << run.lines[2];
  EXPECT_TRUE(absl::StrContains(run.lines[2]["skipped"].get<std::string>(), "9"));
  // Line 9: velocity against line 5 (the previous accepted frame): (1.0 − 0.4) / 0.6.
  const json& last = run.lines[3];
  EXPECT_EQ(last["step"], 3);
  EXPECT_NEAR(last["agents"][0]["vx"].get<double>(), 1.0, 1e-12) << last;
  EXPECT_EQ(last["session"], 1);
}

// Issue 12 item 16: `{"x":1e400}` used to abort the bridge (an uncaught nlohmann::out_of_range).
// Every bad line is reported with its line number and skipped; the lines after it are answered.
TEST_F(BridgeTest, LinesThatUsedToAbortAreReportedAndSkippedAndLaterLinesAnswered) {
  auto server = testing::TestServer::Start();
  ASSERT_NE(server, nullptr);
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  const std::string bad_utf8 = std::string(R"({"t":6,"agents":[{"id":1,"x":0,"y":0,"name":")") + "\xff\xfe" + R"("}]})";
  const std::string with_nul = std::string(R"({"t":6.5,"agents":[{"id":1,"x":0,"y":0}]})") + std::string(1, '\0');
  const BridgeRun run =
      RunBridge({"--server", server->server->address(), "--predictor", "cv", "--dt", "0.5", "--horizon", "2"},
                {
                    R"({"t":0,"agents":[{"id":1,"x":0,"y":0}]})",      // 1: answered
                    R"({"t":1,"agents":[{"id":1,"x":1e400,"y":0}]})",  // 2: x beyond double
                    R"({"t":2,"agents":[{"id":1e400,"x":0,"y":0}]})",  // 3: id beyond double
                    R"({"t":-1e999,"agents":[]})",                     // 4: t beyond double
                    absl::StrCat(R"({"t":3,"agents":[{"id":1,"x":1)", std::string(400, '0'), R"(,"y":0}]})"),  // 5
                    absl::StrCat(R"({"t":4,"agents":[{"id":1,"x":0.4,"y":0}],"extra":)", deep, "}"),    // 6: fine
                    absl::StrCat(R"({"t":5,"agents":[],"pad":")", std::string(1100000, 'x'), R"("})"),  // 7: > 1 MiB
                    bad_utf8,                                        // 8: invalid UTF-8
                    with_nul,                                        // 9: a NUL byte
                    R"({"t":7,"agents":[{"id":1,"x":0.7,"y":0}]})",  // 10: answered
                });
  ASSERT_EQ(run.exit_code, 0) << Stderr().substr(0, 4000);
  const std::string err = Stderr();
  for (const char* where :
       {"<stdin>:2:", "<stdin>:3:", "<stdin>:4:", "<stdin>:5:", "<stdin>:7:", "<stdin>:8:", "<stdin>:9:"}) {
    EXPECT_TRUE(absl::StrContains(err, where)) << where << "\n" << err.substr(0, 4000);
  }
  EXPECT_TRUE(absl::StrContains(err, "<stdin>:2: a number is out of range")) << err.substr(0, 4000);
  EXPECT_TRUE(absl::StrContains(err, "<stdin>:7: longer than")) << err.substr(0, 4000);
  EXPECT_TRUE(absl::StrContains(err, "<stdin>:9: contains a NUL byte")) << err.substr(0, 4000);
  EXPECT_FALSE(absl::StrContains(err, "<stdin>:6:")) << "deep nesting under an ignored key is fine";
  EXPECT_FALSE(absl::StrContains(err, "<stdin>:10:"));
  EXPECT_LT(err.size(), 20000u) << "messages quote bad values briefly, not whole lines";
  ASSERT_EQ(run.lines.size(), 3u) << err.substr(0, 4000);
  EXPECT_NEAR(run.lines[0]["t"].get<double>(), 0.0, 1e-12);
  EXPECT_TRUE(run.lines[0].contains("agents")) << run.lines[0];
  EXPECT_NEAR(run.lines[1]["t"].get<double>(), 4.0, 1e-12);
  ASSERT_TRUE(run.lines[1].contains("agents")) << run.lines[1];
  EXPECT_NEAR(run.lines[1]["agents"][0]["x"].get<double>(), 0.4, 1e-12);
  EXPECT_NEAR(run.lines[2]["t"].get<double>(), 7.0, 1e-12);
  ASSERT_TRUE(run.lines[2].contains("agents")) << run.lines[2];
  EXPECT_NEAR(run.lines[2]["agents"][0]["x"].get<double>(), 0.7, 1e-12);
  EXPECT_EQ(run.lines[2]["step"], 2);
}

// The same bad number in a JSON-lines file (not stdin): reported with the file's name.
TEST_F(BridgeTest, AJsonLinesFileWithAnOutOfRangeNumberIsReportedByFileAndLine) {
  auto server = testing::TestServer::Start();
  ASSERT_NE(server, nullptr);
  std::ofstream(dir_ / "live.jsonl") << R"({"t":1,"agents":[{"id":1,"x":1e400,"y":0}]})"
                                        "\n"
                                        R"({"t":2,"agents":[{"id":1,"x":2,"y":0}]})"
                                        "\n";
  const BridgeRun run = RunBridge({"--input", (dir_ / "live.jsonl").string(), "--server", server->server->address(),
                                   "--predictor", "cv", "--dt", "1"});
  ASSERT_EQ(run.exit_code, 0) << Stderr();
  EXPECT_TRUE(absl::StrContains(Stderr(), "live.jsonl:1: a number is out of range")) << Stderr();
  ASSERT_EQ(run.lines.size(), 1u) << Stderr();
  EXPECT_NEAR(run.lines[0]["agents"][0]["x"].get<double>(), 2.0, 1e-12);
}

TEST_F(BridgeTest, AServerRestartLosesNoObservation) {
  constexpr int kPerPhase = 10;
  auto server = testing::TestServer::Start();
  ASSERT_NE(server, nullptr);
  const int port = server->server->port();
  Child child = Spawn({ATOM_BRIDGE_PATH, "--server", server->server->address(), "--predictor", "cv", "--dt", "0.1",
                       "--horizon", "5", "--timeout", "5"},
                      dir_ / "stderr", {.pipe_stdin = true});
  ASSERT_GT(child.pid, 0);
  LineReader reader(child.stdout_fd);
  auto frame = [](int k) {
    return absl::StrCat(R"({"t":)", 0.1 * k, R"(,"agents":[{"id":7,"x":)", 0.1 * k, R"(,"y":0},{"id":8,"x":5,"y":)",
                        -0.05 * k, "}]}");
  };
  std::vector<json> lines;
  for (int k = 0; k < kPerPhase; ++k) WriteLine(child.stdin_fd, frame(k));
  for (int k = 0; k < kPerPhase; ++k) {
    std::optional<std::string> line = reader.Next(seconds(20));
    ASSERT_TRUE(line.has_value()) << "line " << k << "\n" << Stderr();
    lines.push_back(json::parse(*line));
  }

  server->server->Shutdown(absl::ZeroDuration());
  server.reset();
  for (int k = kPerPhase; k < 2 * kPerPhase; ++k) WriteLine(child.stdin_fd, frame(k));
  std::this_thread::sleep_for(milliseconds(1500));  // several failed attempts, growing backoff
  EXPECT_FALSE(reader.Next(milliseconds(10)).has_value()) << "no answer while the server is down";

  server::ServerOptions options = testing::TestServerOptions();
  options.listen = absl::StrCat("127.0.0.1:", port);
  server = testing::TestServer::Start(options);
  ASSERT_NE(server, nullptr);
  for (int k = 2 * kPerPhase; k < 3 * kPerPhase; ++k) WriteLine(child.stdin_fd, frame(k));
  close(child.stdin_fd);
  for (json& j : RestAsJson(reader, seconds(30))) lines.push_back(std::move(j));
  close(child.stdout_fd);
  ASSERT_EQ(WaitExit(child.pid, seconds(20)), 0) << Stderr();

  const std::string err = Stderr();
  ASSERT_EQ(lines.size(), static_cast<std::size_t>(3 * kPerPhase)) << err;
  int later_session = 0;
  for (int k = 0; k < 3 * kPerPhase; ++k) {
    const json& line = lines[k];
    SCOPED_TRACE(line.dump());
    EXPECT_EQ(line["step"], k);
    EXPECT_NEAR(line["t"].get<double>(), 0.1 * k, 1e-12);
    ASSERT_TRUE(line.contains("agents"));
    EXPECT_NEAR(line["agents"][0]["x"].get<double>(), 0.1 * k, 1e-12);  // its own observation
    if (k < kPerPhase) {
      EXPECT_EQ(line["session"], 1);
    } else {
      if (later_session == 0) later_session = line["session"].get<int>();
      EXPECT_GT(later_session, 1);                // a new session after the restart...
      EXPECT_EQ(line["session"], later_session);  // ...and only one
    }
  }
  EXPECT_TRUE(absl::StrContains(err, "reconnected")) << err;
  EXPECT_TRUE(absl::StrContains(err, "restarts")) << err;  // the predictor's state restarts
  EXPECT_FALSE(server->log.Events("session_created").empty());
}

// --predictor is checked against the server's ListPredictors, not a list built into the bridge.
TEST_F(BridgeTest, AKindTheServerDoesNotOfferExitsWithTwoNamingTheServersKinds) {
  std::ofstream(dir_ / "slice.txt") << "0\t1\t0.0\t0.0\n10\t1\t0.5\t0.0\n";
  auto server = testing::TestServer::Start();
  ASSERT_NE(server, nullptr);
  const BridgeRun run = RunBridge(
      {"--input", (dir_ / "slice.txt").string(), "--server", server->server->address(), "--predictor", "kalman_cv"});
  const std::string err = Stderr();
  EXPECT_EQ(run.exit_code, 2) << err;
  EXPECT_TRUE(run.lines.empty());
  EXPECT_TRUE(absl::StrContains(err, "--predictor 'kalman_cv'")) << err;
  EXPECT_TRUE(absl::StrContains(err, "it offers: atom, game_static, cv, sf")) << err;
  EXPECT_TRUE(server->log.Events("session_created").empty()) << "no session for a kind the server lacks";
}

// A frame of 20 people (a tracker's positions and velocities): above the joint game's 16 it is
// skipped, naming --local-games; with --local-games 2 every person gets an AToM prediction from
// a local game, θ̂ included.
TEST_F(BridgeTest, ACrowdOfTwentyNeedsLocalGamesAndThenEveryoneIsPredicted) {
  auto server = testing::TestServer::Start();
  ASSERT_NE(server, nullptr);
  std::vector<std::string> frames;
  for (int t = 0; t < 3; ++t) {
    std::string agents;
    for (int i = 0; i < 20; ++i) {
      // Two files of ten walking towards each other along x, 1 m apart in y.
      const double dir = i < 10 ? 1.0 : -1.0, x = (i < 10 ? -5.0 : 5.0) + dir * 0.4 * t, y = (i % 10) * 1.0;
      absl::StrAppend(&agents, i > 0 ? "," : "", R"({"id":)", i + 1, R"(,"x":)", x, R"(,"y":)", y, R"(,"vx":)", dir,
                      R"(,"vy":0})");
    }
    frames.push_back(absl::StrCat(R"({"t":)", 0.4 * t, R"(,"agents":[)", agents, "]}"));
  }
  const std::vector<std::string> base = {
      "--server", server->server->address(), "--predictor", "atom", "--dt", "0.4", "--horizon", "4"};
  const BridgeRun joint = RunBridge(base, frames);
  ASSERT_EQ(joint.exit_code, 0) << Stderr();
  ASSERT_EQ(joint.lines.size(), 3u);
  for (const json& line : joint.lines) {
    ASSERT_TRUE(line.contains("skipped")) << line;
    EXPECT_TRUE(absl::StrContains(line["skipped"].get<std::string>(), "--local-games")) << line;
  }
  std::vector<std::string> local = base;
  local.insert(local.end(), {"--local-games", "2"});
  const BridgeRun run = RunBridge(local, frames);
  ASSERT_EQ(run.exit_code, 0) << Stderr();
  ASSERT_EQ(run.lines.size(), 3u) << Stderr();
  for (const json& line : run.lines) {
    ASSERT_FALSE(line.contains("skipped")) << line;
    ASSERT_EQ(line["agents"].size(), 20u);
    for (const json& agent : line["agents"]) {
      ASSERT_EQ(agent["trajectory"].size(), 4u) << agent;  // the 4 predicted steps
      for (const json& knot : agent["trajectory"]) EXPECT_TRUE(Finite(knot[0]) && Finite(knot[1])) << agent;
      ASSERT_EQ(agent["theta"].size(), 2u) << agent;
    }
  }
  // Person 1 walks +x at 1 m/s: its prediction moves on +x.
  const json& first = run.lines[2]["agents"][0];
  EXPECT_NEAR(first["vx"].get<double>(), 1.0, 1e-9) << first;
  EXPECT_GT(first["trajectory"][3][0].get<double>(), first["x"].get<double>() + 0.5) << first;
}

TEST_F(BridgeTest, BadFlagsExitWithTwoAndSayWhatIsWrong) {
  std::ofstream(dir_ / "slice.txt") << "0\t1\t0.0\t0.0\n10\t1\t0.5\t0.0\n";
  const std::string slice = (dir_ / "slice.txt").string();
  // Directories given as --input (issue 12 item 16: the sgan/csv loaders aborted on EISDIR, the
  // JSON-lines reader took the read error for an empty input).
  fs::create_directories(dir_ / "frames.jsonl");
  fs::create_directories(dir_ / "frames.csv");
  const std::string jsonl_dir = (dir_ / "frames.jsonl").string(), csv_dir = (dir_ / "frames.csv").string();
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--input", slice, "--predictor", ""}, "--predictor"},
      {{"--input", slice, "--humans", "1,x"}, "--humans"},
      {{"--input", slice, "--humans", "1,1"}, "twice"},
      {{"--input", slice, "--robot", "1", "--humans", "1"}, "--robot"},
      {{"--input", slice, "--goal", "3:1"}, "--goal"},
      {{"--input", slice, "--dt", "-1"}, "--dt"},
      {{"--input", slice, "--horizon", "0"}, "--horizon"},
      {{"--input", slice, "--local-games", "-1"}, "--local-games"},
      {{"--input", slice, "--local-games", "64"}, "--local-games"},
      {{"--input", slice, "--format", "xml"}, "--format"},
      {{"--input", "/nonexistent/eth.txt"}, "/nonexistent/eth.txt"},
      {{"--dt", "0.4", "--oracle-goals"}, "--oracle-goals"},
      {{}, "--dt"},  // JSON lines on stdin need --dt
      {{"--input", slice, "--auth-token-file", "/nonexistent/token"}, "--auth-token-file"},
      {{"--no-such-flag"}, "no-such-flag"},
      {{"--input", dir_.path().string()}, "directory"},
      {{"--input", jsonl_dir, "--dt", "0.4"}, "directory"},
      {{"--input", csv_dir}, "directory"},
      {{"--input", jsonl_dir, "--format", "sgan"}, "--input"},
      // Every numeric flag's range (issue 12 item 19), each error naming the flag.
      {{"--input", slice, "--timeout", "1e300"}, "--timeout"},
      {{"--input", slice, "--timeout", "nan"}, "--timeout"},
      {{"--input", slice, "--timeout", "inf"}, "--timeout"},
      {{"--input", slice, "--timeout", "0"}, "--timeout"},
      {{"--input", slice, "--timeout", "86401"}, "--timeout"},
      {{"--input", slice, "--radius", "nan"}, "--radius"},
      {{"--input", slice, "--radius", "0"}, "--radius"},
      {{"--input", slice, "--radius", "1e400"}, "--radius"},
      {{"--input", slice, "--dt", "nan"}, "--dt"},
      {{"--input", slice, "--dt", "1e9"}, "--dt"},
      {{"--dt", "inf"}, "--dt"},
      {{"--input", slice, "--max-steps", "-1"}, "--max-steps"},
      {{"--input", slice, "--max-steps", "1e3"}, "--max-steps"},
      {{"--input", slice, "--horizon", "100000000000"}, "--horizon"},
      {{"--input", slice, "--robot", "1e400"}, "--robot"},
      {{"--input", slice, "--humans", "99999999999999999999"}, "--humans"},
      {{"--input", slice, "--humans", "1,99999999999999999999"}, "--humans"},
      {{"--input", slice, "--robot", "99999999999999999999"}, "--robot"},
      {{"--input", slice, "--max-steps", "99999999999999999999"}, "--max-steps"},
      {{"--input", slice, "--goal", "1:nan,0"}, "--goal"},
      {{"--input", slice, "--goal", "1:1e400,0"}, "--goal"},
  };
  for (const auto& [args, expected] : cases) {
    const BridgeRun run = RunBridge(args);
    const std::string err = Stderr();
    EXPECT_EQ(run.exit_code, 2) << expected << "\n" << err;
    EXPECT_TRUE(run.lines.empty()) << expected;
    EXPECT_TRUE(absl::StrContains(err, expected)) << "stderr should name " << expected << ":\n" << err;
  }
}

}  // namespace
}  // namespace atom
