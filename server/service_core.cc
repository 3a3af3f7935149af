#include "server/service_core.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <thread>

#include <google/protobuf/descriptor.h>

#include "absl/strings/ascii.h"

namespace atom::server {
namespace {

int WorkerCount(const ServerOptions& options) {
  if (options.workers > 0) return options.workers;
  return std::max(2, static_cast<int>(std::thread::hardware_concurrency()));
}

bool ConstantTimeEquals(std::string_view a, std::string_view b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  const size_t n = std::min(a.size(), b.size());
  for (size_t i = 0; i < n; ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

}  // namespace

ServerCore::ServerCore(const ServerOptions& options_in)
    : options(options_in),
      log(options_in.log_sink),
      pool(WorkerCount(options_in), options_in.max_queue),
      light_pool(options_in.light_workers, options_in.max_queue) {
  limits.max_scenario_bytes = options.max_scenario_bytes;
  limits.max_predictor_threads = options.max_predictor_threads;
  limits.max_vector_envs = options.max_vector_envs;
  limits.max_vector_threads = options.max_vector_threads;
}

std::string StatusMessageForWire(const absl::Status& status) {
  // HTTP/2 stacks built on nghttp2 (Node's among them) drop a grpc-message header with leading
  // or trailing whitespace, leaving the client an empty message. Messages echo client input
  // (a parser's "got: " with nothing after it), so every message is normalised here.
  std::string message(absl::StripAsciiWhitespace(status.message()));
  if (message.empty()) message = std::string(StatusCodeName(status.code()));
  return message;
}

grpc::Status ToGrpc(const absl::Status& status) {
  if (status.ok()) return grpc::Status::OK;
  // absl and gRPC share the canonical code numbering.
  return grpc::Status(static_cast<grpc::StatusCode>(status.code()), StatusMessageForWire(status));
}

std::string_view StatusCodeName(absl::StatusCode code) {
  switch (code) {
    case absl::StatusCode::kOk:
      return "OK";
    case absl::StatusCode::kCancelled:
      return "CANCELLED";
    case absl::StatusCode::kUnknown:
      return "UNKNOWN";
    case absl::StatusCode::kInvalidArgument:
      return "INVALID_ARGUMENT";
    case absl::StatusCode::kDeadlineExceeded:
      return "DEADLINE_EXCEEDED";
    case absl::StatusCode::kNotFound:
      return "NOT_FOUND";
    case absl::StatusCode::kAlreadyExists:
      return "ALREADY_EXISTS";
    case absl::StatusCode::kPermissionDenied:
      return "PERMISSION_DENIED";
    case absl::StatusCode::kResourceExhausted:
      return "RESOURCE_EXHAUSTED";
    case absl::StatusCode::kFailedPrecondition:
      return "FAILED_PRECONDITION";
    case absl::StatusCode::kAborted:
      return "ABORTED";
    case absl::StatusCode::kOutOfRange:
      return "OUT_OF_RANGE";
    case absl::StatusCode::kUnimplemented:
      return "UNIMPLEMENTED";
    case absl::StatusCode::kInternal:
      return "INTERNAL";
    case absl::StatusCode::kUnavailable:
      return "UNAVAILABLE";
    case absl::StatusCode::kDataLoss:
      return "DATA_LOSS";
    case absl::StatusCode::kUnauthenticated:
      return "UNAUTHENTICATED";
    default:
      return "UNKNOWN";
  }
}

bool Authorized(const ServerCore& core, const grpc::CallbackServerContext* context) {
  const std::string& token = core.options.auth_token;
  if (token.empty()) return true;
  const auto& metadata = context->client_metadata();
  const auto range = metadata.equal_range("authorization");
  bool ok = false;
  for (auto it = range.first; it != range.second; ++it) {
    const std::string_view value(it->second.data(), it->second.size());
    constexpr std::string_view kBearer = "Bearer ";
    if (value.size() > kBearer.size() && value.substr(0, kBearer.size()) == kBearer) {
      ok |= ConstantTimeEquals(value.substr(kBearer.size()), token);
    }
  }
  return ok;
}

std::string PeerKey(std::string_view peer) {
  if (!peer.starts_with("ipv4:") && !peer.starts_with("ipv6:")) return std::string(peer);
  const size_t colon = peer.rfind(':');
  return colon <= 5 ? std::string(peer) : std::string(peer.substr(0, colon));
}

bool ServerCore::ReserveQueueBytes(std::int64_t bytes) {
  const std::int64_t limit = options.max_queue_bytes;
  std::int64_t queued = queued_bytes.load();
  do {
    if (queued + bytes > limit && queued > 0) return false;  // one request alone is always admitted
  } while (!queued_bytes.compare_exchange_weak(queued, queued + bytes));
  return true;
}

absl::Status PeerQuota::Take(const std::string& peer, int count, std::string_view what) {
  if (max_per_peer_ <= 0) return absl::OkStatus();
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = held_.find(peer);
  const int held = it == held_.end() ? 0 : it->second;
  if (held + count > max_per_peer_) {
    return absl::ResourceExhaustedError(absl::StrCat("too many open ", std::string(what), " from this client (", peer,
                                                     "): ", count, " more would exceed the per-client limit of ",
                                                     max_per_peer_, " (", flag_, "; ", held, " held): close some"));
  }
  held_[peer] = held + count;
  return absl::OkStatus();
}

void PeerQuota::Give(const std::string& peer, int count) {
  if (max_per_peer_ <= 0) return;
  std::lock_guard<std::mutex> lock(mutex_);
  if (auto it = held_.find(peer); it != held_.end() && (it->second -= count) <= 0) held_.erase(it);
}

absl::Status BusyStatus(const ServerCore& core, Lane lane) {
  const WorkerPool& pool = lane == Lane::kLight ? core.light_pool : core.pool;
  return absl::ResourceExhaustedError(absl::StrCat(
      "server busy: ", pool.queued(), " requests queued for ", pool.threads(),
      lane == Lane::kLight ? " light workers (--light-workers, --max-queue)" : " workers (--workers, --max-queue)",
      "; retry later"));
}

absl::Status QueueBytesStatus(const ServerCore& core, std::int64_t bytes) {
  return absl::ResourceExhaustedError(
      absl::StrCat("server busy: the requests waiting for a worker hold ", core.queued_bytes.load(), " bytes; ", bytes,
                   " more would pass --max-queue-mb (", core.options.max_queue_bytes >> 20, " MiB); retry later"));
}

void LogRpcError(ServerCore& core, std::string_view method, const grpc::CallbackServerContext* context,
                 const absl::Status& status) {
  std::int64_t suppressed = 0;
  if (!core.rpc_error_lines.Admit(&suppressed)) return;
  if (suppressed > 0) core.log.Error("rpc_errors_suppressed", {{"count", suppressed}});
  core.log.Error("rpc_error", {{"method", std::string(method)},
                               {"code", std::string(StatusCodeName(status.code()))},
                               {"message", std::string(status.message())},
                               {"peer", context->peer()}});
}

grpc::ServerUnaryReactor* RunUnary(ServerCore& core, grpc::CallbackServerContext* context, std::string_view method,
                                   absl::AnyInvocable<absl::Status() &&> work, TryInline try_inline,
                                   Admission admission) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  if (!Authorized(core, context)) {
    const absl::Status status =
        absl::UnauthenticatedError("missing or wrong bearer token (metadata 'authorization: Bearer <token>')");
    LogRpcError(core, method, context, status);
    reactor->Finish(ToGrpc(status));
    return reactor;
  }
  if (try_inline && !core.options.before_work_for_testing) {
    if (std::optional<absl::Status> status = try_inline(); status.has_value()) {
      if (!status->ok()) LogRpcError(core, method, context, *status);
      reactor->Finish(ToGrpc(*status));
      return reactor;
    }
  }
  if (!core.ReserveQueueBytes(admission.bytes)) {
    const absl::Status status = QueueBytesStatus(core, admission.bytes);
    LogRpcError(core, method, context, status);
    reactor->Finish(ToGrpc(status));
    return reactor;
  }
  core.in_flight.fetch_add(1);
  const bool queued = core.PoolFor(admission.lane)
                          .TrySubmit([&core, context, reactor, bytes = admission.bytes, method = std::string(method),
                                      work = std::move(work)]() mutable {
                            core.ReleaseQueueBytes(bytes);
                            absl::Status status;
                            if (context->IsCancelled()) {
                              status = absl::CancelledError("cancelled before it ran");
                            } else {
                              if (core.options.before_work_for_testing) core.options.before_work_for_testing(method);
                              status = std::move(work)();
                            }
                            core.in_flight.fetch_sub(1);
                            if (!status.ok()) LogRpcError(core, method, context, status);
                            reactor->Finish(ToGrpc(status));
                          });
  if (!queued) {
    core.ReleaseQueueBytes(admission.bytes);
    core.in_flight.fetch_sub(1);
    const absl::Status status = BusyStatus(core, admission.lane);
    LogRpcError(core, method, context, status);
    reactor->Finish(ToGrpc(status));
  }
  return reactor;
}

bool StreamSet::Add(Member* member) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (static_cast<int>(members_.size()) >= max_streams_) return false;
  members_.push_back(member);
  return true;
}

void StreamSet::Remove(Member* member) {
  std::lock_guard<std::mutex> lock(mutex_);
  members_.erase(std::remove(members_.begin(), members_.end(), member), members_.end());
}

void StreamSet::EndIdle(std::chrono::steady_clock::duration min_idle) {
  // Claimed under the lock (a member is not deleted before it is finished, and only its claimer
  // finishes it), ended after releasing it (its OnDone takes the lock to remove it).
  std::vector<Member*> claimed;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (Member* member : members_) {
      if (member->ClaimIfIdle(min_idle)) claimed.push_back(member);
    }
  }
  for (Member* member : claimed) member->EndClaimed();
}

int StreamSet::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return static_cast<int>(members_.size());
}

int MethodIndex(std::string_view service, std::string_view method) {
  const google::protobuf::ServiceDescriptor* descriptor =
      google::protobuf::DescriptorPool::generated_pool()->FindServiceByName(std::string(service));
  const google::protobuf::MethodDescriptor* m =
      descriptor == nullptr ? nullptr : descriptor->FindMethodByName(std::string(method));
  if (m == nullptr) {
    std::fprintf(stderr, "atomd: no method %s/%s in the linked .proto descriptors\n", std::string(service).c_str(),
                 std::string(method).c_str());
    std::abort();  // a programming error, found by every test that starts a server
  }
  return m->index();
}

}  // namespace atom::server
