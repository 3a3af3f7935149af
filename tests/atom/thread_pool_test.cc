// ThreadPool (atom/thread_pool.h): every index runs exactly once per ParallelFor and all have
// finished when it returns, worker ids are in [0, size()), the background threads take part,
// the pool is reusable, and an exception from fn reaches the caller after the loop has settled.
#include "atom/thread_pool.h"

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace atom {
namespace {

TEST(ThreadPoolTest, EveryIndexRunsOnceAndHasFinishedWhenParallelForReturns) {
  for (int threads : {1, 2, 4}) {
    ThreadPool pool(threads);
    EXPECT_EQ(pool.size(), threads);
    for (int n : {0, 1, 2, 7, 1000}) {
      std::vector<std::atomic<int>> runs(n);
      std::vector<int> done(n, 0);  // plain ints: written by the workers, read after the join
      std::atomic<int> bad_worker{0};
      pool.ParallelFor(n, [&](int index, int worker) {
        if (worker < 0 || worker >= pool.size()) bad_worker.fetch_add(1);
        runs[index].fetch_add(1);
        done[index] = index + 1;
      });
      EXPECT_EQ(bad_worker.load(), 0);
      for (int i = 0; i < n; ++i) {
        ASSERT_EQ(runs[i].load(), 1) << "threads " << threads << " n " << n << " index " << i;
        ASSERT_EQ(done[i], i + 1);
      }
    }
  }
}

TEST(ThreadPoolTest, OneThreadRunsInlineInIndexOrder) {
  ThreadPool pool(1);
  const std::thread::id caller = std::this_thread::get_id();
  std::vector<int> order;
  pool.ParallelFor(5, [&](int index, int worker) {
    EXPECT_EQ(worker, 0);
    EXPECT_EQ(std::this_thread::get_id(), caller);
    order.push_back(index);
  });
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2, 3, 4}));
}

// Index 0 waits until another index has started: this finishes only if a background worker
// runs alongside the caller (with the caller alone it would wait for ever; hence the bound).
TEST(ThreadPoolTest, BackgroundWorkersRunIndicesConcurrently) {
  ThreadPool pool(2);
  std::atomic<int> started{0};
  std::atomic<bool> saw_other{false};
  std::vector<int> worker_of(2, -1);
  pool.ParallelFor(2, [&](int index, int worker) {
    worker_of[index] = worker;
    started.fetch_add(1);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (started.load() < 2 && std::chrono::steady_clock::now() < deadline) std::this_thread::yield();
    if (started.load() == 2) saw_other.store(true);
  });
  EXPECT_TRUE(saw_other.load());
  EXPECT_NE(worker_of[0], worker_of[1]);
}

TEST(ThreadPoolTest, ReusedManyTimesWithoutLosingIndices) {
  ThreadPool pool(3);
  std::atomic<long> sum{0};
  for (int round = 0; round < 2000; ++round) {
    pool.ParallelFor(round % 5, [&](int index, int) { sum.fetch_add(index + 1); });
  }
  // Σ over rounds of n(n+1)/2 with n = round % 5: 400 rounds each of n = 0..4.
  EXPECT_EQ(sum.load(), 400L * (0 + 1 + 3 + 6 + 10));
}

// An exception thrown by fn — on the caller or on a background worker — is rethrown by
// ParallelFor once no index is running any more; the pool stays usable.
TEST(ThreadPoolTest, AnExceptionFromAnyIndexReachesTheCallerAfterTheLoopSettles) {
  ThreadPool pool(3);
  for (int thrower : {0, 1, 5, 63}) {
    std::atomic<int> running{0}, after_return{0};
    std::atomic<bool> returned{false};
    try {
      pool.ParallelFor(64, [&, thrower](int index, int) {
        running.fetch_add(1);
        std::this_thread::sleep_for(std::chrono::microseconds(200));
        if (returned.load()) after_return.fetch_add(1);
        running.fetch_sub(1);
        if (index == thrower) throw std::runtime_error("index " + std::to_string(index));
      });
      ADD_FAILURE() << "no exception for thrower " << thrower;
    } catch (const std::runtime_error& e) {
      returned.store(true);
      EXPECT_EQ(std::string(e.what()), "index " + std::to_string(thrower));
    }
    EXPECT_EQ(running.load(), 0) << "an index was still running when ParallelFor threw";
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    EXPECT_EQ(after_return.load(), 0);
    std::atomic<int> count{0};
    pool.ParallelFor(10, [&](int, int) { count.fetch_add(1); });
    EXPECT_EQ(count.load(), 10);
  }
}

}  // namespace
}  // namespace atom
