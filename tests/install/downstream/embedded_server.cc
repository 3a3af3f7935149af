// The server as a library: an in-process atomd on a free loopback port, asked for its
// predictor kinds through the client. Prints "embedded_server: ok" if "cv" is among them.
#include <algorithm>
#include <cstdio>

#include "clients/cpp/predictor_client.h"
#include "server/atom_server.h"

int main() {
  atom::server::ServerOptions options;
  options.listen = "127.0.0.1:0";
  options.workers = 2;
  auto server = atom::server::Server::Start(options);
  if (!server.ok()) {
    std::printf("embedded_server: FAILED: Server::Start: %s\n", std::string(server.status().message()).c_str());
    return 1;
  }
  atom::client::ClientOptions client_options;
  client_options.address = (*server)->address();
  auto connection = atom::client::Connection::Create(client_options);
  if (!connection.ok()) {
    std::printf("embedded_server: FAILED: Connection::Create\n");
    return 1;
  }
  auto listed = atom::client::PredictorClient(*connection).ListPredictors();
  (*server)->Shutdown(absl::Seconds(1));
  if (!listed.ok()) {
    std::printf("embedded_server: FAILED: ListPredictors: %s\n", std::string(listed.status().message()).c_str());
    return 1;
  }
  const auto& kinds = listed->kinds();
  if (std::find(kinds.begin(), kinds.end(), "cv") == kinds.end()) {
    std::printf("embedded_server: FAILED: no cv among %d predictor kinds\n", static_cast<int>(kinds.size()));
    return 1;
  }
  std::printf("embedded_server: ok (%d predictor kinds on port %d)\n", static_cast<int>(kinds.size()),
              (*server)->port());
  return 0;
}
