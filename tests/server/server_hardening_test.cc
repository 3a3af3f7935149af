// Regression tests of issue 12's server findings: enum values the .proto does not declare,
// status messages that nghttp2-based clients would drop, the open streams (bounded in number,
// ended at once by a shutdown when idle), rate-limited error lines, and protobuf's own
// diagnostics in the JSON log. The raw-bytes checks (a malformed message inside a stream, the
// grpc-message header as sent) are in clients/python/tests/test_wire.py.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <memory>
#include <string>
#include <vector>

#include <google/protobuf/stubs/logging.h>
#include <google/protobuf/text_format.h>
#include <gtest/gtest.h>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "atom/v1/env.grpc.pb.h"
#include "atom/v1/predictor.grpc.pb.h"
#include "clients/cpp/client_convert.h"
#include "clients/cpp/env_client.h"
#include "env/env.h"
#include "env/scenario_loader.h"
#include "server/service_core.h"
#include "tests/server/test_server.h"

namespace atom {
namespace {

using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using testing::TestServer;

// Sets the first enum field named `name` found depth-first in `message` to `value`.
bool SetFirstEnum(Message* message, const std::string& name, int value) {
  const auto* reflection = message->GetReflection();
  std::vector<const FieldDescriptor*> fields;
  reflection->ListFields(*message, &fields);
  for (const FieldDescriptor* f : fields) {
    if (f->cpp_type() == FieldDescriptor::CPPTYPE_ENUM && f->name() == name && !f->is_repeated()) {
      reflection->SetEnumValue(message, f, value);
      return true;
    }
    if (f->cpp_type() != FieldDescriptor::CPPTYPE_MESSAGE) continue;
    const int n = f->is_repeated() ? reflection->FieldSize(*message, f) : 1;
    for (int i = 0; i < n; ++i) {
      Message* child =
          f->is_repeated() ? reflection->MutableRepeatedMessage(message, f, i) : reflection->MutableMessage(message, f);
      if (SetFirstEnum(child, name, value)) return true;
    }
  }
  return false;
}

// CloseEnv of `env_id`; its response (steps) in *closed if given.
grpc::Status CloseEnv(v1::EnvService::Stub& stub, const client::Connection& connection, const std::string& env_id,
                      v1::CloseEnvResponse* closed = nullptr) {
  v1::CloseEnvRequest request;
  request.set_env_id(env_id);
  v1::CloseEnvResponse response;
  auto context = connection.NewContext();
  const grpc::Status status = stub.CloseEnv(context.get(), request, &response);
  if (closed != nullptr) *closed = response;
  return status;
}

v1::CreateEnvRequest ExchangeMessage() {
  v1::CreateEnvRequest request;
  absl::StatusOr<std::string_view> text = env::BuiltinScenarioText("exchange");
  EXPECT_TRUE(text.ok());
  EXPECT_TRUE(google::protobuf::TextFormat::ParseFromString(std::string(*text), request.mutable_scenario_message()));
  return request;
}

class ServerHardeningTest : public testing::SharedServerTest<> {
 protected:
  std::unique_ptr<v1::EnvService::Stub> Stub() { return v1::EnvService::NewStub(connection_->channel()); }
  std::shared_ptr<client::Connection> connection_ = server_->Connect(absl::Seconds(20));
};

TEST_F(ServerHardeningTest, AnUndeclaredEnumValueIsRefusedNamingTheFieldAndTheValues) {
  for (int side : {99, -1}) {
    v1::CreateEnvRequest request = ExchangeMessage();
    ASSERT_TRUE(SetFirstEnum(&request, "side", side));
    v1::CreateEnvResponse response;
    auto context = connection_->NewContext();
    const grpc::Status s = Stub()->CreateEnv(context.get(), request, &response);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << side;
    EXPECT_TRUE(absl::StrContains(
        s.error_message(), "scripted_path.side: " + std::to_string(side) + " is not a value of atom.v1.DetourSide"))
        << s.error_message();
    EXPECT_TRUE(absl::StrContains(s.error_message(), "DETOUR_SIDE_RIGHT = 2")) << s.error_message();
  }
  v1::CreateEnvRequest valid = ExchangeMessage();
  ASSERT_TRUE(SetFirstEnum(&valid, "side", 2));
  EXPECT_TRUE(server::CheckFieldValues(valid).ok());
}

TEST_F(ServerHardeningTest, StatusMessagesCarryNoLeadingOrTrailingWhitespace) {
  v1::CreateEnvRequest request;
  request.set_scenario_text("agents {");  // protobuf's parser ends its message with "got: "
  v1::CreateEnvResponse response;
  auto context = connection_->NewContext();
  const grpc::Status s = Stub()->CreateEnv(context.get(), request, &response);
  ASSERT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_FALSE(s.error_message().empty());
  EXPECT_EQ(s.error_message(), std::string(absl::StripAsciiWhitespace(s.error_message())));
  EXPECT_EQ(server::StatusMessageForWire(absl::InternalError(" \t\n")), "INTERNAL");
  EXPECT_EQ(server::StatusMessageForWire(absl::NotFoundError("\n env_id: no env 'x'  ")), "env_id: no env 'x'");
}

TEST_F(ServerHardeningTest, ARetriedStepIsAnsweredAgainNotAppliedTwice) {
  auto stub = Stub();
  v1::CreateEnvRequest create;
  create.set_name("exchange");
  v1::CreateEnvResponse created;
  {
    auto context = connection_->NewContext();
    ASSERT_TRUE(stub->CreateEnv(context.get(), create, &created).ok());
  }
  v1::ResetRequest reset;
  reset.set_env_id(created.env_id());
  reset.set_seed(0);
  v1::ResetResponse reset_response;
  {
    auto context = connection_->NewContext();
    ASSERT_TRUE(stub->Reset(context.get(), reset, &reset_response).ok());
  }
  auto step = [&](std::uint32_t expected, double vx, v1::StepResponse* response) {
    v1::StepRequest request;
    request.set_env_id(created.env_id());
    request.add_action(vx);
    request.add_action(0.0);
    request.set_expected_step(expected);
    auto context = connection_->NewContext();
    return stub->Step(context.get(), request, response);
  };
  v1::StepResponse first, retry, second, stale, changed;
  ASSERT_TRUE(step(0, 0.3, &first).ok());
  EXPECT_EQ(first.step(), 1u);
  ASSERT_TRUE(step(0, 0.3, &retry).ok());  // the reply was "lost": the same answer, no step
  EXPECT_EQ(retry.SerializeAsString(), first.SerializeAsString());
  ASSERT_TRUE(step(1, 0.3, &second).ok());
  EXPECT_EQ(second.step(), 2u);
  const grpc::Status skipped = step(0, 0.3, &stale);  // not the last step applied any more
  EXPECT_EQ(skipped.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_TRUE(absl::StrContains(skipped.error_message(), "expects the env at step 0, it is at step 2"))
      << skipped.error_message();
  const grpc::Status other = step(1, -0.3, &changed);  // same step, another action: not a retry
  EXPECT_EQ(other.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  v1::CloseEnvResponse closed;
  ASSERT_TRUE(CloseEnv(*stub, *connection_, created.env_id(), &closed).ok());
  EXPECT_EQ(closed.steps(), 2u);  // the replayed step was not applied
}

TEST_F(ServerHardeningTest, ARetriedCreateEnvReturnsTheSameEnv) {
  auto stub = Stub();
  v1::CreateEnvRequest create;
  create.set_name("corridor");
  create.set_request_id("retry-test-7f1c");
  v1::CreateEnvResponse first, retry, clash;
  const int envs_before = server_->server->stats().envs;
  for (v1::CreateEnvResponse* response : {&first, &retry}) {
    auto context = connection_->NewContext();
    ASSERT_TRUE(stub->CreateEnv(context.get(), create, response).ok());
  }
  EXPECT_EQ(retry.env_id(), first.env_id());
  EXPECT_EQ(server_->server->stats().envs, envs_before + 1);
  create.set_name("exchange");  // the same id for another request
  {
    auto context = connection_->NewContext();
    const grpc::Status s = stub->CreateEnv(context.get(), create, &clash);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::FAILED_PRECONDITION) << s.error_message();
  }
  ASSERT_TRUE(CloseEnv(*stub, *connection_, first.env_id()).ok());
  // Closing the env forgets its id: the id may create a new env now.
  v1::CreateEnvResponse fresh;
  auto context = connection_->NewContext();
  ASSERT_TRUE(stub->CreateEnv(context.get(), create, &fresh).ok());
  EXPECT_NE(fresh.env_id(), first.env_id());
  EXPECT_TRUE(CloseEnv(*stub, *connection_, fresh.env_id()).ok());
}

// Adds `n` small box walls along the top of exchange's map (inside its bounds, off the paths).
void AddBoxWalls(v1::CreateEnvRequest* request, int n) {
  for (int i = 0; i < n; ++i) {
    auto* box = request->mutable_scenario_message()->add_walls()->mutable_box();
    box->mutable_min()->set_x(-1.5 + 0.2 * i);
    box->mutable_min()->set_y(10.6);
    box->mutable_max()->set_x(-1.5 + 0.2 * i + 0.1);
    box->mutable_max()->set_y(10.7);
  }
}

TEST(ServerLimitsTest, ACreateEnvWhoseReplyCannotBeSentCreatesNothing) {
  server::ServerOptions options = testing::TestServerOptions();
  options.max_message_bytes = 4096;
  auto server = TestServer::Start(options);
  auto connection = server->Connect(absl::Seconds(20));
  auto stub = v1::EnvService::NewStub(connection->channel());
  // A box wall is 2 corners in the request and 4 in the reply's scene: some number of them fits
  // in a request but not in its reply.
  bool refused = false;
  for (int walls = 5; walls <= 60 && !refused; walls += 5) {
    v1::CreateEnvRequest create = ExchangeMessage();
    AddBoxWalls(&create, walls);
    ASSERT_LT(create.ByteSizeLong(), 4096u) << walls;
    v1::CreateEnvResponse response;
    auto context = connection->NewContext();
    const grpc::Status s = stub->CreateEnv(context.get(), create, &response);
    if (s.ok()) {
      ASSERT_TRUE(CloseEnv(*stub, *connection, response.env_id()).ok());
      continue;
    }
    ASSERT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << s.error_message();
    ASSERT_TRUE(absl::StrContains(s.error_message(), "no env was created")) << s.error_message();
    refused = true;
  }
  EXPECT_TRUE(refused);
  EXPECT_EQ(server->server->stats().envs, 0);
  EXPECT_EQ(server->server->stats().env_slots, 0);
}

TEST(ServerLimitsTest, HeavyScenariosAreNeverSteppedOnAReactorThread) {
  auto server = TestServer::Start();
  auto connection = server->Connect(absl::Seconds(20));
  auto stub = v1::EnvService::NewStub(connection->channel());
  v1::CreateEnvRequest light = ExchangeMessage();
  v1::CreateEnvRequest heavy = ExchangeMessage();
  AddBoxWalls(&heavy, 60);  // each sub-step tests every body against every wall
  for (v1::CreateEnvRequest* request : {&light, &heavy}) {
    v1::CreateEnvResponse response;
    auto context = connection->NewContext();
    const grpc::Status s = stub->CreateEnv(context.get(), *request, &response);
    ASSERT_TRUE(s.ok()) << s.error_message();
  }
  const auto lines = server->log.Events("env_created");
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_TRUE(lines[0]["inline_steps"].get<bool>());
  EXPECT_FALSE(lines[1]["inline_steps"].get<bool>());
}

// The first Step's reply is lost: the server applies it, but only after the client's deadline
// (the hook delays the work). RemoteEnv retries with the same expected_step and must end up
// exactly where an in-process env is after the same steps, over a stream and over unary calls.
class LostReplyTest : public ::testing::TestWithParam<bool> {};

TEST_P(LostReplyTest, RemoteEnvRetriesAStepWhoseReplyWasLostAndStepsOnce) {
  std::atomic<int> delayed{0};
  server::ServerOptions options = testing::TestServerOptions();
  options.before_work_for_testing = [&delayed](std::string_view method) {
    if (method.find("Step") != std::string_view::npos && delayed.fetch_add(1) == 1) {  // the second step
      std::this_thread::sleep_for(std::chrono::milliseconds(900));
    }
  };
  auto server = TestServer::Start(options);
  auto connection = server->Connect(absl::Milliseconds(400));
  client::RemoteEnvOptions remote_options;
  remote_options.stream = GetParam();
  auto remote = client::RemoteEnv::Create(connection, "exchange", remote_options);
  ASSERT_TRUE(remote.ok()) << remote.status();
  absl::StatusOr<env::Env> local = env::MakeEnv("exchange");
  ASSERT_TRUE(local.ok());
  ASSERT_TRUE((*remote)->Reset(5, {}).ok());
  ASSERT_TRUE(local->Reset(5, {}).ok());
  for (int k = 0; k < 4; ++k) {
    const Vec2 action(0.3, 0.05 * k);
    absl::StatusOr<env::StepResult> r = (*remote)->Step(action);
    ASSERT_TRUE(r.ok()) << k << ": " << r.status();
    absl::StatusOr<env::StepResult> l = local->Step(action);
    ASSERT_TRUE(l.ok());
    EXPECT_EQ(r->observation->step, l->observation->step) << k;
    for (size_t a = 0; a < l->observation->agents.size(); ++a) {
      EXPECT_EQ(r->observation->agents[a].position, l->observation->agents[a].position) << k << " " << a;
    }
  }
  EXPECT_GE(delayed.load(), 5);  // 4 steps + at least one retry
  ASSERT_TRUE((*remote)->Close().ok());
}

INSTANTIATE_TEST_SUITE_P(StreamAndUnary, LostReplyTest, ::testing::Bool());

TEST(ServerLimitsTest, OneClientCannotTakeEveryEnvSlot) {
  server::ServerOptions options = testing::TestServerOptions();
  options.max_envs = 8;
  options.max_envs_per_peer = 2;
  auto server = TestServer::Start(options);
  auto connection = server->Connect(absl::Seconds(20));
  auto stub = v1::EnvService::NewStub(connection->channel());
  v1::CreateEnvRequest create;
  create.set_name("exchange");
  std::vector<std::string> ids;
  for (int i = 0; i < 2; ++i) {
    v1::CreateEnvResponse response;
    auto context = connection->NewContext();
    ASSERT_TRUE(stub->CreateEnv(context.get(), create, &response).ok());
    ids.push_back(response.env_id());
  }
  v1::CreateEnvResponse refused;
  {
    auto context = connection->NewContext();
    const grpc::Status s = stub->CreateEnv(context.get(), create, &refused);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_TRUE(absl::StrContains(s.error_message(), "--max-envs-per-peer")) << s.error_message();
    EXPECT_TRUE(absl::StrContains(s.error_message(), "ipv4:127.0.0.1")) << s.error_message();
  }
  // A vector env of 2 counts 2 against the same quota.
  ASSERT_TRUE(CloseEnv(*stub, *connection, ids[0]).ok());
  v1::CreateVectorEnvRequest vector;
  vector.set_name("exchange");
  vector.set_num_envs(2);
  v1::CreateVectorEnvResponse vector_response;
  {
    auto context = connection->NewContext();
    const grpc::Status s = stub->CreateVectorEnv(context.get(), vector, &vector_response);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << s.error_message();
  }
  v1::CreateEnvResponse again;
  auto context = connection->NewContext();
  EXPECT_TRUE(stub->CreateEnv(context.get(), create, &again).ok());  // the closed env's slot is free
  EXPECT_EQ(server->server->stats().env_slots, 2);
}

TEST(ServerLanesTest, CheapCallsDoNotWaitBehindABusyHeavyLane) {
  testing::Gate gate("EnvService/CreateEnv");
  server::ServerOptions options = testing::TestServerOptions();
  options.workers = 1;
  options.before_work_for_testing = gate.Hook();
  auto server = TestServer::Start(options);
  auto connection = server->Connect(absl::Seconds(20));
  auto stub = v1::EnvService::NewStub(connection->channel());
  std::thread heavy([&] {
    v1::CreateEnvRequest create;
    create.set_name("exchange");
    v1::CreateEnvResponse response;
    auto context = connection->NewContext();
    EXPECT_TRUE(stub->CreateEnv(context.get(), create, &response).ok());
  });
  ASSERT_TRUE(gate.WaitEntered(1));  // the only heavy worker is held
  const auto start = std::chrono::steady_clock::now();
  v1::ListScenariosResponse scenarios;
  auto context = connection->NewContext();
  EXPECT_TRUE(stub->ListScenarios(context.get(), {}, &scenarios).ok());
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
  EXPECT_EQ(scenarios.scenarios_size(), static_cast<int>(env::BuiltinScenarioNames().size()));
  gate.Open();
  heavy.join();
}

TEST(ServerLanesTest, TheQueuedRequestsBytesAreBounded) {
  testing::Gate gate("EnvService/CreateEnv");
  server::ServerOptions options = testing::TestServerOptions();
  options.workers = 1;
  options.max_queue_bytes = 300 << 10;
  options.before_work_for_testing = gate.Hook();
  auto server = TestServer::Start(options);
  auto connection = server->Connect(absl::Seconds(20));
  auto stub = v1::EnvService::NewStub(connection->channel());
  v1::CreateEnvRequest padded;  // a valid scenario of about 200 KB (a long comment)
  absl::StatusOr<std::string_view> text = env::BuiltinScenarioText("exchange");
  ASSERT_TRUE(text.ok());
  padded.set_scenario_text(std::string(*text) + "\n# " + std::string(200 << 10, 'x') + "\n");
  std::vector<std::thread> callers;
  std::atomic<int> ok{0};
  auto create = [&](const v1::CreateEnvRequest& request) {
    v1::CreateEnvResponse response;
    auto context = connection->NewContext();
    const grpc::Status s = stub->CreateEnv(context.get(), request, &response);
    if (s.ok()) ok.fetch_add(1);
    return s;
  };
  v1::CreateEnvRequest small;
  small.set_name("exchange");
  callers.emplace_back([&] { EXPECT_TRUE(create(small).ok()); });
  ASSERT_TRUE(gate.WaitEntered(1));  // the worker is held; what follows waits in the queue
  callers.emplace_back([&] { EXPECT_TRUE(create(padded).ok()); });
  ASSERT_TRUE(testing::WaitFor([&] { return server->server->stats().in_flight == 2; }));
  const grpc::Status refused = create(padded);  // 2 × 200 KB > 300 KB
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(absl::StrContains(refused.error_message(), "--max-queue-mb")) << refused.error_message();
  gate.Open();
  for (std::thread& t : callers) t.join();
  EXPECT_EQ(ok.load(), 2);
  EXPECT_TRUE(create(padded).ok());  // the queue is empty again
}

TEST(ServerLimitsTest, SessionsHaveAPerClientQuotaAndARetriedCreateGetsTheSameSession) {
  server::ServerOptions options = testing::TestServerOptions();
  options.max_sessions_per_peer = 1;
  auto server = TestServer::Start(options);
  auto connection = server->Connect(absl::Seconds(20));
  auto stub = v1::PredictorService::NewStub(connection->channel());
  v1::CreateSessionRequest create;
  create.set_predictor("cv");
  client::SceneToProto(env::MakeEnv("exchange")->MakeScene(10), create.mutable_scene());
  create.set_request_id("session-retry-1");
  v1::CreateSessionResponse first, retry, refused;
  for (v1::CreateSessionResponse* response : {&first, &retry}) {
    auto context = connection->NewContext();
    ASSERT_TRUE(stub->CreateSession(context.get(), create, response).ok());
  }
  EXPECT_EQ(retry.session_id(), first.session_id());  // no second session: the quota of 1 holds
  create.set_request_id("session-other");
  {
    auto context = connection->NewContext();
    const grpc::Status s = stub->CreateSession(context.get(), create, &refused);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_TRUE(absl::StrContains(s.error_message(), "--max-sessions-per-peer")) << s.error_message();
  }
  v1::CloseSessionRequest close;
  close.set_session_id(first.session_id());
  v1::CloseSessionResponse closed;
  {
    auto context = connection->NewContext();
    ASSERT_TRUE(stub->CloseSession(context.get(), close, &closed).ok());
  }
  v1::CreateSessionResponse again;
  auto context = connection->NewContext();
  EXPECT_TRUE(stub->CreateSession(context.get(), create, &again).ok());  // the slot is free again
}

TEST(ServerStreamsTest, StreamsBeyondMaxStreamsAreResourceExhausted) {
  server::ServerOptions options = testing::TestServerOptions();
  options.max_streams = 2;
  auto server = TestServer::Start(options);
  auto connection = server->Connect(absl::Seconds(20));
  auto stub = v1::EnvService::NewStub(connection->channel());
  std::vector<std::unique_ptr<grpc::ClientContext>> contexts;
  std::vector<std::unique_ptr<grpc::ClientReaderWriter<v1::StepRequest, v1::StepResponse>>> streams;
  for (int i = 0; i < 2; ++i) {
    contexts.push_back(connection->NewContext());
    streams.push_back(stub->StepStream(contexts.back().get()));
  }
  // The server opens streams asynchronously: the third must come after both are open there.
  ASSERT_TRUE(testing::WaitFor([&] { return server->server->stats().streams == 2; }));
  ASSERT_TRUE(server->log.Events("rpc_error").empty());
  auto context = connection->NewContext();
  auto third = stub->StepStream(context.get());
  third->WritesDone();
  const grpc::Status s = third->Finish();
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(absl::StrContains(s.error_message(), "--max-streams")) << s.error_message();
  for (auto& stream : streams) {
    stream->WritesDone();
    EXPECT_TRUE(stream->Finish().ok());
  }
  // Closed streams free their places: when gRPC has run their OnDone, which can be just after
  // the client read the status.
  ASSERT_TRUE(testing::WaitFor([&] { return server->server->stats().streams == 0; }));
  auto again_context = connection->NewContext();
  auto again = stub->StepStream(again_context.get());
  again->WritesDone();
  EXPECT_TRUE(again->Finish().ok());
}

TEST(ServerStreamsTest, AShutdownEndsAStreamWithoutRequestsWithinASecondNotAfterTheGrace) {
  auto server = TestServer::Start();
  auto connection = server->Connect(absl::Seconds(20));
  auto stub = v1::EnvService::NewStub(connection->channel());
  auto context = connection->NewContext();
  auto stream = stub->StepStream(context.get());  // open and idle: no request sent
  ASSERT_TRUE(testing::WaitFor([&] { return server->server->stats().streams == 1; }));
  const auto start = std::chrono::steady_clock::now();
  server->server->Shutdown(absl::Seconds(20));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(seconds, 3.0);
  const grpc::Status s = stream->Finish();
  EXPECT_EQ(s.error_code(), grpc::StatusCode::UNAVAILABLE) << s.error_message();
  EXPECT_TRUE(absl::StrContains(s.error_message(), "shutting down")) << s.error_message();
}

TEST(ServerLogTest, RejectedCallsCannotFloodTheLog) {
  server::ServerOptions options = testing::TestServerOptions();
  options.auth_token = "a-token";
  auto server = TestServer::Start(options);
  auto connection = server->Connect(absl::Seconds(20));  // without the token: every call fails
  auto stub = v1::EnvService::NewStub(connection->channel());
  constexpr int kCalls = 400;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < kCalls; ++i) {
    auto context = connection->NewContext();
    v1::ListScenariosResponse response;
    ASSERT_EQ(stub->ListScenarios(context.get(), {}, &response).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const size_t lines = server->log.Events("rpc_error").size();
  // At most kRpcErrorLinesPerSecond in each one-second window the calls spanned.
  EXPECT_LE(lines, static_cast<size_t>(server::kRpcErrorLinesPerSecond) * (static_cast<size_t>(seconds) + 2));
  EXPECT_LT(lines, static_cast<size_t>(kCalls));
  // The count of what was left out arrives with the next line admitted, in a later window.
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  auto context = connection->NewContext();
  v1::ListScenariosResponse response;
  EXPECT_FALSE(stub->ListScenarios(context.get(), {}, &response).ok());
  std::int64_t suppressed = 0;
  for (const auto& line : server->log.Events("rpc_errors_suppressed")) suppressed += line["count"].get<std::int64_t>();
  EXPECT_EQ(suppressed + static_cast<std::int64_t>(server->log.Events("rpc_error").size()), kCalls + 1);
}

TEST(ServerLogTest, ProtobufDiagnosticsGoToTheJsonLog) {
  auto server = TestServer::Start();
  GOOGLE_LOG(ERROR) << "a protobuf diagnostic for the test";
  const auto lines = server->log.Events("protobuf");
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0]["level"], "error");
  EXPECT_EQ(lines[0]["message"], "a protobuf diagnostic for the test");
}

}  // namespace
}  // namespace atom
