// The cost of refusing an oversized scenario (issue 12, item 1): the size limits are checked on
// the raw message before anything is expanded, so refusing a scenario with thousands of agents
// and rounds costs time and memory in proportion to its bytes, not to rounds × agents.
//
// A binary of its own: peak RSS (VmHWM) is a process-wide high-water mark, and each test resets
// it through /proc/self/clear_refs before measuring.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <fstream>
#include <functional>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "atom/v1/scenario.pb.h"
#include "env/scenario.h"
#include "env/scenario_loader.h"

namespace atom::env {
namespace {

using ::testing::HasSubstr;

constexpr double kMaxSeconds = 0.050;
constexpr long kMaxPeakGrowthKb = 50 << 10;  // 50 MB

long ReadStatusKb(const char* key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key, 0) == 0) return std::stol(line.substr(std::string(key).size()));
  }
  return -1;
}

// Resets VmHWM to the current RSS (Linux >= 4.0); false if the kernel does not allow it.
bool ResetPeakRss() {
  std::ofstream out("/proc/self/clear_refs");
  out << "5";
  out.flush();
  return out.good() && ReadStatusKb("VmHWM:") <= ReadStatusKb("VmRSS:") + 64;
}

struct Cost {
  double cpu_seconds = 0.0;   // this thread's CPU time, the best of kRepetitions
  double wall_seconds = 0.0;  // the best of kRepetitions
  long peak_growth_kb = 0;    // of the first repetition
};

double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// The cost of `refuse`, which must fail with a message containing `expected`. Time is this
// thread's CPU time (the bound is on the work, and the test machines are shared: wall time
// under load measures the neighbours), the best of a few repetitions.
Cost MeasureRefusal(const std::function<absl::Status()>& refuse, const std::string& expected) {
  constexpr int kRepetitions = 3;
  Cost cost{INFINITY, INFINITY, 0};
  bool reset = false;
  for (int rep = 0; rep < kRepetitions; ++rep) {
    if (rep == 0) reset = ResetPeakRss();
    const long before = reset ? ReadStatusKb("VmRSS:") : ReadStatusKb("VmHWM:");
    const double cpu = ThreadCpuSeconds();
    const auto start = std::chrono::steady_clock::now();
    const absl::Status status = refuse();
    cost.wall_seconds =
        std::min(cost.wall_seconds, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    cost.cpu_seconds = std::min(cost.cpu_seconds, ThreadCpuSeconds() - cpu);
    if (rep == 0) cost.peak_growth_kb = ReadStatusKb("VmHWM:") - before;
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << status;
    EXPECT_THAT(std::string(status.message()), HasSubstr(expected));
    if (rep == 0) std::printf("%s\n", std::string(status.message()).c_str());
  }
  std::printf("refused in %.2f ms CPU (%.2f ms wall), peak RSS +%ld kB%s\n", 1e3 * cost.cpu_seconds,
              1e3 * cost.wall_seconds, cost.peak_growth_kb,
              reset ? "" : " (VmHWM not resettable: growth over the process's peak)");
  return cost;
}

// The message: `humans` unnamed humans with an (incomplete) default behaviour and
// `rounds` empty rounds, 10 bytes per agent-and-round pair.
v1::Scenario Oversized(int humans, int rounds) {
  v1::Scenario s;
  s.set_name("big");
  for (int i = 0; i < humans; ++i) {
    v1::Agent* a = s.add_agents();
    a->set_kind(v1::AGENT_KIND_HUMAN);
    a->mutable_default_behavior()->mutable_scripted_path();
  }
  for (int r = 0; r < rounds; ++r) s.add_rounds();
  return s;
}

// Unique names and complete behaviours: nothing but the sizes is wrong.
v1::Scenario OversizedWellFormed(int humans, int rounds) {
  v1::Scenario s;
  s.set_name("big");
  s.set_dt(1.0);
  s.set_physics_substeps(4);
  s.mutable_bounds()->mutable_min()->set_x(-1e4);
  s.mutable_bounds()->mutable_min()->set_y(-1e4);
  s.mutable_bounds()->mutable_max()->set_x(1e4);
  s.mutable_bounds()->mutable_max()->set_y(1e4);
  v1::Agent* robot = s.add_agents();
  robot->set_name("robot");
  robot->set_kind(v1::AGENT_KIND_ROBOT);
  robot->set_max_speed(1.0);
  robot->mutable_start()->set_y(-10);
  for (int i = 0; i < humans; ++i) {
    v1::Agent* a = s.add_agents();
    a->set_name(absl::StrCat("h", i));
    a->set_kind(v1::AGENT_KIND_HUMAN);
    a->mutable_start()->set_x(i);
    a->mutable_goal()->set_x(i);
    a->mutable_goal()->set_y(5);
    a->mutable_default_behavior()->mutable_scripted_path()->set_v(0.5);
  }
  for (int r = 0; r < rounds; ++r) s.add_rounds();
  return s;
}

void ExpectCheap(const Cost& cost) {
  EXPECT_LE(cost.cpu_seconds, kMaxSeconds);
  EXPECT_LE(cost.peak_growth_kb, kMaxPeakGrowthKb);
}

TEST(ScenarioLimitsTest, The41KbMessageIsRefusedCheaply) {
  const v1::Scenario s = Oversized(4096, 4096);
  ASSERT_LE(s.ByteSizeLong(), 48u << 10);  // the 41 KB
  ExpectCheap(MeasureRefusal([&] { return ScenarioFromProto(s, "scenario_message").status(); },
                             "scenario_message: agents: 4096 agents; at most 16 are supported"));
}

TEST(ScenarioLimitsTest, The2048SquareMessageIsRefusedCheaply) {
  const v1::Scenario s = Oversized(2048, 2048);
  ExpectCheap(MeasureRefusal([&] { return ScenarioFromProto(s).status(); }, "agents: 2048 agents; at most 16"));
}

TEST(ScenarioLimitsTest, AWellFormedOversizedMessageIsRefusedCheaply) {
  const v1::Scenario s = OversizedWellFormed(4095, 4096);
  ExpectCheap(MeasureRefusal([&] { return ScenarioFromProto(s).status(); }, "agents: 4096 agents; at most 16"));
}

TEST(ScenarioLimitsTest, TheTextFormIsRefusedCheaply) {
  // The 145 KB text (the 2048 × 2048 message, one line per entry).
  std::string text = "name: \"big\"\n";
  for (int i = 0; i < 2048; ++i) text += "agents { kind: AGENT_KIND_HUMAN default_behavior { scripted_path { } } }\n";
  for (int r = 0; r < 2048; ++r) text += "rounds { }\n";
  ASSERT_GE(text.size(), 140u << 10);
  ExpectCheap(MeasureRefusal([&] { return ParseScenarioText(text, "scenario_text").status(); },
                             "scenario_text: agents: 2048 agents; at most 16 are supported"));
}

// Semantic errors of a text still name their line and column (found by parsing it again).
TEST(ScenarioLimitsTest, TextErrorsBelowTheLimitsAreStillLocated) {
  std::string text(*BuiltinScenarioText("exchange"));
  text += "\nwalls { name: \"w\" }\n";
  const int line = static_cast<int>(std::count(text.begin(), text.end(), '\n'));
  EXPECT_EQ(ParseScenarioText(text, "t").status().message(),
            absl::StrCat("t:", line, ":1: walls[0]: no shape (set box, polygon or segment)"));
}

TEST(ScenarioLimitsTest, TooManyRoundsAreRefusedCheaply) {
  const v1::Scenario s = OversizedWellFormed(15, 100000);
  ExpectCheap(MeasureRefusal([&] { return ScenarioFromProto(s).status(); },
                             absl::StrCat("rounds: 100000 rounds; at most ", kMaxRounds, " are supported")));
}

TEST(ScenarioLimitsTest, TheLimitsThemselvesAreAccepted) {
  v1::Scenario s = OversizedWellFormed(kMaxAgents - 1, kMaxRounds);
  for (int w = 0; w < kMaxWalls; ++w) {
    v1::Wall* wall = s.add_walls();
    wall->mutable_segment()->mutable_a()->set_x(-9000 + w);
    wall->mutable_segment()->mutable_a()->set_y(9000);
    wall->mutable_segment()->mutable_b()->set_x(-9000 + w);
    wall->mutable_segment()->mutable_b()->set_y(9001);
  }
  for (int k = 0; k < kMaxKeepOutBoxes; ++k) {
    v1::Box* box = s.mutable_robot_safety()->add_keep_out();
    box->mutable_min()->set_x(-9000 + k);
    box->mutable_min()->set_y(-9000);
    box->mutable_max()->set_x(-8999.5 + k);
    box->mutable_max()->set_y(-8999);
  }
  absl::StatusOr<ScenarioSpec> spec = ScenarioFromProto(s);
  ASSERT_TRUE(spec.ok()) << spec.status();
  EXPECT_EQ(spec->num_rounds(), kMaxRounds);
  EXPECT_EQ(spec->walls.size(), static_cast<size_t>(kMaxWalls));
}

// Each limit, one over, names its field and the limit (and nothing is converted first: the
// other fields of these messages are empty and would fail later checks).
TEST(ScenarioLimitsTest, EachLimitNamesTheFieldAndTheLimit) {
  struct Case {
    std::function<void(v1::Scenario*)> grow;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {[](v1::Scenario* s) {
         for (int i = 0; i <= kMaxAgents; ++i) s->add_agents();
       },
       absl::StrCat("agents: ", kMaxAgents + 1, " agents; at most ", kMaxAgents, " are supported")},
      {[](v1::Scenario* s) {
         for (int i = 0; i <= kMaxWalls; ++i) s->add_walls();
       },
       absl::StrCat("walls: ", kMaxWalls + 1, " walls; at most ", kMaxWalls, " are supported")},
      {[](v1::Scenario* s) {
         for (int i = 0; i <= kMaxRounds; ++i) s->add_rounds();
       },
       absl::StrCat("rounds: ", kMaxRounds + 1, " rounds; at most ", kMaxRounds, " are supported")},
      {[](v1::Scenario* s) {
         for (int i = 0; i <= kMaxKeepOutBoxes; ++i) s->mutable_robot_safety()->add_keep_out();
       },
       absl::StrCat("robot_safety.keep_out: ", kMaxKeepOutBoxes + 1, " boxes; at most ", kMaxKeepOutBoxes,
                    " are supported")},
  };
  for (const Case& c : cases) {
    v1::Scenario s;
    c.grow(&s);
    const absl::Status status = ScenarioFromProto(s, "m").status();
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
    EXPECT_EQ(status.message(), "m: " + c.expected);
  }
}

// The validator enforces the same limits on a spec built in C++.
TEST(ScenarioLimitsTest, TheValidatorEnforcesTheSameLimits) {
  ScenarioSpec spec = *LoadScenario("exchange");
  spec.rounds.resize(kMaxRounds + 1, spec.rounds[0]);
  EXPECT_THAT(std::string(ValidateScenario(spec).message()),
              HasSubstr(absl::StrCat("rounds: ", kMaxRounds + 1, " rounds; at most ", kMaxRounds)));
  spec = *LoadScenario("exchange");
  spec.walls.resize(kMaxWalls + 1, WallSpec{"", Segment{Vec2(50, 50), Vec2(50, 51)}});
  EXPECT_THAT(std::string(ValidateScenario(spec).message()),
              HasSubstr(absl::StrCat("walls: ", kMaxWalls + 1, " walls; at most ", kMaxWalls)));
  spec = *LoadScenario("exchange");
  spec.robot_safety.keep_out.resize(kMaxKeepOutBoxes + 1, Box{Vec2(0, 0), Vec2(1, 1)});
  EXPECT_THAT(std::string(ValidateScenario(spec).message()),
              HasSubstr(absl::StrCat("robot_safety.keep_out: ", kMaxKeepOutBoxes + 1, " boxes")));
}

}  // namespace
}  // namespace atom::env
