// atom-health: a gRPC health probe (grpc.health.v1.Health/Check) for containers, since Debian
// 12 packages no grpc_health_probe. Exit 0 if the service is SERVING, 1 otherwise (not
// serving, unreachable, deadline exceeded), 2 on bad arguments.
//
//   atom-health [--address HOST:PORT] [--service NAME] [--timeout S]
//               [--tls [--ca PEM] [--cert PEM --key PEM] [--server-name NAME]]
//
// --service "" (the default) asks about the server as a whole; atomd also answers for
// atom.v1.EnvService, atom.v1.PredictorService and atom.v1.PlannerService. --timeout is a finite
// number of seconds in (0, 86400] (NaN, inf and 1e300 are refused: the deadline is exact).
#include <cmath>
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>
#include <grpcpp/grpcpp.h>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "clients/cpp/connection.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace {

constexpr double kMaxTimeoutS = 86400.0;  // one day: now + timeout stays far from overflowing

// --timeout's check: CLI::PositiveNumber lets NaN and inf through (and 1e300 s overflowed the
// deadline into "wait forever"). CLI11 prefixes the message with the flag's name.
CLI::Validator TimeoutSeconds() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        double v = 0.0;
        if (!absl::SimpleAtod(text, &v) || !std::isfinite(v))
          return absl::StrCat("'", text, "' is not a finite number");
        if (!(v > 0.0 && v <= kMaxTimeoutS)) return absl::StrCat(text, " is not in (0, ", kMaxTimeoutS, "] seconds");
        return std::string();
      },
      absl::StrCat("SECONDS in (0, ", kMaxTimeoutS, "]"));
}

int Main(int argc, char** argv) {
  atom::client::ClientOptions options;
  std::string service;
  double timeout_s = 3.0;
  std::string ca, cert, key;
  CLI::App app{"atom-health: check an atomd (or any gRPC server) through grpc.health.v1.Health/Check"};
  app.add_option("--address", options.address, "host:port of the server")->capture_default_str();
  app.add_option("--service", service, "service name to check (empty: the whole server)");
  app.add_option("--timeout", timeout_s, "seconds to wait for the answer")
      ->capture_default_str()
      ->check(TimeoutSeconds());
  app.add_flag("--tls", options.tls, "connect with TLS");
  app.add_option("--ca", ca, "PEM file of the CA that signed the server's certificate (TLS)");
  app.add_option("--cert", cert, "PEM client certificate file (mutual TLS)");
  app.add_option("--key", key, "PEM client key file (mutual TLS)");
  app.add_option("--server-name", options.tls_server_name, "expected name in the server's certificate");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  for (const auto& [path, out] : {std::pair<const std::string&, std::string*>{ca, &options.tls_root_certs_pem},
                                  {cert, &options.tls_client_cert_pem},
                                  {key, &options.tls_client_key_pem}}) {
    if (path.empty()) continue;
    absl::StatusOr<std::string> text = atom::client::ReadTextFile(path);
    if (!text.ok()) {
      std::cerr << "atom-health: " << text.status().message() << "\n";
      return 2;
    }
    *out = *std::move(text);
  }
  options.timeout = absl::Seconds(timeout_s);
  absl::StatusOr<std::shared_ptr<atom::client::Connection>> connection = atom::client::Connection::Create(options);
  if (!connection.ok()) {
    std::cerr << "atom-health: " << connection.status().message() << "\n";
    return 2;
  }
  auto stub = grpc::health::v1::Health::NewStub((*connection)->channel());
  auto context = (*connection)->NewContext();
  context->set_wait_for_ready(true);  // ride out the first connection attempt within the timeout
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  grpc::health::v1::HealthCheckResponse response;
  const grpc::Status status = stub->Check(context.get(), request, &response);
  if (!status.ok()) {
    std::cerr << "atom-health: " << (*connection)->ToStatus(status, "Health/Check").message() << "\n";
    return 1;
  }
  const std::string name = grpc::health::v1::HealthCheckResponse::ServingStatus_Name(response.status());
  std::cout << (service.empty() ? "server" : service) << ": " << name << "\n";
  if (!std::cout.flush().good() || std::fflush(stdout) != 0) {
    std::cerr << "atom-health: cannot write to stdout\n";
    return 1;
  }
  return response.status() == grpc::health::v1::HealthCheckResponse::SERVING ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Main(argc, argv);
  } catch (const std::exception& e) {  // a last resort
    std::cerr << "atom-health: unexpected error: " << e.what() << "\n";
    return 1;
  }
}
