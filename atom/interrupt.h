// Interrupt: stopping long work from outside, between iterations.
//
// One Interrupt describes when the work of one call must stop: an absolute deadline on
// std::chrono::steady_clock and/or a cancellation poll (for a server: the RPC was cancelled,
// or the server is shutting down). Every solve of the call shares it — the UKF's 2L+1
// sigma-point solves on several threads and the prediction — and checks it once per solver
// iteration, so the call ends within one iteration of the first solve to notice.
//
// Check() costs one relaxed atomic load when nothing has tripped yet plus one clock read and one
// call of the poll; once it has answered a reason it keeps answering that reason (the first
// one sticks) with a single atomic load, so the other threads stop at their next check.
// Thread-safe: Check() may be called from any number of threads; the poll must be thread-safe.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string_view>

namespace atom {

enum class StopReason : std::uint8_t {
  kNone = 0,
  kDeadline = 1,   // the deadline passed
  kCancelled = 2,  // the poll answered true, or Cancel() was called
};
std::string_view StopReasonName(StopReason reason);

class Interrupt {
 public:
  using Clock = std::chrono::steady_clock;

  // Never stops (unless Cancel() is called).
  Interrupt() = default;
  // Stops at `deadline` (Clock::time_point::max(): none) or once `cancelled` answers true
  // (empty: never).
  explicit Interrupt(Clock::time_point deadline, std::function<bool()> cancelled = nullptr)
      : deadline_(deadline), cancelled_(std::move(cancelled)) {}
  Interrupt(const Interrupt&) = delete;
  Interrupt& operator=(const Interrupt&) = delete;

  // Whether the work must stop now, and why.
  StopReason Check() const {
    if (const auto r = reason_.load(std::memory_order_relaxed); r != 0) return static_cast<StopReason>(r);
    if (cancelled_ && cancelled_()) return Trip(StopReason::kCancelled);
    if (deadline_ != Clock::time_point::max() && Clock::now() >= deadline_) return Trip(StopReason::kDeadline);
    return StopReason::kNone;
  }
  bool Stopped() const { return Check() != StopReason::kNone; }
  // What a previous Check() answered, without polling again (kNone if nothing tripped).
  StopReason reason() const { return static_cast<StopReason>(reason_.load(std::memory_order_relaxed)); }
  void Cancel() { Trip(StopReason::kCancelled); }

  Clock::time_point deadline() const { return deadline_; }

 private:
  StopReason Trip(StopReason reason) const {
    std::uint8_t expected = 0;
    reason_.compare_exchange_strong(expected, static_cast<std::uint8_t>(reason), std::memory_order_relaxed);
    return static_cast<StopReason>(reason_.load(std::memory_order_relaxed));
  }

  Clock::time_point deadline_ = Clock::time_point::max();
  std::function<bool()> cancelled_;
  mutable std::atomic<std::uint8_t> reason_{0};
};

inline std::string_view StopReasonName(StopReason reason) {
  switch (reason) {
    case StopReason::kNone:
      return "none";
    case StopReason::kDeadline:
      return "deadline";
    case StopReason::kCancelled:
      return "cancelled";
  }
  return "unknown";
}

}  // namespace atom
