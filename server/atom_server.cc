#include "server/atom_server.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <thread>
#include <utility>

#include <google/protobuf/stubs/logging.h>
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/security/server_credentials.h>

#include "absl/strings/str_cat.h"
#include "server/env_service.h"
#include "server/planner_service.h"
#include "server/predictor_service.h"
#include "server/service_core.h"

namespace atom::server {
namespace {

// A stream without a request for this long is ended by a shutdown instead of holding it.
constexpr std::chrono::milliseconds kStreamIdleAtShutdown(1000);

constexpr const char* kServiceNames[] = {"atom.v1.EnvService", "atom.v1.PredictorService", "atom.v1.PlannerService"};

absl::Status CheckOptions(const ServerOptions& o) {
  if (o.listen.empty()) return absl::InvalidArgumentError("--listen: empty address");
  if (o.workers < 0) return absl::InvalidArgumentError("--workers: must be >= 0 (0 = one per hardware thread)");
  if (o.max_queue < 1) return absl::InvalidArgumentError("--max-queue: must be >= 1");
  if (o.light_workers < 1) return absl::InvalidArgumentError("--light-workers: must be >= 1");
  if (o.max_queue_bytes < 1) return absl::InvalidArgumentError("--max-queue-mb: must be > 0");
  if (o.max_envs < 1) return absl::InvalidArgumentError("--max-envs: must be >= 1");
  if (o.max_sessions < 1) return absl::InvalidArgumentError("--max-sessions: must be >= 1");
  if (o.max_envs_per_peer < 0) return absl::InvalidArgumentError("--max-envs-per-peer: must be >= 0");
  if (o.max_sessions_per_peer < 0) return absl::InvalidArgumentError("--max-sessions-per-peer: must be >= 0");
  if (o.max_streams < 1) return absl::InvalidArgumentError("--max-streams: must be >= 1");
  if (o.max_streams_per_connection < 1) {
    return absl::InvalidArgumentError("--max-streams-per-connection: must be >= 1");
  }
  if (o.max_vector_envs < 1 || o.max_vector_envs > env::kMaxVectorEnvs) {
    return absl::InvalidArgumentError(absl::StrCat("--max-vector-envs: must be in 1..", env::kMaxVectorEnvs));
  }
  if (o.max_vector_threads < 1 || o.max_vector_threads > 64) {
    return absl::InvalidArgumentError("--max-vector-threads: must be in 1..64");
  }
  if (o.idle_timeout < absl::ZeroDuration()) return absl::InvalidArgumentError("--idle-timeout: must be >= 0");
  if (o.max_message_bytes < 4096) return absl::InvalidArgumentError("--max-message-bytes: must be >= 4096");
  if (o.max_scenario_bytes < 1) return absl::InvalidArgumentError("--max-scenario-bytes: must be >= 1");
  if (o.max_predictor_threads < 1 || o.max_predictor_threads > 64) {
    return absl::InvalidArgumentError("--max-predictor-threads: must be in 1..64");
  }
  if (o.max_agents < 1 || o.max_agents > kMaxSceneAgents) {
    return absl::InvalidArgumentError(absl::StrCat("--max-agents: must be in 1..", kMaxSceneAgents));
  }
  if (!(o.max_observe_seconds >= 0.0)) return absl::InvalidArgumentError("--max-observe-seconds: must be >= 0");
  if (o.tls_cert_pem.empty() != o.tls_key_pem.empty()) {
    return absl::InvalidArgumentError("--tls-cert and --tls-key: give both or neither");
  }
  if (!o.tls_client_ca_pem.empty() && o.tls_cert_pem.empty()) {
    return absl::InvalidArgumentError("--tls-client-ca: needs --tls-cert and --tls-key");
  }
  return absl::OkStatus();
}

bool IsWildcardHost(const std::string& listen) {
  const size_t colon = listen.rfind(':');
  const std::string host = colon == std::string::npos ? listen : listen.substr(0, colon);
  return host.empty() || host == "0.0.0.0" || host == "[::]" || host == "::";
}

// The host to dial for a listen address: wildcards become the loopback address.
std::string DialHost(const std::string& listen) {
  if (IsWildcardHost(listen)) return "127.0.0.1";
  const size_t colon = listen.rfind(':');
  return colon == std::string::npos ? listen : listen.substr(0, colon);
}

// protobuf reports some problems (an unparseable message inside gRPC, for one) through its own
// logger, which prints "[libprotobuf ERROR …]" lines to stderr. They go to the JSON log of the
// most recently started server instead.
std::mutex protobuf_log_mutex;
Logger* protobuf_log_target = nullptr;

void ProtobufLogHandler(google::protobuf::LogLevel level, const char* filename, int line, const std::string& message) {
  std::lock_guard<std::mutex> lock(protobuf_log_mutex);
  const std::string where = absl::StrCat(filename == nullptr ? "?" : filename, ":", line);
  if (protobuf_log_target == nullptr) {
    std::fprintf(stderr, "[libprotobuf %d %s] %s\n", static_cast<int>(level), where.c_str(), message.c_str());
    return;
  }
  const bool error = level >= google::protobuf::LOGLEVEL_ERROR;
  const std::initializer_list<LogField> fields = {{"where", where}, {"message", message}};
  error ? protobuf_log_target->Error("protobuf", fields) : protobuf_log_target->Warn("protobuf", fields);
}

}  // namespace

Server::Server() = default;

absl::StatusOr<std::unique_ptr<Server>> Server::Start(ServerOptions options) {
  if (absl::Status s = CheckOptions(options); !s.ok()) return s;
  std::unique_ptr<Server> server(new Server());
  server->core_ = std::make_unique<ServerCore>(options);
  ServerCore& core = *server->core_;
  server->predictor_service_ = std::make_unique<PredictorServiceImpl>(core);
  server->env_service_ = std::make_unique<EnvServiceImpl>(core, *server->predictor_service_);
  server->planner_service_ = std::make_unique<PlannerServiceImpl>(core);

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  std::shared_ptr<grpc::ServerCredentials> credentials;
  const bool tls = !options.tls_cert_pem.empty();
  if (tls) {
    grpc::SslServerCredentialsOptions ssl(options.tls_client_ca_pem.empty()
                                              ? GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE
                                              : GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
    ssl.pem_root_certs = options.tls_client_ca_pem;
    ssl.pem_key_cert_pairs.push_back({options.tls_key_pem, options.tls_cert_pem});
    credentials = grpc::SslServerCredentials(ssl);
  } else {
    credentials = grpc::InsecureServerCredentials();
  }
  builder.AddListeningPort(options.listen, credentials, &server->port_);
  builder.RegisterService(server->env_service_.get());
  builder.RegisterService(server->predictor_service_.get());
  builder.RegisterService(server->planner_service_.get());
  // gRPC enables SO_REUSEPORT by default: a second atomd on the same port would silently share
  // the traffic. One server per address.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  // HTTP/2 SETTINGS_MAX_CONCURRENT_STREAMS: calls one connection may have open at once.
  builder.AddChannelArgument(GRPC_ARG_MAX_CONCURRENT_STREAMS, options.max_streams_per_connection);
  builder.SetMaxReceiveMessageSize(options.max_message_bytes);
  builder.SetMaxSendMessageSize(options.max_message_bytes);
  server->server_ = builder.BuildAndStart();
  if (server->server_ == nullptr || server->port_ == 0) {
    if (server->server_ != nullptr) server->server_->Shutdown();
    server->server_.reset();
    server->core_->pool.Stop();
    server->core_->light_pool.Stop();
    return absl::UnavailableError(
        absl::StrCat("cannot listen on '", options.listen,
                     "' (address in use, not a local address, or unreadable TLS key/certificate)"));
  }
  server->address_ = absl::StrCat(DialHost(options.listen), ":", server->port_);
  {
    std::lock_guard<std::mutex> lock(protobuf_log_mutex);
    protobuf_log_target = &core.log;
    google::protobuf::SetLogHandler(&ProtobufLogHandler);
  }
  grpc::HealthCheckServiceInterface* health = server->server_->GetHealthCheckService();
  if (health != nullptr) {
    health->SetServingStatus(true);
    for (const char* name : kServiceNames) health->SetServingStatus(name, true);
  }
  if (options.idle_timeout > absl::ZeroDuration()) {
    server->reaper_ = std::thread([s = server.get()] { s->ReaperLoop(); });
  }
  core.log.Info("server_started", {{"listen", options.listen},
                                   {"port", static_cast<std::int64_t>(server->port_)},
                                   {"tls", tls},
                                   {"mutual_tls", !options.tls_client_ca_pem.empty()},
                                   {"auth", !options.auth_token.empty()},
                                   {"workers", static_cast<std::int64_t>(core.pool.threads())},
                                   {"light_workers", static_cast<std::int64_t>(core.light_pool.threads())},
                                   {"max_envs", static_cast<std::int64_t>(options.max_envs)},
                                   {"max_sessions", static_cast<std::int64_t>(options.max_sessions)},
                                   {"idle_timeout_s", absl::ToDoubleSeconds(options.idle_timeout)}});
  // Reachable from other hosts, and either plaintext or open to any client: say so loudly.
  const bool client_authenticated = !options.auth_token.empty() || !options.tls_client_ca_pem.empty();
  if (IsWildcardHost(options.listen) && (!tls || !client_authenticated)) {
    const std::string missing = !tls && !client_authenticated ? "TLS and client authentication"
                                : !tls                        ? "TLS (the bearer token crosses the network in clear)"
                                                              : "client authentication";
    core.log.Warn("insecure_listen",
                  {{"listen", options.listen},
                   {"message", absl::StrCat("listening on every interface without ", missing,
                                            ": use --tls-cert/--tls-key with --auth-token-file or --tls-client-ca "
                                            "(deploy/README.md, 'Secure setup')")}});
  }
  return server;
}

Server::~Server() {
  Shutdown(absl::ZeroDuration());
  if (core_ != nullptr) {
    std::lock_guard<std::mutex> lock(protobuf_log_mutex);
    if (protobuf_log_target == &core_->log) protobuf_log_target = nullptr;
  }
}

bool Server::tls() const { return !core_->options.tls_cert_pem.empty(); }

void Server::Shutdown(absl::Duration grace) {
  std::lock_guard<std::mutex> shutdown_lock(shutdown_mutex_);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopped_ || server_ == nullptr) return;  // done, or never started (Start failed)
    stopping_ = true;
  }
  core_->stopping.store(true);
  changed_.notify_all();
  const ServerStats before = stats();
  core_->log.Info("server_stopping", {{"grace_s", absl::ToDoubleSeconds(grace)},
                                      {"in_flight", before.in_flight},
                                      {"envs", static_cast<std::int64_t>(before.envs)},
                                      {"sessions", static_cast<std::int64_t>(before.sessions)}});
  if (grpc::HealthCheckServiceInterface* health = server_->GetHealthCheckService(); health != nullptr) {
    health->SetServingStatus(false);
    for (const char* name : kServiceNames) health->SetServingStatus(name, false);
  }
  // While the grace runs, streams without a request for kStreamIdleAtShutdown are ended
  // (UNAVAILABLE), so that an abandoned stream does not hold the exit; streams in use go on.
  std::atomic<bool> drained{false};
  std::thread sweeper([this, &drained] {
    while (!drained.load()) {
      core_->streams.EndIdle(kStreamIdleAtShutdown);
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  });
  // Stops accepting, lets in-flight calls finish until the deadline, then cancels the rest;
  // returns once every reactor is done (their work runs on the still-running pool).
  server_->Shutdown(std::chrono::system_clock::now() +
                    absl::ToChronoNanoseconds(std::max(grace, absl::ZeroDuration())));
  server_->Wait();
  drained.store(true);
  sweeper.join();
  core_->pool.Stop();
  core_->light_pool.Stop();
  if (reaper_.joinable()) reaper_.join();
  env_service_->CloseAll();
  predictor_service_->CloseAll();
  core_->log.Info("server_stopped", {{"port", static_cast<std::int64_t>(port_)}});
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopped_ = true;
  }
  changed_.notify_all();
}

void Server::Wait() {
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait(lock, [this] { return stopped_; });
}

ServerStats Server::stats() const {
  ServerStats s;
  s.envs = env_service_->size();
  s.env_slots = env_service_->slots_in_use();
  s.sessions = predictor_service_->size();
  s.in_flight = core_->in_flight.load();
  s.session_bytes = predictor_service_->reserved_bytes();
  s.streams = core_->streams.size();
  return s;
}

void Server::ReaperLoop() {
  const absl::Duration timeout = core_->options.idle_timeout;
  const absl::Duration period = std::clamp(timeout / 4, absl::Milliseconds(10), absl::Seconds(1));
  const std::int64_t timeout_ns = absl::ToInt64Nanoseconds(timeout);
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stopping_) {
    changed_.wait_for(lock, absl::ToChronoNanoseconds(period), [this] { return stopping_; });
    if (stopping_) break;
    lock.unlock();
    env_service_->ReclaimIdle(timeout_ns);
    predictor_service_->ReclaimIdle(timeout_ns);
    lock.lock();
  }
}

}  // namespace atom::server
