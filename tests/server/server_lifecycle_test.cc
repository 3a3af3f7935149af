// Lifecycles: idle envs and sessions are reclaimed; graceful shutdown lets an in-flight call
// finish and refuses new ones; a full work queue answers RESOURCE_EXHAUSTED; limits recover.
#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <functional>
#include <future>
#include <mutex>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "clients/cpp/client_convert.h"
#include "clients/cpp/env_client.h"
#include "clients/cpp/planner_client.h"
#include "clients/cpp/predictor_client.h"
#include "env/env.h"
#include "tests/server/test_server.h"

namespace atom {
namespace {

using testing::Gate;
using testing::TestServer;

v1::CreateSessionRequest CvSession() {
  v1::CreateSessionRequest request;
  request.set_predictor("cv");
  client::SceneToProto(env::MakeEnv("exchange")->MakeScene(10), request.mutable_scene());
  return request;
}

v1::ObserveRequest SomeObservation(const std::string& session) {
  v1::ObserveRequest request;
  request.set_session_id(session);
  for (int i = 0; i < 2; ++i) request.mutable_observation()->add_agents()->mutable_position()->set_x(i);
  return request;
}

TEST(ServerLifecycleTest, IdleEnvsAndSessionsAreReclaimed) {
  server::ServerOptions options = testing::TestServerOptions();
  options.idle_timeout = absl::Milliseconds(300);
  auto server = TestServer::Start(options);
  auto connection = server->Connect();
  client::EnvClient envs(connection);
  client::PredictorClient predictors(connection);
  v1::CreateEnvRequest create;
  create.set_name("exchange");
  const std::string idle_env = envs.CreateEnv(create)->env_id();
  const std::string busy_env = envs.CreateEnv(create)->env_id();
  const std::string idle_session = predictors.CreateSession(CvSession())->session_id();
  v1::ResetRequest reset;
  reset.set_env_id(busy_env);
  // Keep one env busy for well over the timeout.
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(1200);
  while (std::chrono::steady_clock::now() < until) {
    ASSERT_TRUE(envs.Reset(reset).ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_TRUE(envs.Reset(reset).ok());
  reset.set_env_id(idle_env);
  EXPECT_EQ(envs.Reset(reset).status().code(), absl::StatusCode::kNotFound);
  v1::ObserveResponse response;
  EXPECT_EQ(predictors.Observe(SomeObservation(idle_session), &response).code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(server->server->stats().envs, 1);
  EXPECT_EQ(server->server->stats().sessions, 0);
  EXPECT_EQ(server->server->stats().session_bytes, 0);
  bool env_logged = false, session_logged = false;
  for (const auto& e : server->log.Events("env_reclaimed")) env_logged |= e.value("env_id", "") == idle_env;
  for (const auto& e : server->log.Events("session_reclaimed"))
    session_logged |= e.value("session_id", "") == idle_session;
  EXPECT_TRUE(env_logged);
  EXPECT_TRUE(session_logged);
  for (const auto& e : server->log.Events("env_reclaimed")) EXPECT_NE(e.value("env_id", ""), busy_env);
}

TEST(ServerLifecycleTest, NoIdleTimeoutKeepsEverything) {
  server::ServerOptions options = testing::TestServerOptions();
  options.idle_timeout = absl::ZeroDuration();
  auto server = TestServer::Start(options);
  client::EnvClient envs(server->Connect());
  v1::CreateEnvRequest create;
  create.set_name("exchange");
  const std::string id = envs.CreateEnv(create)->env_id();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  v1::ResetRequest reset;
  reset.set_env_id(id);
  EXPECT_TRUE(envs.Reset(reset).ok());
}

TEST(ServerLifecycleTest, GracefulShutdownFinishesTheInFlightCallAndRefusesNewOnes) {
  Gate gate("PredictorService/Observe");
  server::ServerOptions options = testing::TestServerOptions();
  options.before_work_for_testing = gate.Hook();
  auto server = TestServer::Start(options);
  auto connection = server->Connect();
  client::PredictorClient predictors(connection);
  const std::string session = predictors.CreateSession(CvSession())->session_id();

  v1::ObserveResponse in_flight_response;
  std::future<absl::Status> in_flight =
      std::async(std::launch::async, [&] { return predictors.Observe(SomeObservation(session), &in_flight_response); });
  ASSERT_TRUE(gate.WaitEntered(1));
  EXPECT_EQ(server->server->stats().in_flight, 1);

  std::future<void> shutdown = std::async(std::launch::async, [&] { server->server->Shutdown(absl::Seconds(30)); });
  // The server stops accepting: a new call fails while the old one is still running.
  client::ClientOptions fresh = server->ClientOptions(absl::Seconds(5));
  auto late = client::Connection::Create(fresh);
  ASSERT_TRUE(late.ok());
  ASSERT_TRUE(testing::WaitFor([&] {
    client::EnvClient envs(*late);
    return !envs.ListScenarios().ok();
  }));
  EXPECT_EQ(shutdown.wait_for(std::chrono::milliseconds(100)), std::future_status::timeout);

  gate.Open();
  const absl::Status status = in_flight.get();
  EXPECT_TRUE(status.ok()) << status;
  EXPECT_EQ(in_flight_response.session_id(), session);
  shutdown.get();
  EXPECT_EQ(server->log.Events("server_stopping").size(), 1u);
  EXPECT_EQ(server->log.Events("server_stopped").size(), 1u);
  bool closed = false;
  for (const auto& e : server->log.Events("session_closed")) closed |= e.value("reason", "") == "shutdown";
  EXPECT_TRUE(closed);
}

TEST(ServerLifecycleTest, ATakenAddressIsUnavailableNotShared) {
  auto first = TestServer::Start();
  server::ServerOptions options = testing::TestServerOptions();
  options.listen = first->server->address();
  options.log_sink = [](std::string_view) {};
  absl::StatusOr<std::unique_ptr<server::Server>> second = server::Server::Start(options);
  EXPECT_EQ(second.status().code(), absl::StatusCode::kUnavailable);
  testing::ExpectServing(*first->Connect());
}

TEST(ServerLifecycleTest, BadOptionsAreInvalid) {
  for (auto change : std::vector<std::function<void(server::ServerOptions&)>>{
           [](auto& o) { o.max_envs = 0; }, [](auto& o) { o.max_queue = 0; }, [](auto& o) { o.workers = -1; },
           [](auto& o) { o.idle_timeout = absl::Seconds(-1); }, [](auto& o) { o.max_message_bytes = 10; },
           [](auto& o) { o.listen.clear(); }}) {
    server::ServerOptions options = testing::TestServerOptions();
    change(options);
    EXPECT_EQ(server::Server::Start(options).status().code(), absl::StatusCode::kInvalidArgument);
  }
}

TEST(ServerLifecycleTest, ShutdownIsIdempotentAndWaitReturns) {
  auto server = TestServer::Start();
  std::thread waiter([&] { server->server->Wait(); });
  server->server->Shutdown(absl::Seconds(1));
  server->server->Shutdown(absl::Seconds(1));
  waiter.join();
  EXPECT_EQ(server->log.Events("server_stopped").size(), 1u);
}

TEST(ServerLifecycleTest, ShutdownEndsAnOpenStreamAfterTheGrace) {
  auto server = TestServer::Start();
  auto connection = server->Connect();
  auto env = client::RemoteEnv::Create(connection, "exchange");
  ASSERT_TRUE(env.ok());
  ASSERT_TRUE((*env)->Reset(0, {}).ok());
  ASSERT_TRUE((*env)->Step(Vec2(-1, 0)).ok());  // the stream is open and idle now
  const auto start = std::chrono::steady_clock::now();
  server->server->Shutdown(absl::Milliseconds(200));
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
  EXPECT_FALSE((*env)->Step(Vec2(-1, 0)).ok());
}

TEST(ServerLifecycleTest, AFullWorkQueueIsResourceExhausted) {
  Gate gate("PlannerService/Plan");
  server::ServerOptions options = testing::TestServerOptions();
  options.workers = 1;
  options.max_queue = 1;
  options.before_work_for_testing = gate.Hook();
  auto server = TestServer::Start(options);
  auto connection = server->Connect();
  auto plan = [&] {
    client::PlannerClient planner(connection);
    PlanningProblem p;
    p.goal = Vec2(1, 0);
    p.max_speed = 1.0;
    return planner.Plan(p).status();
  };
  std::future<absl::Status> running = std::async(std::launch::async, plan);
  ASSERT_TRUE(gate.WaitEntered(1));  // the only worker is busy
  std::future<absl::Status> queued = std::async(std::launch::async, plan);
  ASSERT_TRUE(testing::WaitFor([&] { return server->server->stats().in_flight == 2; }));
  const absl::Status refused = plan();
  EXPECT_EQ(refused.code(), absl::StatusCode::kResourceExhausted) << refused;
  EXPECT_TRUE(absl::StrContains(refused.message(), "server busy"));
  gate.Open();
  EXPECT_TRUE(running.get().ok());
  EXPECT_TRUE(queued.get().ok());
  EXPECT_TRUE(plan().ok());
}

TEST(ServerLifecycleTest, CallsOnOneEnvAreSerialised) {
  auto server = TestServer::Start();
  auto connection = server->Connect();
  client::EnvClient envs(connection);
  v1::CreateEnvRequest create;
  create.set_name("corridor");
  const std::string id = envs.CreateEnv(create)->env_id();
  v1::ResetRequest reset;
  reset.set_env_id(id);
  ASSERT_TRUE(envs.Reset(reset).ok());
  // Eight threads step the same env; every step index must be handed out exactly once.
  std::vector<std::thread> threads;
  std::mutex mutex;
  std::vector<std::uint32_t> steps;
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&] {
      client::EnvClient mine(connection);
      v1::StepRequest step;
      step.set_env_id(id);
      step.add_action(0.0);
      step.add_action(0.0);
      for (int k = 0; k < 3; ++k) {
        v1::StepResponse response;
        if (!mine.Step(step, &response).ok()) return;
        std::lock_guard<std::mutex> lock(mutex);
        steps.push_back(response.step());
      }
    });
  }
  for (std::thread& t : threads) t.join();
  std::sort(steps.begin(), steps.end());
  for (size_t i = 0; i < steps.size(); ++i) EXPECT_EQ(steps[i], i + 1);
}

}  // namespace
}  // namespace atom
