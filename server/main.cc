// atomd: the AToM Gym gRPC server (EnvService, PredictorService, PlannerService, health,
// reflection). With no flags it serves the built-in scenarios on 127.0.0.1:50051.
//
//   atomd [--listen HOST:PORT] [--workers N] [--light-workers N] [--max-queue N] [--max-queue-mb MB]
//         [--max-envs N] [--max-sessions N]
//         [--max-envs-per-peer N] [--max-sessions-per-peer N]
//         [--max-streams N] [--max-streams-per-connection N]
//         [--max-vector-envs N] [--max-vector-threads N]
//         [--idle-timeout S] [--max-message-bytes B] [--max-scenario-bytes B]
//         [--max-predictor-threads N] [--max-observe-seconds S] [--max-session-memory-mb MB]
//         [--tls-cert PEM --tls-key PEM [--tls-client-ca PEM]] [--auth-token-file FILE]
//         [--shutdown-grace S]
//
// Prints "atomd listening on HOST:PORT" on stdout once serving (the chosen port for port 0);
// JSON log lines go to stderr. SIGTERM/SIGINT: stop accepting, let in-flight calls finish
// (up to --shutdown-grace), exit 0. Exit 2 on bad flags or unreadable files, 1 if the
// address cannot be bound.
#include <signal.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include <CLI/CLI.hpp>

#include "absl/strings/ascii.h"
#include "absl/time/time.h"
#include "atom/predictor.h"
#include "env/vector_env.h"
#include "server/atom_server.h"

namespace {

constexpr int kMaxWorkers = 1024;
constexpr double kMaxSeconds = 365.0 * 24 * 3600;  // a year: far beyond any sensible timeout
constexpr double kMaxShutdownGraceSeconds = 3600.0;
constexpr double kMaxSessionMemoryMb = 1 << 24;  // 16 TiB

// A number in [lo, hi]; unlike CLI::Range it refuses NaN (every comparison with NaN is false).
CLI::Validator InRange(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        double value = 0.0;
        if (!CLI::detail::lexical_cast(text, value) || !std::isfinite(value) || value < lo || value > hi) {
          return "'" + text + "' is not a number in [" + CLI::detail::to_string(lo) + ", " +
                 CLI::detail::to_string(hi) + "]";
        }
        return "";
      },
      "[" + CLI::detail::to_string(lo) + " - " + CLI::detail::to_string(hi) + "]");
}

// HOST:PORT with a non-empty host and a port in 0..65535 (0: pick a free port).
CLI::Validator ListenAddress() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const size_t colon = text.rfind(':');
        if (colon == std::string::npos || colon == 0) return "'" + text + "' is not HOST:PORT";
        const std::string port = text.substr(colon + 1);
        if (port.empty() || port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos ||
            std::stoi(port) > 65535) {
          return "'" + text + "': the port must be a number in 0..65535";
        }
        return "";
      },
      "HOST:PORT");
}

bool ReadFile(const std::string& path, std::string* out, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = "cannot open '" + path + "'";
    return false;
  }
  std::ostringstream text;
  text << in.rdbuf();
  *out = text.str();
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  atom::server::ServerOptions options;
  double idle_timeout_s = absl::ToDoubleSeconds(options.idle_timeout);
  double shutdown_grace_s = 30.0;
  double session_memory_mb = static_cast<double>(options.max_session_bytes) / (1 << 20);
  double queue_mb = static_cast<double>(options.max_queue_bytes) / (1 << 20);
  std::string tls_cert, tls_key, tls_client_ca, token_file;

  CLI::App app{"atomd: the AToM Gym gRPC server (environments, predictors, planner)"};
  app.add_option("--listen", options.listen, "host:port to listen on (port 0: pick a free port and print it)")
      ->capture_default_str()
      ->check(ListenAddress());
  app.add_option("--workers", options.workers, "worker threads for the services' work (0: one per hardware thread)")
      ->capture_default_str()
      ->check(InRange(0, kMaxWorkers));
  app.add_option("--light-workers", options.light_workers,
                 "worker threads for calls that cannot take long (lists, closes, cheap steps, cv/sf Observes)")
      ->capture_default_str()
      ->check(InRange(1, kMaxWorkers));
  app.add_option("--max-queue", options.max_queue, "requests waiting for a worker (per lane) before RESOURCE_EXHAUSTED")
      ->capture_default_str()
      ->check(InRange(1, 1 << 20));
  app.add_option("--max-queue-mb", queue_mb, "bytes (MiB) the requests waiting for a worker may hold together")
      ->capture_default_str()
      ->check(InRange(1, 1 << 20));
  app.add_option("--max-envs", options.max_envs, "open environments at most")
      ->capture_default_str()
      ->check(InRange(1, 1 << 20));
  app.add_option("--max-sessions", options.max_sessions, "open predictor sessions at most")
      ->capture_default_str()
      ->check(InRange(1, 1 << 20));
  app.add_option("--max-envs-per-peer", options.max_envs_per_peer,
                 "open environments one client address may hold (0: only --max-envs applies)")
      ->capture_default_str()
      ->check(InRange(0, 1 << 20));
  app.add_option("--max-sessions-per-peer", options.max_sessions_per_peer,
                 "open predictor sessions one client address may hold (0: only --max-sessions applies)")
      ->capture_default_str()
      ->check(InRange(0, 1 << 20));
  app.add_option("--max-streams", options.max_streams, "open streams (StepStream, ObserveStream, ...) in total")
      ->capture_default_str()
      ->check(InRange(1, 1 << 20));
  app.add_option("--max-streams-per-connection", options.max_streams_per_connection,
                 "concurrent calls one client connection may have open (HTTP/2 max concurrent streams)")
      ->capture_default_str()
      ->check(InRange(1, 1 << 20));
  app.add_option("--max-vector-envs", options.max_vector_envs,
                 "largest num_envs of one vector env (each sub-env counts against --max-envs)")
      ->capture_default_str()
      ->check(InRange(1, atom::env::kMaxVectorEnvs));
  app.add_option("--max-vector-threads", options.max_vector_threads, "largest threads of one vector env")
      ->capture_default_str()
      ->check(InRange(1, 64));
  app.add_option("--idle-timeout", idle_timeout_s, "seconds after which an unused env/session is closed (0: never)")
      ->capture_default_str()
      ->check(InRange(0, kMaxSeconds));
  app.add_option("--max-message-bytes", options.max_message_bytes, "largest message received or sent")
      ->capture_default_str()
      ->check(InRange(4096, 1 << 30));
  app.add_option("--max-scenario-bytes", options.max_scenario_bytes, "largest inline scenario of CreateEnv")
      ->capture_default_str()
      ->check(InRange(1, 1 << 30));
  app.add_option("--max-predictor-threads", options.max_predictor_threads, "largest AtomConfig.threads per session")
      ->capture_default_str()
      ->check(InRange(1, 64));
  app.add_option("--max-agents", options.max_agents,
                 "most agents in a predictor session (joint games: 16; more with AtomConfig.local_game_neighbours)")
      ->capture_default_str()
      ->check(InRange(1, atom::kMaxSceneAgents));
  app.add_option("--max-observe-seconds", options.max_observe_seconds,
                 "deadline of one Observe, all its game solves together (0: none)")
      ->capture_default_str()
      ->check(InRange(0, kMaxSeconds));
  app.add_option("--max-session-memory-mb", session_memory_mb, "estimated memory all predictor sessions may hold")
      ->capture_default_str()
      ->check(InRange(1, kMaxSessionMemoryMb));
  CLI::Option* tls_cert_flag =
      app.add_option("--tls-cert", tls_cert, "PEM server certificate (chain) file: enables TLS");
  CLI::Option* tls_key_flag = app.add_option("--tls-key", tls_key, "PEM private key file of --tls-cert");
  CLI::Option* tls_client_ca_flag =
      app.add_option("--tls-client-ca", tls_client_ca, "PEM CA file: require client certificates signed by it (mTLS)");
  CLI::Option* token_flag =
      app.add_option("--auth-token-file", token_file,
                     "file holding a bearer token every call must carry (metadata 'authorization: Bearer <token>')");
  app.add_option("--shutdown-grace", shutdown_grace_s, "seconds in-flight calls may take to finish on SIGTERM/SIGINT")
      ->capture_default_str()
      ->check(InRange(0, kMaxShutdownGraceSeconds));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  options.idle_timeout = absl::Seconds(idle_timeout_s);
  options.max_session_bytes = static_cast<std::int64_t>(session_memory_mb * (1 << 20));
  options.max_queue_bytes = static_cast<std::int64_t>(queue_mb * (1 << 20));
  // A security flag that is given must take effect: an empty path or an empty file is an error,
  // never a silent fall-back to plaintext, to one-sided TLS or to no authentication.
  struct SecretFile {
    const CLI::Option* flag;
    const std::string& path;
    std::string* contents;
    bool pem;
  };
  for (const SecretFile& file : {SecretFile{tls_cert_flag, tls_cert, &options.tls_cert_pem, true},
                                 SecretFile{tls_key_flag, tls_key, &options.tls_key_pem, true},
                                 SecretFile{tls_client_ca_flag, tls_client_ca, &options.tls_client_ca_pem, true},
                                 SecretFile{token_flag, token_file, &options.auth_token, false}}) {
    if (file.flag->count() == 0) continue;
    const std::string flag = file.flag->get_name();
    std::string error;
    if (file.path.empty()) {
      std::cerr << "atomd: " << flag << ": empty path (omit the flag to run without it)\n";
      return 2;
    }
    if (!ReadFile(file.path, file.contents, &error)) {
      std::cerr << "atomd: " << flag << ": " << error << "\n";
      return 2;
    }
    if (file.pem && file.contents->find("-----BEGIN ") == std::string::npos) {
      std::cerr << "atomd: " << flag << ": '" << file.path << "' holds no PEM block (-----BEGIN ...)\n";
      return 2;
    }
  }
  if (token_flag->count() > 0) {
    options.auth_token = std::string(absl::StripAsciiWhitespace(options.auth_token));
    if (options.auth_token.empty()) {
      std::cerr << "atomd: --auth-token-file: the file holds no token\n";
      return 2;
    }
  }

  // Block the stop signals in every thread (gRPC's and ours inherit the mask); this thread
  // waits for them with sigwait.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  signal(SIGPIPE, SIG_IGN);

  absl::StatusOr<std::unique_ptr<atom::server::Server>> server = atom::server::Server::Start(options);
  if (!server.ok()) {
    std::cerr << "atomd: " << server.status().message() << "\n";
    return server.status().code() == absl::StatusCode::kInvalidArgument ? 2 : 1;
  }
  // The address bound (the --listen host, e.g. 0.0.0.0, with the real port), not the dial address.
  const std::string listen_host = options.listen.substr(0, options.listen.rfind(':'));
  std::printf("atomd listening on %s:%d\n", listen_host.c_str(), (*server)->port());
  std::fflush(stdout);

  int signal_number = 0;
  sigwait(&stop_signals, &signal_number);
  (*server)->Shutdown(absl::Seconds(shutdown_grace_s));
  return 0;
}
