// Time budgets are deadlines (issue 12, item 5): an Observe ends within --max-observe-seconds
// plus about one solver iteration with a flagged prediction; a session whose cheapest Observe
// cannot fit the budget is refused at CreateSession; the call's cancellation (client deadline)
// and the server's shutdown reach the solver between iterations, so that Shutdown(grace) and
// SIGTERM with --shutdown-grace end within the grace, not after the solve. The heavy request is
// the issue's: 16 agents swapping places across a circle over horizon 200 (≈ 0.15 s per solver
// iteration on the reference VM, an untruncated Observe takes minutes).
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <thread>

#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "clients/cpp/predictor_client.h"
#include "tests/server/test_server.h"
#include "tests/testing/subprocess.h"

namespace atom {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

SceneSpec HeavyScene() {
  SceneSpec scene;
  for (int i = 0; i < kMaxAgents; ++i) {
    const double angle = 2.0 * M_PI * i / kMaxAgents;
    const Vec2 p(5.0 * std::cos(angle), 5.0 * std::sin(angle));
    scene.kinds.push_back(i == 0 ? AgentKind::kRobot : AgentKind::kHuman);
    scene.goals.push_back(-p);
    scene.radii.push_back(0.25);
  }
  scene.dt = 0.4;
  scene.horizon = kMaxHorizon;
  return scene;
}

JointObservation HeavyObservation(const SceneSpec& scene, int t) {
  JointObservation obs;
  obs.time = scene.dt * t;
  for (const Vec2& goal : scene.goals) {
    const Vec2 start = -goal;
    const Vec2 velocity = 0.16 * goal;
    obs.agents.push_back({start + obs.time * velocity, velocity});
  }
  return obs;
}

absl::StatusOr<std::unique_ptr<client::RemotePredictor>> HeavySession(std::shared_ptr<client::Connection> connection,
                                                                      int threads) {
  PredictorConfig config;
  config.atom.threads = threads;
  return client::RemotePredictor::Create(std::move(connection), "atom", HeavyScene(), config, {.stream = false});
}

// The slack after a deadline is one solver iteration, and a sanitizer build iterates about 3×
// slower (measured under asan-ci: 2.9–3.5 s for the 2.6 s of the release build).
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr double kIterationSlowdown = 3.0;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
constexpr double kIterationSlowdown = 3.0;
#else
constexpr double kIterationSlowdown = 1.0;
#endif
#else
constexpr double kIterationSlowdown = 1.0;
#endif

TEST(ServerDeadline, ObserveBudgetIsADeadlineWithAFlaggedPrediction) {
  server::ServerOptions options = testing::TestServerOptions();
  options.max_observe_seconds = 2.0;
  auto server = testing::TestServer::Start(options);
  ASSERT_NE(server, nullptr);
  auto connection = server->Connect();

  // One thread: 64 sigma-point solves of ≥ 1 iteration each cannot fit 3 × 2 s: refused.
  absl::StatusOr<std::unique_ptr<client::RemotePredictor>> refused = HeavySession(connection, 1);
  ASSERT_EQ(refused.status().code(), absl::StatusCode::kResourceExhausted) << refused.status();
  EXPECT_TRUE(absl::StrContains(refused.status().message(), "--max-observe-seconds")) << refused.status();
  EXPECT_TRUE(absl::StrContains(refused.status().message(), "16 agents over horizon 200")) << refused.status();

  // Four threads: admitted; both the first Observe (the prediction alone) and the second (the
  // update, then the prediction) end within the budget plus one iteration.
  absl::StatusOr<std::unique_ptr<client::RemotePredictor>> session = HeavySession(connection, 4);
  ASSERT_TRUE(session.ok()) << session.status();
  const SceneSpec scene = HeavyScene();
  for (int t = 0; t < 2; ++t) {
    const auto start = Clock::now();
    absl::StatusOr<Prediction> p = (*session)->Observe(HeavyObservation(scene, t));
    const double seconds = SecondsSince(start);
    ASSERT_TRUE(p.ok()) << p.status();
    std::printf("observe %d under a 2 s budget: %.2f s\n", t, seconds);
    EXPECT_GE(seconds, 2.0);
    EXPECT_LE(seconds, 2.0 + 0.6 * kIterationSlowdown) << "observe " << t << ": overran the 2 s budget";
    EXPECT_EQ(p->solver.status, SolveStatus::kMaxTime);
    EXPECT_TRUE(absl::StrContains(p->solver.message, "budget of 2 s (--max-observe-seconds) ran out"))
        << p->solver.message;
    EXPECT_EQ(p->step, t);
  }
}

TEST(ServerDeadline, ClientDeadlineStopsTheSolve) {
  auto server = testing::TestServer::Start();
  ASSERT_NE(server, nullptr);
  absl::StatusOr<std::unique_ptr<client::RemotePredictor>> session = HeavySession(server->Connect(), 1);
  ASSERT_TRUE(session.ok()) << session.status();
  // A second connection whose calls time out after 1 s, on the same session id.
  auto impatient = server->Connect(absl::Seconds(1));
  client::PredictorClient client(impatient);
  v1::ObserveRequest request;
  request.set_session_id((*session)->session_id());
  const JointObservation obs = HeavyObservation(HeavyScene(), 0);
  for (const AgentState& a : obs.agents) {
    v1::AgentState* s = request.mutable_observation()->add_agents();
    s->mutable_position()->set_x(a.position.x());
    s->mutable_position()->set_y(a.position.y());
    s->mutable_velocity()->set_x(a.velocity.x());
    s->mutable_velocity()->set_y(a.velocity.y());
  }
  v1::ObserveResponse response;
  const auto start = Clock::now();
  const absl::Status status = client.Observe(request, &response);
  EXPECT_EQ(status.code(), absl::StatusCode::kDeadlineExceeded) << status;
  // The server's work stops at its next iteration, not after the (minutes-long) solve.
  EXPECT_TRUE(
      testing::WaitFor([&] { return server->server->stats().in_flight == 0; }, std::chrono::milliseconds(1500)));
  std::printf("client deadline 1 s: the server was idle again after %.2f s\n", SecondsSince(start));
  EXPECT_LE(SecondsSince(start), 2.5);
}

TEST(ServerDeadline, ShutdownStopsALongObserveWithinTheGrace) {
  auto server = testing::TestServer::Start();  // the default budget: 60 s
  ASSERT_NE(server, nullptr);
  absl::StatusOr<std::unique_ptr<client::RemotePredictor>> session = HeavySession(server->Connect(), 1);
  ASSERT_TRUE(session.ok()) << session.status();
  absl::Status observed;
  std::thread observer([&] { observed = (*session)->Observe(HeavyObservation(HeavyScene(), 0)).status(); });
  ASSERT_TRUE(testing::WaitFor([&] { return server->server->stats().in_flight == 1; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // well into the solve
  const auto start = Clock::now();
  server->server->Shutdown(absl::Seconds(1));
  const double seconds = SecondsSince(start);
  observer.join();
  std::printf("Shutdown(1 s) during the solve returned after %.2f s\n", seconds);
  EXPECT_LE(seconds, 2.5) << "Shutdown waited for the solve";
  EXPECT_FALSE(observed.ok());
  EXPECT_EQ(observed.code(), absl::StatusCode::kUnavailable) << observed;
}

// The real binary: SIGTERM with --shutdown-grace 1 during a minutes-long Observe exits 0 within
// about the grace.
TEST(ServerDeadline, SigtermDuringALongObserveExitsWithinTheGrace) {
  testing::ScratchDir dir("atomd-deadline");
  testing::Child child = testing::Spawn(
      {ATOMD_PATH, "--listen", "127.0.0.1:0", "--workers", "2", "--shutdown-grace", "1"}, dir / "stderr");
  ASSERT_GT(child.pid, 0);
  const std::string line = testing::LineReader(child.stdout_fd).Next(std::chrono::seconds(20)).value_or("");
  ASSERT_TRUE(absl::StartsWith(line, "atomd listening on ")) << line;
  client::ClientOptions options;
  options.address = line.substr(std::string("atomd listening on ").size());
  options.timeout = absl::Seconds(60);
  absl::StatusOr<std::shared_ptr<client::Connection>> connection = client::Connection::Create(options);
  ASSERT_TRUE(connection.ok()) << connection.status();
  absl::StatusOr<std::unique_ptr<client::RemotePredictor>> session = HeavySession(*connection, 1);
  ASSERT_TRUE(session.ok()) << session.status();
  absl::Status observed;
  std::thread observer([&] { observed = (*session)->Observe(HeavyObservation(HeavyScene(), 0)).status(); });
  std::this_thread::sleep_for(std::chrono::milliseconds(700));  // the call reached the solver
  const auto start = Clock::now();
  ASSERT_EQ(kill(child.pid, SIGTERM), 0);
  EXPECT_EQ(testing::WaitExit(child.pid, std::chrono::seconds(30)), 0);
  const double seconds = SecondsSince(start);
  observer.join();
  close(child.stdout_fd);
  std::printf("SIGTERM with --shutdown-grace 1 during the solve: exit after %.2f s\n", seconds);
  EXPECT_LE(seconds, 3.0) << dir.Read("stderr");
  EXPECT_FALSE(observed.ok());
}

}  // namespace
}  // namespace atom
