// Client-side conversions: the conversion library (proto/convert/convert.h) for requests and
// responses, plus the shape checks of the responses whose shapes the client relies on (a
// response may come from any implementation of the services).
#pragma once

#include "absl/status/status.h"
#include "proto/convert/convert.h"

namespace atom::client {

// --- shared --------------------------------------------------------------------------------
using convert::ObstaclesFromProto;
using convert::ObstaclesToProto;
using convert::SceneFromProto;
using convert::SceneToProto;

// --- env -----------------------------------------------------------------------------------
using convert::EnvSpecFromProto;
using convert::ObservationFromProto;
using convert::ResetInfoFromProto;
using convert::StepInfoFromProto;

// --- predictor -----------------------------------------------------------------------------
using convert::JointObservationToProto;
using convert::PredictorConfigToProto;
// Internal if the response's shapes do not match the scene: one trajectory per agent, each of
// even length, theta_cov of theta_mean's size squared.
absl::Status PredictionFromProto(const v1::Prediction& proto, int step, const SceneSpec& scene, Prediction* out);

// --- planner -------------------------------------------------------------------------------
using convert::PlanningProblemToProto;
using convert::SamplingMpcParamsToProto;
// Internal if trajectory_xy has an odd length.
absl::Status PlanFromProto(const v1::PlanResponse& proto, Plan* out);

}  // namespace atom::client
