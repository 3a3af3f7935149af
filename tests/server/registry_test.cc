// Registry<T> (server/registry.h) beyond server_units_test: capacity (Add and CheckCapacity,
// a slot freed by Remove), ids, the errors of Find/Remove (and their bounded, printable echo
// of the id), leases on removed entries, Remove waiting for an in-flight call, TryLock, idle
// expiry measured from the last lease, and TakeAll.
#include "server/registry.h"

#include <atomic>
#include <chrono>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace atom::server {
namespace {

using Ints = Registry<int>;

TEST(RegistryTest, AddRefusesAtTheLimitUntilAnEntryIsRemoved) {
  Ints registry("env", "env_id", 3);
  EXPECT_EQ(registry.max_entries(), 3);
  EXPECT_EQ(registry.field(), "env_id");
  std::vector<std::string> ids;
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(registry.CheckCapacity().ok());
    auto entry = registry.Add(i, "label " + std::to_string(i));
    ASSERT_TRUE(entry.ok());
    EXPECT_EQ((*entry)->label, "label " + std::to_string(i));
    EXPECT_EQ((*entry)->value, i);
    ids.push_back((*entry)->id);
  }
  EXPECT_EQ(registry.size(), 3);
  EXPECT_EQ(registry.CheckCapacity().code(), absl::StatusCode::kResourceExhausted);
  const auto full = registry.Add(9, "");
  EXPECT_EQ(full.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_NE(full.status().message().find("limit is 3"), std::string::npos) << full.status();
  EXPECT_EQ(registry.size(), 3);

  ASSERT_TRUE(registry.Remove(ids[1]).ok());
  EXPECT_EQ(registry.size(), 2);
  EXPECT_TRUE(registry.CheckCapacity().ok());
  EXPECT_TRUE(registry.Add(3, "").ok());
  EXPECT_FALSE(registry.Add(4, "").ok());
}

TEST(RegistryTest, IdsArePrefixedHexAndDistinct) {
  Ints registry("session", "session_id", 200);
  std::set<std::string> ids;
  for (int i = 0; i < 200; ++i) {
    auto entry = registry.Add(i, "");
    ASSERT_TRUE(entry.ok());
    const std::string& id = (*entry)->id;
    ASSERT_EQ(id.size(), std::string("session-").size() + 32) << id;
    EXPECT_EQ(id.rfind("session-", 0), 0u) << id;
    EXPECT_EQ(id.find_first_not_of("0123456789abcdef", 8), std::string::npos) << id;
    ids.insert(id);
  }
  EXPECT_EQ(ids.size(), 200u);
}

TEST(RegistryTest, FindAndRemoveErrorsEchoTheIdBoundedAndPrintable) {
  Ints registry("env", "env_id", 4);
  ASSERT_TRUE(registry.Add(1, "").ok());
  EXPECT_EQ(registry.Find("").status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(registry.Remove("").status().code(), absl::StatusCode::kInvalidArgument);

  const auto unknown = registry.Find("env-nope");
  EXPECT_EQ(unknown.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(unknown.status().message().find("env_id: no env 'env-nope'"), std::string::npos) << unknown.status();
  EXPECT_EQ(registry.Remove("env-nope").status().code(), absl::StatusCode::kNotFound);

  const std::string hostile = std::string("a\nb\x01") + std::string(200, 'z');
  const std::string message(registry.Find(hostile).status().message());
  EXPECT_NE(message.find("'a?b?" + std::string(76, 'z') + "...'"), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos);
  EXPECT_LT(message.size(), 200u);
  EXPECT_EQ(registry.size(), 1);  // failed lookups change nothing
}

TEST(RegistryTest, ALeaseOnARemovedEntryReadsClosed) {
  Ints registry("env", "env_id", 4);
  auto entry = registry.Add(7, "");
  ASSERT_TRUE(entry.ok());
  const std::string id = (*entry)->id;
  auto lease = registry.Find(id);
  ASSERT_TRUE(lease.ok());
  auto removed = registry.Remove(id);
  ASSERT_TRUE(removed.ok());
  EXPECT_EQ((*removed)->id, id);
  EXPECT_TRUE((*removed)->closed);
  const absl::Status locked = lease->Lock();
  EXPECT_EQ(locked.code(), absl::StatusCode::kNotFound);
  EXPECT_NE(locked.message().find("was closed"), std::string::npos) << locked;
  EXPECT_EQ(registry.Find(id).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(registry.Remove(id).status().code(), absl::StatusCode::kNotFound);
}

// Remove marks the entry closed under its mutex, so it waits for a call holding the entry.
TEST(RegistryTest, RemoveWaitsForTheCallInFlight) {
  Ints registry("env", "env_id", 4);
  auto entry = registry.Add(0, "");
  ASSERT_TRUE(entry.ok());
  const std::string id = (*entry)->id;
  auto lease = std::make_unique<Ints::Lease>(std::move(registry.Find(id).value()));
  ASSERT_TRUE(lease->Lock().ok());
  std::atomic<bool> removed{false};
  std::thread remover([&] {
    EXPECT_TRUE(registry.Remove(id).ok());
    removed.store(true);
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(30));
  EXPECT_FALSE(removed.load()) << "Remove returned while a call held the entry";
  lease->value() = 42;  // the call in flight finishes its work
  lease.reset();
  remover.join();
  EXPECT_TRUE(removed.load());
  EXPECT_EQ(registry.size(), 0);
  EXPECT_EQ((*entry)->value, 42);
  EXPECT_TRUE((*entry)->closed);
}

TEST(RegistryTest, TryLockDoesNotWaitForABusyEntry) {
  Ints registry("env", "env_id", 4);
  auto entry = registry.Add(0, "");
  ASSERT_TRUE(entry.ok());
  const std::string id = (*entry)->id;
  auto holder = registry.Find(id);
  ASSERT_TRUE(holder.ok());
  ASSERT_TRUE(holder->Lock().ok());
  std::thread other([&] {
    auto lease = registry.Find(id);
    ASSERT_TRUE(lease.ok());
    absl::Status status = absl::UnknownError("untouched");
    EXPECT_FALSE(lease->TryLock(&status));
    EXPECT_EQ(status.code(), absl::StatusCode::kUnknown);  // not written when nothing is locked
  });
  other.join();
  {
    Ints::Lease moved(std::move(*holder));  // the lock travels with the lease
  }
  auto free_lease = registry.Find(id);
  ASSERT_TRUE(free_lease.ok());
  absl::Status status;
  EXPECT_TRUE(free_lease->TryLock(&status));
  EXPECT_TRUE(status.ok()) << status;
}

// The idle clock restarts when a lease ends: an entry used just now survives a timeout that
// takes one left alone for longer. Nothing is taken while the timeout has not passed.
TEST(RegistryTest, IdleExpiryCountsFromTheLastLease) {
  Ints registry("session", "session_id", 4);
  auto old_entry = registry.Add(1, "");
  auto used = registry.Add(2, "");
  ASSERT_TRUE(old_entry.ok() && used.ok());
  const std::int64_t ms = 1'000'000;
  EXPECT_TRUE(registry.TakeIdle(10'000 * ms).empty());
  std::this_thread::sleep_for(std::chrono::milliseconds(60));
  { auto lease = registry.Find((*used)->id); }
  const auto taken = registry.TakeIdle(40 * ms);
  ASSERT_EQ(taken.size(), 1u);
  EXPECT_EQ(taken[0]->id, (*old_entry)->id);
  EXPECT_TRUE(taken[0]->closed);
  EXPECT_FALSE((*used)->closed);
  EXPECT_EQ(registry.size(), 1);
  EXPECT_EQ(registry.Find((*old_entry)->id).status().code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(registry.Find((*used)->id).ok());
}

TEST(RegistryTest, TakeAllEmptiesTheTableAndClosesEveryEntry) {
  Ints registry("env", "env_id", 8);
  std::vector<std::string> ids;
  for (int i = 0; i < 5; ++i) ids.push_back(registry.Add(i, "").value()->id);
  auto lease = registry.Find(ids[2]);
  ASSERT_TRUE(lease.ok());
  const auto taken = registry.TakeAll();
  ASSERT_EQ(taken.size(), 5u);
  std::set<std::string> taken_ids;
  for (const auto& e : taken) {
    EXPECT_TRUE(e->closed);
    taken_ids.insert(e->id);
  }
  EXPECT_EQ(taken_ids, std::set<std::string>(ids.begin(), ids.end()));
  EXPECT_EQ(registry.size(), 0);
  EXPECT_EQ(lease->Lock().code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(registry.TakeAll().empty());
  EXPECT_TRUE(registry.Add(0, "").ok());
}

}  // namespace
}  // namespace atom::server
