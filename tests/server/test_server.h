// Test helpers: an in-process atomd on a loopback port chosen by the OS, with its log lines
// captured, and client connections to it.
#pragma once

#include <chrono>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "absl/strings/match.h"
#include "clients/cpp/connection.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "server/atom_server.h"

namespace atom::testing {

class LogCapture {
 public:
  server::LogSink Sink() {
    return [this](std::string_view line) {
      std::lock_guard<std::mutex> lock(mutex_);
      lines_.emplace_back(line);
    };
  }
  std::vector<std::string> Lines() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return lines_;
  }
  // Parsed lines whose "event" is `event`.
  std::vector<nlohmann::json> Events(std::string_view event) const {
    std::vector<nlohmann::json> out;
    for (const std::string& line : Lines()) {
      nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
      if (!j.is_discarded() && j.value("event", "") == event) out.push_back(std::move(j));
    }
    return out;
  }
  bool Contains(std::string_view text) const {
    for (const std::string& line : Lines()) {
      if (absl::StrContains(line, std::string(text))) return true;
    }
    return false;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<std::string> lines_;
};

inline server::ServerOptions TestServerOptions() {
  server::ServerOptions options;
  options.listen = "127.0.0.1:0";
  options.workers = 2;
  return options;
}

struct TestServer {
  // Starts a server with `options` (listen/log sink overridden for the test).
  static std::unique_ptr<TestServer> Start(server::ServerOptions options = TestServerOptions()) {
    auto t = std::make_unique<TestServer>();
    options.log_sink = t->log.Sink();
    absl::StatusOr<std::unique_ptr<server::Server>> s = server::Server::Start(std::move(options));
    EXPECT_TRUE(s.ok()) << s.status();
    if (!s.ok()) return nullptr;
    t->server = *std::move(s);
    return t;
  }

  client::ClientOptions ClientOptions(absl::Duration timeout = absl::Seconds(60)) const {
    client::ClientOptions options;
    options.address = server->address();
    options.timeout = timeout;
    return options;
  }
  std::shared_ptr<client::Connection> Connect(absl::Duration timeout = absl::Seconds(60)) const {
    absl::StatusOr<std::shared_ptr<client::Connection>> c = client::Connection::Create(ClientOptions(timeout));
    EXPECT_TRUE(c.ok()) << c.status();
    return c.ok() ? *c : nullptr;
  }

  LogCapture log;
  std::unique_ptr<server::Server> server;
};

// A test suite whose tests share one server, started before the first test and stopped after
// the last: `class MyTest : public testing::SharedServerTest<> {...}`, or with
// SharedServerTest<::testing::TestWithParam<P>> for parameterised suites.
template <typename Base = ::testing::Test>
class SharedServerTest : public Base {
 protected:
  static void SetUpTestSuite() { server_ = TestServer::Start().release(); }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }
  static inline TestServer* server_ = nullptr;
};

// grpc.health.v1.Health/Check of the whole server over `connection`.
inline grpc::Status HealthCheck(const client::Connection& connection,
                                grpc::health::v1::HealthCheckResponse::ServingStatus* status,
                                const std::string& service = "") {
  auto stub = grpc::health::v1::Health::NewStub(connection.channel());
  auto context = connection.NewContext();
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  grpc::health::v1::HealthCheckResponse response;
  grpc::Status s = stub->Check(context.get(), request, &response);
  *status = response.status();
  return s;
}

// The server answers health checks with SERVING.
inline void ExpectServing(const client::Connection& connection) {
  grpc::health::v1::HealthCheckResponse::ServingStatus status{};
  grpc::Status s = HealthCheck(connection, &status);
  EXPECT_TRUE(s.ok()) << s.error_message();
  EXPECT_EQ(status, grpc::health::v1::HealthCheckResponse::SERVING);
}

// Blocks the worker at chosen methods until released (ServerOptions::before_work_for_testing).
class Gate {
 public:
  explicit Gate(std::string method) : method_(std::move(method)) {}
  std::function<void(std::string_view)> Hook() {
    return [this](std::string_view method) {
      if (method != method_) return;
      std::unique_lock<std::mutex> lock(mutex_);
      ++entered_;
      changed_.notify_all();
      changed_.wait(lock, [this] { return open_; });
    };
  }
  bool WaitEntered(int n) {
    std::unique_lock<std::mutex> lock(mutex_);
    return changed_.wait_for(lock, std::chrono::seconds(10), [&] { return entered_ >= n; });
  }
  void Open() {
    std::lock_guard<std::mutex> lock(mutex_);
    open_ = true;
    changed_.notify_all();
  }

 private:
  const std::string method_;
  std::mutex mutex_;
  std::condition_variable changed_;
  int entered_ = 0;
  bool open_ = false;
};

// Polls `condition` until it holds or `timeout` passes.
template <typename F>
bool WaitFor(F condition, std::chrono::milliseconds timeout = std::chrono::milliseconds(5000)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return condition();
}

}  // namespace atom::testing
