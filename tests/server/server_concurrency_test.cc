// 16 concurrent clients, each on its own channel, each running full episodes (env stepped
// remotely, a remote predictor observing every knot) in a different scenario / round / speed.
// Every client's trace must equal the same episode run in-process: no errors, no cross-talk.
#include <atomic>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "atom/predictors.h"
#include "clients/cpp/env_client.h"
#include "clients/cpp/predictor_client.h"
#include "env/scenario_loader.h"
#include "tests/server/episode_trace.h"
#include "tests/server/test_server.h"

namespace atom {
namespace {

constexpr int kClients = 16;

struct ClientPlan {
  std::string scenario;
  std::string predictor;
  std::vector<int> rounds;
  double fraction = 1.0;
  bool stream = true;
};

ClientPlan PlanFor(int i) {
  static const std::vector<std::string> kScenarios = env::BuiltinScenarioNames();
  static const char* kPredictors[] = {"cv", "sf", "cv", "game_static"};
  ClientPlan plan;
  plan.scenario = kScenarios[i % kScenarios.size()];
  plan.predictor = i % 8 == 0 && plan.scenario == "exchange" ? "atom" : kPredictors[i % 4];
  const int rounds = env::LoadScenario(plan.scenario)->num_rounds();
  plan.rounds = {i % 8 % rounds, (i + 3) % 8 % rounds};
  plan.fraction = 0.55 + 0.03 * i;
  plan.stream = i % 2 == 0;
  return plan;
}

TEST(ServerConcurrencyTest, SixteenClientsRunFullEpisodesWithoutErrorsOrCrossTalk) {
  server::ServerOptions options = testing::TestServerOptions();
  options.max_queue = 64;
  auto server = testing::TestServer::Start(options);
  ASSERT_NE(server, nullptr);

  std::vector<std::vector<testing::EpisodeTrace>> remote(kClients), local(kClients);
  std::vector<std::string> errors(kClients);
  std::atomic<int> ready{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < kClients; ++i) {
    threads.emplace_back([&, i] {
      const ClientPlan plan = PlanFor(i);
      auto connection = client::Connection::Create(server->ClientOptions());
      if (!connection.ok()) {
        errors[i] = std::string(connection.status().message());
        return;
      }
      client::RemoteEnvOptions env_options;
      env_options.stream = plan.stream;
      auto env = client::RemoteEnv::Create(*connection, plan.scenario, env_options);
      if (!env.ok()) {
        errors[i] = std::string(env.status().message());
        return;
      }
      client::RemotePredictorOptions predictor_options;
      predictor_options.stream = !plan.stream;
      predictor_options.client_label = "client-" + std::to_string(i);
      auto predictor =
          client::RemotePredictor::Create(*connection, plan.predictor, (*env)->MakeScene(10), {}, predictor_options);
      if (!predictor.ok()) {
        errors[i] = std::string(predictor.status().message());
        return;
      }
      // Start together, so the episodes really overlap.
      ready.fetch_add(1);
      while (ready.load() < kClients) std::this_thread::yield();
      for (int round : plan.rounds) {
        absl::StatusOr<testing::EpisodeTrace> trace =
            testing::RunEpisode(**env, predictor->get(), round, 1000 + i, plan.fraction);
        if (!trace.ok()) {
          errors[i] = std::string(trace.status().message());
          return;
        }
        remote[i].push_back(*std::move(trace));
      }
    });
  }
  for (std::thread& t : threads) t.join();

  for (int i = 0; i < kClients; ++i) {
    SCOPED_TRACE("client " + std::to_string(i));
    EXPECT_EQ(errors[i], "");
    const ClientPlan plan = PlanFor(i);
    absl::StatusOr<env::Env> env = env::MakeEnv(plan.scenario);
    ASSERT_TRUE(env.ok());
    auto predictor = MakePredictor(plan.predictor, env->MakeScene(10));
    ASSERT_TRUE(predictor.ok());
    for (int round : plan.rounds) {
      absl::StatusOr<testing::EpisodeTrace> trace =
          testing::RunEpisode(*env, predictor->get(), round, 1000 + i, plan.fraction);
      ASSERT_TRUE(trace.ok()) << trace.status();
      local[i].push_back(*std::move(trace));
    }
    ASSERT_EQ(remote[i].size(), local[i].size());
    for (size_t r = 0; r < local[i].size(); ++r) testing::ExpectSameTrace(local[i][r], remote[i][r]);
  }
  EXPECT_TRUE(server->log.Events("rpc_error").empty()) << server->log.Events("rpc_error").front().dump();
  EXPECT_EQ(server->server->stats().in_flight, 0);
}

}  // namespace
}  // namespace atom
