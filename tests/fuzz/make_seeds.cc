// Writes the seed corpus of the fuzz targets: tests/fuzz/corpus/scenario/ (each built-in
// scenario as text and as a serialised atom.v1.Scenario) and tests/fuzz/corpus/requests/
// (one valid request of each type, prefixed with its type byte as fuzz_requests.cc reads it).
// The files are committed; rerun after a proto change with
//   cmake --build --preset asan-ci --target fuzz_make_seeds && build/asan-ci/tests/fuzz_make_seeds tests/fuzz/corpus
#include <cstdio>
#include <fstream>
#include <filesystem>
#include <string>
#include <vector>

#include "atom/v1/env.pb.h"
#include "atom/v1/planner.pb.h"
#include "atom/v1/predictor.pb.h"
#include "atom/v1/scenario.pb.h"
#include "clients/cpp/client_convert.h"
#include "env/env.h"
#include "env/scenario_loader.h"
#include "google/protobuf/text_format.h"
#include "server/convert.h"
#include "tests/fuzz/request_types.h"

namespace {

namespace fs = std::filesystem;
using namespace atom;
using namespace atom::fuzz;

void Write(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
  if (!out) {
    std::fprintf(stderr, "make_seeds: cannot write %s\n", path.c_str());
    std::exit(1);
  }
}

void Request(const fs::path& dir, const std::string& name, std::uint8_t type, const google::protobuf::Message& m) {
  std::string bytes(1, static_cast<char>(type));
  bytes += m.SerializeAsString();
  Write(dir / name, bytes);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_make_seeds CORPUS_DIR\n");
    return 2;
  }
  const fs::path root = argv[1];
  const fs::path scenarios = root / "scenario", requests = root / "requests";
  fs::create_directories(scenarios);
  fs::create_directories(requests);

  for (const std::string& name : env::BuiltinScenarioNames()) {
    const std::string text(*env::BuiltinScenarioText(name));
    Write(scenarios / (name + ".textproto"), text);
    v1::Scenario proto;
    if (!google::protobuf::TextFormat::ParseFromString(text, &proto)) return 1;
    Write(scenarios / (name + ".binpb"), proto.SerializeAsString());
  }

  absl::StatusOr<env::Env> env = env::MakeEnv("exchange");
  if (!env.ok() || !env->Reset(std::uint64_t{0}).ok()) return 1;
  const std::string id = "env-0123456789abcdef";

  Request(requests, "list_scenarios", kListScenarios, v1::ListScenariosRequest());
  v1::CreateEnvRequest create;
  create.set_name("doorway");
  create.set_seed(7);
  create.set_client_label("fuzz");
  Request(requests, "create_env_name", kCreateEnv, create);
  create.set_scenario_text(std::string(*env::BuiltinScenarioText("exchange")));
  Request(requests, "create_env_text", kCreateEnv, create);
  google::protobuf::TextFormat::ParseFromString(std::string(*env::BuiltinScenarioText("corridor")),
                                                create.mutable_scenario_message());
  Request(requests, "create_env_message", kCreateEnv, create);

  v1::ResetRequest reset;
  reset.set_env_id(id);
  reset.set_seed(3);
  reset.mutable_options()->set_round(1);
  Request(requests, "reset", kReset, reset);
  v1::StepRequest step;
  step.set_env_id(id);
  step.add_action(0.3);
  step.add_action(-0.1);
  Request(requests, "step", kStep, step);
  v1::CloseEnvRequest close;
  close.set_env_id(id);
  Request(requests, "close_env", kCloseEnv, close);

  v1::RenderRequest render;
  render.set_env_id(id);
  render.mutable_options()->set_width(64);
  render.set_include_rgb(true);
  {
    v1::Prediction* prediction = render.mutable_prediction();
    for (int i = 0; i < static_cast<int>(env->Spec().agents.size()); ++i) {
      v1::AgentTrajectory* t = prediction->add_trajectories();
      t->set_agent(static_cast<std::uint32_t>(i));
      for (double v : {0.0, 1.0, 0.5, 1.0}) t->add_xy(v);
    }
  }
  Request(requests, "render", kRender, render);

  v1::CreateVectorEnvRequest create_vector;
  create_vector.set_name("exchange");
  create_vector.set_num_envs(3);
  create_vector.set_autoreset_mode(v1::AUTORESET_MODE_SAME_STEP);
  create_vector.set_threads(1);
  Request(requests, "create_vector_env", kCreateVectorEnv, create_vector);
  v1::VectorResetRequest vector_reset;
  vector_reset.set_vector_env_id("venv-0123456789abcdef");
  vector_reset.set_seed(1);
  Request(requests, "vector_reset", kVectorReset, vector_reset);
  v1::VectorStepRequest vector_step;
  vector_step.set_vector_env_id("venv-0123456789abcdef");
  vector_step.mutable_actions()->set_dtype(v1::DTYPE_FLOAT64);
  vector_step.mutable_actions()->add_shape(4);
  vector_step.mutable_actions()->add_shape(2);
  const std::vector<double> actions = {-0.5, 0.0, -0.5, 0.1, -0.5, -0.1, 0.2, 0.2};
  vector_step.mutable_actions()->set_data(actions.data(), actions.size() * sizeof(double));
  Request(requests, "vector_step", kVectorStep, vector_step);
  v1::CloseVectorEnvRequest close_vector;
  close_vector.set_vector_env_id("venv-0123456789abcdef");
  Request(requests, "close_vector_env", kCloseVectorEnv, close_vector);

  Request(requests, "list_predictors", kListPredictors, v1::ListPredictorsRequest());
  v1::CreateSessionRequest session;
  session.set_predictor("atom");
  server::SceneToProto(env->MakeScene(10), session.mutable_scene());
  session.set_client_label("fuzz");
  Request(requests, "create_session", kCreateSession, session);
  v1::ObserveRequest observe;
  observe.set_session_id("sess-0123456789abcdef");
  {
    JointObservation joint;
    joint.time = env->observation().time;
    for (const env::AgentObservation& a : env->observation().agents) joint.agents.push_back({a.position, a.velocity});
    client::JointObservationToProto(joint, observe.mutable_observation());
  }
  Request(requests, "observe", kObserve, observe);
  v1::CloseSessionRequest close_session;
  close_session.set_session_id("sess-0123456789abcdef");
  Request(requests, "close_session", kCloseSession, close_session);

  PlanningProblem problem;
  problem.robot.position = Vec2(10.0, 5.8);
  problem.goal = Vec2(0.0, 5.8);
  problem.max_speed = 1.0;
  problem.dt = 1.0;
  problem.humans.push_back({{Vec2(0, 6), Vec2(1, 6)}, 0.25, 0});
  v1::PlanRequest plan;
  client::PlanningProblemToProto(problem, &plan);
  Request(requests, "plan", kPlan, plan);
  return 0;
}
