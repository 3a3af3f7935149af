// Scenario loading: the three built-in files, files on disk, and malformed scenarios, each
// rejected with a message naming the source, the position or field, and the reason.
#include "env/scenario_loader.h"

#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/match.h"

#include "atom/geometry.h"
#include "atom/v1/scenario.pb.h"
#include "tests/testing/golden.h"

namespace atom::env {
namespace {

using ::testing::HasSubstr;

// This binary's built-in set: the paper's three (list_order 1, 2, 3) and the test fixture
// (tests/env/fixtures/crossing.textproto, no list_order: after them).
TEST(ScenarioTest, BuiltinNamesInListOrder) {
  EXPECT_EQ(BuiltinScenarioNames(), (std::vector<std::string>{"exchange", "corridor", "doorway", "crossing"}));
}

// Every built-in scenario loads, is named by its file, and carries a valid planner preset.
TEST(ScenarioTest, EveryBuiltinLoadsWithItsPlannerPreset) {
  for (const std::string& name : BuiltinScenarioNames()) {
    SCOPED_TRACE(name);
    absl::StatusOr<ScenarioSpec> s = LoadScenario(name);
    ASSERT_TRUE(s.ok()) << s.status();
    EXPECT_EQ(s->name, name);
    EXPECT_EQ(s->source, "builtin:" + name);
    absl::StatusOr<SamplingMpcParams> p = BuiltinPlannerParams(name);
    ASSERT_TRUE(p.ok()) << p.status();
    EXPECT_EQ(p->num_headings, s->planner.num_headings);
    EXPECT_EQ(p->wall_weight, s->planner.wall_weight);
    EXPECT_TRUE(ValidateSamplingMpcParams(*p).ok());
  }
}

TEST(ScenarioTest, PlannerPresetOfTheFixtureAndUnknownNames) {
  absl::StatusOr<SamplingMpcParams> p = BuiltinPlannerParams("crossing");
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_EQ(p->num_headings, 25);
  EXPECT_EQ(p->wall_weight, 2.0);
  EXPECT_EQ(p->wall_hard_margin, SamplingMpcParams{}.wall_hard_margin);  // not set: the default
  absl::StatusOr<SamplingMpcParams> none = BuiltinPlannerParams("nowhere");
  EXPECT_EQ(none.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(none.status().message(), HasSubstr("'nowhere' (built-in: exchange, corridor, doorway, crossing)"));
}

TEST(ScenarioTest, PlannerPresetFieldsAreCheckedAtTheirField) {
  // The fixture without its own planner preset.
  const std::string text(*BuiltinScenarioText("crossing"));
  const std::string base = text.substr(0, text.find("\nplanner {") + 1);
  ASSERT_LT(base.size(), text.size());
  const std::pair<const char*, const char*> cases[] = {
      {"planner { num_headings: 0 }", "planner.num_headings: 0, need 1..3600"},
      {"planner { rollout_steps: 201 }", "planner.rollout_steps: 201, need 1..200"},
      {"planner { wall_margin: 0 }", "planner.wall_margin: 0, need finite and > 0"},
      {"planner { social_weight: -1 }", "planner.social_weight: -1, need finite and >= 0"},
      {"planner { collision_distance: inf }", "planner.collision_distance: inf, need finite and >= 0"},
  };
  for (const auto& [text, want] : cases) {
    absl::StatusOr<ScenarioSpec> s = ParseScenarioText(base + text + "\n", "t");
    ASSERT_FALSE(s.ok()) << text;
    EXPECT_THAT(s.status().message(), HasSubstr(want)) << text;
  }
  absl::StatusOr<ScenarioSpec> s = ParseScenarioText(base + "planner { turn_after: 0 goal_weight: 2.5 }\n", "t");
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->planner.turn_after, 0);
  EXPECT_EQ(s->planner.goal_weight, 2.5);
  EXPECT_EQ(s->planner.num_headings, 49);  // not set: the default
}

TEST(ScenarioTest, ExchangeMatchesThePaper) {
  absl::StatusOr<ScenarioSpec> s = LoadScenario("exchange");
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->name, "exchange");
  EXPECT_EQ(s->source, "builtin:exchange");
  EXPECT_DOUBLE_EQ(s->dt, 1.0);
  ASSERT_EQ(s->num_agents(), 2);
  EXPECT_EQ(s->agents[0].kind, AgentKind::kHuman);
  EXPECT_EQ(s->agents[0].start, Vec2(0, 6));
  EXPECT_EQ(s->agents[0].goal, Vec2(10, 6));
  EXPECT_EQ(s->robot_index(), 1);
  EXPECT_EQ(s->robot().start, Vec2(10, 5.8));
  EXPECT_EQ(s->robot().goal, Vec2(0, 5.8));
  EXPECT_EQ(s->robot().initial_velocity, Vec2(-1, 0));
  EXPECT_DOUBLE_EQ(s->robot_max_speed(), 1.0);
  EXPECT_DOUBLE_EQ(s->agents[0].radius, 0.25);
  EXPECT_TRUE(s->walls.empty());
  EXPECT_DOUBLE_EQ(s->goal_tolerance, 0.3);
  EXPECT_DOUBLE_EQ(s->collision_distance, 0.5);
  ASSERT_EQ(s->num_rounds(), 8);
  const double kV[] = {0.8, 0.8, 0.9, 0.9, 1.0, 1.0, 1.1, 1.1};
  const double kD[] = {4.0, 3.4, 2.8, 2.2, 1.6, 1.0, 1.0, 1.0};
  for (int r = 0; r < 8; ++r) {
    ASSERT_EQ(s->rounds[r].humans.size(), 1u);
    const auto& p = std::get<ScriptedPathParams>(s->rounds[r].humans[0].model);
    EXPECT_DOUBLE_EQ(p.v, kV[r]);
    EXPECT_DOUBLE_EQ(p.detour, kD[r]);
    EXPECT_DOUBLE_EQ(p.sigma, 5.0);  // merged from the agent's default_behavior
    EXPECT_EQ(p.n_base_points, 11);
    EXPECT_EQ(p.side, DetourSide::kLeft);
    EXPECT_EQ(p.wait_steps, 10);
    EXPECT_EQ(s->rounds[r].humans[0].noise_std, 0.0);
  }
}

TEST(ScenarioTest, CorridorMatchesThePaper) {
  absl::StatusOr<ScenarioSpec> s = LoadScenario("corridor");
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_EQ(s->num_agents(), 3);
  EXPECT_EQ(s->agents[0].start, Vec2(2, 8));
  EXPECT_EQ(s->agents[0].goal, Vec2(2, 0));
  EXPECT_EQ(s->agents[1].start, Vec2(2.5, 1));
  EXPECT_EQ(s->agents[1].goal, Vec2(2.5, 7));
  EXPECT_EQ(s->robot_index(), 2);
  EXPECT_EQ(s->robot().start, Vec2(2.5, 0));
  EXPECT_EQ(s->robot().goal, Vec2(2.5, 8));
  EXPECT_EQ(s->robot().initial_velocity, Vec2(0, 0));
  EXPECT_DOUBLE_EQ(s->robot_max_speed(), 1.0);
  const ObstacleMap obstacles = s->Obstacles();
  ASSERT_EQ(obstacles.polygons.size(), 2u);
  // Free space x ∈ [1, 3]: blocks x ∈ [0, 1] and [3, 4], y ∈ [−1, 9].
  EXPECT_TRUE(ContainsPoint(obstacles.polygons[0], {0.5, 8.9}));
  EXPECT_TRUE(ContainsPoint(obstacles.polygons[1], {3.5, -0.9}));
  EXPECT_FALSE(ContainsPoint(obstacles.polygons[0], {1.01, 4}));
  EXPECT_FALSE(ContainsPoint(obstacles.polygons[1], {2.99, 4}));
  ASSERT_EQ(s->num_rounds(), 8);
  const double kV1[] = {0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2};
  const double kD1[] = {2.5, 2.3, 2.1, 1.9, 1.7, 1.5, 1.3, 1.1};
  const double kV2[] = {0.7, 0.65, 0.6, 0.55, 0.5, 0.45, 0.4, 0.35};
  const double kD2[] = {0.0, 0.2, 0.4, 0.6, 0.4, 0.2, 0.0, 0.0};
  for (int r = 0; r < 8; ++r) {
    ASSERT_EQ(s->rounds[r].humans.size(), 2u);
    const auto& h1 = std::get<ScriptedPathParams>(s->rounds[r].humans[0].model);
    const auto& h2 = std::get<ScriptedPathParams>(s->rounds[r].humans[1].model);
    EXPECT_DOUBLE_EQ(h1.v, kV1[r]);
    EXPECT_DOUBLE_EQ(h1.detour, kD1[r]);
    EXPECT_DOUBLE_EQ(h2.v, kV2[r]);
    EXPECT_DOUBLE_EQ(h2.detour, kD2[r]);
    EXPECT_EQ(h1.n_base_points, 10);
    EXPECT_EQ(h1.side, DetourSide::kRight);
    EXPECT_DOUBLE_EQ(h1.sigma, 5.0);
  }
}

TEST(ScenarioTest, DoorwayMatchesThePaper) {
  absl::StatusOr<ScenarioSpec> s = LoadScenario("doorway");
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_EQ(s->num_agents(), 2);
  EXPECT_EQ(s->agents[0].start, Vec2(0, 4));
  EXPECT_EQ(s->agents[0].goal, Vec2(5, 4));
  EXPECT_EQ(s->robot().start, Vec2(0, 1));
  EXPECT_EQ(s->robot().goal, Vec2(5, 1));
  EXPECT_DOUBLE_EQ(s->robot_max_speed(), 0.6);
  EXPECT_TRUE(s->bounds.solid);
  EXPECT_DOUBLE_EQ(s->bounds.min.y(), 0.0);
  EXPECT_DOUBLE_EQ(s->bounds.max.y(), 5.0);
  const ObstacleMap obstacles = s->Obstacles();
  ASSERT_EQ(obstacles.polygons.size(), 2u + 4u);                   // the two blocks, then the solid bounds' slabs
  EXPECT_TRUE(ContainsPoint(obstacles.polygons[0], {2.5, 3.3}));   // upper block y ∈ [3.25, 5]
  EXPECT_TRUE(ContainsPoint(obstacles.polygons[1], {2.5, 1.7}));   // lower block y ∈ [0, 1.75]
  EXPECT_FALSE(ContainsPoint(obstacles.polygons[0], {2.5, 3.2}));  // door y ∈ [1.75, 3.25]
  EXPECT_FALSE(ContainsPoint(obstacles.polygons[1], {2.5, 1.8}));
  EXPECT_TRUE(obstacles.segments.empty());
  // The slabs enclose the map: outside points are inside a slab (negative signed distance),
  // inside points are not.
  for (const Vec2 out : {Vec2(2.5, -0.2), Vec2(2.5, 5.2), Vec2(-1.2, 2.5), Vec2(6.2, 2.5), Vec2(6.3, 5.3)}) {
    EXPECT_LT(NearestObstacle(obstacles, out)->distance, 0.0) << out.transpose();
  }
  EXPECT_NEAR(NearestObstacle(obstacles, {0.0, 4.0})->distance, 1.0, 1e-12);  // 1 m below the top bound
  ASSERT_EQ(s->num_rounds(), 15);
  const double kV[] = {0.5, 0.5, 0.5, 0.5, 0.5, 0.6, 0.7, 0.6, 0.5, 0.6, 0.6, 0.7, 0.7, 0.8, 0.8};
  const double kD[] = {-2.0, -2.1, -2.2, -2.3, -2.4, -2.4, -2.1, -2.5, -2.3, -2.6, -2.8, -2.9, -3.0, -3.1, -3.2};
  for (int r = 0; r < 15; ++r) {
    const auto& d = std::get<DoorwayParams>(s->rounds[r].humans[0].model);
    EXPECT_EQ(d.style, r < 5    ? DoorwayStyle::kConservative
                       : r < 10 ? DoorwayStyle::kCooperative
                                : DoorwayStyle::kAggressive);
    EXPECT_DOUBLE_EQ(d.path.v, kV[r]);
    EXPECT_DOUBLE_EQ(d.path.detour, kD[r]);
    EXPECT_DOUBLE_EQ(d.path.sigma, 2.0);
    EXPECT_EQ(d.path.n_base_points, 11);
    EXPECT_EQ(d.door.min, Vec2(2, 1.75));
    EXPECT_EQ(d.door.max, Vec2(3, 3.25));
  }
}

TEST(ScenarioTest, EmbeddedFilesEqualTheSourceFiles) {
  for (const std::string& name : BuiltinScenarioNames()) {
    const std::string folder = name == "crossing" ? "tests/env/fixtures/" : "env/scenarios/";
    std::ifstream in(atom::testing::SourcePath(folder + name + ".textproto"), std::ios::binary);
    ASSERT_TRUE(in) << name;
    const std::string file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    absl::StatusOr<std::string_view> text = BuiltinScenarioText(name);
    ASSERT_TRUE(text.ok());
    EXPECT_EQ(std::string(*text), file) << name;
  }
}

TEST(ScenarioTest, LoadsFromAPath) {
  const std::string path = atom::testing::SourcePath("env/scenarios/corridor.textproto");
  absl::StatusOr<ScenarioSpec> s = LoadScenario(path);
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->name, "corridor");
  EXPECT_EQ(s->source, path);
}

TEST(ScenarioTest, UnknownNameOrMissingFile) {
  absl::StatusOr<ScenarioSpec> s = LoadScenario("no_such_scenario");
  EXPECT_EQ(s.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(s.status().message(), HasSubstr("'no_such_scenario' is neither a built-in scenario (exchange, corridor, "
                                              "doorway, crossing) nor a readable file"));
  s = LoadScenarioFile("/nonexistent/x.textproto");
  EXPECT_EQ(s.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(s.status().message(), HasSubstr("/nonexistent/x.textproto: cannot open"));
}

TEST(ScenarioTest, ScenarioFromProtoNamesTheField) {
  atom::v1::Scenario proto;
  ASSERT_TRUE(ScenarioFromProto(proto).status().message().find("name: must not be empty") != std::string::npos);
}

// A valid scenario; every malformed case below changes one thing.
constexpr char kValid[] = R"pb(name: "t"
dt: 1
physics_substeps: 4
bounds { min { x: -5 y: -5 } max { x: 5 y: 5 } }
walls { name: "block" box { min { x: 1 y: -1 } max { x: 2 y: 1 } } }
agents { name: "h" kind: AGENT_KIND_HUMAN start { x: -4 y: 3 } goal { x: 4 y: 3 } }
agents { name: "r" kind: AGENT_KIND_ROBOT start { x: -4 y: 0 } goal { x: 4 y: -3 } max_speed: 1 }
rounds { humans { agent: "h" scripted_path { v: 1 } } }
)pb";

std::string Replace(std::string_view from, std::string_view to) {
  std::string text = kValid;
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(ScenarioTest, ValidBaseParses) {
  absl::StatusOr<ScenarioSpec> s = ParseScenarioText(kValid, "t.textproto");
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->walls.size(), 1u);
}

struct Malformed {
  std::string name;
  std::string text;
  std::string expected;  // the full message
};

void PrintTo(const Malformed& m, std::ostream* os) { *os << m.name; }

class MalformedScenarioTest : public ::testing::TestWithParam<Malformed> {};

TEST_P(MalformedScenarioTest, RejectedWithItsMessage) {
  const Malformed& c = GetParam();
  absl::StatusOr<ScenarioSpec> s = ParseScenarioText(c.text, "t.textproto");
  ASSERT_FALSE(s.ok()) << c.name << " was accepted";
  EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(std::string(s.status().message()), c.expected);
}

INSTANTIATE_TEST_SUITE_P(
    Cases, MalformedScenarioTest,
    ::testing::Values(
        Malformed{"SyntaxError", Replace("dt: 1", "dt: 1 }"), "t.textproto:2:7: Expected identifier, got: }"},
        Malformed{"UnknownField", Replace("dt: 1", "dt: 1\nspeed_of_light: 3"),
                  "t.textproto:3:15: Message type \"atom.v1.Scenario\" has no field named \"speed_of_light\"."},
        Malformed{"UnknownEnumValue", Replace("AGENT_KIND_ROBOT", "AGENT_KIND_DOG"),
                  "t.textproto:7:41: Unknown enumeration value of \"AGENT_KIND_DOG\" for field \"kind\"."},
        Malformed{"StartInsideAWall", Replace("start { x: -4 y: 0 }", "start { x: 1.5 y: 0 }"),
                  "t.textproto:7:43: agents[1].start: (1.5, 0) is inside wall 'block' (walls[0])"},
        Malformed{"StartTouchingAWall", Replace("start { x: -4 y: 0 }", "start { x: 0.9 y: 0 }"),
                  "t.textproto:7:43: agents[1].start: (0.9, 0): the agent's circle (radius 0.25 m) overlaps wall "
                  "'block' (walls[0]) (clearance 0.1 m)"},
        Malformed{"GoalOutsideTheMap", Replace("goal { x: 4 y: 3 }", "goal { x: 40 y: 3 }"),
                  "t.textproto:6:64: agents[0].goal: (40, 3) is outside the map bounds [-5, 5] x [-5, 5]"},
        Malformed{"NegativeRadius", Replace("goal { x: 4 y: 3 }", "goal { x: 4 y: 3 } radius: -0.1"),
                  "t.textproto:6:83: agents[0].radius: -0.1 must be a finite number > 0"},
        Malformed{"NegativeSpeed", Replace("max_speed: 1", "max_speed: -1"),
                  "t.textproto:7:84: agents[1].max_speed: -1 must be a finite number >= 0"},
        Malformed{"RobotWithoutSpeedCap", Replace(" max_speed: 1", ""),
                  "t.textproto:7:1: agents[1].max_speed: the robot needs a speed cap > 0"},
        Malformed{"EmptySchedule", Replace("rounds { humans { agent: \"h\" scripted_path { v: 1 } } }", ""),
                  "t.textproto: rounds: the schedule is empty; add at least one round"},
        Malformed{"ZeroDt", Replace("dt: 1", "dt: 0"), "t.textproto:2:1: dt: 0 must be a finite number > 0"},
        Malformed{"NoRobot", Replace("kind: AGENT_KIND_ROBOT", "kind: AGENT_KIND_HUMAN"),
                  "t.textproto:6:1: agents: no robot (an agent with kind: AGENT_KIND_ROBOT)"},
        Malformed{"DuplicateName", Replace("name: \"r\"", "name: \"h\""),
                  "t.textproto:7:10: agents[1].name: duplicate agent name 'h'"},
        Malformed{"UnknownAgentInRound", Replace("agent: \"h\"", "agent: \"bob\""),
                  "t.textproto:8:19: rounds[0].humans[0].agent: no agent named 'bob'"},
        Malformed{"HumanWithoutBehaviour", Replace("humans { agent: \"h\" scripted_path { v: 1 } }", "label: \"x\""),
                  "t.textproto:8:1: rounds[0]: no behaviour for human 'h' (give it an entry in this round or a "
                  "default_behavior)"},
        Malformed{"NonPositiveStep", Replace("v: 1 }", "v: -0.5 }"),
                  "t.textproto:8:46: rounds[0].humans[0].scripted_path.v: -0.5 must be a finite number > 0"},
        Malformed{"TooFewBasePoints", Replace("v: 1 }", "v: 1 n_base_points: 1 }"),
                  "t.textproto:8:51: rounds[0].humans[0].scripted_path.n_base_points: 1 must be in [2, 10000]"},
        Malformed{"NonConvexPolygon",
                  Replace("box { min { x: 1 y: -1 } max { x: 2 y: 1 } }",
                          "polygon { vertices { x: 1 y: -1 } vertices { x: 1 y: 1 } vertices { x: 2 y: 1 } "
                          "vertices { x: 2 y: -1 } }"),
                  "t.textproto:5:23: walls[0].polygon: vertices must form a convex polygon in counter-clockwise "
                  "order"},
        Malformed{"InvertedBox", Replace("max { x: 2 y: 1 }", "max { x: 0 y: 1 }"),
                  "t.textproto:5:23: walls[0].box: min (1, -1) must be < max (0, 1) in x and y"},
        Malformed{"TooFewSubsteps", Replace("max_speed: 1", "max_speed: 9"),
                  "t.textproto:7:84: agents[1].max_speed: the robot moves 2.25 m per physics substep (speed 9 m/s, "
                  "dt 1 s, 4 substeps); Box2D allows < 2 m: raise physics_substeps"},
        Malformed{"OverlappingStarts", Replace("start { x: -4 y: 0 }", "start { x: -4 y: 2.7 }"),
                  "t.textproto:7:43: agents[1].start: overlaps agent 'h' at the start (distance 0.3 m < 0.5 m, the sum "
                  "of their radii)"},
        Malformed{"UnboundedYieldingRound",
                  Replace("scripted_path { v: 1 }",
                          "doorway { style: DOORWAY_STYLE_CONSERVATIVE path { v: 1 } door { min { x: 1 y: 1 } max { "
                          "x: 2 y: 3 } } }"),
                  "t.textproto:8:1: rounds[0]: the round has no step limit: max_steps is 0 and no human's script "
                  "bounds it (social-force humans, and doorway humans that yield without max_wait_steps, may go on "
                  "forever); set max_steps"},
        Malformed{
            "DoorwayWithoutStyle",
            Replace("scripted_path { v: 1 }", "doorway { path { v: 1 } door { min { x: 1 y: 1 } max { x: 2 y: 3 } } }"),
            "t.textproto:8:30: rounds[0].humans[0].doorway.style: required: DOORWAY_STYLE_CONSERVATIVE, "
            "DOORWAY_STYLE_COOPERATIVE or DOORWAY_STYLE_AGGRESSIVE"},
        Malformed{"NoBehaviourModel", Replace("scripted_path { v: 1 }", "noise_std: 0.1"),
                  "t.textproto:8:10: rounds[0].humans[0]: no behaviour model (set scripted_path, doorway or "
                  "social_force)"},
        Malformed{"BehaviourForTheRobot", Replace("max_speed: 1 }", "max_speed: 1 default_behavior { noise_std: 1 } }"),
                  "t.textproto:7:97: agents[1].default_behavior: the robot is driven by actions, not a behaviour"},
        Malformed{"NegativeNoise", Replace("scripted_path { v: 1 }", "scripted_path { v: 1 } noise_std: -1"),
                  "t.textproto:8:53: rounds[0].humans[0].noise_std: -1 must be a finite number >= 0"},
        Malformed{"MissingBounds", Replace("bounds { min { x: -5 y: -5 } max { x: 5 y: 5 } }", ""),
                  "t.textproto: bounds: min (0, 0) must be < max (0, 0) in x and y (is the bounds field missing?)"}),
    [](const ::testing::TestParamInfo<Malformed>& info) { return info.param.name; });

// Found by fuzzing (tests/fuzz/crashes): both passed validation, then a box 0.44 mm wide made
// Box2D abort the process at Reset, and a step of 3.4e-137 m made the path generator run for ever.
TEST(ScenarioTest, WallsTooThinForBox2dAndPathsOfTooManyStepsAreRefused) {
  absl::StatusOr<ScenarioSpec> thin =
      ParseScenarioText(Replace("max { x: 2 y: 1 }", "max { x: 1.00044 y: 1 }"), "t.textproto");
  ASSERT_FALSE(thin.ok());
  EXPECT_TRUE(absl::StrContains(thin.status().message(), "walls[0].polygon: edge ")) << thin.status();
  absl::StatusOr<ScenarioSpec> tiny_step = ParseScenarioText(Replace("v: 1 }", "v: 3.4e-137 }"), "t.textproto");
  ASSERT_FALSE(tiny_step.ok());
  EXPECT_TRUE(absl::StrContains(tiny_step.status().message(), "scripted_path.v: the path is")) << tiny_step.status();
  EXPECT_TRUE(absl::StrContains(tiny_step.status().message(), "more than 100000 steps")) << tiny_step.status();
  absl::StatusOr<ScenarioSpec> huge_detour =
      ParseScenarioText(Replace("v: 1 }", "v: 1 detour: 1e300 }"), "t.textproto");
  ASSERT_FALSE(huge_detour.ok());
  EXPECT_TRUE(absl::StrContains(huge_detour.status().message(), "scripted_path.v: the path is"))
      << huge_detour.status();
  // Walls of 1 cm and paths of 100000 steps are still fine.
  EXPECT_TRUE(ParseScenarioText(Replace("max { x: 2 y: 1 }", "max { x: 1.01 y: 1 }"), "t.textproto").ok());
}

// Found by fuzzing (tests/fuzz/crashes/scenario-box2d-float-overflow): a wall box reaching
// x = 7.3e223 m passed validation, was inf in Box2D's floats and made it abort at Reset.
TEST(ScenarioTest, CoordinatesBeyondAMillionMetresAreRefused) {
  absl::StatusOr<ScenarioSpec> far_wall =
      ParseScenarioText(Replace("max { x: 2 y: 1 }", "max { x: 7.3e223 y: 1 }"), "t.textproto");
  ASSERT_FALSE(far_wall.ok());
  EXPECT_TRUE(absl::StrContains(far_wall.status().message(), "walls[0].polygon: vertices must be finite and within"))
      << far_wall.status();
  absl::StatusOr<ScenarioSpec> valid = ParseScenarioText(kValid, "t.textproto");
  ASSERT_TRUE(valid.ok()) << valid.status();
  ScenarioSpec spec = *valid;
  spec.agents[0].goal = Vec2(2e6, 0.0);
  const std::optional<FieldError> far_goal = FindScenarioError(spec);
  ASSERT_TRUE(far_goal.has_value());
  EXPECT_EQ(far_goal->field, "agents[0].goal");
  EXPECT_EQ(far_goal->reason, "must be finite and within ±1e6 m");
  spec.agents[0].goal = Vec2(9e5, 0.0);  // within ±1e6 m: the error left is the map's bounds
  const std::optional<FieldError> near_goal = FindScenarioError(spec);
  ASSERT_TRUE(near_goal.has_value());
  EXPECT_TRUE(absl::StrContains(near_goal->reason, "outside the map bounds")) << near_goal->reason;
}

TEST(ScenarioTest, NeverCrashesOnGarbage) {
  const std::string inputs[] = {"",          "\x01\x02\xff", "{{{{",    "agents { agents { } }",
                                "rounds: 3", "dt: 1e400",    "dt: nan", "bounds { min { x: inf } }"};
  for (const std::string& text : inputs) {
    absl::StatusOr<ScenarioSpec> s = ParseScenarioText(text, "g");
    EXPECT_FALSE(s.ok()) << text;
  }
}

}  // namespace
}  // namespace atom::env
