// FrameQueue: the buffer between the reader thread (a source, paced or not) and the main thread
// (the predictor calls). Unbounded: while the server is down the reader keeps reading and every
// frame waits here, so no observation is lost; they are then sent in order.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <mutex>
#include <utility>

#include "clients/bridge/frame.h"

namespace atom::bridge {

class FrameQueue {
 public:
  void Push(SourceFrame frame) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      frames_.push_back(std::move(frame));
    }
    changed_.notify_one();
  }
  // No more frames will come (end of the source).
  void Close() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      closed_ = true;
    }
    changed_.notify_all();
  }
  // Blocks for the next frame; false once the queue is closed and empty.
  bool Pop(SourceFrame* frame) {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [this] { return closed_ || !frames_.empty(); });
    if (frames_.empty()) return false;
    *frame = std::move(frames_.front());
    frames_.pop_front();
    return true;
  }
  std::size_t size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return frames_.size();
  }
  bool closed() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return closed_;
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<SourceFrame> frames_;
  bool closed_ = false;
};

}  // namespace atom::bridge
