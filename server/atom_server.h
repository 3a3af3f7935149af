// atom::server::Server: the gRPC server behind atomd — EnvService, PredictorService,
// PlannerService (proto/atom/v1/), grpc.health.v1.Health and server reflection — as a library,
// so that tests and benchmarks run it in-process on a loopback port.
//
// Threads:
//  - gRPC's own threads accept connections and run the callback handlers (reactors). A handler
//    authenticates and submits the call's work to the worker pool, nothing else.
//  - `workers` pool threads run the work (scenario parsing, env resets and steps, predictor
//    solves, plans) and finish the calls (server/service_core.h). Per-id mutexes serialise calls
//    on one env or session (server/registry.h).
//  - one reaper thread closes envs and sessions idle for longer than idle_timeout.
//
// Lifecycle: Start() binds and serves (health SERVING). Shutdown(grace): health NOT_SERVING,
// gRPC stops accepting calls (new ones fail UNAVAILABLE) and waits up to `grace` for in-flight
// calls to finish (then cancels the rest; open streams are cancelled at the deadline), the
// pool drains, the reaper stops, every env and session is dropped. atomd calls it on
// SIGTERM/SIGINT and exits 0.
//
// Security: binds 127.0.0.1 unless told otherwise; TLS (optionally mutual) and a bearer
// token are options; neither the token nor key material is ever logged.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "server/options.h"

namespace grpc {
class Server;
}

namespace atom::server {

struct ServerCore;
class EnvServiceImpl;
class PredictorServiceImpl;
class PlannerServiceImpl;

struct ServerStats {
  int envs = 0;       // single envs
  int env_slots = 0;  // of --max-envs: envs plus every vector env's sub-envs
  int sessions = 0;
  std::int64_t in_flight = 0;  // calls whose work is queued or running
  std::int64_t session_bytes = 0;
  int streams = 0;  // open StepStream / VectorStepStream / ObserveStream calls
};

class Server {
 public:
  // InvalidArgument for inconsistent options (e.g. a TLS key without a certificate),
  // Unavailable if the address cannot be bound.
  static absl::StatusOr<std::unique_ptr<Server>> Start(ServerOptions options);
  ~Server();  // Shutdown(absl::ZeroDuration()) if not done yet
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // The bound port (the chosen one for port 0) and "host:port" to connect to (a wildcard
  // host is given as 127.0.0.1).
  int port() const { return port_; }
  const std::string& address() const { return address_; }
  bool tls() const;

  // Idempotent; returns when every call has finished and all threads are joined.
  void Shutdown(absl::Duration grace);
  // Blocks until Shutdown() has completed (from another thread).
  void Wait();

  ServerStats stats() const;

 private:
  Server();
  void ReaperLoop();

  std::unique_ptr<ServerCore> core_;
  std::unique_ptr<PredictorServiceImpl> predictor_service_;  // before env_service_, which refers to it
  std::unique_ptr<EnvServiceImpl> env_service_;
  std::unique_ptr<PlannerServiceImpl> planner_service_;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
  std::string address_;

  std::mutex mutex_;
  std::condition_variable changed_;
  bool stopping_ = false;      // guarded by mutex_
  bool stopped_ = false;       // guarded by mutex_
  std::mutex shutdown_mutex_;  // one Shutdown at a time
  std::thread reaper_;
};

}  // namespace atom::server
