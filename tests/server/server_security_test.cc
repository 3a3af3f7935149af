// Bearer-token authentication and TLS (server-only and mutual) with certificates generated at
// test time by the openssl CLI into a temporary directory.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "clients/cpp/env_client.h"
#include "clients/cpp/planner_client.h"
#include "clients/cpp/predictor_client.h"
#include "tests/server/test_server.h"

namespace atom {
namespace {

using testing::TestServer;
namespace fs = std::filesystem;

constexpr char kToken[] = "t0k3n-7f4a9c-never-in-logs";

server::ServerOptions TokenServer() {
  server::ServerOptions options = testing::TestServerOptions();
  options.auth_token = kToken;
  return options;
}

std::shared_ptr<client::Connection> ConnectWith(const TestServer& server, const std::string& token) {
  client::ClientOptions options = server.ClientOptions(absl::Seconds(10));
  options.auth_token = token;
  return *client::Connection::Create(options);
}

TEST(ServerAuthTest, MissingTokenIsUnauthenticatedOnEveryService) {
  auto server = TestServer::Start(TokenServer());
  auto connection = ConnectWith(*server, "");
  client::EnvClient envs(connection);
  client::PredictorClient predictors(connection);
  client::PlannerClient planner(connection);
  EXPECT_EQ(envs.ListScenarios().status().code(), absl::StatusCode::kUnauthenticated);
  EXPECT_EQ(predictors.ListPredictors().status().code(), absl::StatusCode::kUnauthenticated);
  EXPECT_EQ(planner.Plan(PlanningProblem()).status().code(), absl::StatusCode::kUnauthenticated);
  std::unique_ptr<client::EnvClient::StepStream> stream = envs.NewStepStream();
  v1::StepResponse response;
  EXPECT_EQ(stream->RoundTrip(v1::StepRequest(), &response).code(), absl::StatusCode::kUnauthenticated);
  std::unique_ptr<client::PredictorClient::ObserveStream> observe = predictors.NewObserveStream();
  v1::ObserveResponse observed;
  EXPECT_EQ(observe->RoundTrip(v1::ObserveRequest(), &observed).code(), absl::StatusCode::kUnauthenticated);
}

TEST(ServerAuthTest, WrongTokenIsUnauthenticated) {
  auto server = TestServer::Start(TokenServer());
  for (const std::string& token : {std::string("wrong-token"), std::string(kToken) + "x", std::string("t0k3n")}) {
    client::EnvClient envs(ConnectWith(*server, token));
    const absl::Status status = envs.ListScenarios().status();
    EXPECT_EQ(status.code(), absl::StatusCode::kUnauthenticated) << token;
    EXPECT_TRUE(absl::StrContains(status.message(), "bearer token")) << status;
  }
}

TEST(ServerAuthTest, RightTokenServesAndHealthNeedsNone) {
  auto server = TestServer::Start(TokenServer());
  auto connection = ConnectWith(*server, kToken);
  auto env = client::RemoteEnv::Create(connection, "exchange");
  ASSERT_TRUE(env.ok()) << env.status();
  ASSERT_TRUE((*env)->Reset(0, {}).ok());
  EXPECT_TRUE((*env)->Step(Vec2(-1, 0)).ok());
  testing::ExpectServing(*ConnectWith(*server, ""));  // probes carry no token
}

TEST(ServerAuthTest, TokensNeverReachTheLogs) {
  auto server = TestServer::Start(TokenServer());
  client::EnvClient(ConnectWith(*server, "wrong-secret-abc")).ListScenarios().IgnoreError();
  client::EnvClient(ConnectWith(*server, kToken)).ListScenarios().IgnoreError();
  server->server->Shutdown(absl::Seconds(1));
  EXPECT_FALSE(server->log.Events("rpc_error").empty());  // the failure was logged…
  EXPECT_FALSE(server->log.Contains(kToken));             // …without any token
  EXPECT_FALSE(server->log.Contains("wrong-secret-abc"));
}

// A CA, a server certificate for localhost/127.0.0.1 and a client certificate, made by openssl.
class Certificates {
 public:
  Certificates() {
    char pattern[] = "/tmp/atom-tls-XXXXXX";
    dir_ = mkdtemp(pattern);
    ok_ =
        Run("openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -days 1 "
            "-subj /CN=atom-test-ca -keyout ca.key -out ca.pem") &&
        Issue("server", "/CN=localhost", "subjectAltName=DNS:localhost,IP:127.0.0.1\nextendedKeyUsage=serverAuth\n") &&
        Issue("client", "/CN=atom-test-client", "extendedKeyUsage=clientAuth\n") &&
        Run("openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -days 1 "
            "-subj /CN=other-ca -keyout other.key -out other.pem");
  }
  ~Certificates() {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
  bool ok() const { return ok_; }
  std::string Read(const std::string& name) const { return *client::ReadTextFile((dir_ / name).string()); }

 private:
  bool Run(const std::string& command) const {
    const std::string line = "cd '" + dir_.string() + "' && " + command + " >/dev/null 2>&1";
    return std::system(line.c_str()) == 0;
  }
  bool Issue(const std::string& name, const std::string& subject, const std::string& extensions) const {
    {
      std::ofstream ext(dir_ / (name + ".ext"));
      ext << "basicConstraints=CA:FALSE\nkeyUsage=digitalSignature,keyEncipherment\n" << extensions;
    }
    return Run("openssl req -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -subj " + subject + " -keyout " +
               name + ".key -out " + name + ".csr") &&
           Run("openssl x509 -req -in " + name + ".csr -CA ca.pem -CAkey ca.key -CAcreateserial -days 1 -out " + name +
               ".pem -extfile " + name + ".ext");
  }

  fs::path dir_;
  bool ok_ = false;
};

client::ClientOptions TlsClient(const TestServer& server, const std::string& root) {
  client::ClientOptions options = server.ClientOptions(absl::Seconds(10));
  options.address = "localhost:" + std::to_string(server.server->port());
  options.tls = true;
  options.tls_root_certs_pem = root;
  return options;
}

absl::Status TryListScenarios(const client::ClientOptions& options) {
  auto connection = client::Connection::Create(options);
  if (!connection.ok()) return connection.status();
  return client::EnvClient(*connection).ListScenarios().status();
}

TEST(ServerTlsTest, TlsClientsConnectAndPlainOrUntrustingOnesDoNot) {
  Certificates certs;
  ASSERT_TRUE(certs.ok()) << "openssl failed";
  server::ServerOptions options = testing::TestServerOptions();
  options.tls_cert_pem = certs.Read("server.pem");
  options.tls_key_pem = certs.Read("server.key");
  auto server = TestServer::Start(options);
  ASSERT_NE(server, nullptr);
  EXPECT_TRUE(server->server->tls());

  const absl::Status trusted = TryListScenarios(TlsClient(*server, certs.Read("ca.pem")));
  EXPECT_TRUE(trusted.ok()) << trusted;
  client::ClientOptions by_ip = TlsClient(*server, certs.Read("ca.pem"));
  by_ip.address = server->server->address();  // 127.0.0.1 is in the certificate's names too
  EXPECT_TRUE(TryListScenarios(by_ip).ok());
  EXPECT_EQ(TryListScenarios(TlsClient(*server, certs.Read("other.pem"))).code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(TryListScenarios(server->ClientOptions(absl::Seconds(5))).code(), absl::StatusCode::kUnavailable);
  EXPECT_FALSE(server->log.Contains("PRIVATE KEY"));
}

TEST(ServerTlsTest, MutualTlsRequiresAClientCertificate) {
  Certificates certs;
  ASSERT_TRUE(certs.ok()) << "openssl failed";
  server::ServerOptions options = testing::TestServerOptions();
  options.tls_cert_pem = certs.Read("server.pem");
  options.tls_key_pem = certs.Read("server.key");
  options.tls_client_ca_pem = certs.Read("ca.pem");
  options.auth_token = kToken;
  auto server = TestServer::Start(options);
  ASSERT_NE(server, nullptr);

  client::ClientOptions anonymous = TlsClient(*server, certs.Read("ca.pem"));
  anonymous.auth_token = kToken;
  EXPECT_EQ(TryListScenarios(anonymous).code(), absl::StatusCode::kUnavailable);
  client::ClientOptions with_cert = anonymous;
  with_cert.tls_client_cert_pem = certs.Read("client.pem");
  with_cert.tls_client_key_pem = certs.Read("client.key");
  const absl::Status ok = TryListScenarios(with_cert);
  EXPECT_TRUE(ok.ok()) << ok;
  with_cert.auth_token = "";  // TLS and token together: both are required
  EXPECT_EQ(TryListScenarios(with_cert).code(), absl::StatusCode::kUnauthenticated);
}

TEST(ServerTlsTest, InconsistentTlsOptionsAreRejected) {
  server::ServerOptions options = testing::TestServerOptions();
  options.tls_cert_pem = "x";
  EXPECT_EQ(server::Server::Start(options).status().code(), absl::StatusCode::kInvalidArgument);
  options = testing::TestServerOptions();
  options.tls_client_ca_pem = "x";
  EXPECT_EQ(server::Server::Start(options).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace atom
