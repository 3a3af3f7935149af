// atomd: the AToM Gym gRPC server (EnvService, PredictorService, PlannerService, health,
// reflection). With no flags it serves the built-in scenarios on 127.0.0.1:50051.
//
//   atomd [--listen HOST:PORT] [--workers N] [--max-queue N] [--max-envs N] [--max-sessions N]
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

#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include <CLI/CLI.hpp>

#include "absl/strings/ascii.h"
#include "absl/time/time.h"
#include "env/vector_env.h"
#include "server/atom_server.h"

namespace {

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
  std::string tls_cert, tls_key, tls_client_ca, token_file;

  CLI::App app{"atomd: the AToM Gym gRPC server (environments, predictors, planner)"};
  app.add_option("--listen", options.listen, "host:port to listen on (port 0: pick a free port and print it)")
      ->capture_default_str();
  app.add_option("--workers", options.workers, "worker threads for the services' work (0: one per hardware thread)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  app.add_option("--max-queue", options.max_queue, "requests waiting for a worker before RESOURCE_EXHAUSTED")
      ->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--max-envs", options.max_envs, "open environments at most")->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--max-sessions", options.max_sessions, "open predictor sessions at most")->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--max-vector-envs", options.max_vector_envs,
                 "largest num_envs of one vector env (each sub-env counts against --max-envs)")
      ->capture_default_str()->check(CLI::Range(1, atom::env::kMaxVectorEnvs));
  app.add_option("--max-vector-threads", options.max_vector_threads, "largest threads of one vector env")
      ->capture_default_str()->check(CLI::Range(1, 64));
  app.add_option("--idle-timeout", idle_timeout_s, "seconds after which an unused env/session is closed (0: never)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  app.add_option("--max-message-bytes", options.max_message_bytes, "largest message received or sent")
      ->capture_default_str()->check(CLI::Range(4096, 1 << 30));
  app.add_option("--max-scenario-bytes", options.max_scenario_bytes, "largest inline scenario of CreateEnv")
      ->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--max-predictor-threads", options.max_predictor_threads, "largest AtomConfig.threads per session")
      ->capture_default_str()->check(CLI::Range(1, 64));
  app.add_option("--max-observe-seconds", options.max_observe_seconds,
                 "wall-time budget of one Observe's game solves (0: none)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  app.add_option("--max-session-memory-mb", session_memory_mb, "estimated memory all predictor sessions may hold")
      ->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--tls-cert", tls_cert, "PEM server certificate (chain) file: enables TLS");
  app.add_option("--tls-key", tls_key, "PEM private key file of --tls-cert");
  app.add_option("--tls-client-ca", tls_client_ca, "PEM CA file: require client certificates signed by it (mTLS)");
  app.add_option("--auth-token-file", token_file,
                 "file holding a bearer token every call must carry (metadata 'authorization: Bearer <token>')");
  app.add_option("--shutdown-grace", shutdown_grace_s, "seconds in-flight calls may take to finish on SIGTERM/SIGINT")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  options.idle_timeout = absl::Seconds(idle_timeout_s);
  options.max_session_bytes = static_cast<std::int64_t>(session_memory_mb * (1 << 20));
  std::string error;
  for (const auto& [path, out, flag] : {std::tuple<const std::string&, std::string*, const char*>{
                                            tls_cert, &options.tls_cert_pem, "--tls-cert"},
                                        {tls_key, &options.tls_key_pem, "--tls-key"},
                                        {tls_client_ca, &options.tls_client_ca_pem, "--tls-client-ca"},
                                        {token_file, &options.auth_token, "--auth-token-file"}}) {
    if (path.empty()) continue;
    if (!ReadFile(path, out, &error)) {
      std::cerr << "atomd: " << flag << ": " << error << "\n";
      return 2;
    }
  }
  if (!token_file.empty()) {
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
