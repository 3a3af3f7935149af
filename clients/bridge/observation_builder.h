// From a source frame to the joint observation of a predictor session: which agents, in which
// order, with which velocities and goals.
//
// Agent set (a predictor session has a fixed one):
//  - with --humans: exactly those ids plus the --robot id (if given). A frame that lacks one of
//    them is skipped (its output line says which are missing); other people in it are ignored.
//  - without --humans: every agent of the frame (the --robot id, if present, as the robot).
//    People come and go, so whenever the set differs from the open session's, the bridge opens
//    a new session for the new set (bridge.h) — the predictor's state, AToM's θ̂, restarts.
//  Agents are ordered by ascending id. A frame with no human, or with more than max_agents
//  agents (the joint game's 16; 64 with AToM's local games, --local-games), is skipped too.
//
// Velocity of agent i at frame t: the source's (vx, vy) when it has them; else the backward
// difference (p_t − p_prev) / (t − t_prev) if the agent was in the previous frame of the source
// (the previous line of input, skipped or not); else 0 (its first frame).
//
// Goal of agent i (used when a session is opened): --goal ID:X,Y, else --oracle-goals (its last
// position in the file), else the heading goal p + 10 m · v/|v| at that frame (p itself if
// |v| < 0.1 m/s). CV ignores goals; give real goals to the goal-seeking predictors.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "atom/predictor.h"
#include "clients/bridge/frame.h"

namespace atom::bridge {

struct SelectionSpec {
  std::vector<std::int64_t> humans;  // empty: every agent of each frame
  std::optional<std::int64_t> robot;
  std::map<std::int64_t, Vec2> goals;  // --goal, merged over --oracle-goals
  double heading_distance = 10.0;      // m
  double standing_speed = 0.1;         // m/s
  int max_agents = kMaxAgents;         // most agents of a frame's observation
};

struct BuiltObservation {
  std::vector<std::int64_t> ids;  // the session's agents, ascending id
  std::vector<AgentKind> kinds;
  std::vector<Vec2> goals;
  JointObservation observation;
  std::string skip_reason;  // non-empty: this frame gives no observation, for this reason
};

class ObservationBuilder {
 public:
  explicit ObservationBuilder(SelectionSpec spec);
  // Call once per source frame, in order. `out`'s vectors are reused (no allocation once sized).
  void Build(const SourceFrame& frame, BuiltObservation* out);

 private:
  Vec2 Velocity(const TrackedAgent& agent, double time) const;

  SelectionSpec spec_;
  std::vector<std::int64_t> fixed_ids_;              // sorted humans ∪ robot (with --humans)
  std::unordered_map<std::int64_t, Vec2> previous_;  // positions in the previous frame
  std::unordered_map<std::int64_t, Vec2> current_;
  std::optional<double> previous_time_;
  std::vector<const TrackedAgent*> selected_;
};

}  // namespace atom::bridge
