// Frames of the world, drawn with Cairo: the map (bounds, walls), the agents as circles of
// their true radii, goals, trails and — when given — the predicted human trajectories and the
// human-predicted robot trajectory (the "belief" a game predictor holds about the robot).
// Output is a PNG (EnvService.Render, atom-bench --render) or a raw H×W×3 uint8 buffer
// (a Gymnasium render_mode="rgb_array").
//
// Coordinate conventions.
//   World: metres, x right, y up (the frame of env/scenario.h).
//   Image: pixels, column u right, row v down, origin at the top-left corner of the top-left
//          pixel; pixel (col, row) covers [col, col+1) × [row, row+1), its centre is
//          (col + ½, row + ½). Rows are stored top to bottom (PNG and the RGB buffer alike).
//   Scale: one fixed scale s (pixels per metre) for both axes, from the scene's bounds B and
//          the margin m (metres added on every side of B):
//            height = 0:  s = width / (B.width + 2m),  height = max(1, round(s·(B.height + 2m)))
//            height > 0:  s = min(width / (B.width + 2m), height / (B.height + 2m))
//          The centre c of B maps to the centre of the image (letterboxed if the aspect ratios
//          differ):
//            u = width/2  + s·(x − c.x)
//            v = height/2 − s·(y − c.y)        (the y axis is flipped)
//          RenderTransform below is exactly this map.
//
// What is drawn, bottom to top: background; a 1 m grid inside the bounds (optional); the
// bounds' outline; walls (polygons filled, segments as thick lines; a solid bounds' sides are
// wall slabs already in ScenarioSpec::Obstacles()); goals (crosses in the agent's colour);
// trails (translucent polylines ending at the current position); predicted trajectories
// (humans: solid polylines with a filled marker at every knot k ≥ 1; the robot's entry, i.e.
// the human-predicted robot trajectory: dashed with hollow markers); agents (filled circles
// of radius·s, robot and humans in distinct colours, humans cycling through a palette, with
// a darker outline and the agent's name above); the label line (round, step, time,
// predictor, caption) in the top-left corner.
// Stroke widths, marker sizes and text are in pixels, scaled by u = max(1, min(W, H)/400) so
// large images stay legible; everything else scales with s.
//
// Validation: every input is checked first and a problem is an InvalidArgumentError naming
// the field ("frame.positions[1]", "options.width", ...). Image sides are capped at
// kMaxRenderSide pixels, world coordinates at ±kMaxRenderCoordinate metres, bounds extents
// at [kMinRenderExtent, kMaxRenderCoordinate]; geometry outside the image is clipped before
// it reaches Cairo. Text must be valid UTF-8 of at most kMaxRenderText bytes.
//
// Determinism: the same scene, frame and options give byte-identical PNG and RGB output on
// one machine (text glyphs depend on the installed fonts: DejaVu Sans via fontconfig).
// Thread safety: the functions are reentrant (each call owns its Cairo surface).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "atom/predictor.h"
#include "atom/types.h"
#include "env/env.h"
#include "env/scenario.h"

namespace atom::env {

inline constexpr int kMaxRenderSide = 4096;          // pixels, width and height
inline constexpr double kMaxRenderCoordinate = 1e9;  // metres, |x| and |y| of any input
inline constexpr double kMinRenderExtent = 1e-3;     // metres, bounds width and height
inline constexpr int kMaxRenderAgents = 1024;
inline constexpr int kMaxRenderPoints = 1 << 20;  // trails + predictions + wall vertices
inline constexpr int kMaxRenderText = 256;        // bytes per name / label string

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb&, const Rgb&) = default;
};

struct RenderPalette {
  Rgb background{255, 255, 255};
  Rgb grid{232, 232, 232};
  Rgb bounds{110, 110, 110};
  Rgb wall{80, 80, 80};
  Rgb text{20, 20, 20};
  Rgb robot{31, 119, 180};  // blue
  // Human j (the j-th human in agent order) gets humans[j % size]; must not be empty.
  std::vector<Rgb> humans{{214, 39, 40},   {255, 127, 14}, {44, 160, 44},
                          {148, 103, 189}, {140, 86, 75},  {227, 119, 194}};
};

struct RenderOptions {
  int width = 800;        // pixels, in [1, kMaxRenderSide]
  int height = 0;         // pixels; 0: keep the map's aspect (see the banner)
  double margin_m = 0.5;  // metres around the bounds, finite, ≥ 0
  bool draw_grid = true;  // 1 m grid lines inside the bounds
  bool draw_goals = true;
  bool draw_trails = true;
  bool draw_predictions = true;
  bool draw_names = true;  // agent names above the circles
  bool draw_label = true;  // the round/step/time line
  int trail_length = 0;    // most recent trail points drawn; 0 = all
  RenderPalette palette;
};

struct RenderAgent {
  std::string name;
  AgentKind kind = AgentKind::kHuman;
  double radius = kDefaultRadius;  // metres, > 0
  Vec2 goal = Vec2::Zero();
};

// The static part of a picture: what does not change between frames of a round.
struct RenderScene {
  Box bounds;         // the map's rectangle; the view is fitted to it plus the margin
  ObstacleMap walls;  // polygons (≥ 3 vertices) and segments
  std::vector<RenderAgent> agents;
};

// One instant. Every per-agent vector is indexed like RenderScene::agents; the optional ones
// (trails, predictions) are either empty or of that size, with empty entries for agents that
// have nothing to draw.
struct RenderFrame {
  std::vector<Vec2> positions;  // required: one per agent
  std::vector<Path2> trails;    // past positions, oldest first (the current one optional)
  // predictions[i][k]: agent i at t + k·dt, knot 0 = now (atom::Prediction::trajectories).
  // The robot's entry is drawn as the human-predicted robot trajectory (dashed).
  std::vector<Path2> predictions;
  // The label, "round r   step k   t = x.xx s   <predictor>   <caption>", each part only if
  // set; numbers are printed as given (Observation::round and ::step are 0-based).
  std::optional<int> round, step;
  std::optional<double> time;
  std::string predictor;
  std::string caption;
};

// The world → image map of the banner, for a validated scene and options.
struct RenderTransform {
  int width = 0, height = 0;
  double scale = 1.0;          // pixels per metre
  Vec2 center = Vec2::Zero();  // world point at the image centre

  Vec2 ToPixel(const Vec2& world) const {
    return Vec2(0.5 * width + scale * (world.x() - center.x()), 0.5 * height - scale * (world.y() - center.y()));
  }
  Vec2 ToWorld(const Vec2& pixel) const {
    return Vec2(center.x() + (pixel.x() - 0.5 * width) / scale, center.y() - (pixel.y() - 0.5 * height) / scale);
  }
};

// The scene of a scenario: bounds, ScenarioSpec::Obstacles() (incl. solid bounds' slabs),
// agents' names, kinds, radii and goals.
RenderScene RenderSceneFromScenario(const ScenarioSpec& spec);
// The current positions and the round/step/time label of an observation; trails and
// predictions are the caller's (predictions: pass a Prediction to copy its trajectories).
RenderFrame RenderFrameFromObservation(const Observation& obs, const Prediction* prediction = nullptr);

// InvalidArgument naming the field if something is wrong (see the banner).
absl::Status ValidateRender(const RenderScene& scene, const RenderFrame& frame, const RenderOptions& options);
absl::StatusOr<RenderTransform> ComputeRenderTransform(const RenderScene& scene, const RenderOptions& options);

// The picture as PNG bytes (8-bit RGB, no alpha).
absl::StatusOr<std::string> RenderPng(const RenderScene& scene, const RenderFrame& frame,
                                      const RenderOptions& options = {});
// The same picture as height × width × 3 bytes, row-major from the top row, channels R, G, B.
absl::StatusOr<std::vector<std::uint8_t>> RenderRgb(const RenderScene& scene, const RenderFrame& frame,
                                                    const RenderOptions& options = {});

}  // namespace atom::env
