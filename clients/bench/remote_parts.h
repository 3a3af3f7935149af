// atom-bench --server ADDR: a run's environment, predictor and planner behind atomd's three
// services — EnvService (RemoteEnv, stepped over StepStream), PredictorService (one
// RemotePredictor session per run, Observe over ObserveStream) and PlannerService
// (RemotePlanner with the same MPC parameters the in-process run uses). The closed loop itself
// stays in this process, so the metrics are byte-identical to the in-process run with the same
// arguments (tests/clients/closed_loop_client_test.cc, tests/clients/bench_server_test.cc).
// With --human-noise the scenario goes as a message with the noise set (the server's built-in
// copy has none), so noisy runs are byte-identical too.
// atom-bench --predictor-server ADDR2: the predictor is a session at another PredictorService
// (WithRemotePredictor; e.g. clients/python/examples/external_predictor.py), env and planner stay
// where they were (atomd with --server, else in process); its kinds and their traits come from
// that server's ListPredictors (RemotePredictorCatalog).
#pragma once

#include <memory>
#include <string>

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

// `base` builds each run's env and planner (LocalRunParts or RemoteRunParts), asked for the
// predictor "none"; the run's predictor is then a session at `predictors` on the env's scene.
RunPartsFactory WithRemotePredictor(RunPartsFactory base, std::shared_ptr<client::Connection> predictors);

// The kinds `connection`'s ListPredictors offers, with their traits (a server that gives no
// PredictorInfo: every trait false); `source` names the server in messages. Also the check that
// a predictor-only endpoint answers before any run starts.
absl::StatusOr<PredictorCatalog> RemotePredictorCatalog(std::shared_ptr<client::Connection> connection,
                                                        std::string source);

// One cheap call (ListScenarios) so that an unreachable server or a rejected token is reported
// before any run starts.
absl::Status CheckServer(std::shared_ptr<client::Connection> connection);

}  // namespace atom::bench
