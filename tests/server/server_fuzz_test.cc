// Mutation fuzzing of every request type over a real loopback server: valid requests (a live
// env, a live vector env, a live session, a real planning problem) get one to three random mutations anywhere in
// their message tree — edge-case numbers (NaN, ±Inf, ±1e308, -0, huge counts), enum values out
// of range, strings that name nothing, repeated fields grown or shrunk — and are sent. Every
// answer must be OK or a client-error status (never INTERNAL, UNKNOWN, a dropped connection or a
// hang), and afterwards the server must still be healthy and run a normal episode and Observe.
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "clients/cpp/client_convert.h"
#include "clients/cpp/env_client.h"
#include "clients/cpp/planner_client.h"
#include "clients/cpp/predictor_client.h"
#include "env/env.h"
#include "env/scenario_loader.h"
#include "tests/server/test_server.h"

namespace atom {
namespace {

using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using google::protobuf::Reflection;
using Rng = std::mt19937_64;

// Defaults for ./run test; ATOM_FUZZ_SEED and ATOM_FUZZ_ITERATIONS explore further.
std::uint64_t EnvOr(const char* name, std::uint64_t fallback) {
  const char* value = std::getenv(name);
  return value != nullptr && *value != '\0' ? std::strtoull(value, nullptr, 10) : fallback;
}

double RandomDouble(Rng& rng) {
  static const double kEdges[] = {0.0,
                                  -0.0,
                                  1.0,
                                  -1.0,
                                  0.25,
                                  1e-12,
                                  1e12,
                                  1e308,
                                  -1e308,
                                  std::numeric_limits<double>::quiet_NaN(),
                                  std::numeric_limits<double>::infinity(),
                                  -std::numeric_limits<double>::infinity(),
                                  std::numeric_limits<double>::denorm_min()};
  if (rng() % 3 == 0) return std::uniform_real_distribution<double>(-20.0, 20.0)(rng);
  return kEdges[rng() % std::size(kEdges)];
}

std::int64_t RandomInt(Rng& rng) {
  static const std::int64_t kEdges[] = {0,
                                        1,
                                        2,
                                        3,
                                        7,
                                        16,
                                        100,
                                        1000,
                                        1 << 20,
                                        -1,
                                        -100,
                                        std::numeric_limits<std::int32_t>::max(),
                                        std::numeric_limits<std::int64_t>::max()};
  return kEdges[rng() % std::size(kEdges)];
}

std::string RandomString(Rng& rng) {
  static const std::string kEdges[] = {"",
                                       "x",
                                       "atom",
                                       "cv",
                                       "sf",
                                       "game_static",
                                       "exchange",
                                       "doorway",
                                       "0123456789abcdef0123456789abcdef",
                                       std::string(300, 'a'),
                                       "agents { name: \"h\" }",
                                       "\n\t:{}"};
  return kEdges[rng() % std::size(kEdges)];
}

void SetScalar(Message* m, const FieldDescriptor* f, int index, Rng& rng) {
  const Reflection* r = m->GetReflection();
  const bool add = index < 0;
  switch (f->cpp_type()) {
    case FieldDescriptor::CPPTYPE_DOUBLE: {
      const double v = RandomDouble(rng);
      add ? r->AddDouble(m, f, v) : f->is_repeated() ? r->SetRepeatedDouble(m, f, index, v) : r->SetDouble(m, f, v);
      break;
    }
    case FieldDescriptor::CPPTYPE_FLOAT: {
      const float v = static_cast<float>(RandomDouble(rng));
      add ? r->AddFloat(m, f, v) : f->is_repeated() ? r->SetRepeatedFloat(m, f, index, v) : r->SetFloat(m, f, v);
      break;
    }
    case FieldDescriptor::CPPTYPE_INT32: {
      const auto v = static_cast<std::int32_t>(RandomInt(rng));
      add ? r->AddInt32(m, f, v) : f->is_repeated() ? r->SetRepeatedInt32(m, f, index, v) : r->SetInt32(m, f, v);
      break;
    }
    case FieldDescriptor::CPPTYPE_INT64: {
      const std::int64_t v = RandomInt(rng);
      add ? r->AddInt64(m, f, v) : f->is_repeated() ? r->SetRepeatedInt64(m, f, index, v) : r->SetInt64(m, f, v);
      break;
    }
    case FieldDescriptor::CPPTYPE_UINT32: {
      const auto v = static_cast<std::uint32_t>(RandomInt(rng));
      add ? r->AddUInt32(m, f, v) : f->is_repeated() ? r->SetRepeatedUInt32(m, f, index, v) : r->SetUInt32(m, f, v);
      break;
    }
    case FieldDescriptor::CPPTYPE_UINT64: {
      const auto v = static_cast<std::uint64_t>(RandomInt(rng));
      add ? r->AddUInt64(m, f, v) : f->is_repeated() ? r->SetRepeatedUInt64(m, f, index, v) : r->SetUInt64(m, f, v);
      break;
    }
    case FieldDescriptor::CPPTYPE_BOOL: {
      const bool v = rng() % 2 == 0;
      add ? r->AddBool(m, f, v) : f->is_repeated() ? r->SetRepeatedBool(m, f, index, v) : r->SetBool(m, f, v);
      break;
    }
    case FieldDescriptor::CPPTYPE_ENUM: {
      // Open (proto3) enums carry unknown numbers through: the server must reject them.
      const int v = rng() % 2 == 0 ? f->enum_type()->value(rng() % f->enum_type()->value_count())->number()
                                   : static_cast<int>(RandomInt(rng) % 1000);
      add                ? r->AddEnumValue(m, f, v)
      : f->is_repeated() ? r->SetRepeatedEnumValue(m, f, index, v)
                         : r->SetEnumValue(m, f, v);
      break;
    }
    case FieldDescriptor::CPPTYPE_STRING: {
      const std::string v = RandomString(rng);
      add ? r->AddString(m, f, v) : f->is_repeated() ? r->SetRepeatedString(m, f, index, v) : r->SetString(m, f, v);
      break;
    }
    case FieldDescriptor::CPPTYPE_MESSAGE:
      break;
  }
}

// One random change somewhere below `m`.
void Mutate(Message* m, Rng& rng, int depth = 0) {
  const google::protobuf::Descriptor* d = m->GetDescriptor();
  if (d->field_count() == 0) return;
  const FieldDescriptor* f = d->field(static_cast<int>(rng() % d->field_count()));
  const Reflection* r = m->GetReflection();
  const bool message = f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE;
  if (f->is_repeated()) {
    const int n = r->FieldSize(*m, f);
    const int action = static_cast<int>(rng() % 4);
    if (action == 0 && n > 0) {
      r->RemoveLast(m, f);
    } else if (action == 1 && n > 0 && n < 64) {  // duplicate an element: a valid-looking extra entry
      if (message) {
        r->AddMessage(m, f)->CopyFrom(r->GetRepeatedMessage(*m, f, static_cast<int>(rng() % n)));
      } else {
        SetScalar(m, f, -1, rng);
      }
    } else if (message) {
      Message* sub = n == 0 ? r->AddMessage(m, f) : r->MutableRepeatedMessage(m, f, static_cast<int>(rng() % n));
      if (depth < 6) Mutate(sub, rng, depth + 1);
    } else {
      SetScalar(m, f, n == 0 ? -1 : static_cast<int>(rng() % n), rng);
    }
    return;
  }
  if (message) {
    if (depth < 6) Mutate(r->MutableMessage(m, f), rng, depth + 1);
    return;
  }
  SetScalar(m, f, 0, rng);
}

// The joint state of an env observation, as a predictor observes it.
v1::JointObservation JointStateOf(const v1::Observation& proto) {
  env::Observation obs;
  client::ObservationFromProto(proto, &obs);
  JointObservation joint;
  joint.time = obs.time;
  for (const env::AgentObservation& a : obs.agents) joint.agents.push_back({a.position, a.velocity});
  v1::JointObservation out;
  client::JointObservationToProto(joint, &out);
  return out;
}

// The request after one to three mutations; `sent` keeps it for the failure message.
template <typename Request>
Request Mutated(Request request, Rng& rng, std::string* sent) {
  const int mutations = 1 + static_cast<int>(rng() % 3);
  for (int i = 0; i < mutations; ++i) Mutate(&request, rng);
  *sent = request.ShortDebugString().substr(0, 4000);
  return request;
}

bool IsClientError(absl::StatusCode code) {
  switch (code) {
    case absl::StatusCode::kOk:
    case absl::StatusCode::kInvalidArgument:
    case absl::StatusCode::kNotFound:
    case absl::StatusCode::kFailedPrecondition:
    case absl::StatusCode::kResourceExhausted:
    case absl::StatusCode::kOutOfRange:
      return true;
    default:
      return false;
  }
}

class ServerFuzzTest : public testing::SharedServerTest<> {
 protected:
  static void SetUpTestSuite() {
    server::ServerOptions options = testing::TestServerOptions();
    options.max_observe_seconds = 0.5;  // a mutated solver budget must not stall the test
    options.max_envs = 64;
    options.max_sessions = 64;
    server_ = testing::TestServer::Start(options).release();
  }
};

TEST_F(ServerFuzzTest, MutatedRequestsGetClientErrorsAndTheServerKeepsServing) {
  std::shared_ptr<client::Connection> connection = server_->Connect(absl::Seconds(20));
  client::EnvClient envs(connection);
  client::PredictorClient predictors(connection);
  client::PlannerClient planner(connection);

  // The valid templates.
  v1::CreateEnvRequest create_env;
  create_env.set_name("doorway");
  absl::StatusOr<v1::CreateEnvResponse> env = envs.CreateEnv(create_env);
  ASSERT_TRUE(env.ok()) << env.status();
  v1::ResetRequest reset;
  reset.set_env_id(env->env_id());
  ASSERT_TRUE(envs.Reset(reset).ok());
  v1::StepRequest step;
  step.set_env_id(env->env_id());
  step.add_action(0.3);
  step.add_action(0.0);
  v1::RenderRequest render;
  render.set_env_id(env->env_id());
  render.mutable_options()->set_width(64);
  v1::CreateEnvRequest create_inline;
  create_inline.set_scenario_text(std::string(*env::BuiltinScenarioText("exchange")));

  v1::CreateSessionRequest create_session;
  create_session.set_predictor("atom");
  *create_session.mutable_scene() = env->spec().scene();
  absl::StatusOr<v1::CreateSessionResponse> session = predictors.CreateSession(create_session);
  ASSERT_TRUE(session.ok()) << session.status();
  v1::StepResponse stepped;
  ASSERT_TRUE(envs.Step(step, &stepped).ok());
  v1::ObserveRequest observe;
  observe.set_session_id(session->session_id());
  *observe.mutable_observation() = JointStateOf(stepped.observation());
  v1::ObserveResponse observed;
  ASSERT_TRUE(predictors.Observe(observe, &observed).ok());
  render.set_session_id(session->session_id());

  auto env_stub = v1::EnvService::NewStub(connection->channel());
  v1::CreateVectorEnvRequest create_vector;
  create_vector.set_name("exchange");
  create_vector.set_num_envs(3);
  create_vector.set_autoreset_mode(v1::AUTORESET_MODE_SAME_STEP);
  v1::CreateVectorEnvResponse vector;
  {
    auto context = connection->NewContext();
    ASSERT_TRUE(env_stub->CreateVectorEnv(context.get(), create_vector, &vector).ok());
  }
  v1::VectorResetRequest vector_reset;
  vector_reset.set_vector_env_id(vector.vector_env_id());
  v1::VectorStepRequest vector_step;
  vector_step.set_vector_env_id(vector.vector_env_id());
  vector_step.mutable_actions()->set_dtype(v1::DTYPE_FLOAT64);
  vector_step.mutable_actions()->add_shape(3);
  vector_step.mutable_actions()->add_shape(2);
  const std::vector<double> vector_actions = {-0.5, 0.0, -0.5, 0.1, -0.5, -0.1};
  vector_step.mutable_actions()->set_data(vector_actions.data(), vector_actions.size() * sizeof(double));
  auto vector_call = [&](auto method, const auto& request, auto* response) {
    auto context = connection->NewContext();
    return connection->ToStatus(((*env_stub).*method)(context.get(), request, response), "EnvService");
  };
  {
    v1::VectorResetResponse response;
    ASSERT_TRUE(vector_call(&v1::EnvService::Stub::VectorReset, vector_reset, &response).ok());
  }

  PlanningProblem problem;
  problem.robot.position = Vec2(10.0, 5.8);
  problem.goal = Vec2(0.0, 5.8);
  problem.max_speed = 1.0;
  problem.dt = 1.0;
  problem.humans.push_back({{Vec2(0, 6), Vec2(1, 6)}, 0.25, 0});
  v1::PlanRequest plan;
  client::PlanningProblemToProto(problem, &plan);

  const std::uint64_t seed = EnvOr("ATOM_FUZZ_SEED", 20261213);
  const int iterations = static_cast<int>(EnvOr("ATOM_FUZZ_ITERATIONS", 3000));
  Rng rng(seed);
  int ok = 0;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < iterations; ++i) {
    absl::Status status;
    std::string what, sent;
    switch (rng() % 11) {
      case 0: {
        what = "CreateEnv";
        absl::StatusOr<v1::CreateEnvResponse> r =
            envs.CreateEnv(Mutated(rng() % 2 ? create_env : create_inline, rng, &sent));
        status = r.status();
        if (r.ok()) {
          EXPECT_TRUE(envs.CloseEnv(r->env_id()).ok());
        }
        break;
      }
      case 1:
        what = "Reset";
        status = envs.Reset(Mutated(reset, rng, &sent)).status();
        break;
      case 2:
      case 3: {
        what = "Step";
        v1::StepResponse response;
        status = envs.Step(Mutated(step, rng, &sent), &response);
        if (status.code() == absl::StatusCode::kFailedPrecondition) (void)envs.Reset(reset);  // episode over
        break;
      }
      case 4:
        what = "Render";
        status = envs.Render(Mutated(render, rng, &sent)).status();
        break;
      case 5: {
        what = "CreateSession";
        absl::StatusOr<v1::CreateSessionResponse> r = predictors.CreateSession(Mutated(create_session, rng, &sent));
        status = r.status();
        if (r.ok()) {
          EXPECT_TRUE(predictors.CloseSession(r->session_id()).ok());
        }
        break;
      }
      case 6: {
        what = "Observe";
        v1::ObserveResponse response;
        status = predictors.Observe(Mutated(observe, rng, &sent), &response);
        break;
      }
      case 8: {
        what = "CreateVectorEnv";
        v1::CreateVectorEnvResponse response;
        status = vector_call(&v1::EnvService::Stub::CreateVectorEnv, Mutated(create_vector, rng, &sent), &response);
        if (status.ok()) {
          v1::CloseVectorEnvRequest close;
          close.set_vector_env_id(response.vector_env_id());
          v1::CloseVectorEnvResponse closed;
          EXPECT_TRUE(vector_call(&v1::EnvService::Stub::CloseVectorEnv, close, &closed).ok());
        }
        break;
      }
      case 9: {
        what = "VectorReset";
        v1::VectorResetResponse response;
        status = vector_call(&v1::EnvService::Stub::VectorReset, Mutated(vector_reset, rng, &sent), &response);
        break;
      }
      case 10: {
        what = "VectorStep";
        v1::VectorStepResponse response;
        status = vector_call(&v1::EnvService::Stub::VectorStep, Mutated(vector_step, rng, &sent), &response);
        break;
      }
      default: {
        what = "Plan";
        v1::PlanResponse response;
        status = planner.Call(Mutated(plan, rng, &sent), &response);
        break;
      }
    }
    ok += status.ok() ? 1 : 0;
    ASSERT_TRUE(IsClientError(status.code()))
        << "seed " << seed << ", iteration " << i << ", " << what << ": " << status << "\nrequest: " << sent;
    if (!status.ok()) {
      EXPECT_FALSE(status.message().empty()) << what;
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::cout << iterations << " mutated requests (seed " << seed << "), " << ok << " accepted, in " << seconds << " s\n";
  EXPECT_GT(ok, iterations / 20);  // the mutations are near-valid: some must still pass
  EXPECT_LT(ok, iterations);       // ...and some must be refused

  // Still healthy, and the untouched env and session still work.
  testing::ExpectServing(*connection);
  ASSERT_TRUE(envs.Reset(reset).ok());
  v1::StepResponse response;
  EXPECT_TRUE(envs.Step(step, &response).ok());
  *observe.mutable_observation() = JointStateOf(response.observation());
  EXPECT_TRUE(predictors.Observe(observe, &observed).ok());
}

}  // namespace
}  // namespace atom
