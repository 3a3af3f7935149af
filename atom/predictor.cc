#include "atom/predictor.h"

#include <cmath>

#include "absl/strings/str_cat.h"

namespace atom {
namespace {

bool Finite(const Vec2& v) { return std::isfinite(v.x()) && std::isfinite(v.y()); }

}  // namespace

absl::Status ValidateScene(const SceneSpec& scene) {
  const int n = scene.num_agents();
  if (n < 1 || n > kMaxAgents) {
    return absl::InvalidArgumentError(absl::StrCat("scene.agents: ", n, " agents, need 1..", kMaxAgents));
  }
  if (static_cast<int>(scene.goals.size()) != n || static_cast<int>(scene.radii.size()) != n) {
    return absl::InvalidArgumentError(absl::StrCat("scene: ", n, " agent kinds but ", scene.goals.size(),
                                                   " goals and ", scene.radii.size(), " radii"));
  }
  bool any_human = false;
  for (int i = 0; i < n; ++i) {
    any_human |= scene.kinds[i] == AgentKind::kHuman;
    if (!Finite(scene.goals[i])) return absl::InvalidArgumentError(absl::StrCat("scene.goals[", i, "] is not finite"));
    if (!(scene.radii[i] >= 0.0 && std::isfinite(scene.radii[i]))) {
      return absl::InvalidArgumentError(absl::StrCat("scene.radii[", i, "] must be finite and >= 0"));
    }
  }
  if (!any_human) return absl::InvalidArgumentError("scene.agents: no human to predict");
  if (!(scene.dt > 0.0 && std::isfinite(scene.dt))) return absl::InvalidArgumentError("scene.dt must be > 0");
  if (scene.horizon < 1 || scene.horizon > kMaxHorizon) {
    return absl::InvalidArgumentError(absl::StrCat("scene.horizon: ", scene.horizon, ", need 1..", kMaxHorizon));
  }
  for (size_t p = 0; p < scene.obstacles.polygons.size(); ++p) {
    for (const Vec2& v : scene.obstacles.polygons[p].vertices) {
      if (!Finite(v)) return absl::InvalidArgumentError(absl::StrCat("scene.obstacles.polygons[", p, "] has a non-finite vertex"));
    }
  }
  for (size_t s = 0; s < scene.obstacles.segments.size(); ++s) {
    if (!Finite(scene.obstacles.segments[s].a) || !Finite(scene.obstacles.segments[s].b)) {
      return absl::InvalidArgumentError(absl::StrCat("scene.obstacles.segments[", s, "] is not finite"));
    }
  }
  return absl::OkStatus();
}

absl::Status ValidateObservation(const SceneSpec& scene, const JointObservation& obs) {
  if (static_cast<int>(obs.agents.size()) != scene.num_agents()) {
    return absl::InvalidArgumentError(
        absl::StrCat("observation.agents: got ", obs.agents.size(), " agents, the scene has ", scene.num_agents()));
  }
  if (!std::isfinite(obs.time)) return absl::InvalidArgumentError("observation.time is not finite");
  for (size_t i = 0; i < obs.agents.size(); ++i) {
    if (!Finite(obs.agents[i].position) || !Finite(obs.agents[i].velocity)) {
      return absl::InvalidArgumentError(absl::StrCat("observation.agents[", i, "] has a non-finite position or velocity"));
    }
  }
  return absl::OkStatus();
}

}  // namespace atom
