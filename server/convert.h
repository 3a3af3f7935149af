// The server boundary: proto messages (proto/atom/v1/*.proto) ↔ the plain C++ structs of
// env/ and atom/, over the conversion library (proto/convert/convert.h). Requests are validated
// here, field by field, before they are converted and reach the algorithms: errors are
// InvalidArgument("<field path>: <reason>") with the proto field path as the client wrote it
// ("scene.agents[2].goal.x: not finite (nan)"), NotFound for unknown
// names, ResourceExhausted for the server's size limits. Responses are the library's
// conversions (every double copied bit for bit, so a client sees what the in-process library
// computed), with the scenario's fields added to EnvSpec.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "atom/planner.h"
#include "atom/predictor.h"
#include "atom/predictors.h"
#include "atom/v1/env.pb.h"
#include "atom/v1/planner.pb.h"
#include "atom/v1/predictor.pb.h"
#include "env/env.h"
#include "env/render.h"
#include "env/scenario.h"
#include "env/vector_env.h"
#include "proto/convert/convert.h"

namespace atom::server {

// Limits the conversions enforce (from the server's flags).
struct ConvertLimits {
  std::int64_t max_scenario_bytes = 256 << 10;
  int max_predictor_threads = 4;
  int max_label_bytes = 128;
  int max_vector_envs = 256;   // largest num_envs of a vector env
  int max_vector_threads = 2;  // largest CreateVectorEnvRequest.threads
};

// Obstacles of a scene or plan: at most this many corners in total (polygon vertices + 4 per
// segment): the predictor's shortest-path field is quadratic-times-linear in them.
inline constexpr int kMaxObstacleCorners = 256;
inline constexpr int kMaxPolygonVertices = 64;
// Knots of a planner's predicted human path.
inline constexpr int kMaxPathKnots = kMaxHorizon + 1;
// Humans of a planning problem.
inline constexpr int kMaxPlanHumans = 64;

// --- generic -------------------------------------------------------------------------------

// Descriptor-driven checks of every field at any depth, so that no field is forgotten:
// InvalidArgument naming the first float/double that is NaN or ±Inf, or the first enum value
// the .proto does not declare (proto3 enums are open, so e.g. DetourSide 99 parses).
absl::Status CheckFieldValues(const google::protobuf::Message& message);
// InvalidArgument if a free-text label is too long.
absl::Status CheckLabel(std::string_view field, const std::string& label, const ConvertLimits& limits);

// --- vector environments (server/vector_convert.cc) ------------------------------------------

// The scenario oneof of a CreateVectorEnvRequest, as ScenarioFromRequest reads it.
absl::StatusOr<env::ScenarioSpec> ScenarioFromVectorRequest(const v1::CreateVectorEnvRequest& request,
                                                            const ConvertLimits& limits);
// num_envs, autoreset_mode, threads, predictor and horizon, checked against the limits.
absl::StatusOr<env::VectorEnvOptions> VectorEnvOptionsFromProto(const v1::CreateVectorEnvRequest& request,
                                                                const ConvertLimits& limits);
v1::AutoresetMode AutoresetModeToProto(env::AutoresetMode mode);
// Decodes VectorStepRequest.actions (float32 or float64, shape [num_envs, 2], exact size) into
// `out` (resized to 2·num_envs; no allocation once it has that size). Finiteness is checked by
// VectorEnv::Step, which names the env.
absl::Status ActionsFromTensor(const v1::Tensor& tensor, int num_envs, std::vector<double>* out);
// The batch as little-endian Tensors (the final_* fields only in same-step mode).
void VectorBatchToProto(const env::VectorBatch& batch, env::AutoresetMode mode, v1::VectorBatch* proto);
// Upper bound of a VectorBatch message's serialised size (for the message-size limit).
std::int64_t VectorBatchBytes(int num_envs, int observation_size, env::AutoresetMode mode);

// --- shared value types ---------------------------------------------------------------------

// InvalidArgument naming "<field>.polygons[i]…" / "<field>.segments[i]": too many corners,
// a polygon with fewer than 3 or more than kMaxPolygonVertices vertices or not convex CCW, or
// a point that is not finite.
absl::Status CheckObstacles(const v1::Obstacles& proto, std::string_view field);
// CheckObstacles, then the conversion.
absl::StatusOr<ObstacleMap> ObstaclesFromProto(const v1::Obstacles& proto, std::string_view field);
using convert::ObstaclesToProto;

// --- EnvService -----------------------------------------------------------------------------

// The scenario of a CreateEnv request: a built-in name (NotFound otherwise; no file is ever
// read), an inline text (with line:column errors) or an inline message. ResourceExhausted if
// the inline scenario exceeds limits.max_scenario_bytes; InvalidArgument for > kMaxAgents agents.
absl::StatusOr<env::ScenarioSpec> ScenarioFromRequest(const v1::CreateEnvRequest& request, const ConvertLimits& limits);
// convert::EnvSpecToProto plus the scenario's fields: description, the agents' start, goal and
// belief prior, the observation layout, the predictor scene (horizon 10) and the bounds.
void EnvSpecToProto(const env::EnvSpec& spec, const env::ScenarioSpec& scenario, v1::EnvSpec* proto);
// ResetRequest.options and VectorResetRequest.options.
absl::StatusOr<env::ResetOptions> ResetOptionsFromProto(const v1::ResetOptions& proto);
// Exactly 2 finite values.
absl::Status CheckAction(const v1::StepRequest& request);
using convert::ObservationToProto;
using convert::ResetInfoToProto;
using convert::StepInfoToProto;
// Render: RenderOptions.width 0 means this.
inline constexpr int kDefaultRenderWidth = 640;
// The options with the proto's defaults applied (width 0 → 640, unset layers drawn, margin
// 0.5 m); InvalidArgument naming "options.<field>" for sizes outside [0, kMaxRenderSide], a
// negative or non-finite margin, a negative trail_length or an over-long caption.
absl::StatusOr<env::RenderOptions> RenderOptionsFromProto(const v1::RenderOptions& proto);
// An inline prediction's trajectories by agent index: exactly num_agents trajectories, each
// agent index once, xy of shape [K, 2] with K <= kMaxPathKnots, finite values.
absl::StatusOr<std::vector<Path2>> PredictionPathsFromProto(const v1::Prediction& proto, int num_agents,
                                                            std::string_view field = "prediction");

// --- PredictorService -----------------------------------------------------------------------

absl::StatusOr<SceneSpec> SceneFromProto(const v1::Scene& proto, std::string_view field = "scene");
using convert::SceneToProto;
// The library defaults with the request's fields applied; InvalidArgument naming the field.
// With the scene's message, config.atom.priors defaults to its agents' belief_prior fields
// (when any is set and the config gives no priors).
absl::StatusOr<PredictorConfig> PredictorConfigFromProto(const v1::PredictorConfig& proto, const SceneSpec& scene,
                                                         const ConvertLimits& limits,
                                                         const v1::Scene* scene_proto = nullptr);
absl::StatusOr<JointObservation> JointObservationFromProto(const v1::JointObservation& proto, const SceneSpec& scene,
                                                           std::string_view field = "observation");
using convert::PredictionToProto;

// --- PlannerService -------------------------------------------------------------------------

absl::StatusOr<PlanningProblem> PlanningProblemFromProto(const v1::PlanRequest& request);
// The preset's (or the library's) parameters with the request's fields applied.
absl::StatusOr<SamplingMpcParams> PlannerParamsFromProto(const v1::PlanRequest& request);
// Work of one plan: candidates × rollout steps × (humans + obstacle edges), for the budget.
double PlanWork(const PlanningProblem& problem, const SamplingMpcParams& params);
using convert::PlanToProto;

}  // namespace atom::server
