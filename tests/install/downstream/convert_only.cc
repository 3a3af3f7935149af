// A program that links AtomGym::proto_convert alone (protobuf messages and the value types, no
// gRPC): a scene and a plan to their messages and back, through the wire format. Prints
// "convert_only: ok" if both come back equal.
#include <cstdio>

#include "proto/convert/convert.h"

int main() {
  atom::SceneSpec scene;
  scene.kinds = {atom::AgentKind::kRobot, atom::AgentKind::kHuman};
  scene.goals = {atom::Vec2(1.0, 2.0), atom::Vec2(-3.0, 4.0)};
  scene.radii = {0.25, 0.3};
  scene.obstacles.segments.push_back({atom::Vec2(0.0, 0.0), atom::Vec2(0.1, 1.0 / 3.0)});
  scene.dt = 0.4;
  scene.horizon = 8;
  atom::v1::Scene scene_wire;
  atom::convert::SceneToProto(scene, &scene_wire);
  atom::v1::Scene scene_parsed;
  if (!scene_parsed.ParseFromString(scene_wire.SerializeAsString()) ||
      atom::convert::SceneFromProto(scene_parsed) != scene) {
    std::printf("convert_only: FAILED: scene round trip\n");
    return 1;
  }
  atom::Plan plan;
  plan.velocity = atom::Vec2(0.7, -0.1);
  plan.trajectory = {atom::Vec2(0.0, 0.0), atom::Vec2(0.07, -0.01)};
  plan.heading_index = 3;
  plan.speed = plan.velocity.norm();
  plan.cost.social = 1e-3;
  plan.num_candidates = 97;
  atom::v1::PlanResponse plan_wire;
  atom::convert::PlanToProto(plan, &plan_wire);
  atom::Plan back;
  atom::convert::PlanFromProto(plan_wire, &back);
  if (back != plan) {
    std::printf("convert_only: FAILED: plan round trip\n");
    return 1;
  }
  std::printf("convert_only: ok\n");
  return 0;
}
