// A program that links AtomGym::client alone: the scene through the client's conversions and
// one call to a server that is not there (gRPC answers UNAVAILABLE at once). Prints
// "client_only: ok" if both behave.
#include <cstdio>
#include <string>

#include "clients/cpp/client_convert.h"
#include "clients/cpp/predictor_client.h"

int main() {
  atom::SceneSpec scene;
  scene.kinds = {atom::AgentKind::kRobot, atom::AgentKind::kHuman};
  scene.goals = {atom::Vec2(1.0, 2.0), atom::Vec2(-3.0, 4.0)};
  scene.radii = {0.25, 0.3};
  scene.dt = 0.5;
  scene.horizon = 8;
  atom::v1::Scene wire;
  atom::client::SceneToProto(scene, &wire);
  const atom::SceneSpec back = atom::client::SceneFromProto(wire);
  if (back != scene) {
    std::printf("client_only: FAILED: scene round trip\n");
    return 1;
  }

  atom::client::ClientOptions options;
  options.address = "127.0.0.1:1";  // nothing listens on port 1
  options.timeout = absl::Seconds(5);
  auto connection = atom::client::Connection::Create(options);
  if (!connection.ok()) {
    std::printf("client_only: FAILED: Connection::Create\n");
    return 1;
  }
  atom::client::PredictorClient client(*connection);
  auto listed = client.ListPredictors();
  if (listed.ok() || listed.status().code() != absl::StatusCode::kUnavailable) {
    std::printf("client_only: FAILED: ListPredictors without a server should be UNAVAILABLE\n");
    return 1;
  }
  std::printf("client_only: ok (no server: %s)\n", std::string(listed.status().message()).substr(0, 60).c_str());
  return 0;
}
