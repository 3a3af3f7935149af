// The real atomd binary as a subprocess: port 0 (the chosen port printed on stdout), token
// auth from a file, every service reachable, the atom-health probe, SIGTERM → graceful exit 0,
// JSON log lines on stderr without the token; bad flags exit 2.
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_split.h"
#include "clients/cpp/env_client.h"
#include "clients/cpp/planner_client.h"
#include "clients/cpp/predictor_client.h"
#include "tests/testing/subprocess.h"

namespace atom {
namespace {

namespace fs = std::filesystem;
constexpr char kToken[] = "binary-test-token-93af";

using testing::Child;
using testing::Spawn;
using testing::WaitExit;

// The first line of the child's stdout, waiting at most `timeout` ("" if none).
std::string ReadLine(int fd, std::chrono::milliseconds timeout) {
  return testing::LineReader(fd).Next(timeout).value_or("");
}

int RunToExit(const std::vector<std::string>& args, const fs::path& stderr_path) {
  Child child = Spawn(args, stderr_path, {.stdout_path = fs::path(stderr_path).replace_extension(".out")});
  if (child.pid < 0) return -2;
  close(child.stdout_fd);
  return WaitExit(child.pid, std::chrono::seconds(20));
}

class AtomdBinaryTest : public ::testing::Test {
 protected:
  void SetUp() override { std::ofstream(dir_ / "token") << kToken << "\n"; }
  std::string Stderr() const { return dir_.Read("stderr"); }
  testing::ScratchDir dir_{"atomd-test"};
};

TEST_F(AtomdBinaryTest, ServesOnAChosenPortAndStopsGracefullyOnSigterm) {
  Child child = Spawn({ATOMD_PATH, "--listen", "127.0.0.1:0", "--workers", "2", "--auth-token-file",
                       (dir_ / "token").string(), "--shutdown-grace", "2"},
                      dir_ / "stderr");
  ASSERT_GT(child.pid, 0);
  const std::string line = ReadLine(child.stdout_fd, std::chrono::seconds(20));
  ASSERT_TRUE(absl::StartsWith(line, "atomd listening on 127.0.0.1:")) << line;
  const std::string address = line.substr(std::string("atomd listening on ").size());
  int port = 0;
  ASSERT_TRUE(absl::SimpleAtoi(address.substr(address.rfind(':') + 1), &port));
  EXPECT_GT(port, 0);

  client::ClientOptions options;
  options.address = address;
  options.auth_token = kToken;
  options.timeout = absl::Seconds(20);
  auto connection = client::Connection::Create(options);
  ASSERT_TRUE(connection.ok());
  client::EnvClient envs(*connection);
  absl::StatusOr<v1::ListScenariosResponse> scenarios = envs.ListScenarios();
  ASSERT_TRUE(scenarios.ok()) << scenarios.status();
  // atomd serves the files of env/scenarios (this test binary's own set has the fixtures too).
  std::set<std::string> files, served;
  for (const auto& f : std::filesystem::directory_iterator(std::string(ATOM_SOURCE_DIR) + "/env/scenarios")) {
    if (f.path().extension() == ".textproto") files.insert(f.path().stem().string());
  }
  for (const v1::ScenarioInfo& info : scenarios->scenarios()) served.insert(info.name());
  EXPECT_EQ(served, files);
  EXPECT_EQ(served.size(), static_cast<size_t>(scenarios->scenarios_size()));
  // The built-ins serve out of the box.
  for (const std::string& name : served) {
    auto env = client::RemoteEnv::Create(*connection, name);
    ASSERT_TRUE(env.ok()) << env.status();
    ASSERT_TRUE((*env)->Reset(0, {}).ok());
    ASSERT_TRUE((*env)->Step(Vec2(0.1, 0.0)).ok());
    auto predictor = client::RemotePredictor::Create(*connection, "cv", (*env)->MakeScene(5));
    ASSERT_TRUE(predictor.ok()) << predictor.status();
  }
  client::PlannerClient planner(*connection);
  PlanningProblem problem;
  problem.goal = Vec2(1, 1);
  problem.max_speed = 1.0;
  EXPECT_TRUE(planner.Plan(problem).ok());
  client::ClientOptions anonymous = options;
  anonymous.auth_token.clear();
  EXPECT_EQ(client::EnvClient(*client::Connection::Create(anonymous)).ListScenarios().status().code(),
            absl::StatusCode::kUnauthenticated);

  // The health probe binary: SERVING → 0.
  EXPECT_EQ(RunToExit({ATOM_HEALTH_PATH, "--address", address}, dir_ / "health.err"), 0);
  EXPECT_EQ(
      RunToExit({ATOM_HEALTH_PATH, "--address", address, "--service", "atom.v1.PredictorService"}, dir_ / "health.err"),
      0);

  // An idle open stream must not hold up the shutdown beyond the grace.
  auto streaming = client::RemoteEnv::Create(*connection, "exchange");
  ASSERT_TRUE(streaming.ok());
  ASSERT_TRUE((*streaming)->Reset(0, {}).ok());
  ASSERT_TRUE((*streaming)->Step(Vec2(-1, 0)).ok());
  (*streaming).reset();  // close it while the server is up (the destructor calls CloseEnv)
  auto open_stream = client::RemoteEnv::Create(*connection, "exchange", {.stream = true, .close_on_destroy = false});
  ASSERT_TRUE((*open_stream)->Reset(0, {}).ok());
  ASSERT_TRUE((*open_stream)->Step(Vec2(-1, 0)).ok());

  ASSERT_EQ(kill(child.pid, SIGTERM), 0);
  EXPECT_EQ(WaitExit(child.pid, std::chrono::seconds(20)), 0);
  close(child.stdout_fd);

  const std::string log = Stderr();
  EXPECT_FALSE(absl::StrContains(log, kToken));
  std::vector<std::string> events;
  for (absl::string_view l : absl::StrSplit(log, '\n', absl::SkipEmpty())) {
    nlohmann::json j = nlohmann::json::parse(std::string(l), nullptr, false);
    ASSERT_FALSE(j.is_discarded()) << l;  // every stderr line is one JSON object
    events.push_back(j.value("event", ""));
  }
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.front(), "server_started");
  EXPECT_EQ(events.back(), "server_stopped");
  EXPECT_NE(std::find(events.begin(), events.end(), "env_created"), events.end());
  EXPECT_NE(std::find(events.begin(), events.end(), "session_closed"), events.end());
  EXPECT_NE(std::find(events.begin(), events.end(), "rpc_error"), events.end());  // the anonymous call

  // Nothing listens now: the probe says so with exit 1.
  EXPECT_EQ(RunToExit({ATOM_HEALTH_PATH, "--address", address, "--timeout", "0.5"}, dir_ / "health.err"), 1);
}

TEST_F(AtomdBinaryTest, SigintStopsItToo) {
  Child child = Spawn({ATOMD_PATH, "--listen", "127.0.0.1:0"}, dir_ / "stderr");
  ASSERT_GT(child.pid, 0);
  ASSERT_TRUE(absl::StartsWith(ReadLine(child.stdout_fd, std::chrono::seconds(20)), "atomd listening on "));
  ASSERT_EQ(kill(child.pid, SIGINT), 0);
  EXPECT_EQ(WaitExit(child.pid, std::chrono::seconds(20)), 0);
  close(child.stdout_fd);
}

TEST_F(AtomdBinaryTest, DefaultsAreTheLoopbackAddressAndTheDocumentedLimits) {
  EXPECT_EQ(RunToExit({ATOMD_PATH, "--help"}, dir_ / "help.err"), 0);
  std::ifstream in(dir_ / "help.out");
  std::stringstream text;
  text << in.rdbuf();
  const std::string help = text.str();
  EXPECT_TRUE(absl::StrContains(help, "127.0.0.1:50051")) << help;
  for (const char* flag : {"--listen", "--workers", "--max-envs", "--max-sessions", "--idle-timeout",
                           "--max-message-bytes", "--tls-cert", "--tls-key", "--tls-client-ca", "--auth-token-file"}) {
    EXPECT_TRUE(absl::StrContains(help, flag)) << flag;
  }
}

TEST_F(AtomdBinaryTest, BadFlagsExitWithTwo) {
  EXPECT_EQ(RunToExit({ATOMD_PATH, "--workers", "-1"}, dir_ / "stderr"), 2);
  EXPECT_EQ(RunToExit({ATOMD_PATH, "--tls-cert", "/nonexistent.pem", "--tls-key", "/nonexistent.key"}, dir_ / "stderr"),
            2);
  EXPECT_EQ(RunToExit({ATOMD_PATH, "--tls-key", (dir_ / "token").string()}, dir_ / "stderr"), 2);
  std::ofstream(dir_ / "empty");
  EXPECT_EQ(RunToExit({ATOMD_PATH, "--auth-token-file", (dir_ / "empty").string()}, dir_ / "stderr"), 2);
  EXPECT_EQ(RunToExit({ATOMD_PATH, "--no-such-flag"}, dir_ / "stderr"), 2);
}

// Each value the hardening probes found accepted (or crashing) is now exit 2, naming the flag.
TEST_F(AtomdBinaryTest, OutOfRangeAndNonFiniteFlagValuesExitWithTwoNamingTheFlag) {
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--workers", "100000"}, "--workers"},
      {{"--listen", "127.0.0.1:115735"}, "--listen"},
      {{"--listen", ":50051"}, "--listen"},
      {{"--listen", "localhost"}, "--listen"},
      {{"--max-session-memory-mb", "1e30"}, "--max-session-memory-mb"},
      {{"--idle-timeout", "nan"}, "--idle-timeout"},
      {{"--shutdown-grace", "nan"}, "--shutdown-grace"},
      {{"--shutdown-grace", "inf"}, "--shutdown-grace"},
      {{"--max-observe-seconds", "-1"}, "--max-observe-seconds"},
      {{"--max-streams", "0"}, "--max-streams"},
  };
  for (const auto& [flags, name] : cases) {
    std::vector<std::string> args = {ATOMD_PATH};
    args.insert(args.end(), flags.begin(), flags.end());
    EXPECT_EQ(RunToExit(args, dir_ / "stderr"), 2) << flags[0] << " " << flags[1];
    EXPECT_TRUE(absl::StrContains(Stderr(), name)) << Stderr();
  }
}

// A security flag that is given never silently falls back: an empty path or a file without a
// PEM block is exit 2 (it used to start a plaintext server, or one without client checks).
TEST_F(AtomdBinaryTest, SecurityFlagsThatCannotTakeEffectExitWithTwo) {
  std::ofstream(dir_ / "empty.pem");
  std::ofstream(dir_ / "not.pem") << "not a certificate\n";
  const std::string empty = (dir_ / "empty.pem").string();
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--tls-cert", "", "--tls-key", ""}, "--tls-cert: empty path"},
      {{"--auth-token-file", ""}, "--auth-token-file: empty path"},
      {{"--tls-cert", (dir_ / "not.pem").string(), "--tls-key", (dir_ / "not.pem").string()}, "holds no PEM block"},
      {{"--tls-client-ca", empty}, "--tls-client-ca"},
  };
  for (const auto& [flags, message] : cases) {
    std::vector<std::string> args = {ATOMD_PATH, "--listen", "127.0.0.1:0"};
    args.insert(args.end(), flags.begin(), flags.end());
    EXPECT_EQ(RunToExit(args, dir_ / "stderr"), 2) << flags[0];
    EXPECT_TRUE(absl::StrContains(Stderr(), message)) << Stderr();
  }
}

TEST_F(AtomdBinaryTest, ListeningOnEveryInterfaceWithoutTlsAndTokenWarns) {
  Child child = Spawn({ATOMD_PATH, "--listen", "0.0.0.0:0"}, dir_ / "stderr");
  ASSERT_GT(child.pid, 0);
  ASSERT_TRUE(absl::StartsWith(ReadLine(child.stdout_fd, std::chrono::seconds(20)), "atomd listening on "));
  ASSERT_EQ(kill(child.pid, SIGTERM), 0);
  EXPECT_EQ(WaitExit(child.pid, std::chrono::seconds(20)), 0);
  close(child.stdout_fd);
  const std::string log = Stderr();
  EXPECT_TRUE(absl::StrContains(log, R"("level":"warning","event":"insecure_listen")")) << log;
  EXPECT_TRUE(absl::StrContains(log, "without TLS and client authentication")) << log;
}

TEST_F(AtomdBinaryTest, AnAddressInUseExitsWithOne) {
  Child first = Spawn({ATOMD_PATH, "--listen", "127.0.0.1:0"}, dir_ / "stderr");
  const std::string line = ReadLine(first.stdout_fd, std::chrono::seconds(20));
  ASSERT_TRUE(absl::StartsWith(line, "atomd listening on ")) << line;
  const std::string address = line.substr(std::string("atomd listening on ").size());
  EXPECT_EQ(RunToExit({ATOMD_PATH, "--listen", address}, dir_ / "second.err"), 1);
  kill(first.pid, SIGTERM);
  EXPECT_EQ(WaitExit(first.pid, std::chrono::seconds(20)), 0);
  close(first.stdout_fd);
}

}  // namespace
}  // namespace atom
