// EnvService conversions: the spec, observations, reset and step information.
#include <algorithm>
#include <cstdint>
#include <initializer_list>
#include <vector>

#include "proto/convert/convert.h"

namespace atom::convert {
namespace {

void SetBox(std::initializer_list<std::int64_t> shape, const std::vector<float>& low, const std::vector<float>& high,
            v1::BoxSpace* box) {
  for (std::int64_t s : shape) box->add_shape(s);
  box->set_dtype(v1::DTYPE_FLOAT32);
  for (float v : low) box->add_low(v);
  for (float v : high) box->add_high(v);
}

}  // namespace

void EnvSpecToProto(const env::EnvSpec& spec, v1::EnvSpec* proto) {
  proto->Clear();
  proto->set_scenario(spec.scenario);
  proto->set_dt(spec.dt);
  proto->set_num_rounds(spec.num_rounds);
  for (int m : spec.max_steps) proto->add_max_steps(static_cast<std::uint32_t>(std::max(0, m)));
  proto->set_robot(spec.robot);
  for (const env::AgentInfo& a : spec.agents) {
    v1::AgentInfo* out = proto->add_agents();
    out->set_name(a.name);
    out->set_kind(AgentKindToProto(a.kind));
    out->set_radius(a.radius);
    out->set_max_speed(a.max_speed);
  }
  SetBox({spec.observation_size}, spec.observation_low, spec.observation_high, proto->mutable_observation_space());
  SetBox({spec.action_size}, spec.action_low, spec.action_high, proto->mutable_action_space());
  proto->set_robot_max_speed(spec.robot_max_speed);
  proto->set_goal_tolerance(spec.goal_tolerance);
  proto->set_collision_distance(spec.collision_distance);
  v1::RewardWeights* reward = proto->mutable_reward();
  reward->set_progress(spec.reward.progress);
  reward->set_time(spec.reward.time);
  reward->set_collision(spec.reward.collision);
  reward->set_goal(spec.reward.goal);
  proto->set_collision_terminates(spec.collision_terminates);
}

env::EnvSpec EnvSpecFromProto(const v1::EnvSpec& proto) {
  env::EnvSpec spec;
  spec.scenario = proto.scenario();
  spec.dt = proto.dt();
  spec.num_rounds = static_cast<int>(proto.num_rounds());
  spec.robot = static_cast<int>(proto.robot());
  for (const v1::AgentInfo& a : proto.agents()) {
    env::AgentInfo info;
    info.name = a.name();
    info.kind = AgentKindFromProto(a.kind()).value_or(AgentKind::kHuman);
    info.radius = a.radius();
    info.max_speed = a.max_speed();
    spec.agents.push_back(std::move(info));
  }
  const v1::BoxSpace& obs = proto.observation_space();
  spec.observation_size = obs.shape_size() > 0 ? static_cast<int>(obs.shape(0)) : 0;
  spec.observation_low.assign(obs.low().begin(), obs.low().end());
  spec.observation_high.assign(obs.high().begin(), obs.high().end());
  const v1::BoxSpace& act = proto.action_space();
  spec.action_size = act.shape_size() > 0 ? static_cast<int>(act.shape(0)) : env::kActionSize;
  spec.action_low.assign(act.low().begin(), act.low().end());
  spec.action_high.assign(act.high().begin(), act.high().end());
  spec.robot_max_speed = proto.robot_max_speed();
  spec.goal_tolerance = proto.goal_tolerance();
  spec.collision_distance = proto.collision_distance();
  spec.collision_terminates = proto.collision_terminates();
  const v1::RewardWeights& w = proto.reward();
  if (w.has_progress()) spec.reward.progress = w.progress();
  if (w.has_time()) spec.reward.time = w.time();
  if (w.has_collision()) spec.reward.collision = w.collision();
  if (w.has_goal()) spec.reward.goal = w.goal();
  spec.max_steps.assign(proto.max_steps().begin(), proto.max_steps().end());
  return spec;
}

void ObservationToProto(const env::Observation& observation, v1::Observation* proto) {
  proto->set_round(static_cast<std::uint32_t>(observation.round));
  proto->set_step(static_cast<std::uint32_t>(observation.step));
  proto->set_time(observation.time);
  proto->mutable_flat()->Clear();
  proto->mutable_flat()->Reserve(static_cast<int>(observation.flat.size()));
  for (float v : observation.flat) proto->mutable_flat()->AddAlreadyReserved(v);
  auto* agents = proto->mutable_agents();
  agents->Clear();
  for (const env::AgentObservation& a : observation.agents) {
    v1::AgentObservation* out = agents->Add();
    Vec2ToProto(a.position, out->mutable_position());
    Vec2ToProto(a.velocity, out->mutable_velocity());
    Vec2ToProto(a.goal, out->mutable_goal());
    out->set_radius(a.radius);
    out->set_kind(AgentKindToProto(a.kind));
  }
}

void ObservationFromProto(const v1::Observation& proto, env::Observation* out) {
  out->round = static_cast<int>(proto.round());
  out->step = static_cast<int>(proto.step());
  out->time = proto.time();
  out->flat.assign(proto.flat().begin(), proto.flat().end());
  out->agents.resize(proto.agents_size());
  for (int i = 0; i < proto.agents_size(); ++i) {
    const v1::AgentObservation& a = proto.agents(i);
    env::AgentObservation& o = out->agents[i];
    o.position = Vec2FromProto(a.position());
    o.velocity = Vec2FromProto(a.velocity());
    o.goal = Vec2FromProto(a.goal());
    o.radius = a.radius();
    o.kind = AgentKindFromProto(a.kind()).value_or(AgentKind::kHuman);
  }
}

void ResetInfoToProto(const env::ResetInfo& info, v1::ResetInfo* proto) {
  proto->Clear();
  proto->set_round(static_cast<std::uint32_t>(info.round));
  proto->set_num_rounds(static_cast<std::uint32_t>(info.num_rounds));
  proto->set_wrapped(info.wrapped);
  proto->set_seed(info.seed);
  proto->set_max_steps(static_cast<std::uint32_t>(std::max(0, info.max_steps)));
  proto->set_label(info.label);
  for (const std::string& b : info.behaviors) proto->add_behaviors(b);
}

void ResetInfoFromProto(const v1::ResetInfo& proto, env::ResetInfo* out) {
  out->round = static_cast<int>(proto.round());
  out->num_rounds = static_cast<int>(proto.num_rounds());
  out->wrapped = proto.wrapped();
  out->seed = proto.seed();
  out->max_steps = static_cast<int>(proto.max_steps());
  out->label = proto.label();
  out->behaviors.assign(proto.behaviors().begin(), proto.behaviors().end());
}

void StepInfoToProto(const env::StepInfo& info, v1::StepInfo* proto) {
  proto->set_round(static_cast<std::uint32_t>(info.round));
  proto->set_step(static_cast<std::uint32_t>(info.step));
  Vec2ToProto(info.command, proto->mutable_command());
  proto->set_action_clipped(info.action_clipped);
  proto->set_safety_stop(info.safety_stop);
  proto->set_robot_wall_contact(info.robot_wall_contact);
  proto->mutable_collisions()->Clear();
  for (const env::CollisionEvent& e : info.collisions) {
    v1::CollisionEvent* out = proto->add_collisions();
    out->set_step(static_cast<std::uint32_t>(e.step));
    out->set_time(e.time);
    out->set_a(static_cast<std::uint32_t>(e.a));
    out->set_b(static_cast<std::uint32_t>(e.b));
    out->set_distance(e.distance);
    out->set_contact(e.contact);
  }
  proto->set_robot_human_collisions(static_cast<std::uint32_t>(info.robot_human_collisions));
  proto->set_round_collisions(static_cast<std::uint32_t>(info.round_collisions));
  proto->set_goal_distance(info.goal_distance);
  proto->set_reached_goal(info.reached_goal);
  proto->set_step_limit(info.step_limit);
  proto->set_scripts_done(info.scripts_done);
  proto->mutable_min_robot_distance()->Clear();
  for (double d : info.min_robot_distance) proto->add_min_robot_distance(d);
  auto* humans = proto->mutable_humans();
  humans->Clear();
  for (const env::HumanStatus& h : info.humans) {
    v1::HumanStatus* out = humans->Add();
    out->mutable_model()->assign(h.model.data(), h.model.size());
    out->set_waiting(h.waiting);
    out->set_finished(h.finished);
    out->set_script_index(h.script_index);
  }
}

void StepInfoFromProto(const v1::StepInfo& proto, const std::function<std::string_view(const std::string&)>& intern,
                       env::StepInfo* out) {
  out->round = static_cast<int>(proto.round());
  out->step = static_cast<int>(proto.step());
  out->command = Vec2FromProto(proto.command());
  out->action_clipped = proto.action_clipped();
  out->safety_stop = proto.safety_stop();
  out->robot_wall_contact = proto.robot_wall_contact();
  out->collisions.resize(proto.collisions_size());
  for (int i = 0; i < proto.collisions_size(); ++i) {
    const v1::CollisionEvent& e = proto.collisions(i);
    env::CollisionEvent& c = out->collisions[i];
    c.step = static_cast<int>(e.step());
    c.time = e.time();
    c.a = static_cast<int>(e.a());
    c.b = static_cast<int>(e.b());
    c.distance = e.distance();
    c.contact = e.contact();
  }
  out->robot_human_collisions = static_cast<int>(proto.robot_human_collisions());
  out->round_collisions = static_cast<int>(proto.round_collisions());
  out->goal_distance = proto.goal_distance();
  out->reached_goal = proto.reached_goal();
  out->step_limit = proto.step_limit();
  out->scripts_done = proto.scripts_done();
  out->min_robot_distance.assign(proto.min_robot_distance().begin(), proto.min_robot_distance().end());
  out->humans.resize(proto.humans_size());
  for (int i = 0; i < proto.humans_size(); ++i) {
    const v1::HumanStatus& h = proto.humans(i);
    env::HumanStatus& s = out->humans[i];
    s.model = intern(h.model());
    s.waiting = h.waiting();
    s.finished = h.finished();
    s.script_index = h.script_index();
  }
}

}  // namespace atom::convert
