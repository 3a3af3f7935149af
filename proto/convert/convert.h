// The one conversion between the atom.v1 messages (proto/atom/v1/*.proto) and the value types
// of atom/ and env/, in both directions, used by the server (server/convert.h) and the C++
// client (clients/cpp/client_convert.h). Protobuf and the value types only: no gRPC, no
// simulator, no solver.
//
// The conversions are total and check nothing: every field is copied as it is (doubles bit for
// bit), an absent message field reads as the message's default. Validation is the caller's: the
// server checks a request field by field (server/convert.h) before converting it, the client
// checks the shapes of a response it reads. Where a message cannot say what a value type holds:
// - a count or index that is an unsigned field is sent as max(0, value);
// - an AgentKind other than AGENT_KIND_ROBOT reads as a human (AgentKindFromProto tells the
//   declared kinds apart for a caller that checks);
// - a flattened [K, 2] array (xy, path_xy, trajectory_xy) of odd length drops its last value.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include "atom/planner.h"
#include "atom/predictor.h"
#include "atom/predictors.h"
#include "atom/types.h"
#include "atom/v1/env.pb.h"
#include "atom/v1/planner.pb.h"
#include "atom/v1/predictor.pb.h"
#include "env/env.h"

namespace atom::convert {

// --- shared value types ----------------------------------------------------------------------

void Vec2ToProto(const Vec2& v, v1::Vec2* proto);
Vec2 Vec2FromProto(const v1::Vec2& proto);
v1::AgentKind AgentKindToProto(AgentKind kind);
// The kind, or nullopt for AGENT_KIND_UNSPECIFIED and values the .proto does not declare.
std::optional<AgentKind> AgentKindFromProto(v1::AgentKind kind);
// A flattened [K, 2] array → K points, and back (appended to *xy).
Path2 PathFromXy(const google::protobuf::RepeatedField<double>& xy);
void PathToXy(const Path2& path, google::protobuf::RepeatedField<double>* xy);

void BehaviourParamsToProto(const BehaviourParams& params, v1::BehaviourParams* proto);
void ObstaclesToProto(const ObstacleMap& map, v1::Obstacles* proto);
ObstacleMap ObstaclesFromProto(const v1::Obstacles& proto);
Polygon PolygonFromProto(const v1::Polygon& proto);
// Agent i's goal and radius are sent only where the scene has them (a valid scene has all).
void SceneToProto(const SceneSpec& scene, v1::Scene* proto);
SceneSpec SceneFromProto(const v1::Scene& proto);

// --- EnvService ------------------------------------------------------------------------------

// The fields of EnvSpec that env::EnvSpec holds; the server adds those of the scenario
// (description, agents' start, goal and belief prior, scene, bounds, observation layout).
void EnvSpecToProto(const env::EnvSpec& spec, v1::EnvSpec* proto);
// Absent reward weights keep the library defaults; no action_space shape means kActionSize.
env::EnvSpec EnvSpecFromProto(const v1::EnvSpec& proto);
void ObservationToProto(const env::Observation& observation, v1::Observation* proto);
// Reuses *out's buffers.
void ObservationFromProto(const v1::Observation& proto, env::Observation* out);
void ResetInfoToProto(const env::ResetInfo& info, v1::ResetInfo* proto);
void ResetInfoFromProto(const v1::ResetInfo& proto, env::ResetInfo* out);
void StepInfoToProto(const env::StepInfo& info, v1::StepInfo* proto);
// HumanStatus.model is a string_view: `intern` turns a model name into one that outlives *out.
void StepInfoFromProto(const v1::StepInfo& proto, const std::function<std::string_view(const std::string&)>& intern,
                       env::StepInfo* out);

// --- PredictorService ------------------------------------------------------------------------

// Every field of the config explicitly (a server then uses exactly these values).
void PredictorConfigToProto(const PredictorConfig& config, v1::PredictorConfig* proto);
void JointObservationToProto(const JointObservation& observation, v1::JointObservation* proto);
JointObservation JointObservationFromProto(const v1::JointObservation& proto);
// Trajectory i is agent i (AgentTrajectory.agent = i, its kind from the scene).
void PredictionToProto(const Prediction& prediction, const SceneSpec& scene, v1::Prediction* proto);
// Trajectories in message order; theta_cov is read as l × l for l = theta_mean's size, entries
// the message lacks are 0.
void PredictionFromProto(const v1::Prediction& proto, int step, Prediction* out);

// --- PlannerService --------------------------------------------------------------------------

void PlanningProblemToProto(const PlanningProblem& problem, v1::PlanRequest* proto);
PlanningProblem PlanningProblemFromProto(const v1::PlanRequest& proto);
// Every parameter explicitly.
void SamplingMpcParamsToProto(const SamplingMpcParams& params, v1::SamplingMpcConfig* proto);
void PlanToProto(const Plan& plan, v1::PlanResponse* proto);
void PlanFromProto(const v1::PlanResponse& proto, Plan* out);

}  // namespace atom::convert
