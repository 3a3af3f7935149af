// atom-bench --server ADDR: a run's environment, predictor and planner behind atomd's three
// services — EnvService (RemoteEnv, stepped over StepStream), PredictorService (one
// RemotePredictor session per run, Observe over ObserveStream) and PlannerService
// (RemotePlanner with the same MPC parameters the in-process run uses). The closed loop itself
// stays in this process, so the metrics are byte-identical to the in-process run with the same
// arguments (tests/clients/closed_loop_client_test.cc, tests/clients/bench_server_test.cc).
// With --human-noise the scenario goes as a message with the noise set (the server's built-in
// copy has none), so noisy runs are byte-identical too.
#pragma once

#include <memory>

#include "absl/status/status.h"
#include "atom/v1/scenario.pb.h"
#include "clients/bench/experiment.h"
#include "clients/cpp/connection.h"

namespace atom::bench {

// The factory for ExperimentConfig::make_parts; `connection` is shared by all runs.
RunPartsFactory RemoteRunParts(std::shared_ptr<client::Connection> connection);

// SetScriptedHumanNoise (clients/bench/experiment.h) on the message: after the loader's merge of
// a round's entry over the agent's default_behavior, every scripted_path and doorway human has
// noise_std = sigma and every social-force human its own.
void SetScriptedHumanNoise(v1::Scenario& scenario, double sigma);

// One cheap call (ListScenarios) so that an unreachable server or a rejected token is reported
// before any run starts.
absl::Status CheckServer(std::shared_ptr<client::Connection> connection);

}  // namespace atom::bench
