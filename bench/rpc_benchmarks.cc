// RPC overheads of atomd, client and server in this process over loopback TCP (server with 2
// workers, like atomd on this machine):
//   BM_RpcStep/unary       one env step per unary Step call (RemoteEnv, stream off)
//   BM_RpcStep/stream      one env step per StepStream round trip (RemoteEnv's default)
//   BM_RpcObserve/exchange one AToM Observe per ObserveStream round trip (RemotePredictor)
//   BM_LocalObserve/exchange the same Observe in-process, for the comparison
//   BM_RpcHealthCheck      baseline: gRPC's own unary round trip (its built-in health service)
//   BM_RpcVectorStep/{unary,stream}/envs:N/threads:T  one VectorEnv batch of N envs stepped
//                          by the server on T threads per round trip (RemoteVectorEnv);
//                          items_per_second counts env-steps, comparable to BM_VectorEnvStep
// ATOM_BENCH_WORKERS=N sets the server's worker count (default 2).
// Steps: a go-to-goal robot; at the end of a round the next round is reset inside the timed
// loop (as BM_EnvStep does). Observes: the observations of exchange round 1 (recorded once
// with a go-to-goal robot) fed in order to a fresh predictor per round (created outside the
// timing), so both Observe benchmarks do identical work per iteration.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <vector>

#include "atom/predictors.h"
#include "clients/cpp/env_client.h"
#include "clients/cpp/predictor_client.h"
#include "bench/vector_actions.h"
#include "clients/cpp/vector_env_client.h"
#include "env/env.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "server/atom_server.h"

namespace {

using atom::Vec2;

struct RpcFixture {
  std::unique_ptr<atom::server::Server> server;
  std::shared_ptr<atom::client::Connection> connection;

  static RpcFixture& Get() {
    static RpcFixture* fixture = [] {
      auto* f = new RpcFixture();
      atom::server::ServerOptions options;
      options.listen = "127.0.0.1:0";
      const char* workers = std::getenv("ATOM_BENCH_WORKERS");  // default 2, as atomd on this machine
      options.workers = workers != nullptr ? std::max(1, std::atoi(workers)) : 2;
      options.log_sink = [](std::string_view) {};
      f->server = *atom::server::Server::Start(options);
      atom::client::ClientOptions client;
      client.address = f->server->address();
      f->connection = *atom::client::Connection::Create(client);
      return f;
    }();
    return *fixture;
  }
};

Vec2 GoToGoal(const atom::env::EnvSpec& spec, const atom::env::Observation& obs) {
  const atom::env::AgentObservation& r = obs.agents[spec.robot];
  const Vec2 d = r.goal - r.position;
  const double n = d.norm();
  return n > 1e-9 ? Vec2(d * (std::min(spec.robot_max_speed, n / spec.dt) / n)) : Vec2::Zero();
}

void BM_RpcStep(benchmark::State& state, bool stream) {
  RpcFixture& f = RpcFixture::Get();
  atom::client::RemoteEnvOptions options;
  options.stream = stream;
  auto env = atom::client::RemoteEnv::Create(f.connection, "exchange", options);
  if (!env.ok()) {
    state.SkipWithError(std::string(env.status().message()).c_str());
    return;
  }
  absl::StatusOr<atom::env::ResetResult> reset = (*env)->Reset(0, {});
  if (!reset.ok()) std::abort();
  atom::env::Observation obs = *reset->observation;
  std::int64_t resets = 0;
  for (auto _ : state) {
    absl::StatusOr<atom::env::StepResult> s = (*env)->Step(GoToGoal((*env)->Spec(), obs));
    if (!s.ok()) {
      state.SkipWithError(std::string(s.status().message()).c_str());
      break;
    }
    obs = *s->observation;
    if (s->terminated || s->truncated) {
      reset = (*env)->Reset(std::nullopt, {});
      if (!reset.ok()) std::abort();
      obs = *reset->observation;
      ++resets;
    }
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["resets"] = benchmark::Counter(static_cast<double>(resets));
}
BENCHMARK_CAPTURE(BM_RpcStep, unary, false)->UseRealTime();

void BM_RpcVectorStep(benchmark::State& state, bool stream) {
  RpcFixture& f = RpcFixture::Get();
  const int n = static_cast<int>(state.range(0));
  atom::v1::CreateVectorEnvRequest request;
  request.set_name("exchange");
  request.set_num_envs(static_cast<std::uint32_t>(n));
  request.set_threads(static_cast<std::uint32_t>(state.range(1)));
  auto vec = atom::client::RemoteVectorEnv::Create(f.connection, request, {.stream = stream});
  if (!vec.ok()) {
    state.SkipWithError(std::string(vec.status().message()).c_str());
    return;
  }
  if (!(*vec)->Reset(0).ok()) std::abort();
  const int robot = static_cast<int>((*vec)->created().spec().robot());
  const double vmax = (*vec)->created().spec().robot_max_speed();
  std::vector<double> actions;
  for (auto _ : state) {
    atom::bench::GoToGoalActions((*vec)->batch(), robot, vmax, &actions);
    absl::StatusOr<const atom::env::VectorBatch*> r = (*vec)->Step(actions);
    if (!r.ok()) {
      state.SkipWithError(std::string(r.status().message()).c_str());
      break;
    }
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK_CAPTURE(BM_RpcVectorStep, unary, false)
    ->ArgNames({"envs", "threads"})
    ->ArgsProduct({{1, 16, 64}, {1, 2}})
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_RpcVectorStep, stream, true)
    ->ArgNames({"envs", "threads"})
    ->ArgsProduct({{1, 16, 64}, {1, 2}})
    ->UseRealTime();

// Baseline: gRPC's own unary loopback round trip (the built-in health service, no code of ours).
void BM_RpcHealthCheck(benchmark::State& state) {
  RpcFixture& f = RpcFixture::Get();
  auto stub = grpc::health::v1::Health::NewStub(f.connection->channel());
  grpc::health::v1::HealthCheckRequest request;
  grpc::health::v1::HealthCheckResponse response;
  for (auto _ : state) {
    auto context = f.connection->NewContext();
    if (!stub->Check(context.get(), request, &response).ok()) {
      state.SkipWithError("health check failed");
      break;
    }
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RpcHealthCheck)->UseRealTime();
BENCHMARK_CAPTURE(BM_RpcStep, stream, true)->UseRealTime();

// The joint observations of one exchange round, and its scene.
struct RecordedRound {
  atom::SceneSpec scene;
  std::vector<atom::JointObservation> observations;
};

const RecordedRound& ExchangeRound() {
  static const RecordedRound* round = [] {
    auto* r = new RecordedRound();
    absl::StatusOr<atom::env::Env> env = atom::env::MakeEnv("exchange");
    r->scene = env->MakeScene(10);
    absl::StatusOr<atom::env::ResetResult> reset = env->Reset(0, {.round = 0});
    atom::env::Observation obs = *reset->observation;
    for (;;) {
      atom::JointObservation joint;
      joint.time = obs.time;
      for (const auto& a : obs.agents) joint.agents.push_back({a.position, a.velocity});
      r->observations.push_back(std::move(joint));
      absl::StatusOr<atom::env::StepResult> s = env->Step(GoToGoal(env->Spec(), obs));
      if (!s.ok()) break;
      obs = *s->observation;
      if (s->terminated || s->truncated) break;
    }
    return r;
  }();
  return *round;
}

// counters: solve_ms = the predictor's own time per Observe (Prediction::wall_time_s);
// server_ms (remote only) = the server's time from receiving the request to the response.
template <typename MakeFn>
void RunObserve(benchmark::State& state, MakeFn make) {
  const RecordedRound& round = ExchangeRound();
  std::unique_ptr<atom::Predictor> predictor;
  size_t k = round.observations.size();
  double solve_s = 0.0, server_s = 0.0;
  for (auto _ : state) {
    if (k == round.observations.size()) {
      state.PauseTiming();
      predictor.reset();
      predictor = make(round.scene);
      if (predictor == nullptr) {
        state.SkipWithError("cannot create the predictor");
        return;
      }
      k = 0;
      state.ResumeTiming();
    }
    absl::StatusOr<atom::Prediction> p = predictor->Observe(round.observations[k++]);
    if (!p.ok()) {
      state.SkipWithError(std::string(p.status().message()).c_str());
      return;
    }
    solve_s += p->wall_time_s;
    if (auto* remote = dynamic_cast<atom::client::RemotePredictor*>(predictor.get())) {
      server_s += remote->last_response().server_time_s();
    }
    benchmark::DoNotOptimize(p);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["round_steps"] = static_cast<double>(round.observations.size());
  const double n = static_cast<double>(std::max<std::int64_t>(1, state.iterations()));
  state.counters["solve_ms"] = 1e3 * solve_s / n;
  if (server_s > 0.0) state.counters["server_ms"] = 1e3 * server_s / n;
}

void BM_LocalObserve(benchmark::State& state) {
  RunObserve(state, [](const atom::SceneSpec& scene) -> std::unique_ptr<atom::Predictor> {
    auto p = atom::MakePredictor("atom", scene);
    return p.ok() ? *std::move(p) : nullptr;
  });
}
BENCHMARK(BM_LocalObserve)->Name("BM_LocalObserve/exchange")->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_RpcObserve(benchmark::State& state) {
  RpcFixture& f = RpcFixture::Get();
  RunObserve(state, [&f](const atom::SceneSpec& scene) -> std::unique_ptr<atom::Predictor> {
    auto p = atom::client::RemotePredictor::Create(f.connection, "atom", scene);
    return p.ok() ? std::unique_ptr<atom::Predictor>(*std::move(p)) : nullptr;
  });
}
BENCHMARK(BM_RpcObserve)->Name("BM_RpcObserve/exchange")->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
