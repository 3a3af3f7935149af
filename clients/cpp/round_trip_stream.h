// RoundTripStream<Request, Response>: a bidirectional stream used as a fast sequence of round
// trips (write one request, read its response), as StepStream and ObserveStream are defined.
//
// Deadlines: a stream is one long call, so instead of a call deadline every round trip is
// bounded by the connection's timeout. A watchdog thread cancels the stream's context when a
// round trip overruns; the round trip then fails with DEADLINE_EXCEEDED. Any failure closes
// the stream (the server ends it after an error too) and the next round trip opens a new one.
// Arming and disarming the watchdog is a mutex lock, no wake-up, so the happy path costs
// nothing measurable; the watchdog sleeps in steps of at most the timeout.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>

#include <grpcpp/grpcpp.h>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/time/time.h"
#include "clients/cpp/connection.h"

namespace atom::client {

class Watchdog {
 public:
  explicit Watchdog(absl::Duration timeout)
      : timeout_(absl::ToChronoNanoseconds(timeout)), thread_([this] { Loop(); }) {}
  ~Watchdog() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }
  Watchdog(const Watchdog&) = delete;
  Watchdog& operator=(const Watchdog&) = delete;

  // Cancels `context` unless Disarm() comes within the timeout.
  void Arm(grpc::ClientContext* context) {
    std::lock_guard<std::mutex> lock(mutex_);
    context_ = context;
    deadline_ = std::chrono::steady_clock::now() + timeout_;
    armed_ = true;
    fired_ = false;
  }
  // True if the watchdog cancelled the context since Arm().
  bool Disarm() {
    std::lock_guard<std::mutex> lock(mutex_);
    armed_ = false;
    context_ = nullptr;
    return fired_;
  }

 private:
  void Loop() {
    std::unique_lock<std::mutex> lock(mutex_);
    while (!stop_) {
      const auto now = std::chrono::steady_clock::now();
      if (armed_ && now >= deadline_) {
        context_->TryCancel();
        fired_ = true;
        armed_ = false;
        continue;
      }
      // Sleeping at most one timeout: an Arm() made meanwhile has a later deadline.
      wake_.wait_until(lock, armed_ ? deadline_ : now + timeout_);
    }
  }

  const std::chrono::nanoseconds timeout_;
  std::mutex mutex_;
  std::condition_variable wake_;
  grpc::ClientContext* context_ = nullptr;
  std::chrono::steady_clock::time_point deadline_;
  bool armed_ = false;
  bool fired_ = false;
  bool stop_ = false;
  std::thread thread_;  // last: starts after the fields above are initialised
};

template <typename Request, typename Response>
class RoundTripStream {
 public:
  using Stream = grpc::ClientReaderWriter<Request, Response>;
  using Opener = std::function<std::unique_ptr<Stream>(grpc::ClientContext*)>;

  RoundTripStream(std::shared_ptr<Connection> connection, std::string method, Opener opener)
      : connection_(std::move(connection)),
        method_(std::move(method)),
        opener_(std::move(opener)),
        watchdog_(connection_->options().timeout) {}
  ~RoundTripStream() { Close(); }
  RoundTripStream(const RoundTripStream&) = delete;
  RoundTripStream& operator=(const RoundTripStream&) = delete;

  absl::Status RoundTrip(const Request& request, Response* response) {
    if (stream_ == nullptr) {
      context_ = connection_->NewStreamContext();
      watchdog_.Arm(context_.get());
      stream_ = opener_(context_.get());
      if (watchdog_.Disarm() || stream_ == nullptr) return Broken(true);
    }
    watchdog_.Arm(context_.get());
    const bool ok = stream_->Write(request) && stream_->Read(response);
    const bool fired = watchdog_.Disarm();
    if (!ok) return Broken(fired);
    if (fired) Reset();  // answered just in time, but the context is cancelled now
    return absl::OkStatus();
  }

  // Half-closes and finishes the stream (bounded by the timeout). Idempotent.
  void Close() {
    if (stream_ == nullptr) return;
    watchdog_.Arm(context_.get());
    stream_->WritesDone();
    stream_->Finish();
    watchdog_.Disarm();
    Reset();
  }

  bool open() const { return stream_ != nullptr; }

 private:
  absl::Status Broken(bool timed_out) {
    grpc::Status status = grpc::Status(grpc::StatusCode::UNAVAILABLE, "the stream could not be opened");
    if (stream_ != nullptr) {
      watchdog_.Arm(context_.get());
      status = stream_->Finish();
      timed_out |= watchdog_.Disarm();
    }
    Reset();
    if (timed_out) {
      return absl::DeadlineExceededError(absl::StrCat(method_, ": no answer from ", connection_->options().address,
                                                      " within ", absl::FormatDuration(connection_->options().timeout),
                                                      " (deadline exceeded; the stream was cancelled)"));
    }
    if (status.ok()) {  // the server ended the stream without an error: not expected mid-stream
      status = grpc::Status(grpc::StatusCode::UNAVAILABLE, "the server closed the stream");
    }
    return connection_->ToStatus(status, method_);
  }

  void Reset() {
    stream_.reset();
    context_.reset();
  }

  std::shared_ptr<Connection> connection_;
  const std::string method_;
  Opener opener_;
  Watchdog watchdog_;
  std::unique_ptr<grpc::ClientContext> context_;  // outlives stream_
  std::unique_ptr<Stream> stream_;
};

}  // namespace atom::client
