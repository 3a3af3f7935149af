// WorkerPool (server/worker_pool.h) beyond server_units_test: FIFO order, Stop() with queued
// work (every queued task runs before Stop returns, and tasks it runs cannot submit more),
// concurrent Stop calls, refused tasks are destroyed unrun, the clamped sizes, and a task that
// throws terminates the process (the contract: tasks report errors by finishing their RPC).
#include "server/worker_pool.h"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace atom::server {
namespace {

// Holds the pool's workers inside a task until Open().
class Latch {
 public:
  void Wait() {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait(lock, [&] { return open_; });
  }
  void Open() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      open_ = true;
    }
    cv_.notify_all();
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool open_ = false;
};

// Waits (bounded) until the pool's queue is empty, i.e. every worker has picked up its task.
void WaitUntilDequeued(const WorkerPool& pool) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (pool.queued() != 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_EQ(pool.queued(), 0);
}

TEST(WorkerPoolTest, SizesAreClampedToAtLeastOne) {
  WorkerPool pool(0, 0);
  EXPECT_EQ(pool.threads(), 1);
  EXPECT_EQ(pool.max_queue(), 1);
  pool.Stop();
  EXPECT_EQ(pool.threads(), 0);
}

TEST(WorkerPoolTest, OneWorkerRunsTasksInSubmissionOrder) {
  WorkerPool pool(1, 64);
  Latch latch;
  std::vector<int> order;  // written by the one worker only
  ASSERT_TRUE(pool.TrySubmit([&] { latch.Wait(); }));
  WaitUntilDequeued(pool);
  for (int i = 0; i < 50; ++i) ASSERT_TRUE(pool.TrySubmit([&order, i] { order.push_back(i); }));
  EXPECT_EQ(pool.queued(), 50);
  latch.Open();
  pool.Stop();
  ASSERT_EQ(order.size(), 50u);
  for (int i = 0; i < 50; ++i) EXPECT_EQ(order[i], i);
}

// Stop() while both workers are held and the queue is full: it returns only after every
// queued task has run, and a task that runs during the drain cannot submit another.
TEST(WorkerPoolTest, StopRunsTheQueuedTasksAndRefusesTheirSubmissions) {
  WorkerPool pool(2, 8);
  Latch latch;
  std::atomic<int> ran{0}, resubmitted{0};
  for (int i = 0; i < 2; ++i) ASSERT_TRUE(pool.TrySubmit([&] { latch.Wait(); }));
  WaitUntilDequeued(pool);
  for (int i = 0; i < 8; ++i) {
    ASSERT_TRUE(pool.TrySubmit([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      ran.fetch_add(1);
      if (pool.TrySubmit([&] { ran.fetch_add(100); })) resubmitted.fetch_add(1);
    }));
  }
  EXPECT_FALSE(pool.TrySubmit([] {}));  // full
  std::atomic<bool> stopped{false};
  std::thread stopper([&] {
    pool.Stop();
    stopped.store(true);
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_FALSE(stopped.load()) << "Stop returned while workers were still held";
  EXPECT_EQ(ran.load(), 0);
  latch.Open();
  stopper.join();
  EXPECT_EQ(ran.load(), 8);
  EXPECT_EQ(resubmitted.load(), 0);
  EXPECT_EQ(pool.queued(), 0);
}

TEST(WorkerPoolTest, ConcurrentStopsBothWaitForTheDrain) {
  WorkerPool pool(1, 4);
  Latch latch;
  std::atomic<bool> finished{false};
  ASSERT_TRUE(pool.TrySubmit([&] { latch.Wait(); }));
  ASSERT_TRUE(pool.TrySubmit([&] { finished.store(true); }));
  std::atomic<int> saw_unfinished{0};
  std::vector<std::thread> stoppers;
  for (int t = 0; t < 2; ++t) {
    stoppers.emplace_back([&] {
      pool.Stop();
      if (!finished.load()) saw_unfinished.fetch_add(1);
    });
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(10));
  latch.Open();
  for (std::thread& t : stoppers) t.join();
  EXPECT_EQ(saw_unfinished.load(), 0);
}

// A refused task is destroyed without running (what it holds is released at once); an
// accepted one is destroyed after it ran.
TEST(WorkerPoolTest, RefusedTasksAreDestroyedUnrun) {
  WorkerPool pool(1, 1);
  Latch latch;
  ASSERT_TRUE(pool.TrySubmit([&] { latch.Wait(); }));
  WaitUntilDequeued(pool);
  auto held = std::make_shared<int>(0);
  ASSERT_TRUE(pool.TrySubmit([held, p = std::make_unique<int>(1)] { *held += *p; }));
  EXPECT_EQ(held.use_count(), 2);
  EXPECT_FALSE(pool.TrySubmit([held] { *held += 10; }));
  EXPECT_EQ(held.use_count(), 2);  // the refused task's copy is gone
  latch.Open();
  pool.Stop();
  EXPECT_EQ(*held, 1);
  EXPECT_EQ(held.use_count(), 1);
}

TEST(WorkerPoolDeathTest, ATaskThatThrowsTerminatesTheProcess) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_DEATH(
      {
        WorkerPool pool(1, 1);
        pool.TrySubmit([] { throw std::runtime_error("task failed"); });
        pool.Stop();
      },
      "");
}

}  // namespace
}  // namespace atom::server
