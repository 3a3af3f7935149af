// Uses the installed package as a robot stack would: a constant-velocity prediction (algorithm
// library), the observation as the wire message (client conversions, generated headers), and
// one step of the simulated exchange scenario (env). Prints "downstream: ok" if all agree.
#include <cmath>
#include <cstdio>

#include "atom/cv_predictor.h"
#include "atom/v1/predictor.pb.h"
#include "clients/cpp/client_convert.h"
#include "env/env.h"

namespace {

int Fail(const char* what) {
  std::printf("downstream: FAILED: %s\n", what);
  return 1;
}

}  // namespace

int main() {
  atom::SceneSpec scene;
  scene.kinds = {atom::AgentKind::kRobot, atom::AgentKind::kHuman};
  scene.goals = {atom::Vec2(5.0, 0.0), atom::Vec2(-5.0, 0.0)};
  scene.radii = {0.3, 0.3};
  scene.dt = 0.4;
  scene.horizon = 5;
  auto predictor = atom::CvPredictor::Create(scene);
  if (!predictor.ok()) return Fail("CvPredictor::Create");

  atom::JointObservation obs;
  obs.agents = {{atom::Vec2(-2.0, 0.0), atom::Vec2(0.5, 0.0)}, {atom::Vec2(2.0, 1.0), atom::Vec2(-0.5, 0.25)}};
  auto prediction = (*predictor)->Observe(obs);
  if (!prediction.ok() || prediction->trajectories.size() != 2) return Fail("CvPredictor::Observe");
  const atom::Path2& human = prediction->trajectories[1];
  if (static_cast<int>(human.size()) != scene.horizon + 1) return Fail("prediction length");
  for (int k = 0; k <= scene.horizon; ++k) {
    const atom::Vec2 expected = obs.agents[1].position + k * scene.dt * obs.agents[1].velocity;
    if ((human[k] - expected).norm() > 1e-12) return Fail("constant-velocity knot");
  }

  atom::v1::JointObservation wire;
  atom::client::JointObservationToProto(obs, &wire);
  if (wire.agents_size() != 2 || wire.agents(1).velocity().y() != 0.25) return Fail("JointObservationToProto");

  auto env = atom::env::MakeEnv("exchange");
  if (!env.ok()) return Fail("MakeEnv(exchange)");
  if (!env->Reset(7).ok()) return Fail("Env::Reset");
  auto step = env->Step(atom::Vec2(0.1, 0.0));
  if (!step.ok() || step->observation == nullptr) return Fail("Env::Step");
  if (static_cast<int>(step->observation->flat.size()) != env->Spec().observation_size) return Fail("observation size");

  std::printf("downstream: ok (human knot %d at %.2f, %.2f; env step %d)\n", scene.horizon, human.back().x(),
              human.back().y(), step->observation->step);
  return 0;
}
