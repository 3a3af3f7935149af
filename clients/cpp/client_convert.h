// Client-side conversions between the proto messages and the plain structs of env/ and atom/.
// Plain → proto for requests (every parameter set explicitly, so the server rebuilds exactly
// the caller's configuration), proto → plain for responses (doubles copied bit for bit; shapes
// checked, since a response may come from any implementation of the services).
#pragma once

#include <functional>
#include <string_view>

#include "absl/status/status.h"
#include "atom/planner.h"
#include "atom/predictor.h"
#include "atom/predictors.h"
#include "atom/v1/env.pb.h"
#include "atom/v1/planner.pb.h"
#include "atom/v1/predictor.pb.h"
#include "env/env.h"

namespace atom::client {

// --- shared --------------------------------------------------------------------------------
void ObstaclesToProto(const ObstacleMap& map, v1::Obstacles* proto);
ObstacleMap ObstaclesFromProto(const v1::Obstacles& proto);
void SceneToProto(const SceneSpec& scene, v1::Scene* proto);
SceneSpec SceneFromProto(const v1::Scene& proto);

// --- env -----------------------------------------------------------------------------------
env::EnvSpec EnvSpecFromProto(const v1::EnvSpec& proto);
// Reuses *out's buffers.
void ObservationFromProto(const v1::Observation& proto, env::Observation* out);
void ResetInfoFromProto(const v1::ResetInfo& proto, env::ResetInfo* out);
// `intern` turns a behaviour-model name into a string_view that outlives *out.
void StepInfoFromProto(const v1::StepInfo& proto, const std::function<std::string_view(const std::string&)>& intern,
                       env::StepInfo* out);

// --- predictor -----------------------------------------------------------------------------
// Every field of the config explicitly (the server then uses exactly these values).
void PredictorConfigToProto(const PredictorConfig& config, v1::PredictorConfig* proto);
void JointObservationToProto(const JointObservation& obs, v1::JointObservation* proto);
// InvalidArgument/Internal if the response's shapes do not match the scene.
absl::Status PredictionFromProto(const v1::Prediction& proto, int step, const SceneSpec& scene, Prediction* out);

// --- planner -------------------------------------------------------------------------------
void PlanningProblemToProto(const PlanningProblem& problem, v1::PlanRequest* proto);
void SamplingMpcParamsToProto(const SamplingMpcParams& params, v1::SamplingMpcConfig* proto);
absl::Status PlanFromProto(const v1::PlanResponse& proto, Plan* out);

}  // namespace atom::client
