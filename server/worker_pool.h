// A bounded pool of worker threads for the server's long work (predictor solves, plans,
// environment creation and steps), so that gRPC's callback (reactor) threads never run or
// wait for it: a reactor hands a task over with TrySubmit and returns; the task finishes the
// RPC from its worker thread.
//
// Bounded twice: `threads` workers, and at most `max_queue` tasks waiting. TrySubmit refuses
// (returns false) when the queue is full or the pool is stopping; the caller answers
// RESOURCE_EXHAUSTED / UNAVAILABLE. Tasks run in submission order (FIFO) as workers free up.
// A task must not throw: it reports errors by finishing its RPC, and an exception escaping it
// ends the process (std::terminate, as for any thread).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <thread>
#include <vector>

#include "absl/functional/any_invocable.h"

namespace atom::server {

class WorkerPool {
 public:
  // threads >= 1, max_queue >= 1.
  WorkerPool(int threads, int max_queue);
  ~WorkerPool();  // Stop()
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  bool TrySubmit(absl::AnyInvocable<void() &&> task);
  // Refuses new tasks, runs every queued task to completion, joins the workers. Idempotent.
  void Stop();

  int threads() const { return static_cast<int>(workers_.size()); }
  int max_queue() const { return max_queue_; }
  int queued() const;

 private:
  void Loop();

  const int max_queue_;
  std::mutex stop_mutex_;
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<absl::AnyInvocable<void() &&>> queue_;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace atom::server
