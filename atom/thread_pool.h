// A fixed set of worker threads for short fork-join loops (the UKF's sigma-point game solves):
// ParallelFor(n, fn) runs fn(index, worker) for index = 0..n-1 and returns when all are done.
// worker ∈ [0, size()) identifies the thread (the caller is worker 0), so callers keep one
// workspace per worker. Indices are handed out dynamically; callers that write only
// index-owned outputs get results independent of the thread count. If fn throws, no further
// indices are started and ParallelFor rethrows the first exception once none is running.
#pragma once

#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace atom {

class ThreadPool {
 public:
  // threads >= 1; threads - 1 background threads are started (1 = run inline).
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()) + 1; }
  void ParallelFor(int n, const std::function<void(int index, int worker)>& fn);

 private:
  void WorkerLoop(int worker);
  void RunIndices(int worker);

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_, done_;
  const std::function<void(int, int)>* task_ = nullptr;
  int count_ = 0, next_ = 0, active_ = 0;
  long generation_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;  // the first exception of the current ParallelFor
};

}  // namespace atom
