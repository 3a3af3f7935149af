// Conversions of the value types every service shares: points, agent kinds, θ, obstacles, scenes.
#include <algorithm>
#include <cstdint>

#include "proto/convert/convert.h"

namespace atom::convert {

void Vec2ToProto(const Vec2& v, v1::Vec2* proto) {
  proto->set_x(v.x());
  proto->set_y(v.y());
}

Vec2 Vec2FromProto(const v1::Vec2& proto) { return Vec2(proto.x(), proto.y()); }

v1::AgentKind AgentKindToProto(AgentKind kind) {
  return kind == AgentKind::kRobot ? v1::AGENT_KIND_ROBOT : v1::AGENT_KIND_HUMAN;
}

std::optional<AgentKind> AgentKindFromProto(v1::AgentKind kind) {
  switch (kind) {
    case v1::AGENT_KIND_ROBOT:
      return AgentKind::kRobot;
    case v1::AGENT_KIND_HUMAN:
      return AgentKind::kHuman;
    default:
      return std::nullopt;
  }
}

Path2 PathFromXy(const google::protobuf::RepeatedField<double>& xy) {
  Path2 path(static_cast<size_t>(xy.size() / 2));
  for (size_t k = 0; k < path.size(); ++k) path[k] = Vec2(xy[2 * k], xy[2 * k + 1]);
  return path;
}

void PathToXy(const Path2& path, google::protobuf::RepeatedField<double>* xy) {
  xy->Reserve(xy->size() + 2 * static_cast<int>(path.size()));
  for (const Vec2& p : path) {
    xy->AddAlreadyReserved(p.x());
    xy->AddAlreadyReserved(p.y());
  }
}

void BehaviourParamsToProto(const BehaviourParams& params, v1::BehaviourParams* proto) {
  proto->set_v_max(params.v_max);
  proto->set_preferred_distance(params.preferred_distance);
}

void ObstaclesToProto(const ObstacleMap& map, v1::Obstacles* proto) {
  proto->Clear();
  for (const Polygon& polygon : map.polygons) {
    v1::Polygon* p = proto->add_polygons();
    for (const Vec2& v : polygon.vertices) Vec2ToProto(v, p->add_vertices());
  }
  for (const Segment& s : map.segments) {
    v1::Segment* out = proto->add_segments();
    Vec2ToProto(s.a, out->mutable_a());
    Vec2ToProto(s.b, out->mutable_b());
  }
}

Polygon PolygonFromProto(const v1::Polygon& proto) {
  Polygon polygon;
  polygon.vertices.reserve(proto.vertices_size());
  for (const v1::Vec2& v : proto.vertices()) polygon.vertices.push_back(Vec2FromProto(v));
  return polygon;
}

ObstacleMap ObstaclesFromProto(const v1::Obstacles& proto) {
  ObstacleMap map;
  map.polygons.reserve(proto.polygons_size());
  for (const v1::Polygon& p : proto.polygons()) map.polygons.push_back(PolygonFromProto(p));
  map.segments.reserve(proto.segments_size());
  for (const v1::Segment& s : proto.segments()) map.segments.push_back({Vec2FromProto(s.a()), Vec2FromProto(s.b())});
  return map;
}

void SceneToProto(const SceneSpec& scene, v1::Scene* proto) {
  proto->Clear();
  for (int i = 0; i < scene.num_agents(); ++i) {
    v1::SceneAgent* a = proto->add_agents();
    a->set_kind(AgentKindToProto(scene.kinds[i]));
    if (i < static_cast<int>(scene.goals.size())) Vec2ToProto(scene.goals[i], a->mutable_goal());
    if (i < static_cast<int>(scene.radii.size())) a->set_radius(scene.radii[i]);
  }
  ObstaclesToProto(scene.obstacles, proto->mutable_obstacles());
  proto->set_dt(scene.dt);
  proto->set_horizon(static_cast<std::uint32_t>(std::max(0, scene.horizon)));
}

SceneSpec SceneFromProto(const v1::Scene& proto) {
  SceneSpec scene;
  for (const v1::SceneAgent& a : proto.agents()) {
    scene.kinds.push_back(AgentKindFromProto(a.kind()).value_or(AgentKind::kHuman));
    scene.goals.push_back(Vec2FromProto(a.goal()));
    scene.radii.push_back(a.radius());
  }
  scene.obstacles = ObstaclesFromProto(proto.obstacles());
  scene.dt = proto.dt();
  scene.horizon = static_cast<int>(proto.horizon());
  return scene;
}

}  // namespace atom::convert
