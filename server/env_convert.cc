// EnvService request checks and conversions: CreateEnv's scenario, the spec's scenario fields,
// reset options, actions, Render's options and inline prediction (observations and step
// information are the library's, proto/convert/env.cc).
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "env/scenario_loader.h"
#include "server/convert.h"

namespace atom::server {

absl::StatusOr<env::ScenarioSpec> ScenarioFromRequest(const v1::CreateEnvRequest& request,
                                                      const ConvertLimits& limits) {
  absl::StatusOr<env::ScenarioSpec> spec;
  std::string field;
  switch (request.scenario_case()) {
    case v1::CreateEnvRequest::kName: {
      field = "name";
      const std::vector<std::string> names = env::BuiltinScenarioNames();
      if (std::find(names.begin(), names.end(), request.name()) == names.end()) {
        std::string shown = request.name().substr(0, 80);
        for (char& c : shown) {
          if (c < 0x20 || c >= 0x7f) c = '?';
        }
        return absl::NotFoundError(absl::StrCat("name: no built-in scenario '", shown,
                                                "' (available: ", absl::StrJoin(names, ", "),
                                                "; send scenario_text or scenario_message for others)"));
      }
      spec = env::LoadScenario(request.name());
      break;
    }
    case v1::CreateEnvRequest::kScenarioText: {
      field = "scenario_text";
      const auto size = static_cast<std::int64_t>(request.scenario_text().size());
      if (size > limits.max_scenario_bytes) {
        return absl::ResourceExhaustedError(absl::StrCat("scenario_text: ", size, " bytes, the server's limit is ",
                                                         limits.max_scenario_bytes, " (--max-scenario-bytes)"));
      }
      spec = env::ParseScenarioText(request.scenario_text(), "scenario_text");
      break;
    }
    case v1::CreateEnvRequest::kScenarioMessage: {
      field = "scenario_message";
      const auto size = static_cast<std::int64_t>(request.scenario_message().ByteSizeLong());
      if (size > limits.max_scenario_bytes) {
        return absl::ResourceExhaustedError(absl::StrCat("scenario_message: ", size, " bytes, the server's limit is ",
                                                         limits.max_scenario_bytes, " (--max-scenario-bytes)"));
      }
      spec = env::ScenarioFromProto(request.scenario_message(), "scenario_message");
      break;
    }
    case v1::CreateEnvRequest::SCENARIO_NOT_SET:
      return absl::InvalidArgumentError("scenario: set one of name, scenario_text or scenario_message");
  }
  if (!spec.ok()) {
    // The loader's messages already start with the source ("scenario_text:3:7: …").
    if (spec.status().code() == absl::StatusCode::kNotFound) {
      return absl::InvalidArgumentError(spec.status().message());
    }
    return spec.status();
  }
  if (spec->num_agents() > kMaxAgents) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ".agents: ", spec->num_agents(), " agents, at most ", kMaxAgents));
  }
  return spec;
}

void EnvSpecToProto(const env::EnvSpec& spec, const env::ScenarioSpec& scenario, v1::EnvSpec* proto) {
  convert::EnvSpecToProto(spec, proto);
  proto->set_description(scenario.description);
  for (int i = 0; i < proto->agents_size() && i < static_cast<int>(scenario.agents.size()); ++i) {
    const env::AgentSpec& s = scenario.agents[i];
    v1::AgentInfo* out = proto->mutable_agents(i);
    convert::Vec2ToProto(s.start, out->mutable_start());
    convert::Vec2ToProto(s.goal, out->mutable_goal());
    if (s.belief_prior.has_value()) {
      out->mutable_belief_prior()->set_v_max(s.belief_prior->v_max);
      out->mutable_belief_prior()->set_preferred_distance(s.belief_prior->preferred_distance);
    }
  }
  v1::ObservationLayout* layout = proto->mutable_observation_layout();
  layout->set_header_size(env::kObsHeaderSize);
  layout->set_agent_stride(env::kObsPerAgent);
  for (const char* f : {"round", "step", "time"}) layout->add_header_fields(f);
  for (const char* f : {"px", "py", "vx", "vy", "gx", "gy", "radius", "kind"}) layout->add_agent_fields(f);
  convert::SceneToProto(env::MakeSceneSpec(scenario, 10), proto->mutable_scene());
  for (size_t i = 0; i < scenario.agents.size() && i < static_cast<size_t>(proto->scene().agents_size()); ++i) {
    // The prior a game predictor made from this scene starts from (SceneAgent.belief_prior).
    if (const auto& prior = scenario.agents[i].belief_prior; prior.has_value()) {
      v1::BehaviourParams* out = proto->mutable_scene()->mutable_agents(static_cast<int>(i))->mutable_belief_prior();
      out->set_v_max(prior->v_max);
      out->set_preferred_distance(prior->preferred_distance);
    }
  }
  convert::Vec2ToProto(scenario.bounds.min, proto->mutable_bounds()->mutable_min());
  convert::Vec2ToProto(scenario.bounds.max, proto->mutable_bounds()->mutable_max());
  proto->mutable_bounds()->set_solid(scenario.bounds.solid);
}

absl::StatusOr<env::ResetOptions> ResetOptionsFromProto(const v1::ResetOptions& proto) {
  env::ResetOptions options;
  if (proto.has_round()) {
    if (proto.round() > static_cast<std::uint32_t>(1 << 30)) {
      return absl::InvalidArgumentError(absl::StrCat("options.round: ", proto.round(), " is out of range"));
    }
    options.round = static_cast<int>(proto.round());
  }
  options.restart = proto.restart();
  return options;
}

absl::Status CheckAction(const v1::StepRequest& request) {
  if (request.action_size() != env::kActionSize) {
    return absl::InvalidArgumentError(absl::StrCat("action: ", request.action_size(), " values, need exactly ",
                                                   env::kActionSize, " (vx, vy) in m/s"));
  }
  for (int i = 0; i < request.action_size(); ++i) {
    if (!std::isfinite(request.action(i))) {
      return absl::InvalidArgumentError(absl::StrCat("action[", i, "]: not finite"));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<env::RenderOptions> RenderOptionsFromProto(const v1::RenderOptions& proto) {
  env::RenderOptions o;
  if (proto.width() < 0 || proto.width() > env::kMaxRenderSide) {
    return absl::InvalidArgumentError(absl::StrCat("options.width: ", proto.width(), " px, must be 0 (",
                                                   kDefaultRenderWidth, " px) or in [1, ", env::kMaxRenderSide, "]"));
  }
  if (proto.height() < 0 || proto.height() > env::kMaxRenderSide) {
    return absl::InvalidArgumentError(absl::StrCat("options.height: ", proto.height(),
                                                   " px, must be 0 (keep the map's aspect) or in [1, ",
                                                   env::kMaxRenderSide, "]"));
  }
  o.width = proto.width() == 0 ? kDefaultRenderWidth : proto.width();
  o.height = proto.height();
  if (proto.has_margin()) {
    if (!std::isfinite(proto.margin()) || proto.margin() < 0.0 || proto.margin() > env::kMaxRenderCoordinate) {
      return absl::InvalidArgumentError(absl::StrFormat("options.margin: %g m, must be finite and in [0, %g]",
                                                        proto.margin(), env::kMaxRenderCoordinate));
    }
    o.margin_m = proto.margin();
  }
  if (proto.trail_length() < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("options.trail_length: ", proto.trail_length(), ", must be >= 0 (0: the whole trail)"));
  }
  o.trail_length = proto.trail_length();
  if (static_cast<int>(proto.caption().size()) > env::kMaxRenderText) {
    return absl::InvalidArgumentError(
        absl::StrCat("options.caption: ", proto.caption().size(), " bytes, at most ", env::kMaxRenderText));
  }
  o.draw_grid = !proto.has_draw_grid() || proto.draw_grid();
  o.draw_goals = !proto.has_draw_goals() || proto.draw_goals();
  o.draw_trails = !proto.has_draw_trails() || proto.draw_trails();
  o.draw_predictions = !proto.has_draw_predictions() || proto.draw_predictions();
  o.draw_names = !proto.has_draw_names() || proto.draw_names();
  o.draw_label = !proto.has_draw_label() || proto.draw_label();
  return o;
}

absl::StatusOr<std::vector<Path2>> PredictionPathsFromProto(const v1::Prediction& proto, int num_agents,
                                                            std::string_view field_view) {
  const std::string field(field_view);
  if (proto.trajectories_size() != num_agents) {
    return absl::InvalidArgumentError(absl::StrCat(field, ".trajectories: ", proto.trajectories_size(),
                                                   " entries, the env has ", num_agents,
                                                   " agents (one trajectory per agent)"));
  }
  std::vector<Path2> paths(static_cast<size_t>(num_agents));
  std::vector<bool> seen(static_cast<size_t>(num_agents), false);
  for (int i = 0; i < proto.trajectories_size(); ++i) {
    const v1::AgentTrajectory& t = proto.trajectories(i);
    const std::string f = absl::StrCat(field, ".trajectories[", i, "]");
    if (t.agent() >= static_cast<std::uint32_t>(num_agents)) {
      return absl::InvalidArgumentError(
          absl::StrCat(f, ".agent: ", t.agent(), " is not an agent index (the env has ", num_agents, " agents)"));
    }
    if (seen[t.agent()]) {
      return absl::InvalidArgumentError(absl::StrCat(f, ".agent: agent ", t.agent(), " appears twice"));
    }
    seen[t.agent()] = true;
    if (t.xy_size() % 2 != 0 || t.xy_size() > 2 * kMaxPathKnots) {
      return absl::InvalidArgumentError(
          absl::StrCat(f, ".xy: ", t.xy_size(), " values, need shape [K, 2] with K <= ", kMaxPathKnots));
    }
    Path2& path = paths[t.agent()];
    path.reserve(static_cast<size_t>(t.xy_size() / 2));
    for (int k = 0; k < t.xy_size() / 2; ++k) {
      const Vec2 p(t.xy(2 * k), t.xy(2 * k + 1));
      if (!p.allFinite()) return absl::InvalidArgumentError(absl::StrCat(f, ".xy[", k, "]: not finite"));
      path.push_back(p);
    }
  }
  return paths;
}

}  // namespace atom::server
