// atom-bench --server and --render: the closed loop run through atomd's three services writes
// byte-identical metrics.csv and episodes.jsonl to the in-process run (the library path, and the
// real atom-bench binary against a real loopback server), and --render writes one decodable
// PNG per knot of the chosen rounds. With --human-noise the noisy runs are byte-identical too.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <variant>

#include <google/protobuf/text_format.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "clients/bench/experiment.h"
#include "clients/bench/output.h"
#include "clients/bench/remote_parts.h"
#include "clients/bench/render_frames.h"
#include "env/scenario_loader.h"
#include "tests/server/test_server.h"

namespace atom::bench {
namespace {

std::string Csv(const std::vector<RunResult>& runs) {
  std::string csv = MetricsCsvHeader();
  for (const RunResult& run : runs) {
    for (const RoundResult& round : run.rounds) absl::StrAppend(&csv, MetricsCsvRow(run.labels, round));
  }
  return csv;
}

std::string Episodes(const std::vector<RunResult>& runs) {
  std::string out;
  for (const RunResult& run : runs) {
    for (const RoundResult& round : run.rounds) absl::StrAppend(&out, EpisodeJsonLines(run.labels, run.spec, round));
  }
  return out;
}

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class BenchServerTest : public testing::SharedServerTest<> {};

TEST_F(BenchServerTest, RemoteExperimentEqualsInProcessForEveryScenarioAndPredictor) {
  ExperimentConfig config;
  config.scenarios = env::BuiltinScenarioNames();
  config.predictors = {"atom", "game_static", "cv", "sf"};
  config.rounds = 3;
  config.jobs = 2;
  absl::StatusOr<std::vector<RunResult>> local = RunExperiment(config, nullptr);
  ASSERT_TRUE(local.ok()) << local.status();
  config.make_parts = RemoteRunParts(server_->Connect());
  absl::StatusOr<std::vector<RunResult>> remote = RunExperiment(config, nullptr);
  ASSERT_TRUE(remote.ok()) << remote.status();
  const size_t runs = 4 * config.scenarios.size();  // the fixture scenarios too
  ASSERT_EQ(local->size(), runs);
  EXPECT_EQ(Csv(*local), Csv(*remote));
  EXPECT_EQ(Episodes(*local), Episodes(*remote));
  // The remote runs really went through the server: one env and one session per run.
  EXPECT_GE(server_->log.Events("env_created").size(), runs);
  EXPECT_GE(server_->log.Events("session_created").size(), runs);
}

TEST_F(BenchServerTest, RemoteRunOfAScenarioFileSendsItInline) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "bench_server_inline";
  std::filesystem::create_directories(dir);
  const std::filesystem::path file = dir / "my_exchange.textproto";
  std::ofstream(file) << *env::BuiltinScenarioText("exchange");
  ExperimentConfig config;
  config.scenarios = {file.string()};
  config.predictors = {"cv"};
  config.rounds = 2;
  absl::StatusOr<std::vector<RunResult>> local = RunExperiment(config, nullptr);
  ASSERT_TRUE(local.ok()) << local.status();
  config.make_parts = RemoteRunParts(server_->Connect());
  absl::StatusOr<std::vector<RunResult>> remote = RunExperiment(config, nullptr);
  ASSERT_TRUE(remote.ok()) << remote.status();
  EXPECT_EQ(Csv(*local), Csv(*remote));
}

// --human-noise through the server: the scenario goes as a message with the noise set.
TEST_F(BenchServerTest, ANoisyRemoteExperimentEqualsTheNoisyInProcessOne) {
  ExperimentConfig config;
  config.scenarios = {"exchange", "doorway"};
  config.predictors = {"atom", "cv"};
  config.rounds = 2;
  config.seeds = 2;
  config.jobs = 2;
  absl::StatusOr<std::vector<RunResult>> quiet = RunExperiment(config, nullptr);
  ASSERT_TRUE(quiet.ok()) << quiet.status();
  config.human_noise = 0.05;
  absl::StatusOr<std::vector<RunResult>> local = RunExperiment(config, nullptr);
  ASSERT_TRUE(local.ok()) << local.status();
  config.make_parts = RemoteRunParts(server_->Connect());
  absl::StatusOr<std::vector<RunResult>> remote = RunExperiment(config, nullptr);
  ASSERT_TRUE(remote.ok()) << remote.status();
  ASSERT_EQ(local->size(), 8u);
  EXPECT_NE(Csv(*quiet), Csv(*local)) << "the noise changes the runs";
  EXPECT_EQ(Csv(*local), Csv(*remote));
  EXPECT_EQ(Episodes(*local), Episodes(*remote));
}

// The message-level noise gives the loaded scenario the spec-level one gives, also where a
// round's entry changes the model of the agent's default and inherits its noise_std.
TEST(ScriptedHumanNoiseMessage, LoadsAsTheSpecLevelNoise) {
  for (const std::string& name : env::BuiltinScenarioNames()) {
    SCOPED_TRACE(name);
    v1::Scenario message;
    ASSERT_TRUE(google::protobuf::TextFormat::ParseFromString(std::string(*env::BuiltinScenarioText(name)), &message));
    if (name == "exchange") {  // round 2: a social-force human inheriting the default's noise_std
      message.mutable_agents(0)->mutable_default_behavior()->set_noise_std(0.02);
      ASSERT_EQ(message.agents(0).name(), message.rounds(1).humans(0).agent());
      message.mutable_rounds(1)->mutable_humans(0)->mutable_social_force()->set_preferred_speed(1.0);
      message.mutable_rounds(1)->set_max_steps(30);
    }
    env::ScenarioSpec expected = env::ScenarioFromProto(message).value();
    SetScriptedHumanNoise(expected, 0.05);
    SetScriptedHumanNoise(message, 0.05);
    const env::ScenarioSpec got = env::ScenarioFromProto(message).value();
    ASSERT_EQ(got.rounds.size(), expected.rounds.size());
    int social = 0;
    for (size_t r = 0; r < got.rounds.size(); ++r) {
      ASSERT_EQ(got.rounds[r].humans.size(), expected.rounds[r].humans.size());
      for (size_t h = 0; h < got.rounds[r].humans.size(); ++h) {
        EXPECT_EQ(got.rounds[r].humans[h].noise_std, expected.rounds[r].humans[h].noise_std) << r << " " << h;
        const bool force = std::holds_alternative<env::SocialForceBehaviorParams>(got.rounds[r].humans[h].model);
        social += force;
        EXPECT_EQ(got.rounds[r].humans[h].noise_std, force ? 0.02 : 0.05) << r << " " << h;
      }
    }
    EXPECT_EQ(social, name == "exchange" ? 1 : 0);
  }
}

TEST_F(BenchServerTest, CheckServerReportsAnUnreachableAddress) {
  client::ClientOptions options;
  options.address = "127.0.0.1:1";
  options.timeout = absl::Seconds(5);
  absl::Status status = CheckServer(*client::Connection::Create(options));
  EXPECT_EQ(status.code(), absl::StatusCode::kUnavailable) << status;
  EXPECT_NE(status.message().find("127.0.0.1:1"), std::string::npos) << status;
}

TEST_F(BenchServerTest, TheBinaryWritesByteIdenticalMetricsWithServer) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "bench_server_binary";
  std::filesystem::remove_all(dir);
  const std::string common = absl::StrCat(ATOM_BENCH_PATH, " --scenario corridor --rounds 3 --no-plots");
  ASSERT_EQ(std::system(absl::StrCat(common, " --out ", (dir / "local").string(), " > /dev/null 2>&1").c_str()), 0);
  ASSERT_EQ(std::system(absl::StrCat(common, " --out ", (dir / "remote").string(), " --server ",
                                     server_->server->address(), " > /dev/null 2>&1")
                            .c_str()),
            0);
  const std::string local = ReadFile(dir / "local" / "metrics.csv");
  EXPECT_GT(std::count(local.begin(), local.end(), '\n'), 12);  // header + 4 predictors × 3 rounds
  EXPECT_EQ(local, ReadFile(dir / "remote" / "metrics.csv"));
  EXPECT_EQ(ReadFile(dir / "local" / "episodes.jsonl"), ReadFile(dir / "remote" / "episodes.jsonl"));
}

TEST(RenderRoundsTest, ParsesNamesNumbersAndAll) {
  EXPECT_EQ(*ParseRenderRounds("first,middle,last", 15), (std::vector<int>{0, 7, 14}));
  EXPECT_EQ(*ParseRenderRounds("last, 1 ,3,3", 8), (std::vector<int>{0, 2, 7}));
  EXPECT_EQ(ParseRenderRounds("all", 4)->size(), 4u);
  EXPECT_EQ(ParseRenderRounds("9", 8).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ParseRenderRounds("0", 8).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ParseRenderRounds("second", 8).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ParseRenderRounds("", 8).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(RenderRunTest, WritesOnePngPerKnotOfTheChosenRounds) {
  ExperimentConfig config;
  config.scenarios = {"doorway"};
  config.predictors = {"atom"};
  config.rounds = 2;
  absl::StatusOr<std::vector<RunResult>> runs = RunExperiment(config, nullptr);
  ASSERT_TRUE(runs.ok()) << runs.status();
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "bench_render";
  std::filesystem::remove_all(dir);
  env::RenderOptions options;
  options.width = 200;
  absl::StatusOr<std::vector<RenderedRound>> rendered =
      RenderRun(runs->front(), *env::LoadScenario("doorway"), {1}, options, dir);
  ASSERT_TRUE(rendered.ok()) << rendered.status();
  ASSERT_EQ(rendered->size(), 1u);
  const RenderedRound& round = rendered->front();
  EXPECT_EQ(round.frames_dir, dir / "doorway" / "atom" / "seed0" / "round02");
  EXPECT_EQ(round.frames, static_cast<int>(runs->front().rounds[1].observations.size()));
  int pngs = 0;
  for (const auto& entry : std::filesystem::directory_iterator(round.frames_dir)) {
    const std::string png = ReadFile(entry.path());
    ASSERT_GT(png.size(), 24u);
    EXPECT_EQ(png.substr(1, 3), "PNG") << entry.path();
    const auto be32 = [&](int at) {
      return (static_cast<unsigned char>(png[at]) << 24) | (static_cast<unsigned char>(png[at + 1]) << 16) |
             (static_cast<unsigned char>(png[at + 2]) << 8) | static_cast<unsigned char>(png[at + 3]);
    };
    EXPECT_EQ(be32(16), 200u) << entry.path();  // IHDR width
    ++pngs;
  }
  EXPECT_EQ(pngs, round.frames);
  EXPECT_FALSE(std::filesystem::exists(dir / "doorway" / "atom" / "seed0" / "round01"));
  if (GifTool().empty()) {
    EXPECT_TRUE(round.gif.empty());
  } else {
    EXPECT_EQ(ReadFile(round.gif).substr(0, 6), "GIF89a");
  }
}

}  // namespace
}  // namespace atom::bench
