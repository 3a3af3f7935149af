// ObservationBuilder: the agent-set policy, velocity estimate and goal rule of
// observation_builder.h.
#include "clients/bridge/observation_builder.h"

#include <algorithm>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace atom::bridge {

ObservationBuilder::ObservationBuilder(SelectionSpec spec) : spec_(std::move(spec)) {
  if (!spec_.humans.empty()) {
    fixed_ids_ = spec_.humans;
    if (spec_.robot.has_value()) fixed_ids_.push_back(*spec_.robot);
    std::sort(fixed_ids_.begin(), fixed_ids_.end());
  }
  selected_.reserve(spec_.max_agents);
}

Vec2 ObservationBuilder::Velocity(const TrackedAgent& agent, double time) const {
  if (agent.velocity.has_value()) return *agent.velocity;
  if (!previous_time_.has_value()) return Vec2::Zero();
  const auto it = previous_.find(agent.id);
  if (it == previous_.end()) return Vec2::Zero();
  return (agent.position - it->second) / (time - *previous_time_);
}

void ObservationBuilder::Build(const SourceFrame& frame, BuiltObservation* out) {
  out->ids.clear();
  out->kinds.clear();
  out->goals.clear();
  out->observation.agents.clear();
  out->observation.time = frame.time;
  out->skip_reason.clear();
  selected_.clear();

  auto find = [&frame](std::int64_t id) -> const TrackedAgent* {
    for (const TrackedAgent& a : frame.agents) {
      if (a.id == id) return &a;
    }
    return nullptr;
  };
  if (!fixed_ids_.empty()) {
    std::vector<std::int64_t> missing;
    for (std::int64_t id : fixed_ids_) {
      const TrackedAgent* a = find(id);
      if (a == nullptr) {
        missing.push_back(id);
      } else {
        selected_.push_back(a);
      }
    }
    if (!missing.empty()) {
      out->skip_reason = absl::StrCat("agent", missing.size() > 1 ? "s " : " ", absl::StrJoin(missing, ","),
                                      " (of --humans/--robot) not in this frame");
    }
  } else {
    for (const TrackedAgent& a : frame.agents) selected_.push_back(&a);
    std::sort(selected_.begin(), selected_.end(),
              [](const TrackedAgent* a, const TrackedAgent* b) { return a->id < b->id; });
  }
  if (out->skip_reason.empty()) {
    const auto humans = std::count_if(selected_.begin(), selected_.end(),
                                      [this](const TrackedAgent* a) { return a->id != spec_.robot; });
    if (humans == 0) {
      out->skip_reason = "no human in this frame";
    } else if (static_cast<int>(selected_.size()) > spec_.max_agents) {
      out->skip_reason = absl::StrCat(selected_.size(), " agents in this frame, more than the predictor's limit of ",
                                      spec_.max_agents, " (choose at most ", spec_.max_agents, " with --humans",
                                      spec_.max_agents < kMaxSceneAgents ? ", or use --local-games" : "", ")");
    }
  }
  if (out->skip_reason.empty()) {
    for (const TrackedAgent* a : selected_) {
      AgentState state;
      state.position = a->position;
      state.velocity = Velocity(*a, frame.time);
      out->ids.push_back(a->id);
      out->kinds.push_back(a->id == spec_.robot ? AgentKind::kRobot : AgentKind::kHuman);
      if (const auto goal = spec_.goals.find(a->id); goal != spec_.goals.end()) {
        out->goals.push_back(goal->second);
      } else if (const double speed = state.velocity.norm(); speed < spec_.standing_speed) {
        out->goals.push_back(state.position);
      } else {
        out->goals.push_back(state.position + spec_.heading_distance * state.velocity / speed);
      }
      out->observation.agents.push_back(state);
    }
  }

  // The next frame's velocities difference against this one (every agent, selected or not).
  current_.clear();
  for (const TrackedAgent& a : frame.agents) current_[a.id] = a.position;
  std::swap(previous_, current_);
  previous_time_ = frame.time;
}

}  // namespace atom::bridge
