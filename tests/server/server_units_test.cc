// Unit tests of the server's concurrency pieces without gRPC, so that ThreadSanitizer can check
// them (preset tsan-ci: Debian's gRPC is not instrumented, which makes TSan's reports on the
// RPC suites unusable): the worker pool, the registry of envs/sessions, the request-id table,
// the log-line budget and the peer key of the per-client quotas.
#include <atomic>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "server/log.h"
#include "server/registry.h"
#include "server/request_ids.h"
#include "server/service_core.h"
#include "server/worker_pool.h"

namespace atom::server {
namespace {

TEST(WorkerPoolTest, RunsEveryAcceptedTaskOnceAndRefusesBeyondTheQueue) {
  WorkerPool pool(2, 4);
  std::atomic<bool> release{false};
  std::atomic<int> ran{0};
  auto blocker = [&] {
    while (!release.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    ran.fetch_add(1);
  };
  ASSERT_TRUE(pool.TrySubmit(blocker));
  ASSERT_TRUE(pool.TrySubmit(blocker));
  // Both workers busy: the queue takes 4 more, then refuses.
  for (int deadline = 0; pool.queued() != 0 && deadline < 5000; ++deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  int accepted = 0;
  for (int i = 0; i < 10; ++i) accepted += pool.TrySubmit([&] { ran.fetch_add(1); }) ? 1 : 0;
  EXPECT_EQ(accepted, 4);
  release.store(true);
  pool.Stop();  // drains the queue
  EXPECT_EQ(ran.load(), 6);
  EXPECT_FALSE(pool.TrySubmit([] {}));  // stopped
}

TEST(WorkerPoolTest, ConcurrentSubmittersAndAStopRace) {
  WorkerPool pool(2, 1 << 16);
  std::atomic<int> accepted{0}, ran{0};
  std::vector<std::thread> submitters;
  for (int t = 0; t < 4; ++t) {
    submitters.emplace_back([&] {
      for (int i = 0; i < 2000; ++i) accepted += pool.TrySubmit([&] { ran.fetch_add(1); }) ? 1 : 0;
    });
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(2));
  std::thread stopper([&] { pool.Stop(); });
  for (std::thread& t : submitters) t.join();
  stopper.join();
  pool.Stop();                             // idempotent
  EXPECT_EQ(ran.load(), accepted.load());  // every accepted task ran, none twice
}

TEST(RegistryTest, CallsOnOneIdAreSerialisedAndRemovalWaitsForThem) {
  Registry<int> registry("env", "env_id", 8);
  auto entry = registry.Add(0, "test");
  ASSERT_TRUE(entry.ok());
  const std::string id = (*entry)->id;
  std::vector<std::thread> callers;
  for (int t = 0; t < 4; ++t) {
    callers.emplace_back([&] {
      for (int i = 0; i < 500; ++i) {
        auto lease = registry.Find(id);
        ASSERT_TRUE(lease.ok());
        ASSERT_TRUE(lease->Lock().ok());
        ++lease->value();  // a data race here unless the entry's mutex serialises the calls
      }
    });
  }
  for (std::thread& t : callers) t.join();
  auto lease = registry.Find(id);
  ASSERT_TRUE(lease.ok());
  ASSERT_TRUE(lease->Lock().ok());
  EXPECT_EQ(lease->value(), 2000);
}

TEST(RegistryTest, IdleEntriesAreTakenButBusyOnesAreNot) {
  Registry<int> registry("session", "session_id", 8);
  auto idle = registry.Add(1, "");
  auto busy = registry.Add(2, "");
  ASSERT_TRUE(idle.ok() && busy.ok());
  auto lease = registry.Find((*busy)->id);
  ASSERT_TRUE(lease.ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const auto taken = registry.TakeIdle(1'000'000);  // idle for 1 ms
  ASSERT_EQ(taken.size(), 1u);
  EXPECT_EQ(taken[0]->id, (*idle)->id);
  EXPECT_EQ(registry.size(), 1);
  EXPECT_TRUE(registry.Add(3, "").ok());
}

TEST(RequestIdsTest, ConcurrentRetriesOfOneIdCreateOnce) {
  RequestIds<std::string> ids;
  std::atomic<int> created{0}, replayed{0}, refused{0};
  std::vector<std::thread> clients;
  for (int t = 0; t < 4; ++t) {
    clients.emplace_back([&] {
      for (int i = 0; i < 200; ++i) {
        std::optional<std::string> replay;
        const absl::Status s = ids.Begin("id-1", 42, &replay);
        if (!s.ok()) {
          EXPECT_TRUE(absl::IsAborted(s)) << s;
          refused.fetch_add(1);
        } else if (replay.has_value()) {
          EXPECT_EQ(*replay, "env-1");
          replayed.fetch_add(1);
        } else {
          created.fetch_add(1);
          ids.Done("id-1", "env-1");
        }
      }
    });
  }
  for (std::thread& t : clients) t.join();
  EXPECT_EQ(created.load(), 1);
  EXPECT_EQ(created + replayed + refused, 800);
  std::optional<std::string> replay;
  EXPECT_TRUE(absl::IsFailedPrecondition(ids.Begin("id-1", 43, &replay)));  // another request
  ids.Forget("id-1");
  EXPECT_TRUE(ids.Begin("id-1", 43, &replay).ok());
  EXPECT_FALSE(replay.has_value());
  ids.Abandon("id-1");
  EXPECT_EQ(ids.size(), 0);
  EXPECT_TRUE(absl::IsInvalidArgument(ids.Begin(std::string(kMaxRequestIdBytes + 1, 'x'), 1, &replay)));
}

TEST(LineBudgetTest, AdmitsAtMostTheBudgetPerWindowAndCountsTheRest) {
  LineBudget budget(10);
  std::atomic<int> admitted{0};
  std::atomic<std::int64_t> reported{0};
  std::vector<std::thread> writers;
  const auto start = std::chrono::steady_clock::now();
  for (int t = 0; t < 4; ++t) {
    writers.emplace_back([&] {
      for (int i = 0; i < 100; ++i) {
        std::int64_t suppressed = 0;
        if (budget.Admit(&suppressed)) admitted.fetch_add(1);
        reported.fetch_add(suppressed);
      }
    });
  }
  for (std::thread& t : writers) t.join();
  const auto seconds = std::chrono::duration_cast<std::chrono::seconds>(std::chrono::steady_clock::now() - start);
  EXPECT_LE(admitted.load(), 10 * (static_cast<int>(seconds.count()) + 2));
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  std::int64_t suppressed = 0;
  ASSERT_TRUE(budget.Admit(&suppressed));
  EXPECT_EQ(admitted.load() + reported.load() + suppressed, 400);
}

TEST(PeerKeyTest, ThePortIsDroppedAndOtherAddressesKept) {
  EXPECT_EQ(PeerKey("ipv4:10.0.0.7:52114"), "ipv4:10.0.0.7");
  EXPECT_EQ(PeerKey("ipv6:[::1]:40000"), "ipv6:[::1]");
  EXPECT_EQ(PeerKey("unix:/tmp/atomd.sock"), "unix:/tmp/atomd.sock");
  EXPECT_EQ(PeerKey("ipv4:"), "ipv4:");
}

}  // namespace
}  // namespace atom::server
