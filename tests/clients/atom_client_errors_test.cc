// The client library's rules: a deadline on every call (unary and per stream round trip),
// clear errors for an unreachable server, a slow server, a missing token; option checks.
#include <atomic>
#include <chrono>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "clients/cpp/env_client.h"
#include "clients/cpp/planner_client.h"
#include "clients/cpp/predictor_client.h"
#include "tests/server/test_server.h"

namespace atom {
namespace {

// A port nobody listens on: bind, read the port, close.
int UnusedPort() {
  server::ServerOptions options = testing::TestServerOptions();
  options.log_sink = [](std::string_view) {};
  auto server = server::Server::Start(options);
  const int port = (*server)->port();
  (*server)->Shutdown(absl::ZeroDuration());
  return port;
}

TEST(AtomClientErrorsTest, AnUnreachableServerIsUnavailableAndNamesTheAddress) {
  client::ClientOptions options;
  options.address = "127.0.0.1:" + std::to_string(UnusedPort());
  options.timeout = absl::Seconds(5);
  auto connection = client::Connection::Create(options);
  ASSERT_TRUE(connection.ok());
  const absl::Status status = client::EnvClient(*connection).ListScenarios().status();
  EXPECT_EQ(status.code(), absl::StatusCode::kUnavailable);
  EXPECT_TRUE(
      absl::StrContains(status.message(), "EnvService/ListScenarios: server " + options.address + " unavailable"))
      << status;
  auto env = client::RemoteEnv::Create(*connection, "exchange");
  EXPECT_EQ(env.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ((*connection)->WaitForConnected(absl::Milliseconds(200)).code(), absl::StatusCode::kUnavailable);
}

TEST(AtomClientErrorsTest, ASlowUnaryCallHitsItsDeadline) {
  std::atomic<bool> slow{true};
  server::ServerOptions options = testing::TestServerOptions();
  options.before_work_for_testing = [&slow](std::string_view method) {
    if (slow && method == "PlannerService/Plan") std::this_thread::sleep_for(std::chrono::milliseconds(600));
  };
  auto server = testing::TestServer::Start(options);
  client::PlannerClient planner(server->Connect(absl::Milliseconds(150)));
  PlanningProblem p;
  p.goal = Vec2(1, 0);
  p.max_speed = 1.0;
  const auto start = std::chrono::steady_clock::now();
  const absl::Status status = planner.Plan(p).status();
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(550));
  EXPECT_EQ(status.code(), absl::StatusCode::kDeadlineExceeded);
  EXPECT_TRUE(absl::StrContains(status.message(), "PlannerService/Plan: no answer from")) << status;
  slow = false;
  std::this_thread::sleep_for(std::chrono::milliseconds(700));  // let the slow call drain
  EXPECT_TRUE(planner.Plan(p).ok());
}

TEST(AtomClientErrorsTest, ASlowStreamRoundTripHitsItsDeadlineAndTheStreamRecovers) {
  std::atomic<bool> slow{false};
  server::ServerOptions options = testing::TestServerOptions();
  options.before_work_for_testing = [&slow](std::string_view method) {
    if (slow && method == "PredictorService/ObserveStream") std::this_thread::sleep_for(std::chrono::milliseconds(800));
  };
  auto server = testing::TestServer::Start(options);
  auto env = env::MakeEnv("exchange");
  auto remote = client::RemotePredictor::Create(server->Connect(absl::Milliseconds(300)), "cv", env->MakeScene(10));
  ASSERT_TRUE(remote.ok()) << remote.status();
  JointObservation obs;
  obs.agents.resize(2);
  ASSERT_TRUE((*remote)->Observe(obs).ok());
  slow = true;
  const auto start = std::chrono::steady_clock::now();
  const absl::Status status = (*remote)->Observe(obs).status();
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(750));
  EXPECT_EQ(status.code(), absl::StatusCode::kDeadlineExceeded) << status;
  EXPECT_TRUE(absl::StrContains(status.message(), "PredictorService/ObserveStream: no answer from")) << status;
  slow = false;
  std::this_thread::sleep_for(std::chrono::milliseconds(900));
  absl::StatusOr<Prediction> again = (*remote)->Observe(obs);  // on a new stream
  EXPECT_TRUE(again.ok()) << again.status();
}

TEST(AtomClientErrorsTest, AStreamLivesLongerThanOneTimeout) {
  auto server = testing::TestServer::Start();
  auto remote = client::RemoteEnv::Create(server->Connect(absl::Milliseconds(200)), "exchange");
  ASSERT_TRUE(remote.ok());
  ASSERT_TRUE((*remote)->Reset(0, {}).ok());
  for (int k = 0; k < 4; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(150));  // 600 ms in all: no call deadline
    ASSERT_TRUE((*remote)->Step(Vec2(-1, 0)).ok()) << k;
  }
}

TEST(AtomClientErrorsTest, AMissingTokenSaysSo) {
  server::ServerOptions options = testing::TestServerOptions();
  options.auth_token = "abc";
  auto server = testing::TestServer::Start(options);
  const absl::Status status = client::EnvClient(server->Connect()).ListScenarios().status();
  EXPECT_EQ(status.code(), absl::StatusCode::kUnauthenticated);
  EXPECT_TRUE(absl::StrContains(status.message(), "bearer token")) << status;
}

TEST(AtomClientErrorsTest, InconsistentOptionsAreRejected) {
  client::ClientOptions options;
  options.address.clear();
  EXPECT_EQ(client::Connection::Create(options).status().code(), absl::StatusCode::kInvalidArgument);
  options = client::ClientOptions();
  options.timeout = absl::ZeroDuration();
  EXPECT_EQ(client::Connection::Create(options).status().code(), absl::StatusCode::kInvalidArgument);
  options.timeout = absl::Seconds(1);
  options.tls = true;
  options.tls_client_cert_pem.assign(1, 'x');
  EXPECT_EQ(client::Connection::Create(options).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(client::ReadTextFile("/nonexistent/file").status().code(), absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace atom
