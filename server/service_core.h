// What the three services share: the options, the logger, the worker pool, authentication,
// and the two helpers every RPC goes through.
//
// Threading model (see also server/atom_server.h):
//  - gRPC's callback API calls our handlers on its own (reactor) threads. A handler only
//    authenticates and hands the call over: RunUnary / StreamReactor submit the work to the
//    bounded WorkerPool and return at once; the worker runs it and finishes the RPC
//    (reactor->Finish / StartWrite) from its own thread. Reactor threads never run an
//    algorithm, never wait for a lock held by one, never block.
//  - Work on one env/session id is serialised by that entry's mutex (server/registry.h); a
//    worker may wait for it, a reactor never does.
//  - The one exception: a call may offer a non-blocking fast path (`try_inline`), run on the
//    reactor thread, which either completes the call or declines (returns nullopt) and the
//    call goes to the pool as usual. EnvService uses it for steps and resets of cheap
//    scenarios (physics_substeps × agents ≤ 64) when the env's lock is free: a Box2D step of
//    a few µs costs less than the hand-off to a worker thread, which on this project's VMs is
//    the dominant cost of a round trip. It never waits for a lock and never runs a solver.
//  - A full queue answers RESOURCE_EXHAUSTED at once; work whose call was cancelled while
//    queued (client deadline, disconnect, server shutdown) is skipped.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <grpcpp/grpcpp.h>

#include "absl/functional/any_invocable.h"
#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "server/convert.h"
#include "server/log.h"
#include "server/options.h"
#include "server/worker_pool.h"

namespace atom::server {

struct ServerCore {
  explicit ServerCore(const ServerOptions& options);

  const ServerOptions options;
  Logger log;
  WorkerPool pool;
  ConvertLimits limits;
  std::atomic<std::int64_t> in_flight{0};  // calls whose work is queued or running
  // Set when the server begins to shut down: long work (game solves) polls it between
  // iterations and stops, so that --shutdown-grace bounds the exit.
  std::atomic<bool> stopping{false};
};

grpc::Status ToGrpc(const absl::Status& status);
std::string_view StatusCodeName(absl::StatusCode code);

// Whether the call carries the server's bearer token (always true without --auth-token-file).
// Constant-time comparison; the token is never logged.
bool Authorized(const ServerCore& core, const grpc::CallbackServerContext* context);

// RESOURCE_EXHAUSTED: the worker pool's queue is full.
absl::Status BusyStatus(const ServerCore& core);

// One rpc_error log line.
void LogRpcError(ServerCore& core, std::string_view method, const grpc::CallbackServerContext* context,
                 const absl::Status& status);

// Unary RPCs: authenticates, then runs `work` on the worker pool and finishes the call with
// its status (errors are logged). `work` may use the request and response until it returns.
// `try_inline` (optional): the non-blocking fast path described above.
using TryInline = absl::AnyInvocable<std::optional<absl::Status>()>;
grpc::ServerUnaryReactor* RunUnary(ServerCore& core, grpc::CallbackServerContext* context, std::string_view method,
                                   absl::AnyInvocable<absl::Status() &&> work, TryInline try_inline = nullptr);

// Bidirectional streams of one request → one response, strictly in order: one read
// outstanding at a time, each request handled on the worker pool, its response written, then
// the next read. The first failing request ends the stream with its status.
template <typename Request, typename Response>
class StreamReactor final : public grpc::ServerBidiReactor<Request, Response> {
 public:
  using Handler = absl::AnyInvocable<absl::Status(const Request&, Response*, std::chrono::steady_clock::time_point)>;
  // The fast path: completes the request without blocking, or declines with nullopt.
  using InlineHandler = absl::AnyInvocable<std::optional<absl::Status>(const Request&, Response*)>;

  StreamReactor(ServerCore& core, grpc::CallbackServerContext* context, std::string_view method, Handler handler,
                InlineHandler inline_handler = nullptr)
      : core_(core),
        context_(context),
        method_(method),
        handler_(std::move(handler)),
        inline_handler_(std::move(inline_handler)) {
    if (!Authorized(core_, context_)) {
      Fail(absl::UnauthenticatedError("missing or wrong bearer token (metadata 'authorization: Bearer <token>')"));
      return;
    }
    this->StartRead(&request_);
  }

  void OnReadDone(bool ok) override {
    if (!ok) {  // the client closed its side (or the call ended)
      this->Finish(grpc::Status::OK);
      return;
    }
    const auto received = std::chrono::steady_clock::now();
    if (inline_handler_ && !core_.options.before_work_for_testing) {
      response_.Clear();
      if (std::optional<absl::Status> status = inline_handler_(request_, &response_); status.has_value()) {
        if (!status->ok()) {
          Fail(*status);
        } else {
          this->StartWrite(&response_);
        }
        return;
      }
    }
    core_.in_flight.fetch_add(1);
    const bool queued = core_.pool.TrySubmit([this, received] {
      absl::Status status;
      if (context_->IsCancelled()) {
        status = absl::CancelledError("cancelled before it ran");
      } else {
        if (core_.options.before_work_for_testing) core_.options.before_work_for_testing(method_);
        response_.Clear();
        status = handler_(request_, &response_, received);
      }
      core_.in_flight.fetch_sub(1);
      if (!status.ok()) {
        Fail(status);
        return;
      }
      this->StartWrite(&response_);
    });
    if (!queued) {
      core_.in_flight.fetch_sub(1);
      Fail(BusyStatus(core_));
    }
  }

  void OnWriteDone(bool ok) override {
    if (!ok) {
      this->Finish(grpc::Status(grpc::StatusCode::CANCELLED, "the stream was closed"));
      return;
    }
    this->StartRead(&request_);
  }

  void OnDone() override { delete this; }

 private:
  void Fail(const absl::Status& status) {
    LogRpcError(core_, method_, context_, status);
    this->Finish(ToGrpc(status));
  }

  ServerCore& core_;
  grpc::CallbackServerContext* context_;
  const std::string method_;
  Handler handler_;
  InlineHandler inline_handler_;
  Request request_;
  Response response_;
};

}  // namespace atom::server
