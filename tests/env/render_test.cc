// The Cairo renderer: PNG bytes and size, the world → pixel map (scale, y flip, letterbox),
// colours of agents, walls and background, predictions (solid humans, dashed robot belief),
// trails, labels, the RGB buffer against the PNG, determinism, clipping and bad input; and a
// frame of every built-in scenario (written to $ATOM_RENDER_DIR if set, for viewing).
#include "env/render.h"
#include "env/scenario_loader.h"

#include <cairo.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace atom::env {
namespace {

using ::testing::HasSubstr;

// A decoded image, independent of the renderer's own RGB conversion.
struct Image {
  int width = 0, height = 0;
  std::vector<Rgb> pixels;  // row-major from the top
  Rgb at(int col, int row) const { return pixels.at(static_cast<size_t>(row) * width + col); }
};

struct PngReader {
  const std::string* png;
  size_t offset = 0;
};

cairo_status_t ReadPng(void* closure, unsigned char* data, unsigned int length) {
  auto* r = static_cast<PngReader*>(closure);
  if (r->offset + length > r->png->size()) return CAIRO_STATUS_READ_ERROR;
  std::memcpy(data, r->png->data() + r->offset, length);
  r->offset += length;
  return CAIRO_STATUS_SUCCESS;
}

Image DecodePng(const std::string& png) {
  PngReader reader{&png};
  cairo_surface_t* s = cairo_image_surface_create_from_png_stream(ReadPng, &reader);
  Image img;
  EXPECT_EQ(cairo_surface_status(s), CAIRO_STATUS_SUCCESS);
  if (cairo_surface_status(s) == CAIRO_STATUS_SUCCESS) {
    cairo_surface_flush(s);
    img.width = cairo_image_surface_get_width(s);
    img.height = cairo_image_surface_get_height(s);
    const int stride = cairo_image_surface_get_stride(s);
    const unsigned char* data = cairo_image_surface_get_data(s);
    EXPECT_EQ(cairo_image_surface_get_format(s), CAIRO_FORMAT_RGB24);  // an opaque PNG
    for (int y = 0; y < img.height; ++y) {
      for (int x = 0; x < img.width; ++x) {
        std::uint32_t px;
        std::memcpy(&px, data + y * stride + 4 * x, 4);
        img.pixels.push_back(
            {static_cast<std::uint8_t>(px >> 16), static_cast<std::uint8_t>(px >> 8), static_cast<std::uint8_t>(px)});
      }
    }
  }
  cairo_surface_destroy(s);
  return img;
}

std::string ToString(const Rgb& c) {
  return "(" + std::to_string(c.r) + "," + std::to_string(c.g) + "," + std::to_string(c.b) + ")";
}

// Bounds [0,10]×[0,5], margin 0, width 200 → 20 px/m, 200×100 px:
//   u = 20·x, v = 100 − 20·y.
// A wall block at the bottom-left, x ∈ [0,2], y ∈ [0,1] (pixels u ∈ [0,40], v ∈ [80,100]);
// a segment wall from (9,0) to (9,2); human at (3,4) → (60,20), robot at (7,3) → (140,40).
RenderScene TestScene() {
  RenderScene scene;
  scene.bounds = Box{Vec2(0, 0), Vec2(10, 5)};
  scene.walls.polygons.push_back(Polygon{{Vec2(0, 0), Vec2(2, 0), Vec2(2, 1), Vec2(0, 1)}});
  scene.walls.segments.push_back(Segment{Vec2(9, 0), Vec2(9, 2)});
  scene.agents.push_back({"human", AgentKind::kHuman, 0.5, Vec2(5, 0.5)});
  scene.agents.push_back({"robot", AgentKind::kRobot, 0.5, Vec2(4, 0.5)});
  return scene;
}

RenderFrame TestFrame() {
  RenderFrame frame;
  frame.positions = {Vec2(3, 4), Vec2(7, 3)};
  return frame;
}

RenderOptions TestOptions() {
  RenderOptions o;
  o.width = 200;
  o.margin_m = 0.0;
  o.draw_label = false;
  o.draw_grid = false;  // most checks sit on integer metres, i.e. on grid lines
  return o;
}

Image Render(const RenderScene& scene, const RenderFrame& frame, const RenderOptions& o) {
  absl::StatusOr<std::string> png = RenderPng(scene, frame, o);
  EXPECT_TRUE(png.ok()) << png.status();
  return png.ok() ? DecodePng(*png) : Image{};
}

TEST(RenderTest, PngSignatureAndSize) {
  absl::StatusOr<std::string> png = RenderPng(TestScene(), TestFrame(), TestOptions());
  ASSERT_TRUE(png.ok()) << png.status();
  ASSERT_GE(png->size(), 8u);
  EXPECT_EQ(png->substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  const Image img = DecodePng(*png);
  EXPECT_EQ(img.width, 200);
  EXPECT_EQ(img.height, 100);  // height 0 keeps the 2:1 aspect of the bounds

  absl::StatusOr<RenderTransform> t = ComputeRenderTransform(TestScene(), TestOptions());
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_EQ(t->width, 200);
  EXPECT_EQ(t->height, 100);
  EXPECT_DOUBLE_EQ(t->scale, 20.0);
  EXPECT_TRUE(t->ToPixel(Vec2(7, 3)).isApprox(Vec2(140, 40)));
  EXPECT_TRUE(t->ToWorld(Vec2(140, 40)).isApprox(Vec2(7, 3)));
}

TEST(RenderTest, AgentsWallsAndBackgroundLandWhereTheMapSays) {
  RenderOptions o = TestOptions();
  o.draw_grid = true;  // 1 m lines: columns 20·k, rows 20·k (pixel checks below avoid them)
  const Image img = Render(TestScene(), TestFrame(), o);
  ASSERT_EQ(img.width, 200);
  const RenderPalette& pal = o.palette;
  EXPECT_EQ(img.at(60, 20), pal.humans[0]) << ToString(img.at(60, 20));
  EXPECT_EQ(img.at(140, 40), pal.robot) << ToString(img.at(140, 40));
  // Inside the radius (0.5 m = 10 px), off the outline.
  EXPECT_EQ(img.at(140 + 6, 40), pal.robot);
  EXPECT_EQ(img.at(140, 40 - 6), pal.robot);
  EXPECT_NE(img.at(140 + 13, 40), pal.robot);  // outside it
  // y is flipped: the wall block at the world's bottom-left is in the image's bottom rows…
  EXPECT_EQ(img.at(20, 90), pal.wall) << ToString(img.at(20, 90));
  EXPECT_EQ(img.at(5, 95), pal.wall);
  // …and not in the mirrored top rows.
  EXPECT_EQ(img.at(30, 10), pal.background) << ToString(img.at(30, 10));
  // The segment wall x = 9, y ∈ [0, 2] → column 180, rows 60..100 (3 px wide).
  EXPECT_EQ(img.at(180, 75), pal.wall) << ToString(img.at(180, 75));
  EXPECT_EQ(img.at(181, 50), pal.background);
  // Far from everything (and between grid lines).
  EXPECT_EQ(img.at(110, 70), pal.background) << ToString(img.at(110, 70));
  EXPECT_EQ(img.at(150, 10), pal.background);
  // A grid line at x = 6 m (column 120), off every drawn object.
  EXPECT_EQ(img.at(120, 70), pal.grid) << ToString(img.at(120, 70));
}

TEST(RenderTest, LetterboxKeepsTheScaleAndCentresTheMap) {
  RenderOptions o = TestOptions();
  o.height = 300;  // 200×300: scale min(20, 60) = 20, map centred vertically (+100 px)
  absl::StatusOr<RenderTransform> t = ComputeRenderTransform(TestScene(), o);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_DOUBLE_EQ(t->scale, 20.0);
  EXPECT_TRUE(t->ToPixel(Vec2(7, 3)).isApprox(Vec2(140, 140)));
  const Image img = Render(TestScene(), TestFrame(), o);
  ASSERT_EQ(img.height, 300);
  EXPECT_EQ(img.at(140, 140), o.palette.robot);
  EXPECT_EQ(img.at(60, 120), o.palette.humans[0]);
  EXPECT_EQ(img.at(20, 190), o.palette.wall);
  EXPECT_EQ(img.at(100, 30), o.palette.background);  // above the map
}

TEST(RenderTest, RgbBufferMatchesThePng) {
  RenderFrame frame = TestFrame();
  frame.trails = {{Vec2(1, 4), Vec2(2, 4)}, {}};
  frame.predictions = {{Vec2(3, 4), Vec2(4, 3.5), Vec2(5, 3)}, {Vec2(7, 3), Vec2(6, 2), Vec2(5, 1)}};
  frame.round = 2;
  frame.step = 5;
  frame.time = 5.0;
  RenderOptions o = TestOptions();
  o.draw_label = true;
  absl::StatusOr<std::vector<std::uint8_t>> rgb = RenderRgb(TestScene(), frame, o);
  ASSERT_TRUE(rgb.ok()) << rgb.status();
  ASSERT_EQ(rgb->size(), 200u * 100u * 3u);
  const Image img = Render(TestScene(), frame, o);
  ASSERT_EQ(img.pixels.size(), 200u * 100u);
  for (size_t i = 0; i < img.pixels.size(); ++i) {
    ASSERT_EQ((Rgb{(*rgb)[3 * i], (*rgb)[3 * i + 1], (*rgb)[3 * i + 2]}), img.pixels[i]) << "pixel " << i;
  }
}

TEST(RenderTest, SameInputGivesIdenticalBytes) {
  RenderFrame frame = TestFrame();
  frame.trails = {{Vec2(1, 4), Vec2(2, 4)}, {Vec2(8, 3)}};
  frame.predictions = {{Vec2(3, 4), Vec2(4, 3.5)}, {Vec2(7, 3), Vec2(6, 2)}};
  frame.round = 1;
  frame.step = 3;
  frame.time = 3.0;
  frame.predictor = "atom";
  RenderOptions o = TestOptions();
  o.draw_label = true;
  absl::StatusOr<std::string> a = RenderPng(TestScene(), frame, o);
  absl::StatusOr<std::string> b = RenderPng(TestScene(), frame, o);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(*a, *b);
  absl::StatusOr<std::vector<std::uint8_t>> c = RenderRgb(TestScene(), frame, o);
  absl::StatusOr<std::vector<std::uint8_t>> d = RenderRgb(TestScene(), frame, o);
  ASSERT_TRUE(c.ok() && d.ok());
  EXPECT_EQ(*c, *d);
}

TEST(RenderTest, ConcurrentRendersAgree) {
  RenderFrame frame = TestFrame();
  frame.predictions = {{Vec2(3, 4), Vec2(4, 3.5)}, {Vec2(7, 3), Vec2(6, 2)}};
  frame.caption = "threads";
  RenderOptions o = TestOptions();
  o.draw_label = true;
  absl::StatusOr<std::string> expected = RenderPng(TestScene(), frame, o);
  ASSERT_TRUE(expected.ok());
  std::vector<std::string> out(4);
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&, i] {
      for (int k = 0; k < 5; ++k) {
        absl::StatusOr<std::string> png = RenderPng(TestScene(), frame, o);
        out[i] = png.ok() ? *png : std::string();
      }
    });
  }
  for (std::thread& t : threads) t.join();
  for (const std::string& png : out) EXPECT_EQ(png, *expected);
}

TEST(RenderTest, PredictionsAreDrawnAlongTheirPaths) {
  const RenderOptions o = TestOptions();
  const Image before = Render(TestScene(), TestFrame(), o);
  RenderFrame frame = TestFrame();
  // Human: (3,4) → (8,4), knots every metre (pixel row 20, columns 80..160).
  // Robot belief: (7,1.975) → (3,1.975) on pixel row 60.5 (the centre of row 60), knots every metre.
  frame.predictions = {{Vec2(3, 4), Vec2(4, 4), Vec2(5, 4), Vec2(6, 4), Vec2(7, 4), Vec2(8, 4)},
                       {Vec2(7, 1.975), Vec2(6, 1.975), Vec2(5, 1.975), Vec2(4, 1.975), Vec2(3, 1.975)}};
  frame.positions[1] = Vec2(7, 1.975);
  RenderFrame no_pred = frame;
  no_pred.predictions.clear();
  const Image without = Render(TestScene(), no_pred, o);
  const Image with = Render(TestScene(), frame, o);
  const RenderPalette& pal = o.palette;
  // Human knots are filled markers in the human's colour; the line between them is coloured.
  for (int k = 1; k <= 5; ++k) {
    const int col = 60 + 20 * k;
    EXPECT_EQ(without.at(col, 20), pal.background) << k;
    EXPECT_EQ(with.at(col, 20), pal.humans[0]) << k << " " << ToString(with.at(col, 20));
  }
  EXPECT_NE(with.at(90, 20), pal.background);
  // Robot knots are hollow: a ring around a background-coloured centre.
  for (int k = 1; k <= 4; ++k) {
    const int col = 140 - 20 * k;
    EXPECT_EQ(with.at(col, 60), pal.background) << k;
    EXPECT_NE(with.at(col + 3, 60), pal.background) << k;
  }
  // The belief line is dashed: along row 60 between the robot and its first knot, some pixels
  // are drawn and some are gaps.
  int drawn = 0, gaps = 0;
  for (int col = 84; col <= 115; ++col) {
    if (col >= 96 && col <= 104) continue;  // the knot marker at column 100
    (with.at(col, 60) == pal.background ? gaps : drawn) += 1;
    EXPECT_EQ(without.at(col, 60), pal.background);
  }
  EXPECT_GT(drawn, 5);
  EXPECT_GT(gaps, 3);
  // Without predictions in the frame, or with draw_predictions off, nothing changes.
  RenderOptions off = o;
  off.draw_predictions = false;
  const Image hidden = Render(TestScene(), frame, off);
  EXPECT_EQ(hidden.pixels, without.pixels);
  EXPECT_NE(before.pixels, with.pixels);
}

TEST(RenderTest, TrailsGoalsAndLabelChangePixels) {
  RenderOptions o = TestOptions();
  const Image plain = Render(TestScene(), TestFrame(), o);
  RenderFrame frame = TestFrame();
  frame.trails = {{Vec2(0.5, 4.0), Vec2(1.5, 4.0)}, {}};  // row 20, ending at the human
  const Image trail = Render(TestScene(), frame, o);
  EXPECT_EQ(plain.at(30, 20), o.palette.background);
  EXPECT_NE(trail.at(30, 20), o.palette.background);
  EXPECT_NE(trail.at(30, 20), o.palette.humans[0]);  // translucent
  o.trail_length = 1;  // only (1.5, 4) → current position: column 30 no longer drawn... (u=30 is x=1.5)
  const Image short_trail = Render(TestScene(), frame, o);
  EXPECT_EQ(short_trail.at(15, 20), o.palette.background);
  EXPECT_NE(trail.at(15, 20), o.palette.background);
  // The goal crosses: human's at (5, 0.5) → (100, 90).
  EXPECT_NE(plain.at(100, 90), o.palette.background);
  o.draw_goals = false;
  EXPECT_EQ(Render(TestScene(), TestFrame(), o).at(100, 90), o.palette.background);
  // The label, top-left.
  RenderOptions labelled = TestOptions();
  labelled.draw_label = true;
  frame.round = 3;
  frame.step = 12;
  frame.time = 12.0;
  frame.predictor = "atom";
  const Image with_label = Render(TestScene(), frame, labelled);
  int changed = 0;
  for (int y = 0; y < 30; ++y) {
    for (int x = 0; x < 200; ++x) changed += with_label.at(x, y) != trail.at(x, y);
  }
  EXPECT_GT(changed, 50);
}

TEST(RenderTest, HumansGetDistinctColoursFromThePalette) {
  RenderScene scene = TestScene();
  scene.agents.push_back({"h2", AgentKind::kHuman, 0.4, Vec2(8, 4.5)});
  RenderFrame frame = TestFrame();
  frame.positions.push_back(Vec2(5, 2.5));  // → (100, 50)
  const RenderOptions o = TestOptions();
  const Image img = Render(scene, frame, o);
  EXPECT_EQ(img.at(60, 20), o.palette.humans[0]);
  EXPECT_EQ(img.at(100, 50), o.palette.humans[1]);
  EXPECT_EQ(img.at(140, 40), o.palette.robot);
}

TEST(RenderTest, GeometryFarOutsideTheImageIsClipped) {
  RenderFrame frame = TestFrame();
  // A diverged prediction heading far to the right along row 20.
  frame.predictions = {{Vec2(3, 4), Vec2(1e8, 4)}, {}};
  frame.trails = {{Vec2(-1e8, -1e8)}, {}};
  RenderScene scene = TestScene();
  scene.walls.polygons.push_back(Polygon{{Vec2(-1e8, 4.5), Vec2(1e8, 4.5), Vec2(1e8, 1e8), Vec2(-1e8, 1e8)}});
  scene.agents[1].goal = Vec2(5e8, 5e8);
  const RenderOptions o = TestOptions();
  const Image img = Render(scene, frame, o);
  ASSERT_EQ(img.width, 200);
  EXPECT_NE(img.at(120, 20), o.palette.background);
  EXPECT_NE(img.at(199, 20), o.palette.background);
  EXPECT_EQ(img.at(100, 3), o.palette.wall);  // the huge block covers y > 4.5 (rows < 10)
  EXPECT_EQ(img.at(140, 40), o.palette.robot);
}

TEST(RenderTest, BadInputIsInvalidArgumentNamingTheField) {
  auto expect_error = [](const RenderScene& scene, const RenderFrame& frame, const RenderOptions& o,
                         const std::string& field) {
    absl::StatusOr<std::string> png = RenderPng(scene, frame, o);
    ASSERT_FALSE(png.ok()) << field;
    EXPECT_EQ(png.status().code(), absl::StatusCode::kInvalidArgument) << png.status();
    EXPECT_THAT(std::string(png.status().message()), HasSubstr(field));
    absl::StatusOr<std::vector<std::uint8_t>> rgb = RenderRgb(scene, frame, o);
    EXPECT_EQ(rgb.status().code(), absl::StatusCode::kInvalidArgument);
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const RenderScene scene = TestScene();
  const RenderFrame frame = TestFrame();
  const RenderOptions o = TestOptions();

  RenderFrame f = frame;
  f.positions[1] = Vec2(nan, 1);
  expect_error(scene, f, o, "frame.positions[1]");
  f = frame;
  f.positions[0] = Vec2(1e12, 1);
  expect_error(scene, f, o, "frame.positions[0]");
  f = frame;
  f.positions.pop_back();
  expect_error(scene, f, o, "frame.positions");
  f = frame;
  f.trails = {{}};
  expect_error(scene, f, o, "frame.trails");
  f = frame;
  f.predictions = {{Vec2(0, 0)}, {Vec2(1, 1), Vec2(2, 2), Vec2(inf, 2)}};
  expect_error(scene, f, o, "frame.predictions[1][2]");
  f = frame;
  f.predictions = {{}, {}, {}};
  expect_error(scene, f, o, "frame.predictions");
  f = frame;
  f.time = nan;
  expect_error(scene, f, o, "frame.time");
  f = frame;
  f.caption = "bad \xff utf-8";
  expect_error(scene, f, o, "frame.caption");
  f = frame;
  f.predictor = std::string(kMaxRenderText + 1, 'a');
  expect_error(scene, f, o, "frame.predictor");

  RenderOptions oo = o;
  oo.width = 0;
  expect_error(scene, frame, oo, "options.width");
  oo.width = kMaxRenderSide + 1;
  expect_error(scene, frame, oo, "options.width");
  oo = o;
  oo.height = -1;
  expect_error(scene, frame, oo, "options.height");
  oo.height = 100000;
  expect_error(scene, frame, oo, "options.height");
  oo = o;
  oo.margin_m = nan;
  expect_error(scene, frame, oo, "options.margin_m");
  oo.margin_m = -1;
  expect_error(scene, frame, oo, "options.margin_m");
  oo = o;
  oo.trail_length = -2;
  expect_error(scene, frame, oo, "options.trail_length");
  oo = o;
  oo.palette.humans.clear();
  expect_error(scene, frame, oo, "options.palette.humans");
  // A tall map at the widest width: the derived height would exceed the cap.
  RenderScene tall = scene;
  tall.bounds = Box{Vec2(0, 0), Vec2(10, 50)};
  oo = o;
  oo.width = kMaxRenderSide;
  expect_error(tall, frame, oo, "options.height");
  oo.height = kMaxRenderSide;  // explicit: fine (letterboxed)
  EXPECT_TRUE(ValidateRender(tall, frame, oo).ok());
  EXPECT_TRUE(ComputeRenderTransform(tall, oo).ok());

  RenderScene s = scene;
  s.bounds = Box{Vec2(0, 0), Vec2(-1, 5)};
  expect_error(s, frame, o, "scene.bounds");
  s.bounds = Box{Vec2(0, nan), Vec2(10, 5)};
  expect_error(s, frame, o, "scene.bounds.min");
  s = scene;
  s.agents[0].radius = 0.0;
  expect_error(s, frame, o, "scene.agents[0].radius");
  s.agents[0].radius = 1e6;  // bigger than the map
  expect_error(s, frame, o, "scene.agents[0].radius");
  s = scene;
  s.agents[1].goal = Vec2(inf, 0);
  expect_error(s, frame, o, "scene.agents[1].goal");
  s = scene;
  s.agents[1].kind = static_cast<AgentKind>(7);
  expect_error(s, frame, o, "scene.agents[1].kind");
  s = scene;
  s.agents[0].name = "\xc0\xaf";  // overlong
  expect_error(s, frame, o, "scene.agents[0].name");
  s = scene;
  s.walls.polygons.push_back(Polygon{{Vec2(0, 0), Vec2(1, 1)}});
  expect_error(s, frame, o, "scene.walls.polygons[1]");
  s = scene;
  s.walls.polygons[0].vertices[2] = Vec2(nan, 0);
  expect_error(s, frame, o, "scene.walls.polygons[0].vertices[2]");
  s = scene;
  s.walls.segments[0].b = Vec2(0, inf);
  expect_error(s, frame, o, "scene.walls.segments[0].b");

  // Valid UTF-8 text is fine.
  f = frame;
  f.caption = "θ̂ → ok";
  RenderOptions with_label = o;
  with_label.draw_label = true;
  EXPECT_TRUE(RenderPng(scene, f, with_label).ok());
}

TEST(RenderTest, FrameFromObservationCopiesPositionsLabelsAndPredictions) {
  absl::StatusOr<Env> env = MakeEnv("corridor");
  ASSERT_TRUE(env.ok()) << env.status();
  absl::StatusOr<ResetResult> r = env->Reset(3);
  ASSERT_TRUE(r.ok()) << r.status();
  Prediction pred;
  pred.trajectories = {{Vec2(2, 8), Vec2(2, 7)}, {Vec2(2.5, 1)}, {Vec2(2.5, 0), Vec2(2.5, 1)}};
  const RenderFrame frame = RenderFrameFromObservation(*r->observation, &pred);
  ASSERT_EQ(frame.positions.size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(frame.positions[i], r->observation->agents[i].position);
  EXPECT_EQ(frame.round, 0);
  EXPECT_EQ(frame.step, 0);
  EXPECT_EQ(frame.time, 0.0);
  EXPECT_EQ(frame.predictions, pred.trajectories);
  const RenderScene scene = RenderSceneFromScenario(env->Scenario());
  EXPECT_EQ(scene.agents.size(), 3u);
  EXPECT_EQ(scene.walls.polygons.size(), 2u);
  EXPECT_EQ(scene.agents[2].kind, AgentKind::kRobot);
  EXPECT_EQ(scene.agents[0].goal, Vec2(2, 0));
}

// Every built-in scenario's first observation, with its scripted human paths as "predictions"
// and the straight line to the robot's goal as the belief; written as PNGs for viewing.
TEST(RenderTest, BuiltinScenariosRender) {
  std::filesystem::path dir = ::testing::TempDir();
  if (const char* out = std::getenv("ATOM_RENDER_DIR")) dir = out;
  std::filesystem::create_directories(dir);
  for (const std::string& name : BuiltinScenarioNames()) {
    SCOPED_TRACE(name);
    absl::StatusOr<Env> env = MakeEnv(name);
    ASSERT_TRUE(env.ok()) << env.status();
    absl::StatusOr<ResetResult> r = env->Reset(0);
    ASSERT_TRUE(r.ok()) << r.status();
    const RenderScene scene = RenderSceneFromScenario(env->Scenario());
    RenderFrame frame = RenderFrameFromObservation(*r->observation);
    frame.predictor = "scripts";
    frame.trails.resize(scene.agents.size());
    frame.predictions.resize(scene.agents.size());
    const int robot = env->Spec().robot;
    for (int i = 0; i < static_cast<int>(scene.agents.size()); ++i) {
      const Vec2 p = frame.positions[i];
      frame.trails[i] = {p + Vec2(0.3, 0.3), p + Vec2(0.1, 0.2)};
      if (i == robot) {
        const Vec2 g = scene.agents[i].goal;
        for (int k = 0; k <= 5; ++k) frame.predictions[i].push_back(p + (g - p) * (k / 10.0));
      } else {
        const Path2& script = env->ScriptOf(i);
        for (size_t k = 0; k < script.size() && k <= 10; ++k) frame.predictions[i].push_back(script[k]);
      }
    }
    const RenderOptions o;
    absl::StatusOr<std::string> png = RenderPng(scene, frame, o);
    ASSERT_TRUE(png.ok()) << png.status();
    const Image img = DecodePng(*png);
    absl::StatusOr<RenderTransform> t = ComputeRenderTransform(scene, o);
    ASSERT_TRUE(t.ok());
    EXPECT_EQ(img.width, 800);
    EXPECT_EQ(img.height, t->height);
    const Vec2 rp = t->ToPixel(frame.positions[robot]);
    EXPECT_EQ(img.at(static_cast<int>(rp.x()), static_cast<int>(rp.y())), o.palette.robot);
    const int human = robot == 0 ? 1 : 0;
    const Vec2 hp = t->ToPixel(frame.positions[human]);
    EXPECT_EQ(img.at(static_cast<int>(hp.x()), static_cast<int>(hp.y())), o.palette.humans[0]);
    std::ofstream(dir / (std::string(name) + ".png"), std::ios::binary) << *png;
  }
}

}  // namespace
}  // namespace atom::env
