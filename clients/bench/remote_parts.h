// atom-bench --server ADDR: a run's environment, predictor and planner behind atomd's three
// services — EnvService (RemoteEnv, stepped over StepStream), PredictorService (one
// RemotePredictor session per run, Observe over ObserveStream) and PlannerService
// (RemotePlanner with the same MPC parameters the in-process run uses). The closed loop itself
// stays in this process, so the metrics are byte-identical to the in-process run with the same
// arguments (tests/clients/closed_loop_client_test.cc, tests/clients/bench_server_test.cc).
#pragma once

#include <memory>

#include "absl/status/status.h"
#include "clients/bench/experiment.h"
#include "clients/cpp/connection.h"

namespace atom::bench {

// The factory for ExperimentConfig::make_parts; `connection` is shared by all runs.
RunPartsFactory RemoteRunParts(std::shared_ptr<client::Connection> connection);

// One cheap call (ListScenarios) so that an unreachable server or a rejected token is reported
// before any run starts.
absl::Status CheckServer(std::shared_ptr<client::Connection> connection);

}  // namespace atom::bench
