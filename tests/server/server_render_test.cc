// EnvService.Render against a real loopback server: the PNG and RGB it returns (signature,
// size, what is where), trails since the last Reset, predictions from a predictor session or
// inline, and the bad-input matrix (each case asserts the status code, that the message names
// the field, and that the server still serves afterwards).
#include <atomic>
#include <cstdint>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clients/cpp/env_client.h"
#include "clients/cpp/predictor_client.h"
#include "env/render.h"
#include "env/scenario_loader.h"
#include "tests/server/test_server.h"

namespace atom {
namespace {

using client::EnvClient;
using client::PredictorClient;
using ::testing::HasSubstr;
using testing::TestServer;

void ExpectError(const absl::StatusOr<v1::RenderResponse>& r, absl::StatusCode code, std::string_view text) {
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), code) << r.status();
  EXPECT_THAT(std::string(r.status().message()), HasSubstr(std::string(text)));
}

std::uint32_t BigEndian32(const std::string& s, size_t offset) {
  std::uint32_t v = 0;
  for (size_t i = 0; i < 4; ++i) v = (v << 8) | static_cast<unsigned char>(s[offset + i]);
  return v;
}

// The PNG signature and IHDR (the first chunk) with this size.
void ExpectPng(const std::string& png, std::uint32_t width, std::uint32_t height) {
  ASSERT_GE(png.size(), 33u);
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(BigEndian32(png, 8), 13u);  // IHDR length
  EXPECT_EQ(png.substr(12, 4), "IHDR");
  EXPECT_EQ(BigEndian32(png, 16), width);
  EXPECT_EQ(BigEndian32(png, 20), height);
}

env::Rgb PixelAt(const v1::RenderResponse& r, int col, int row) {
  const size_t i = (static_cast<size_t>(row) * r.width() + col) * 3;
  return env::Rgb{static_cast<std::uint8_t>(r.rgb()[i]), static_cast<std::uint8_t>(r.rgb()[i + 1]),
                  static_cast<std::uint8_t>(r.rgb()[i + 2])};
}

class ServerRenderTest : public testing::SharedServerTest<> {
 protected:
  void SetUp() override {
    ASSERT_NE(server_, nullptr);
    connection_ = server_->Connect();
    envs_ = std::make_unique<EnvClient>(connection_);
    predictors_ = std::make_unique<PredictorClient>(connection_);
  }

  // A built-in env, reset with seed 1; spec_ is its spec, obs_ the observation.
  std::string NewEnv(const std::string& scenario = "exchange", bool reset = true) {
    v1::CreateEnvRequest request;
    request.set_name(scenario);
    absl::StatusOr<v1::CreateEnvResponse> r = envs_->CreateEnv(request);
    EXPECT_TRUE(r.ok()) << r.status();
    if (!r.ok()) return "";
    spec_ = r->spec();
    if (reset) {
      v1::ResetRequest reset_request;
      reset_request.set_env_id(r->env_id());
      reset_request.set_seed(1);
      absl::StatusOr<v1::ResetResponse> rr = envs_->Reset(reset_request);
      EXPECT_TRUE(rr.ok()) << rr.status();
      if (rr.ok()) obs_ = rr->observation();
    }
    return r->env_id();
  }
  void StepEnv(const std::string& id, int steps) {
    for (int k = 0; k < steps; ++k) {
      v1::StepRequest request;
      request.set_env_id(id);
      request.add_action(-1.0);
      request.add_action(0.0);
      v1::StepResponse response;
      ASSERT_TRUE(envs_->Step(request, &response).ok());
      obs_ = response.observation();
    }
  }
  // A "cv" session over the env's scene, observed once at the env's current state.
  std::string NewSession(const v1::Scene& scene, v1::Prediction* prediction = nullptr) {
    v1::CreateSessionRequest request;
    request.set_predictor("cv");
    *request.mutable_scene() = scene;
    absl::StatusOr<v1::CreateSessionResponse> s = predictors_->CreateSession(request);
    EXPECT_TRUE(s.ok()) << s.status();
    if (!s.ok()) return "";
    if (prediction != nullptr) {
      v1::ObserveRequest observe;
      observe.set_session_id(s->session_id());
      observe.mutable_observation()->set_time(obs_.time());
      for (const v1::AgentObservation& a : obs_.agents()) {
        v1::AgentState* state = observe.mutable_observation()->add_agents();
        *state->mutable_position() = a.position();
        *state->mutable_velocity() = a.velocity();
      }
      v1::ObserveResponse response;
      EXPECT_TRUE(predictors_->Observe(observe, &response).ok());
      *prediction = response.prediction();
    }
    return s->session_id();
  }
  static v1::RenderRequest Request(const std::string& id, int width = 320, bool rgb = true) {
    v1::RenderRequest request;
    request.set_env_id(id);
    request.set_include_rgb(rgb);
    request.mutable_options()->set_width(width);
    return request;
  }
  absl::StatusOr<v1::RenderResponse> Render(const v1::RenderRequest& request) { return envs_->Render(request); }

  std::shared_ptr<client::Connection> connection_;
  std::unique_ptr<EnvClient> envs_;
  std::unique_ptr<PredictorClient> predictors_;
  v1::EnvSpec spec_;
  v1::Observation obs_;
};

TEST_F(ServerRenderTest, PngAndRgbOfTheCurrentKnot) {
  const std::string id = NewEnv();
  StepEnv(id, 3);
  absl::StatusOr<v1::RenderResponse> r = Render(Request(id, 320));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->env_id(), id);
  EXPECT_EQ(r->step(), 3u);
  // The size is the transform's of env/render.h (height 0: the map's aspect).
  absl::StatusOr<env::ScenarioSpec> scenario = env::LoadScenario("exchange");
  ASSERT_TRUE(scenario.ok());
  const env::RenderScene scene = env::RenderSceneFromScenario(*scenario);
  env::RenderOptions options;
  options.width = 320;
  absl::StatusOr<env::RenderTransform> t = env::ComputeRenderTransform(scene, options);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_EQ(r->width(), 320u);
  EXPECT_EQ(r->height(), static_cast<std::uint32_t>(t->height));
  ExpectPng(r->png(), r->width(), r->height());
  ASSERT_EQ(r->rgb().size(), static_cast<size_t>(r->width()) * r->height() * 3);
  // The robot's centre pixel has the robot's colour.
  const v1::Vec2& p = obs_.agents(static_cast<int>(spec_.robot())).position();
  const Vec2 px = t->ToPixel(Vec2(p.x(), p.y()));
  EXPECT_EQ(PixelAt(*r, static_cast<int>(px.x()), static_cast<int>(px.y())), options.palette.robot);

  // PNG only: no rgb; width 0 is 640.
  absl::StatusOr<v1::RenderResponse> png_only = Render(Request(id, 0, false));
  ASSERT_TRUE(png_only.ok()) << png_only.status();
  EXPECT_EQ(png_only->width(), 640u);
  EXPECT_TRUE(png_only->rgb().empty());
  ExpectPng(png_only->png(), png_only->width(), png_only->height());

  // Rendering does not advance the episode, and the same request gives the same picture.
  absl::StatusOr<v1::RenderResponse> again = Render(Request(id, 320));
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->png(), r->png());
  EXPECT_EQ(again->rgb(), r->rgb());
  StepEnv(id, 1);
  EXPECT_EQ(obs_.step(), 4u);
}

TEST_F(ServerRenderTest, ExplicitHeightLetterboxes) {
  const std::string id = NewEnv();
  v1::RenderRequest request = Request(id, 200);
  request.mutable_options()->set_height(300);
  absl::StatusOr<v1::RenderResponse> r = Render(request);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->width(), 200u);
  EXPECT_EQ(r->height(), 300u);
  ExpectPng(r->png(), 200, 300);
  EXPECT_EQ(r->rgb().size(), 200u * 300u * 3u);
}

TEST_F(ServerRenderTest, TrailsSinceTheLastReset) {
  const std::string id = NewEnv();
  auto render = [&](bool trails) {
    v1::RenderRequest request = Request(id, 320);
    request.mutable_options()->set_draw_trails(trails);
    absl::StatusOr<v1::RenderResponse> r = Render(request);
    EXPECT_TRUE(r.ok()) << r.status();
    return r.ok() ? r->rgb() : std::string();
  };
  // At k = 0 the trail is the current position alone: hidden under the agents.
  EXPECT_EQ(render(true), render(false));
  StepEnv(id, 10);
  EXPECT_NE(render(true), render(false));
  v1::ResetRequest reset;
  reset.set_env_id(id);
  reset.set_seed(1);
  ASSERT_TRUE(envs_->Reset(reset).ok());
  EXPECT_EQ(render(true), render(false));
}

TEST_F(ServerRenderTest, SessionPredictionIsDrawnAndMatchesTheInlineOne) {
  const std::string id = NewEnv();
  StepEnv(id, 2);
  v1::Prediction prediction;
  const std::string session = NewSession(spec_.scene(), &prediction);
  ASSERT_EQ(prediction.trajectories_size(), 2);

  v1::RenderRequest plain = Request(id, 320);
  plain.mutable_options()->set_draw_label(false);
  absl::StatusOr<v1::RenderResponse> without = Render(plain);
  ASSERT_TRUE(without.ok()) << without.status();

  v1::RenderRequest with_session = plain;
  with_session.set_session_id(session);
  absl::StatusOr<v1::RenderResponse> from_session = Render(with_session);
  ASSERT_TRUE(from_session.ok()) << from_session.status();
  EXPECT_NE(from_session->rgb(), without->rgb());

  v1::RenderRequest with_inline = plain;
  *with_inline.mutable_prediction() = prediction;
  absl::StatusOr<v1::RenderResponse> from_inline = Render(with_inline);
  ASSERT_TRUE(from_inline.ok()) << from_inline.status();
  EXPECT_EQ(from_inline->rgb(), from_session->rgb());

  // draw_predictions = false hides them.
  with_session.mutable_options()->set_draw_predictions(false);
  absl::StatusOr<v1::RenderResponse> hidden = Render(with_session);
  ASSERT_TRUE(hidden.ok());
  EXPECT_EQ(hidden->rgb(), without->rgb());

  // A session before its first Observe has nothing to draw (not an error).
  v1::RenderRequest fresh = plain;
  fresh.set_session_id(NewSession(spec_.scene()));
  absl::StatusOr<v1::RenderResponse> nothing = Render(fresh);
  ASSERT_TRUE(nothing.ok()) << nothing.status();
  EXPECT_EQ(nothing->rgb(), without->rgb());
}

TEST_F(ServerRenderTest, RenderWhileTheSessionObserves) {
  const std::string id = NewEnv();
  v1::Prediction prediction;
  const std::string session = NewSession(spec_.scene(), &prediction);
  std::atomic<bool> stop{false};
  std::atomic<int> failures{0};
  std::thread observer([&] {
    PredictorClient client(server_->Connect());
    for (int k = 0; !stop.load() && k < 200; ++k) {
      v1::ObserveRequest observe;
      observe.set_session_id(session);
      observe.mutable_observation()->set_time(0.1 * (k + 1));
      for (const v1::AgentObservation& a : obs_.agents()) {
        v1::AgentState* state = observe.mutable_observation()->add_agents();
        *state->mutable_position() = a.position();
        state->mutable_velocity()->set_x(0.01 * k);
      }
      v1::ObserveResponse response;
      if (!client.Observe(observe, &response).ok()) failures.fetch_add(1);
    }
  });
  v1::RenderRequest request = Request(id, 160);
  request.set_session_id(session);
  for (int i = 0; i < 20; ++i) {
    absl::StatusOr<v1::RenderResponse> r = Render(request);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_EQ(r->rgb().size(), static_cast<size_t>(r->width()) * r->height() * 3);
  }
  stop.store(true);
  observer.join();
  EXPECT_EQ(failures.load(), 0);
}

// --- bad input ---------------------------------------------------------------------------

class ServerRenderBadInputTest : public ServerRenderTest {
 protected:
  void TearDown() override {
    testing::ExpectServing(*connection_);
    const std::string id = NewEnv();
    absl::StatusOr<v1::RenderResponse> r = Render(Request(id, 64));
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_EQ(r->rgb().size(), static_cast<size_t>(r->width()) * r->height() * 3);
  }
};

TEST_F(ServerRenderBadInputTest, UnknownEnvId) {
  ExpectError(Render(Request("env-0123456789abcdef0123456789abcdef")), absl::StatusCode::kNotFound, "env_id");
  ExpectError(Render(Request("")), absl::StatusCode::kInvalidArgument, "env_id");
  const std::string id = NewEnv();
  ASSERT_TRUE(envs_->CloseEnv(id).ok());
  ExpectError(Render(Request(id)), absl::StatusCode::kNotFound, "env_id");
}

TEST_F(ServerRenderBadInputTest, BeforeTheFirstReset) {
  ExpectError(Render(Request(NewEnv("exchange", /*reset=*/false))), absl::StatusCode::kFailedPrecondition, "Reset");
}

TEST_F(ServerRenderBadInputTest, UnknownSessionId) {
  v1::RenderRequest request = Request(NewEnv());
  request.set_session_id("session-0123456789abcdef0123456789abcdef");
  ExpectError(Render(request), absl::StatusCode::kNotFound, "session_id");
  const std::string session = NewSession(spec_.scene());
  ASSERT_TRUE(predictors_->CloseSession(session).ok());
  request.set_session_id(session);
  ExpectError(Render(request), absl::StatusCode::kNotFound, "session_id");
}

TEST_F(ServerRenderBadInputTest, SessionOfAnotherAgentCount) {
  NewEnv("corridor");
  ASSERT_EQ(spec_.agents_size(), 3);
  v1::Prediction prediction;
  const std::string session = NewSession(spec_.scene(), &prediction);
  v1::RenderRequest request = Request(NewEnv("exchange"));
  request.set_session_id(session);
  ExpectError(Render(request), absl::StatusCode::kInvalidArgument, "session_id: the session predicts 3 agents");
}

TEST_F(ServerRenderBadInputTest, BadSizes) {
  const std::string id = NewEnv();
  for (int width : {-1, env::kMaxRenderSide + 1}) {
    ExpectError(Render(Request(id, width)), absl::StatusCode::kInvalidArgument, "options.width");
  }
  for (int height : {-3, env::kMaxRenderSide + 1}) {
    v1::RenderRequest request = Request(id);
    request.mutable_options()->set_height(height);
    ExpectError(Render(request), absl::StatusCode::kInvalidArgument, "options.height");
  }
  v1::RenderRequest request = Request(id);
  request.mutable_options()->set_margin(-1.0);
  ExpectError(Render(request), absl::StatusCode::kInvalidArgument, "options.margin");
  request = Request(id);
  request.mutable_options()->set_trail_length(-1);
  ExpectError(Render(request), absl::StatusCode::kInvalidArgument, "options.trail_length");
}

TEST_F(ServerRenderBadInputTest, InlinePredictionOfAnotherAgentCount) {
  const std::string id = NewEnv();
  v1::Prediction prediction;
  NewSession(spec_.scene(), &prediction);
  v1::RenderRequest request = Request(id);
  *request.mutable_prediction() = prediction;
  request.mutable_prediction()->mutable_trajectories()->RemoveLast();
  ExpectError(Render(request), absl::StatusCode::kInvalidArgument, "prediction.trajectories: 1 entries");
  *request.mutable_prediction() = prediction;
  request.mutable_prediction()->mutable_trajectories(1)->set_agent(0);
  ExpectError(Render(request), absl::StatusCode::kInvalidArgument, "prediction.trajectories[1].agent");
  *request.mutable_prediction() = prediction;
  request.mutable_prediction()->mutable_trajectories(0)->add_xy(1.0);
  ExpectError(Render(request), absl::StatusCode::kInvalidArgument, "prediction.trajectories[0].xy");
}

TEST_F(ServerRenderBadInputTest, InlinePredictionWithNaN) {
  const std::string id = NewEnv();
  v1::Prediction prediction;
  NewSession(spec_.scene(), &prediction);
  v1::RenderRequest request = Request(id);
  *request.mutable_prediction() = prediction;
  request.mutable_prediction()->mutable_trajectories(1)->set_xy(3, std::numeric_limits<double>::quiet_NaN());
  ExpectError(Render(request), absl::StatusCode::kInvalidArgument, "prediction.trajectories");
}

TEST_F(ServerRenderBadInputTest, RgbLargerThanTheMessageLimit) {
  // 4096 × 4096 × 3 = 48 MiB > the 4 MiB default: refused before drawing, not in transport.
  v1::RenderRequest request = Request(NewEnv(), env::kMaxRenderSide);
  request.mutable_options()->set_height(env::kMaxRenderSide);
  ExpectError(Render(request), absl::StatusCode::kResourceExhausted, "--max-message-bytes");
}

}  // namespace
}  // namespace atom
