// Social force against svenkreiss/socialforce 0.2.3 (golden/socialforce_hm1995_golden.json),
// finite-difference checks of the analytic forces, and behavioural properties.
#include "atom/social_force.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <string>
#include <vector>

#include "atom/geometry.h"
#include "tests/testing/golden.h"

#include "tests/testing/allocation_counter.h"

namespace atom {
namespace {

using testing::LoadGolden;

constexpr double kTol = 1e-9;

// socialforce's parameters as stated in the golden file.
SocialForceParams GoldenParams(const nlohmann::json& golden) {
  const auto& p = golden["params"];
  SocialForceParams params;
  params.v0 = p["V0"].get<double>();
  params.sigma = p["sigma"].get<double>();
  params.lookahead_time = p["delta_t_step_in_b"].get<double>();
  params.tau = p["tau"].get<double>();
  params.field_of_view_deg = p["field_of_view_twophi_deg"].get<double>();
  params.out_of_view_factor = p["out_of_view_factor"].get<double>();
  params.max_speed_multiplier = p["max_speed_multiplier"].get<double>();
  return params;
}

// Rows x, y, vx, vy, gx, gy; socialforce's preferred speed is the initial speed.
std::vector<SocialForceAgent> AgentsFrom(const nlohmann::json& rows) {
  std::vector<SocialForceAgent> agents;
  for (const auto& r : rows) {
    SocialForceAgent a;
    a.position = Vec2(r[0].get<double>(), r[1].get<double>());
    a.velocity = Vec2(r[2].get<double>(), r[3].get<double>());
    a.goal = Vec2(r[4].get<double>(), r[5].get<double>());
    a.preferred_speed = a.velocity.norm();
    agents.push_back(a);
  }
  return agents;
}

double RelError(double a, double b) { return std::abs(a - b) / std::max(1.0, std::abs(b)); }

TEST(SocialForceTest, DefaultParamsAreTheGoldenOnes) {
  const nlohmann::json golden = LoadGolden("socialforce_hm1995_golden.json");
  const SocialForceParams g = GoldenParams(golden);
  const SocialForceParams d;
  EXPECT_EQ(d.v0, g.v0);
  EXPECT_EQ(d.sigma, g.sigma);
  EXPECT_EQ(d.lookahead_time, g.lookahead_time);
  EXPECT_EQ(d.tau, g.tau);
  EXPECT_EQ(d.field_of_view_deg, g.field_of_view_deg);
  EXPECT_EQ(d.out_of_view_factor, g.out_of_view_factor);
  EXPECT_EQ(d.max_speed_multiplier, g.max_speed_multiplier);
  EXPECT_EQ(d.arrival_radius, 0.0);
}

TEST(SocialForceTest, PairQuantitiesMatchSocialforceForAllConfigurations) {
  const nlohmann::json golden = LoadGolden("socialforce_hm1995_golden.json");
  const SocialForceModel model(GoldenParams(golden));
  int configurations = 0;
  double max_error = 0.0;
  for (const auto& c : golden["cases"]) {
    if (!c.contains("b_ab")) continue;
    ++configurations;
    const std::string name = c["name"].get<std::string>();
    SCOPED_TRACE(name);
    const std::vector<SocialForceAgent> agents = AgentsFrom(c["state_x_y_vx_vy_gx_gy"]);
    const size_t n = agents.size();
    for (size_t a = 0; a < n; ++a) {
      for (size_t b = 0; b < n; ++b) {
        if (a == b) continue;  // diagonal entries are meaningless in the golden file
        SCOPED_TRACE("a=" + std::to_string(a) + " b=" + std::to_string(b));
        const PedPedInteraction pair = model.Interaction(agents[a], agents[b]);
        const auto& f = c["f_ab_force_on_a_from_b"][a][b];
        const double w = model.FieldOfViewWeight(SocialForceModel::DesiredDirection(agents[a]),
                                                 agents[b].position - agents[a].position);
        const double e = std::max(
            {RelError(pair.b, c["b_ab"][a][b].get<double>()), RelError(pair.potential, c["V_ab"][a][b].get<double>()),
             RelError(pair.force.x(), f[0].get<double>()), RelError(pair.force.y(), f[1].get<double>())});
        EXPECT_LE(e, kTol);
        EXPECT_EQ(w, c["fov_weight_w_ab"][a][b].get<double>());
        max_error = std::max(max_error, e);
      }
    }
    // Accelerations = relaxation + Σ_b w_ab f_ab, with the golden forces.
    std::vector<Vec2> acc(n);
    model.Accelerations(agents, ObstacleMap{}, absl::MakeSpan(acc));
    for (size_t a = 0; a < n; ++a) {
      Vec2 expected = (1.0 / 0.5) *
                      (agents[a].preferred_speed * SocialForceModel::DesiredDirection(agents[a]) - agents[a].velocity);
      for (size_t b = 0; b < n; ++b) {
        if (b == a) continue;
        const auto& f = c["f_ab_force_on_a_from_b"][a][b];
        expected += c["fov_weight_w_ab"][a][b].get<double>() * Vec2(f[0].get<double>(), f[1].get<double>());
      }
      EXPECT_LE((acc[a] - expected).norm(), kTol);
      EXPECT_EQ(model.Acceleration(agents, a, ObstacleMap{}), acc[a]);
    }
  }
  EXPECT_EQ(configurations, 4);
  std::printf("[ golden   ] pair quantities: max rel error %.3g\n", max_error);
}

TEST(SocialForceTest, FieldOfViewWeightsOutOfView) {
  const SocialForceModel model;
  // Facing +x: an agent ahead is in view, one behind is not; the boundary is at 100° from e.
  EXPECT_EQ(model.FieldOfViewWeight(Vec2(1, 0), Vec2(2, 0)), 1.0);
  EXPECT_EQ(model.FieldOfViewWeight(Vec2(1, 0), Vec2(-2, 0)), 0.5);
  const double in = 99.0 / 180.0 * M_PI, out = 101.0 / 180.0 * M_PI;
  EXPECT_EQ(model.FieldOfViewWeight(Vec2(1, 0), 3.0 * Vec2(std::cos(in), std::sin(in))), 1.0);
  EXPECT_EQ(model.FieldOfViewWeight(Vec2(1, 0), 3.0 * Vec2(std::cos(out), -std::sin(out))), 0.5);
  // The direction to b decides, not the force direction: b beside a (90°, in view) and fast
  // along −x, so that its ellipse pushes a forwards and −f_ab points 120° away from e_a.
  SocialForceAgent a, b;
  a.goal = Vec2(10, 0);
  a.velocity = Vec2(1, 0);
  a.preferred_speed = 1.0;
  b.position = Vec2(0, 1);
  b.velocity = Vec2(-5, 0);
  b.goal = Vec2(-10, 1);
  b.preferred_speed = 5.0;
  const Vec2 f = model.Interaction(a, b).force;
  ASSERT_LT((-f).normalized().x(), std::cos(out));  // the force-direction test would say "out of view"
  std::vector<SocialForceAgent> pair = {a, b};
  std::vector<Vec2> acc(2);
  model.Accelerations(pair, ObstacleMap{}, absl::MakeSpan(acc));
  EXPECT_LE((acc[0] - f).norm(), 1e-15);  // relaxation is 0 (v = v0·e): w_ab = 1
}

TEST(SocialForceTest, BothSimulationsMatchSocialforceAtEveryStep) {
  const nlohmann::json golden = LoadGolden("socialforce_hm1995_golden.json");
  const double dt = golden["params"]["sim_delta_t"].get<double>();
  const int substeps = golden["params"]["oversampling"].get<int>();
  SocialForceModel model(GoldenParams(golden));
  int simulations = 0;
  for (const auto& c : golden["cases"]) {
    if (!c.contains("positions_per_0.4s_step")) continue;
    ++simulations;
    const std::string name = c["name"].get<std::string>();
    SCOPED_TRACE(name);
    std::vector<SocialForceAgent> agents = AgentsFrom(c["initial"]);
    const auto& positions = c["positions_per_0.4s_step"];
    const auto& velocities = c["velocities"];
    // socialforce's run(21): the initial state and 21 steps of 0.4 s.
    ASSERT_EQ(positions.size(), 22u);
    ASSERT_EQ(velocities.size(), 22u);
    double max_error = 0.0;
    for (size_t k = 0; k < positions.size(); ++k) {
      if (k > 0) model.Step(absl::MakeSpan(agents), ObstacleMap{}, dt, substeps);
      for (size_t a = 0; a < agents.size(); ++a) {
        const double e = std::max({RelError(agents[a].position.x(), positions[k][a][0].get<double>()),
                                   RelError(agents[a].position.y(), positions[k][a][1].get<double>()),
                                   RelError(agents[a].velocity.x(), velocities[k][a][0].get<double>()),
                                   RelError(agents[a].velocity.y(), velocities[k][a][1].get<double>())});
        EXPECT_LE(e, kTol) << "step " << k << " agent " << a;
        max_error = std::max(max_error, e);
      }
    }
    std::printf("[ golden   ] %s: max rel error %.3g over 21 steps (+ initial state)\n", name.c_str(), max_error);
  }
  EXPECT_EQ(simulations, 2);
}

// The analytic f_ab = −∇_{r_ab} V against central differences of V in r_a (b fixed).
TEST(SocialForceTest, PedPedForceIsMinusTheGradientOfThePotential) {
  const SocialForceModel model;
  const double h = 1e-6;
  for (int trial = 0; trial < 50; ++trial) {
    SocialForceAgent a, b;
    a.position = Vec2(std::sin(1.3 * trial), std::cos(0.7 * trial));
    b.position = Vec2(0.3 * std::cos(2.1 * trial), 0.5 * std::sin(0.4 * trial));
    b.velocity = Vec2(std::cos(0.9 * trial), std::sin(1.7 * trial)) * (0.2 + 0.03 * trial);
    b.goal = b.position + Vec2(std::cos(0.3 * trial), std::sin(0.3 * trial)) * 5.0;
    const Vec2 f = model.Interaction(a, b).force;
    Vec2 fd;
    for (int d = 0; d < 2; ++d) {
      SocialForceAgent plus = a, minus = a;
      plus.position[d] += h;
      minus.position[d] -= h;
      fd[d] = -(model.Interaction(plus, b).potential - model.Interaction(minus, b).potential) / (2 * h);
    }
    EXPECT_LE((f - fd).norm(), 1e-7 * std::max(1.0, f.norm())) << "trial " << trial;
  }
}

TEST(SocialForceTest, ObstacleForceIsMinusTheGradientOfThePotential) {
  const SocialForceModel model;
  ObstacleMap map;
  map.polygons.push_back(Rectangle(2.0, 0.0, 3.0, 1.5));
  map.segments.push_back(Segment{Vec2(0.0, -1.0), Vec2(4.0, -1.0)});
  map.segments.push_back(Segment{Vec2(-1.0, 0.0), Vec2(-1.0, 3.0)});
  const double h = 1e-6;
  const std::vector<Vec2> points = {{1.7, 0.4}, {2.5, 1.8},  {0.0, -0.7}, {-0.6, 1.0},
                                    {1.0, 1.0}, {3.3, -0.4}, {2.2, 0.6} /* inside the rectangle */};
  for (const Vec2& p : points) {
    const Vec2 f = model.ObstacleForce(p, map);
    Vec2 fd;
    for (int d = 0; d < 2; ++d) {
      Vec2 plus = p, minus = p;
      plus[d] += h;
      minus[d] -= h;
      fd[d] = -(model.ObstaclePotential(plus, map) - model.ObstaclePotential(minus, map)) / (2 * h);
    }
    EXPECT_LE((f - fd).norm(), 1e-6 * std::max(1.0, f.norm())) << p.transpose();
    EXPECT_GT(f.norm(), 0.0);
  }
  // Near the wall segment y = −1 the force points away from it (+y) with magnitude U0/R·e^{−d/R}.
  const Vec2 f = model.ObstacleForce(Vec2(10.0, -0.9), ObstacleMap{{}, {Segment{Vec2(0, -1), Vec2(20, -1)}}});
  EXPECT_NEAR(f.x(), 0.0, 1e-15);
  EXPECT_NEAR(f.y(), 10.0 / 0.2 * std::exp(-0.1 / 0.2), 1e-12);
  EXPECT_EQ(model.ObstacleForce(Vec2(1, 1), ObstacleMap{}), Vec2::Zero());
}

TEST(SocialForceTest, PedestrianWalksToItsGoalInFreeSpace) {
  SocialForceParams params;
  params.arrival_radius = 0.5;
  SocialForceModel model(params);
  std::vector<SocialForceAgent> agents(1);
  agents[0].goal = Vec2(6.0, 3.0);
  agents[0].preferred_speed = 1.2;
  double max_speed = 0.0;
  for (int k = 0; k < 40; ++k) {
    model.Step(absl::MakeSpan(agents), ObstacleMap{}, 0.4, 10);
    max_speed = std::max(max_speed, agents[0].velocity.norm());
  }
  EXPECT_LT((agents[0].position - agents[0].goal).norm(), 0.05);
  EXPECT_LT(agents[0].velocity.norm(), 0.05);
  EXPECT_LE(max_speed, 1.3 * 1.2 + 1e-12);
  EXPECT_GT(max_speed, 1.0);

  // Without an arrival radius (socialforce) it still gets there, then keeps circling close by.
  SocialForceModel plain;
  std::vector<SocialForceAgent> walker(1);
  walker[0].goal = Vec2(6.0, 3.0);
  walker[0].preferred_speed = 1.2;
  double closest = 1e9;
  for (int k = 0; k < 40; ++k) {
    plain.Step(absl::MakeSpan(walker), ObstacleMap{}, 0.4, 10);
    closest = std::min(closest, (walker[0].position - walker[0].goal).norm());
  }
  EXPECT_LT(closest, 0.1);
}

TEST(SocialForceTest, WallRepelsAPedestrianWalkingAlongIt) {
  SocialForceModel model;
  ObstacleMap map;
  map.segments.push_back(Segment{Vec2(-1.0, 0.0), Vec2(20.0, 0.0)});
  std::vector<SocialForceAgent> agents(1);
  agents[0].position = Vec2(0.0, 0.15);
  agents[0].velocity = Vec2(1.0, 0.0);
  agents[0].goal = Vec2(10.0, 0.15);
  agents[0].preferred_speed = 1.0;
  for (int k = 0; k < 10; ++k) model.Step(absl::MakeSpan(agents), map, 0.4, 10);
  EXPECT_GT(agents[0].position.y(), 0.3);
  EXPECT_GT(agents[0].position.x(), 2.0);
}

TEST(SocialForceTest, NonReactiveAgentMovesAtConstantVelocityAndRepelsOthers) {
  SocialForceModel model;
  SocialForceAgent robot;
  robot.position = Vec2(4.0, 0.1);
  robot.velocity = Vec2(-1.0, 0.0);
  robot.goal = Vec2(-10.0, 0.1);
  robot.reactive = false;
  SocialForceAgent human;
  human.velocity = Vec2(1.0, 0.0);
  human.goal = Vec2(10.0, 0.0);
  human.preferred_speed = 1.0;
  std::vector<SocialForceAgent> with_robot = {human, robot};
  std::vector<SocialForceAgent> alone = {human};
  double min_distance = 1e9;
  for (int k = 0; k < 8; ++k) {
    model.Step(absl::MakeSpan(with_robot), ObstacleMap{}, 0.5, 10);
    model.Step(absl::MakeSpan(alone), ObstacleMap{}, 0.5, 10);
    min_distance = std::min(min_distance, (with_robot[0].position - with_robot[1].position).norm());
  }
  EXPECT_NEAR(with_robot[1].position.x(), 4.0 - 8 * 0.5, 1e-12);
  EXPECT_EQ(with_robot[1].position.y(), 0.1);
  EXPECT_EQ(with_robot[1].acceleration, Vec2::Zero());
  EXPECT_LT(std::abs(alone[0].position.y()), 1e-12);  // alone: straight line
  EXPECT_LT(with_robot[0].position.y(), -0.1);        // sidestepped the robot (it is above)
  EXPECT_GT(min_distance, 0.2);                       // walking straight it would pass at 0.1 m
}

TEST(SocialForceTest, StepWithScratchIsDeterministicAndAllocationFree) {
  const SocialForceModel model;
  ObstacleMap map;
  map.polygons.push_back(Rectangle(1.0, 1.0, 2.0, 2.0));
  map.segments.push_back(Segment{Vec2(-5, -2), Vec2(5, -2)});
  std::vector<SocialForceAgent> agents(6);
  for (int i = 0; i < 6; ++i) {
    agents[i].position = Vec2(std::cos(i), std::sin(i)) * 3.0;
    agents[i].goal = -agents[i].position;
    agents[i].preferred_speed = 0.8 + 0.1 * i;
  }
  std::vector<SocialForceAgent> copy = agents;
  std::vector<Vec2> scratch(6);
  const long before = testing::Allocations();
  for (int k = 0; k < 10; ++k) model.Step(absl::MakeSpan(agents), map, 0.4, 10, absl::MakeSpan(scratch));
  EXPECT_EQ(testing::Allocations() - before, 0);
  for (int k = 0; k < 10; ++k) model.Step(absl::MakeSpan(copy), map, 0.4, 10, absl::MakeSpan(scratch));
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(agents[i].position, copy[i].position);
    EXPECT_EQ(agents[i].velocity, copy[i].velocity);
  }
}

TEST(SocialForceTest, InvalidParamsAndMisuse) {
  SocialForceParams bad;
  bad.tau = 0.0;
  EXPECT_EQ(ValidateSocialForceParams(bad).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THROW(SocialForceModel{bad}, std::invalid_argument);
  EXPECT_TRUE(ValidateSocialForceParams(SocialForceParams{}).ok());
  SocialForceModel model;
  std::vector<SocialForceAgent> agents(2);
  std::vector<Vec2> small(1);
  EXPECT_THROW(model.Step(absl::MakeSpan(agents), ObstacleMap{}, 0.4, 10, absl::MakeSpan(small)),
               std::invalid_argument);
  EXPECT_THROW(model.Step(absl::MakeSpan(agents), ObstacleMap{}, -0.4, 10), std::invalid_argument);
  EXPECT_THROW(model.Step(absl::MakeSpan(agents), ObstacleMap{}, 0.4, 0), std::invalid_argument);
}

}  // namespace
}  // namespace atom
