// ServerOptions: everything atomd's flags set (server/main.cc maps flag → field one to one).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

#include "absl/time/time.h"
#include "server/log.h"

namespace atom::server {

struct ServerOptions {
  // host:port to listen on; port 0 picks a free port (Server::port() tells which).
  std::string listen = "127.0.0.1:50051";
  // Worker threads for the services' work; 0 = one per hardware thread (at least 2).
  int workers = 0;
  // Workers of the light lane (lists, closes, cheap steps, cv/sf Observes: service_core.h Lane).
  int light_workers = 1;
  // Requests that may wait for a worker (per lane) before new ones get RESOURCE_EXHAUSTED, and
  // the bytes all waiting requests may hold together.
  int max_queue = 1024;
  std::int64_t max_queue_bytes = std::int64_t{256} << 20;
  // Open streams (StepStream, VectorStepStream, ObserveStream) in total, and concurrent HTTP/2
  // streams (calls) per client connection; beyond them RESOURCE_EXHAUSTED / the client waits.
  int max_streams = 1024;
  int max_streams_per_connection = 128;
  // Open environments / predictor sessions before CreateEnv / CreateSession get
  // RESOURCE_EXHAUSTED.
  int max_envs = 256;
  int max_sessions = 256;
  // The same per client address (the peer's IP, port ignored); 0 = only the totals apply.
  int max_envs_per_peer = 0;
  int max_sessions_per_peer = 0;
  // Largest num_envs of one vector env (each of its N sub-envs counts against max_envs), and
  // the largest number of threads one vector env may step its batch with.
  int max_vector_envs = 256;
  int max_vector_threads = 2;
  // Environments and sessions unused this long are closed (reclaimed); 0 = never.
  absl::Duration idle_timeout = absl::Minutes(10);
  // Largest message received or sent (bytes).
  int max_message_bytes = 4 << 20;
  // Largest inline scenario of CreateEnv (bytes of text, or of the serialised message).
  std::int64_t max_scenario_bytes = 256 << 10;
  // Largest AtomConfig.threads a session may ask for.
  int max_predictor_threads = 4;
  // Most agents in a predictor session's scene, 1..64 (atom::kMaxSceneAgents); joint games take
  // at most 16 whatever this says (AtomConfig.local_game_neighbours).
  int max_agents = 64;
  // Deadline of one Observe (s), for all its game solves together, counted from when a worker
  // starts it: at the deadline it answers the best iterate, flagged "max_time". 0 = none.
  double max_observe_seconds = 60.0;
  // Estimated memory all predictor sessions together may hold (bytes).
  std::int64_t max_session_bytes = std::int64_t{4} << 30;
  // Largest plan: candidates × rollout steps × (1 + humans + obstacle edges).
  double max_plan_work = 2e8;

  // TLS: PEM contents (not paths). cert and key together enable TLS; client_ca additionally
  // requires and verifies client certificates (mutual TLS).
  std::string tls_cert_pem;
  std::string tls_key_pem;
  std::string tls_client_ca_pem;
  // Non-empty: every call of the three services must carry `authorization: Bearer <token>`
  // (the health and reflection services stay open, for probes and tools).
  std::string auth_token;

  // Where the JSON log lines go (null: stderr).
  LogSink log_sink;
  // Tests only: called on the worker thread before each call's work, with the method name
  // (setting it also turns off the reactor fast path, so every call passes through it).
  std::function<void(std::string_view method)> before_work_for_testing;
};

}  // namespace atom::server
