#include "atom/predictor.h"

#include <cmath>
#include <string>

#include "absl/strings/str_cat.h"

namespace atom {
namespace {

bool Finite(const Vec2& v) { return std::isfinite(v.x()) && std::isfinite(v.y()); }

bool Bounded(const Vec2& v, double limit) { return Finite(v) && std::abs(v.x()) <= limit && std::abs(v.y()) <= limit; }

// Why v fails Bounded(v, limit), naming `field` (built only on the error path: validation runs
// on every Observe, which must not allocate).
absl::Status OutOfBounds(const Vec2& v, double limit, const std::string& field, const char* unit) {
  if (!Finite(v)) return absl::InvalidArgumentError(absl::StrCat(field, " is not finite"));
  return absl::InvalidArgumentError(absl::StrCat(field, " = (", v.x(), ", ", v.y(), "): beyond ±", limit, " ", unit));
}

}  // namespace

absl::StatusOr<Prediction> Predictor::ObserveInterruptible(const JointObservation& obs, const Interrupt& interrupt) {
  return Observe(obs);  // microseconds: finishing costs less than stopping (a graceful shutdown lets it finish)
}

absl::Status ValidateScene(const SceneSpec& scene) {
  const int n = scene.num_agents();
  if (n < 1 || n > kMaxSceneAgents) {
    return absl::InvalidArgumentError(absl::StrCat("scene.agents: ", n, " agents, need 1..", kMaxSceneAgents));
  }
  if (static_cast<int>(scene.goals.size()) != n || static_cast<int>(scene.radii.size()) != n) {
    return absl::InvalidArgumentError(absl::StrCat("scene: ", n, " agent kinds but ", scene.goals.size(), " goals and ",
                                                   scene.radii.size(), " radii"));
  }
  bool any_human = false;
  for (int i = 0; i < n; ++i) {
    any_human |= scene.kinds[i] == AgentKind::kHuman;
    if (!Bounded(scene.goals[i], kMaxCoordinate)) {
      return OutOfBounds(scene.goals[i], kMaxCoordinate, absl::StrCat("scene.goals[", i, "]"), "m");
    }
    if (!(scene.radii[i] >= 0.0 && scene.radii[i] <= kMaxRadius)) {
      return absl::InvalidArgumentError(
          absl::StrCat("scene.radii[", i, "] = ", scene.radii[i], ": need 0..", kMaxRadius, " m"));
    }
  }
  if (!any_human) return absl::InvalidArgumentError("scene.agents: no human to predict");
  if (!(scene.dt > 0.0 && std::isfinite(scene.dt))) return absl::InvalidArgumentError("scene.dt must be > 0");
  if (scene.horizon < 1 || scene.horizon > kMaxHorizon) {
    return absl::InvalidArgumentError(absl::StrCat("scene.horizon: ", scene.horizon, ", need 1..", kMaxHorizon));
  }
  for (size_t p = 0; p < scene.obstacles.polygons.size(); ++p) {
    for (const Vec2& v : scene.obstacles.polygons[p].vertices) {
      if (!Bounded(v, kMaxCoordinate)) {
        return OutOfBounds(v, kMaxCoordinate, absl::StrCat("scene.obstacles.polygons[", p, "] vertex"), "m");
      }
    }
  }
  for (size_t s = 0; s < scene.obstacles.segments.size(); ++s) {
    for (const Vec2& end : {scene.obstacles.segments[s].a, scene.obstacles.segments[s].b}) {
      if (!Bounded(end, kMaxCoordinate)) {
        return OutOfBounds(end, kMaxCoordinate, absl::StrCat("scene.obstacles.segments[", s, "]"), "m");
      }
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
    const AgentState& a = obs.agents[i];
    if (!Bounded(a.position, kMaxCoordinate)) {
      return OutOfBounds(a.position, kMaxCoordinate, absl::StrCat("observation.agents[", i, "].position"), "m");
    }
    if (!Bounded(a.velocity, kMaxObservedSpeed)) {
      return OutOfBounds(a.velocity, kMaxObservedSpeed, absl::StrCat("observation.agents[", i, "].velocity"), "m/s");
    }
  }
  return absl::OkStatus();
}

}  // namespace atom
