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
//    scenarios when the env's lock is free: a Box2D step of a few µs costs less than the
//    hand-off to a worker thread, which on this project's VMs is the dominant cost of a round
//    trip. Cheap = a small estimated work (sub-steps × bodies and walls × social-force
//    humans, server/env_service.cc StepWork) and no step or reset of that env measured slower
//    than 200 µs so far. It never waits for a lock and never runs a solver.
//  - A full queue answers RESOURCE_EXHAUSTED at once; work whose call was cancelled while
//    queued (client deadline, disconnect, server shutdown) is skipped.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <grpcpp/grpcpp.h>
#include <grpcpp/impl/codegen/server_callback_handlers.h>

#include "absl/functional/any_invocable.h"
#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "server/convert.h"
#include "server/log.h"
#include "server/options.h"
#include "server/worker_pool.h"

namespace atom::server {

// The open streams, so that a shutdown can end the idle ones (a stream left open without
// requests would otherwise hold the shutdown for the whole grace) while streams in use finish
// within the grace, and so that their number is bounded (--max-streams).
class StreamSet {
 public:
  class Member {
   public:
    virtual ~Member() = default;
    // True if the stream has been waiting for its client's next request for at least
    // `min_idle`: it is then claimed (nothing else will finish it) and EndClaimed() must follow.
    // A stream in use goes on (a shutdown's grace is for it).
    virtual bool ClaimIfIdle(std::chrono::steady_clock::duration min_idle) = 0;
    // Ends a claimed stream with UNAVAILABLE. Called without StreamSet's lock: gRPC may run
    // the stream's OnDone (which removes it from the set) inside this call.
    virtual void EndClaimed() = 0;
  };
  explicit StreamSet(int max_streams) : max_streams_(max_streams) {}
  // False (and nothing added) when max_streams are open.
  bool Add(Member* member);
  void Remove(Member* member);
  void EndIdle(std::chrono::steady_clock::duration min_idle);
  int size() const;
  int max_streams() const { return max_streams_; }

 private:
  const int max_streams_;
  mutable std::mutex mutex_;
  std::vector<Member*> members_;
};

// Which workers run a call: kHeavy (--workers) for anything that solves, plans, draws or builds
// a world; kLight (--light-workers) for calls that cannot take long (lists, closes, cheap steps
// and resets, constant-velocity and social-force Observes), so that they never wait behind a
// long solve.
enum class Lane { kHeavy, kLight };

// How a call is admitted: its lane, and the bytes its request holds while it waits (bounded
// in total by --max-queue-mb).
struct Admission {
  Lane lane = Lane::kHeavy;
  std::int64_t bytes = 0;
};

struct ServerCore {
  explicit ServerCore(const ServerOptions& options);

  WorkerPool& PoolFor(Lane lane) { return lane == Lane::kLight ? light_pool : pool; }
  // Counts `bytes` as queued unless that would pass --max-queue-mb (then false).
  bool ReserveQueueBytes(std::int64_t bytes);
  void ReleaseQueueBytes(std::int64_t bytes) { queued_bytes.fetch_sub(bytes); }

  const ServerOptions options;
  Logger log;
  LineBudget rpc_error_lines{kRpcErrorLinesPerSecond};
  WorkerPool pool;        // Lane::kHeavy
  WorkerPool light_pool;  // Lane::kLight
  std::atomic<std::int64_t> queued_bytes{0};
  StreamSet streams{options.max_streams};
  ConvertLimits limits;
  std::atomic<std::int64_t> in_flight{0};  // calls whose work is queued or running
  // Set when the server begins to shut down: long work (game solves) polls it between
  // iterations and stops, so that --shutdown-grace bounds the exit.
  std::atomic<bool> stopping{false};
};

// The one conversion of our statuses to gRPC's. The message is stripped of leading and trailing
// whitespace (and replaced by the code's name if nothing is left): see StatusMessageForWire.
grpc::Status ToGrpc(const absl::Status& status);
std::string StatusMessageForWire(const absl::Status& status);
std::string_view StatusCodeName(absl::StatusCode code);

// Whether the call carries the server's bearer token (always true without --auth-token-file).
// Constant-time comparison; the token is never logged.
bool Authorized(const ServerCore& core, const grpc::CallbackServerContext* context);

// The client's address without its port ("ipv4:10.0.0.7:52114" → "ipv4:10.0.0.7"): the key of
// the per-client quotas (--max-envs-per-peer, --max-sessions-per-peer).
std::string PeerKey(std::string_view peer);

// Per-client counts of held slots (envs or sessions) against a per-client limit (0 = none).
class PeerQuota {
 public:
  PeerQuota(int max_per_peer, std::string flag) : max_per_peer_(max_per_peer), flag_(std::move(flag)) {}
  // RESOURCE_EXHAUSTED naming the client and the flag if `count` more would pass the limit.
  absl::Status Take(const std::string& peer, int count, std::string_view what);
  void Give(const std::string& peer, int count);

 private:
  const int max_per_peer_;
  const std::string flag_;
  std::mutex mutex_;
  std::map<std::string, int> held_;
};

// RESOURCE_EXHAUSTED: the lane's queue is full, or the queued requests' bytes would pass
// --max-queue-mb.
absl::Status BusyStatus(const ServerCore& core, Lane lane = Lane::kHeavy);
absl::Status QueueBytesStatus(const ServerCore& core, std::int64_t bytes);

// One rpc_error log line (rate-limited: see LineBudget).
void LogRpcError(ServerCore& core, std::string_view method, const grpc::CallbackServerContext* context,
                 const absl::Status& status);

// Unary RPCs: authenticates, then runs `work` on the worker pool and finishes the call with
// its status (errors are logged). `work` may use the request and response until it returns.
// `try_inline` (optional): the non-blocking fast path described above. `admission`: the lane
// and the request's bytes (Admit() below).
using TryInline = absl::AnyInvocable<std::optional<absl::Status>()>;
grpc::ServerUnaryReactor* RunUnary(ServerCore& core, grpc::CallbackServerContext* context, std::string_view method,
                                   absl::AnyInvocable<absl::Status() &&> work, TryInline try_inline = nullptr,
                                   Admission admission = {});

inline Admission Admit(const google::protobuf::MessageLite& request, Lane lane = Lane::kHeavy) {
  return Admission{lane, static_cast<std::int64_t>(request.ByteSizeLong())};
}

// Bidirectional streams of one request → one response, strictly in order: one read
// outstanding at a time, each request handled on the worker pool, its response written, then
// the next read. The first failing request ends the stream with its status.
//
// The stream is served raw (grpc::ByteBuffer both ways) and parsed here, because gRPC's typed
// streams report an unparseable message exactly like the client's half-close: the stream
// would end with OK, dropping the rest. Here a malformed message ends it with
// INVALID_ARGUMENT naming its position. InstallCheckedStream puts it in place of the
// generated handler.
template <typename Request, typename Response>
class StreamReactor final : public grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>,
                            public StreamSet::Member {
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
    if (core_.stopping.load()) {
      Fail(absl::UnavailableError("the server is shutting down"));
      return;
    }
    if (!core_.streams.Add(this)) {
      Fail(absl::ResourceExhaustedError(absl::StrCat("too many open streams: ", core_.streams.max_streams(),
                                                     " (--max-streams); close one or use unary calls")));
      return;
    }
    registered_ = true;
    Read();
  }

  void OnReadDone(bool ok) override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      reading_ = false;
      last_activity_ = std::chrono::steady_clock::now();
      if (finished_) return;  // ended by EndIfIdle while the read was pending
    }
    if (!ok) {  // the client closed its side (or the call ended)
      FinishOnce(grpc::Status::OK);
      return;
    }
    ++messages_;
    request_.Clear();
    if (!grpc::SerializationTraits<Request>::Deserialize(&read_buffer_, &request_).ok()) {
      Fail(absl::InvalidArgumentError(absl::StrCat("message ", messages_, " of the stream is not a valid ",
                                                   Request::descriptor()->full_name(),
                                                   " (unparseable protobuf): the stream ends here")));
      return;
    }
    const auto received = std::chrono::steady_clock::now();
    if (inline_handler_ && !core_.options.before_work_for_testing) {
      response_.Clear();
      if (std::optional<absl::Status> status = inline_handler_(request_, &response_); status.has_value()) {
        status->ok() ? Write() : Fail(*status);
        return;
      }
    }
    const std::int64_t bytes = static_cast<std::int64_t>(request_.ByteSizeLong());
    if (!core_.ReserveQueueBytes(bytes)) {
      Fail(QueueBytesStatus(core_, bytes));
      return;
    }
    core_.in_flight.fetch_add(1);
    const bool queued = core_.pool.TrySubmit([this, received, bytes] {
      core_.ReleaseQueueBytes(bytes);
      absl::Status status;
      if (context_->IsCancelled()) {
        status = absl::CancelledError("cancelled before it ran");
      } else {
        if (core_.options.before_work_for_testing) core_.options.before_work_for_testing(method_);
        response_.Clear();
        status = handler_(request_, &response_, received);
      }
      core_.in_flight.fetch_sub(1);
      status.ok() ? Write() : Fail(status);
    });
    if (!queued) {
      core_.ReleaseQueueBytes(bytes);
      core_.in_flight.fetch_sub(1);
      Fail(BusyStatus(core_));
    }
  }

  void OnWriteDone(bool ok) override {
    if (!ok) {
      FinishOnce(grpc::Status(grpc::StatusCode::CANCELLED, "the stream was closed"));
      return;
    }
    Read();
  }

  bool ClaimIfIdle(std::chrono::steady_clock::duration min_idle) override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!reading_ || finished_ || std::chrono::steady_clock::now() - last_activity_ < min_idle) return false;
    finished_ = true;  // from here on only EndClaimed finishes it, so it outlives the claim
    return true;
  }

  void EndClaimed() override { this->Finish(ToGrpc(absl::UnavailableError("the server is shutting down"))); }

  void OnDone() override {
    if (registered_) core_.streams.Remove(this);
    delete this;
  }

 private:
  void Read() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (finished_) return;
      reading_ = true;
      last_activity_ = std::chrono::steady_clock::now();
    }
    this->StartRead(&read_buffer_);
  }

  void Write() {
    bool own_buffer = false;
    write_buffer_.Clear();
    const grpc::Status serialised =
        grpc::SerializationTraits<Response>::Serialize(response_, &write_buffer_, &own_buffer);
    if (!serialised.ok()) {
      Fail(absl::InternalError(absl::StrCat("cannot serialise the response: ", serialised.error_message())));
      return;
    }
    this->StartWrite(&write_buffer_);
  }

  void Fail(const absl::Status& status) {
    LogRpcError(core_, method_, context_, status);
    FinishOnce(ToGrpc(status));
  }

  void FinishOnce(const grpc::Status& status) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (finished_) return;
      finished_ = true;
    }
    this->Finish(status);
  }

  ServerCore& core_;
  grpc::CallbackServerContext* context_;
  const std::string method_;
  Handler handler_;
  InlineHandler inline_handler_;
  bool registered_ = false;
  std::mutex mutex_;
  bool reading_ = false;   // a read is pending (waiting for the client's next request)
  bool finished_ = false;  // Finish was called
  std::chrono::steady_clock::time_point last_activity_ = std::chrono::steady_clock::now();
  std::int64_t messages_ = 0;
  grpc::ByteBuffer read_buffer_;
  grpc::ByteBuffer write_buffer_;
  Request request_;
  Response response_;
};

// The index of `method` in `service` (the order of the .proto, which gRPC's generated code uses).
int MethodIndex(std::string_view service, std::string_view method);

// Replaces the generated (typed) handler of the bidirectional streaming `method` of `service`
// (e.g. "atom.v1.EnvService", "StepStream") with `make_reactor`'s raw one. Call from the
// constructor of the service implementation, which passes itself as `target`.
using RawBidiReactor = grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>;
template <typename Service>
class CheckedStreams : public Service {
 protected:
  void InstallCheckedStream(std::string_view service, std::string_view method,
                            std::function<RawBidiReactor*(grpc::CallbackServerContext*)> make_reactor) {
    this->MarkMethodRawCallback(
        MethodIndex(service, method),
        new grpc::internal::CallbackBidiHandler<grpc::ByteBuffer, grpc::ByteBuffer>(std::move(make_reactor)));
  }
};

}  // namespace atom::server
