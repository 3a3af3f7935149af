// Vector envs over a real loopback server: byte parity with the in-process VectorEnv (stream
// and unary, both autoreset modes, with a predictor), limits (--max-envs counts sub-envs,
// --max-vector-envs, --max-vector-threads), atomic bad batches, ids, idle reclamation, auth,
// and that the work runs on the worker pool.
#include <cmath>
#include <cstring>
#include <set>
#include <thread>

#include <gtest/gtest.h>

#include "clients/cpp/env_client.h"
#include "clients/cpp/vector_env_client.h"
#include "env/scenario_loader.h"
#include "env/vector_env.h"
#include "tests/server/test_server.h"

namespace atom {
namespace {

using testing::TestServer;

v1::CreateVectorEnvRequest Request(const std::string& scenario, int n, v1::AutoresetMode mode, int threads = 1) {
  v1::CreateVectorEnvRequest r;
  r.set_name(scenario);
  r.set_num_envs(static_cast<std::uint32_t>(n));
  r.set_autoreset_mode(mode);
  r.set_threads(static_cast<std::uint32_t>(threads));
  return r;
}

// Towards the robot's goal, perturbed per env and step.
void Actions(const env::VectorBatch& b, int robot, int t, std::vector<double>* out) {
  out->resize(2 * b.num_envs);
  for (int i = 0; i < b.num_envs; ++i) {
    const float* row = b.observations.data() + i * b.observation_size;
    const int o = env::ObsAgentOffset(robot);
    const double dx = row[o + 4] - row[o + 0], dy = row[o + 5] - row[o + 1];
    const double d = std::max(1e-9, std::hypot(dx, dy));
    (*out)[2 * i] = dx / d + 0.3 * std::sin(0.5 * t + i);
    (*out)[2 * i + 1] = dy / d + 0.3 * std::cos(0.3 * t + 2 * i);
  }
}

template <typename T>
bool SameBytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

void ExpectSameBatch(const env::VectorBatch& local, const env::VectorBatch& remote, bool same_step, int t) {
  EXPECT_TRUE(SameBytes(local.observations, remote.observations)) << "t " << t;
  EXPECT_TRUE(SameBytes(local.rewards, remote.rewards)) << "t " << t;
  EXPECT_EQ(local.terminated, remote.terminated);
  EXPECT_EQ(local.truncated, remote.truncated);
  EXPECT_EQ(local.round, remote.round);
  EXPECT_EQ(local.step, remote.step);
  EXPECT_EQ(local.collisions, remote.collisions);
  EXPECT_EQ(local.reached_goal, remote.reached_goal);
  EXPECT_EQ(local.autoreset, remote.autoreset);
  if (same_step) {
    EXPECT_EQ(local.final_valid, remote.final_valid);
    EXPECT_TRUE(SameBytes(local.final_observations, remote.final_observations)) << "t " << t;
    EXPECT_EQ(local.final_step, remote.final_step);
    EXPECT_EQ(local.final_round, remote.final_round);
  }
}

class VectorParityTest : public testing::SharedServerTest<::testing::TestWithParam<std::tuple<bool, bool>>> {};

TEST_P(VectorParityTest, RemoteBatchesAreByteIdenticalToInProcess) {
  const auto [stream, same_step] = GetParam();
  const int n = 6;
  const v1::AutoresetMode mode = same_step ? v1::AUTORESET_MODE_SAME_STEP : v1::AUTORESET_MODE_NEXT_STEP;
  for (const char* scenario : {"exchange", "corridor"}) {
    v1::CreateVectorEnvRequest request = Request(scenario, n, mode, 2);
    request.set_predictor("cv");
    request.set_prediction_horizon(3);
    auto remote = client::RemoteVectorEnv::Create(server_->Connect(), request, {.stream = stream});
    ASSERT_TRUE(remote.ok()) << remote.status();
    absl::StatusOr<env::ScenarioSpec> spec = env::LoadScenario(scenario);
    env::VectorEnvOptions options;
    options.num_envs = n;
    options.autoreset_mode = same_step ? env::AutoresetMode::kSameStep : env::AutoresetMode::kNextStep;
    options.predictor = "cv";
    options.prediction_horizon = 3;
    absl::StatusOr<env::VectorEnv> local = env::VectorEnv::Create(*spec, options);
    ASSERT_TRUE(local.ok());
    EXPECT_EQ((*remote)->observation_size(), local->observation_size());
    EXPECT_EQ((*remote)->created().prediction_layout().offset(),
              static_cast<std::uint32_t>(local->single_spec().observation_size));
    absl::StatusOr<const env::VectorBatch*> r = (*remote)->Reset(5);
    ASSERT_TRUE(r.ok()) << r.status();
    ASSERT_TRUE(local->Reset(5).ok());
    ExpectSameBatch(local->batch(), **r, same_step, -1);
    std::vector<double> actions;
    int ends = 0;
    for (int t = 0; t < 40; ++t) {
      Actions(local->batch(), local->single_spec().robot, t, &actions);
      r = (*remote)->Step(actions);
      ASSERT_TRUE(r.ok()) << r.status();
      ASSERT_TRUE(local->Step(actions).ok());
      ExpectSameBatch(local->batch(), **r, same_step, t);
      for (int i = 0; i < n; ++i) ends += (**r).autoreset[i];
    }
    EXPECT_GT(ends, 0) << scenario << ": the run should cross an autoreset";
  }
}

INSTANTIATE_TEST_SUITE_P(StreamAndMode, VectorParityTest, ::testing::Combine(::testing::Bool(), ::testing::Bool()));

class VectorServiceTest : public testing::SharedServerTest<> {};

TEST_F(VectorServiceTest, CreateResponseDescribesTheBatch) {
  v1::CreateVectorEnvRequest request = Request("corridor", 3, v1::AUTORESET_MODE_UNSPECIFIED);
  request.set_predictor("cv");
  request.set_prediction_horizon(4);
  auto v = client::RemoteVectorEnv::Create(server_->Connect(), request);
  ASSERT_TRUE(v.ok()) << v.status();
  const v1::CreateVectorEnvResponse& c = (*v)->created();
  EXPECT_EQ(c.num_envs(), 3u);
  EXPECT_EQ(c.autoreset_mode(), v1::AUTORESET_MODE_NEXT_STEP);
  const int base = 3 + 8 * c.spec().agents_size();
  const int humans = c.spec().agents_size() - 1;
  ASSERT_EQ(c.single_observation_space().shape_size(), 1);
  EXPECT_EQ(c.single_observation_space().shape(0), base + 2 * 4 * humans);
  EXPECT_EQ(c.single_observation_space().low_size(), base + 2 * 4 * humans);
  EXPECT_TRUE(std::isinf(c.single_observation_space().high(base)));
  EXPECT_EQ(c.prediction_layout().horizon(), 4u);
  EXPECT_EQ(c.prediction_layout().agents_size(), humans);
  EXPECT_EQ(c.spec().observation_space().shape(0), base);
}

TEST_F(VectorServiceTest, BadBatchesAreRefusedWholeAndNothingMoves) {
  auto connection = server_->Connect();
  auto stub = v1::EnvService::NewStub(connection->channel());
  auto v = client::RemoteVectorEnv::Create(connection, Request("exchange", 4, v1::AUTORESET_MODE_NEXT_STEP),
                                           {.stream = false});
  ASSERT_TRUE(v.ok());
  const std::vector<double> zero(8, 0.0);
  EXPECT_EQ((*v)->Step(zero).status().code(), absl::StatusCode::kFailedPrecondition);
  ASSERT_TRUE((*v)->Reset(0).ok());
  ASSERT_TRUE((*v)->Step(zero).ok());
  auto step = [&](const v1::Tensor& actions) {
    v1::VectorStepRequest request;
    request.set_vector_env_id((*v)->id());
    *request.mutable_actions() = actions;
    v1::VectorStepResponse response;
    auto context = connection->NewContext();
    return stub->VectorStep(context.get(), request, &response);
  };
  v1::Tensor good;
  good.set_dtype(v1::DTYPE_FLOAT32);
  good.add_shape(4);
  good.add_shape(2);
  std::vector<float> values(8, 0.1f);
  good.set_data(values.data(), values.size() * sizeof(float));
  struct Case {
    std::string what;
    v1::Tensor tensor;
    std::string expect;
  };
  std::vector<Case> cases;
  v1::Tensor t = good;
  values[5] = std::nanf("");
  t.set_data(values.data(), values.size() * sizeof(float));
  cases.push_back({"NaN in env 2", t, "env 2"});
  values[5] = 0.1f;
  t = good;
  t.set_dtype(v1::DTYPE_INT32);
  cases.push_back({"dtype", t, "actions.dtype"});
  t = good;
  t.set_shape(0, 3);
  cases.push_back({"shape", t, "actions.shape"});
  t = good;
  t.set_data(values.data(), 7 * sizeof(float));
  cases.push_back({"size", t, "actions.data"});
  t = good;
  t.clear_shape();
  cases.push_back({"no shape", t, "actions.shape"});
  for (const Case& c : cases) {
    grpc::Status s = step(c.tensor);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << c.what;
    EXPECT_NE(s.error_message().find(c.expect), std::string::npos) << c.what << ": " << s.error_message();
  }
  // Nothing advanced: the next good step is step 2 everywhere.
  grpc::Status s = step(good);
  ASSERT_TRUE(s.ok()) << s.error_message();
  absl::StatusOr<const env::VectorBatch*> b = (*v)->Step(zero);
  ASSERT_TRUE(b.ok());
  for (int i = 0; i < 4; ++i) EXPECT_EQ((*b)->step[i], 3);
}

TEST_F(VectorServiceTest, CreateRefusesBadOptionsByName) {
  auto connection = server_->Connect();
  struct Case {
    v1::CreateVectorEnvRequest request;
    absl::StatusCode code;
    std::string field;
  };
  std::vector<Case> cases;
  cases.push_back(
      {Request("exchange", 0, v1::AUTORESET_MODE_NEXT_STEP), absl::StatusCode::kInvalidArgument, "num_envs"});
  cases.push_back({Request("exchange", 257, v1::AUTORESET_MODE_NEXT_STEP), absl::StatusCode::kInvalidArgument,
                   "--max-vector-envs"});
  cases.push_back({Request("exchange", 2, v1::AUTORESET_MODE_NEXT_STEP, 99), absl::StatusCode::kInvalidArgument,
                   "--max-vector-threads"});
  cases.push_back({Request("nowhere", 2, v1::AUTORESET_MODE_NEXT_STEP), absl::StatusCode::kNotFound, "name"});
  cases.push_back({Request("exchange", 2, static_cast<v1::AutoresetMode>(7)), absl::StatusCode::kInvalidArgument,
                   "autoreset_mode"});
  Case unknown{Request("exchange", 2, v1::AUTORESET_MODE_NEXT_STEP), absl::StatusCode::kNotFound, "predictor"};
  unknown.request.set_predictor("oracle");
  unknown.request.set_prediction_horizon(3);
  cases.push_back(unknown);
  Case horizon{Request("exchange", 2, v1::AUTORESET_MODE_NEXT_STEP), absl::StatusCode::kInvalidArgument,
               "prediction_horizon"};
  horizon.request.set_predictor("cv");
  cases.push_back(horizon);
  Case label{Request("exchange", 2, v1::AUTORESET_MODE_NEXT_STEP), absl::StatusCode::kInvalidArgument, "client_label"};
  label.request.set_client_label(std::string(300, 'x'));
  cases.push_back(label);
  for (const Case& c : cases) {
    auto v = client::RemoteVectorEnv::Create(connection, c.request);
    EXPECT_EQ(v.status().code(), c.code) << c.field << ": " << v.status();
    EXPECT_NE(v.status().message().find(c.field), std::string::npos) << v.status();
  }
  EXPECT_EQ(server_->server->stats().env_slots, 0) << "a refused create kept slots";
}

TEST_F(VectorServiceTest, UnknownIdsAreNotFound) {
  auto connection = server_->Connect();
  auto stub = v1::EnvService::NewStub(connection->channel());
  v1::VectorResetRequest reset;
  reset.set_vector_env_id("venv-0000");
  v1::VectorResetResponse response;
  auto context = connection->NewContext();
  EXPECT_EQ(stub->VectorReset(context.get(), reset, &response).error_code(), grpc::StatusCode::NOT_FOUND);
  v1::CloseVectorEnvRequest close;
  v1::CloseVectorEnvResponse closed;
  context = connection->NewContext();
  EXPECT_EQ(stub->CloseVectorEnv(context.get(), close, &closed).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
}

TEST(VectorLimitsTest, SubEnvsCountAgainstMaxEnvs) {
  server::ServerOptions options = testing::TestServerOptions();
  options.max_envs = 10;
  auto server = TestServer::Start(options);
  auto connection = server->Connect();
  auto eight = client::RemoteVectorEnv::Create(connection, Request("exchange", 8, v1::AUTORESET_MODE_NEXT_STEP));
  ASSERT_TRUE(eight.ok()) << eight.status();
  EXPECT_EQ(server->server->stats().env_slots, 8);
  auto three = client::RemoteVectorEnv::Create(connection, Request("exchange", 3, v1::AUTORESET_MODE_NEXT_STEP));
  EXPECT_EQ(three.status().code(), absl::StatusCode::kResourceExhausted) << three.status();
  EXPECT_NE(three.status().message().find("--max-envs"), std::string::npos);
  client::EnvClient envs(connection);
  v1::CreateEnvRequest single;
  single.set_name("exchange");
  EXPECT_TRUE(envs.CreateEnv(single).ok());
  EXPECT_TRUE(envs.CreateEnv(single).ok());
  EXPECT_EQ(envs.CreateEnv(single).status().code(), absl::StatusCode::kResourceExhausted);
  ASSERT_TRUE((*eight)->Close().ok());
  EXPECT_EQ(server->server->stats().env_slots, 2);
  EXPECT_TRUE(client::RemoteVectorEnv::Create(connection, Request("exchange", 8, v1::AUTORESET_MODE_NEXT_STEP)).ok());
}

TEST(VectorLimitsTest, IdleVectorEnvsAreReclaimed) {
  server::ServerOptions options = testing::TestServerOptions();
  options.idle_timeout = absl::Milliseconds(300);
  auto server = TestServer::Start(options);
  auto connection = server->Connect();
  auto v = client::RemoteVectorEnv::Create(connection, Request("exchange", 5, v1::AUTORESET_MODE_NEXT_STEP));
  ASSERT_TRUE(v.ok());
  EXPECT_EQ(server->server->stats().env_slots, 5);
  EXPECT_TRUE(testing::WaitFor([&] { return server->server->stats().env_slots == 0; }));
  EXPECT_EQ((*v)->Reset(0).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(server->log.Events("vector_env_reclaimed").size(), 1u);
}

TEST(VectorLimitsTest, TokenIsRequired) {
  server::ServerOptions options = testing::TestServerOptions();
  options.auth_token = "vector-secret";
  auto server = TestServer::Start(options);
  auto v = client::RemoteVectorEnv::Create(server->Connect(), Request("exchange", 2, v1::AUTORESET_MODE_NEXT_STEP));
  EXPECT_EQ(v.status().code(), absl::StatusCode::kUnauthenticated);
  client::ClientOptions with = server->ClientOptions();
  with.auth_token = "vector-secret";
  auto v2 = client::RemoteVectorEnv::Create(*client::Connection::Create(with),
                                            Request("exchange", 2, v1::AUTORESET_MODE_NEXT_STEP));
  ASSERT_TRUE(v2.ok()) << v2.status();
  EXPECT_TRUE((*v2)->Reset().ok());
}

// Every vector call passes through the worker pool (the hook runs on the worker, never on a
// reactor thread), for unary and streamed steps alike.
TEST(VectorLimitsTest, BatchesRunOnTheWorkerPool) {
  server::ServerOptions options = testing::TestServerOptions();
  std::mutex mutex;
  std::multiset<std::string> methods;
  options.before_work_for_testing = [&](std::string_view method) {
    std::lock_guard<std::mutex> lock(mutex);
    methods.emplace(method);
  };
  auto server = TestServer::Start(options);
  for (bool stream : {false, true}) {
    auto v = client::RemoteVectorEnv::Create(server->Connect(), Request("exchange", 2, v1::AUTORESET_MODE_NEXT_STEP),
                                             {.stream = stream});
    ASSERT_TRUE(v.ok());
    ASSERT_TRUE((*v)->Reset().ok());
    const std::vector<double> zero(4, 0.0);
    for (int t = 0; t < 3; ++t) ASSERT_TRUE((*v)->Step(zero).ok());
  }
  std::lock_guard<std::mutex> lock(mutex);
  EXPECT_EQ(methods.count("EnvService/CreateVectorEnv"), 2u);
  EXPECT_EQ(methods.count("EnvService/VectorReset"), 2u);
  EXPECT_EQ(methods.count("EnvService/VectorStep"), 3u);
  EXPECT_EQ(methods.count("EnvService/VectorStepStream"), 3u);
}

}  // namespace
}  // namespace atom
