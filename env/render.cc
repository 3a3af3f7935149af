#include "env/render.h"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <numbers>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace atom::env {
namespace {

// ---------------------------------------------------------------------------------------------
// Validation.

std::string Fmt(const Vec2& v) { return absl::StrFormat("(%g, %g)", v.x(), v.y()); }

absl::Status Invalid(const std::string& field, const std::string& reason) {
  return absl::InvalidArgumentError(absl::StrCat(field, ": ", reason));
}

bool InRange(double x) { return std::isfinite(x) && std::abs(x) <= kMaxRenderCoordinate; }

absl::Status CheckPoint(const std::string& field, const Vec2& p) {
  if (!std::isfinite(p.x()) || !std::isfinite(p.y())) return Invalid(field, absl::StrCat(Fmt(p), " must be finite"));
  if (!InRange(p.x()) || !InRange(p.y())) {
    return Invalid(field, absl::StrFormat("%s is beyond +-%g m", Fmt(p), kMaxRenderCoordinate));
  }
  return absl::OkStatus();
}

absl::Status CheckPath(const std::string& field, const Path2& path) {
  for (size_t k = 0; k < path.size(); ++k) {
    if (absl::Status s = CheckPoint(absl::StrCat(field, "[", k, "]"), path[k]); !s.ok()) return s;
  }
  return absl::OkStatus();
}

// True if `s` is well-formed UTF-8 (no overlongs, surrogates or code points > U+10FFFF).
bool ValidUtf8(const std::string& s) {
  const auto* p = reinterpret_cast<const unsigned char*>(s.data());
  const size_t n = s.size();
  size_t i = 0;
  while (i < n) {
    const unsigned char c = p[i];
    if (c < 0x80) {
      ++i;
      continue;
    }
    int len = 0;
    std::uint32_t cp = 0;
    if ((c & 0xE0) == 0xC0) {
      len = 2, cp = c & 0x1F;
    } else if ((c & 0xF0) == 0xE0) {
      len = 3, cp = c & 0x0F;
    } else if ((c & 0xF8) == 0xF0) {
      len = 4, cp = c & 0x07;
    } else {
      return false;
    }
    if (i + len > n) return false;
    for (int k = 1; k < len; ++k) {
      if ((p[i + k] & 0xC0) != 0x80) return false;
      cp = (cp << 6) | (p[i + k] & 0x3F);
    }
    static constexpr std::uint32_t kMin[] = {0, 0, 0x80, 0x800, 0x10000};
    if (cp < kMin[len] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return false;
    i += len;
  }
  return true;
}

absl::Status CheckText(const std::string& field, const std::string& text) {
  if (static_cast<int>(text.size()) > kMaxRenderText) {
    return Invalid(field, absl::StrCat("is ", text.size(), " bytes long, at most ", kMaxRenderText, " allowed"));
  }
  if (!ValidUtf8(text)) return Invalid(field, "must be valid UTF-8");
  return absl::OkStatus();
}

absl::Status CheckOptions(const RenderOptions& o) {
  if (o.width < 1 || o.width > kMaxRenderSide) {
    return Invalid("options.width", absl::StrCat(o.width, " must be in [1, ", kMaxRenderSide, "]"));
  }
  if (o.height < 0 || o.height > kMaxRenderSide) {
    return Invalid("options.height",
                   absl::StrCat(o.height, " must be 0 (keep the map's aspect) or in [1, ", kMaxRenderSide, "]"));
  }
  if (!std::isfinite(o.margin_m) || o.margin_m < 0.0 || o.margin_m > kMaxRenderCoordinate) {
    return Invalid("options.margin_m",
                   absl::StrFormat("%g must be a finite number in [0, %g]", o.margin_m, kMaxRenderCoordinate));
  }
  if (o.trail_length < 0) {
    return Invalid("options.trail_length", absl::StrCat(o.trail_length, " must be >= 0 (0: the whole trail)"));
  }
  if (o.palette.humans.empty()) return Invalid("options.palette.humans", "must not be empty");
  return absl::OkStatus();
}

absl::Status CheckScene(const RenderScene& scene) {
  const Box& b = scene.bounds;
  if (absl::Status s = CheckPoint("scene.bounds.min", b.min); !s.ok()) return s;
  if (absl::Status s = CheckPoint("scene.bounds.max", b.max); !s.ok()) return s;
  const Vec2 extent = b.max - b.min;
  if (!(extent.x() >= kMinRenderExtent && extent.y() >= kMinRenderExtent)) {
    return Invalid("scene.bounds", absl::StrFormat("min %s must be below max %s by at least %g m in x and y",
                                                   Fmt(b.min), Fmt(b.max), kMinRenderExtent));
  }
  if (extent.x() > kMaxRenderCoordinate || extent.y() > kMaxRenderCoordinate) {
    return Invalid("scene.bounds", absl::StrFormat("extent %s exceeds %g m", Fmt(extent), kMaxRenderCoordinate));
  }
  size_t points = 0;
  for (size_t i = 0; i < scene.walls.polygons.size(); ++i) {
    const std::string field = absl::StrCat("scene.walls.polygons[", i, "]");
    const std::vector<Vec2>& v = scene.walls.polygons[i].vertices;
    if (v.size() < 3) return Invalid(field, absl::StrCat("needs at least 3 vertices, has ", v.size()));
    points += v.size();
    if (points > static_cast<size_t>(kMaxRenderPoints)) {
      return Invalid("scene.walls", absl::StrCat("more than ", kMaxRenderPoints, " vertices"));
    }
    if (absl::Status s = CheckPath(absl::StrCat(field, ".vertices"), v); !s.ok()) return s;
  }
  if (scene.walls.segments.size() > static_cast<size_t>(kMaxRenderPoints)) {
    return Invalid("scene.walls.segments", absl::StrCat("more than ", kMaxRenderPoints, " segments"));
  }
  for (size_t i = 0; i < scene.walls.segments.size(); ++i) {
    const std::string field = absl::StrCat("scene.walls.segments[", i, "]");
    if (absl::Status s = CheckPoint(field + ".a", scene.walls.segments[i].a); !s.ok()) return s;
    if (absl::Status s = CheckPoint(field + ".b", scene.walls.segments[i].b); !s.ok()) return s;
  }
  if (scene.agents.size() > static_cast<size_t>(kMaxRenderAgents)) {
    return Invalid("scene.agents", absl::StrCat(scene.agents.size(), " agents, at most ", kMaxRenderAgents));
  }
  const double diagonal = extent.norm();
  for (size_t i = 0; i < scene.agents.size(); ++i) {
    const std::string field = absl::StrCat("scene.agents[", i, "]");
    const RenderAgent& a = scene.agents[i];
    if (a.kind != AgentKind::kRobot && a.kind != AgentKind::kHuman) {
      return Invalid(field + ".kind", absl::StrCat(static_cast<int>(a.kind), " is not a known agent kind"));
    }
    if (!std::isfinite(a.radius) || a.radius <= 0.0) {
      return Invalid(field + ".radius", absl::StrFormat("%g must be a finite number > 0", a.radius));
    }
    if (a.radius > diagonal) {
      return Invalid(field + ".radius",
                     absl::StrFormat("%g m is larger than the map (bounds diagonal %g m)", a.radius, diagonal));
    }
    if (absl::Status s = CheckPoint(field + ".goal", a.goal); !s.ok()) return s;
    if (absl::Status s = CheckText(field + ".name", a.name); !s.ok()) return s;
  }
  return absl::OkStatus();
}

absl::Status CheckPaths(const std::string& field, const std::vector<Path2>& paths, size_t num_agents, size_t* points) {
  if (paths.empty()) return absl::OkStatus();
  if (paths.size() != num_agents) {
    return Invalid(field,
                   absl::StrCat(paths.size(), " entries for ", num_agents, " agents (must be empty or one per agent)"));
  }
  for (size_t i = 0; i < paths.size(); ++i) {
    *points += paths[i].size();
    if (*points > static_cast<size_t>(kMaxRenderPoints)) {
      return Invalid(field, absl::StrCat("more than ", kMaxRenderPoints, " points in trails and predictions"));
    }
    if (absl::Status s = CheckPath(absl::StrCat(field, "[", i, "]"), paths[i]); !s.ok()) return s;
  }
  return absl::OkStatus();
}

absl::Status CheckFrame(const RenderFrame& f, size_t num_agents) {
  if (f.positions.size() != num_agents) {
    return Invalid("frame.positions", absl::StrCat(f.positions.size(), " entries for ", num_agents, " agents"));
  }
  for (size_t i = 0; i < f.positions.size(); ++i) {
    if (absl::Status s = CheckPoint(absl::StrCat("frame.positions[", i, "]"), f.positions[i]); !s.ok()) return s;
  }
  size_t points = 0;
  if (absl::Status s = CheckPaths("frame.trails", f.trails, num_agents, &points); !s.ok()) return s;
  if (absl::Status s = CheckPaths("frame.predictions", f.predictions, num_agents, &points); !s.ok()) return s;
  if (f.time.has_value() && !std::isfinite(*f.time)) {
    return Invalid("frame.time", absl::StrFormat("%g must be finite", *f.time));
  }
  if (absl::Status s = CheckText("frame.predictor", f.predictor); !s.ok()) return s;
  if (absl::Status s = CheckText("frame.caption", f.caption); !s.ok()) return s;
  return absl::OkStatus();
}

// The transform of the banner; the inputs are validated.
absl::StatusOr<RenderTransform> MakeTransform(const RenderScene& scene, const RenderOptions& o) {
  const Vec2 view = (scene.bounds.max - scene.bounds.min) + Vec2::Constant(2.0 * o.margin_m);
  RenderTransform t;
  t.width = o.width;
  t.center = scene.bounds.center();
  if (o.height == 0) {
    t.scale = o.width / view.x();
    const double h = std::round(t.scale * view.y());
    if (!(h <= kMaxRenderSide)) {
      return Invalid("options.height",
                     absl::StrFormat("0 keeps the map's aspect, which makes the image %g px high at width %d "
                                     "(at most %d): set a height or a smaller width",
                                     h, o.width, kMaxRenderSide));
    }
    t.height = std::max(1, static_cast<int>(h));
  } else {
    t.height = o.height;
    t.scale = std::min(o.width / view.x(), o.height / view.y());
  }
  return t;
}

// ---------------------------------------------------------------------------------------------
// Clipping (pixel space), so that nothing Cairo sees is far outside the image.

struct Rect {
  double x0, y0, x1, y1;
  bool Contains(const Vec2& p) const { return p.x() >= x0 && p.x() <= x1 && p.y() >= y0 && p.y() <= y1; }
  // Euclidean distance from p to the rectangle (0 inside).
  double Distance(const Vec2& p) const {
    const double dx = std::max({x0 - p.x(), 0.0, p.x() - x1});
    const double dy = std::max({y0 - p.y(), 0.0, p.y() - y1});
    return std::hypot(dx, dy);
  }
};

// Liang–Barsky: clips the segment a→b to r in place; false if nothing is left.
bool ClipSegment(const Rect& r, Vec2* a, Vec2* b) {
  const Vec2 d = *b - *a;
  double t0 = 0.0, t1 = 1.0;
  const double p[4] = {-d.x(), d.x(), -d.y(), d.y()};
  const double q[4] = {a->x() - r.x0, r.x1 - a->x(), a->y() - r.y0, r.y1 - a->y()};
  for (int k = 0; k < 4; ++k) {
    if (p[k] == 0.0) {
      if (q[k] < 0.0) return false;
      continue;
    }
    const double t = q[k] / p[k];
    if (p[k] < 0.0) {
      t0 = std::max(t0, t);
    } else {
      t1 = std::min(t1, t);
    }
    if (t0 > t1) return false;
  }
  const Vec2 a0 = *a;
  if (t1 < 1.0) *b = a0 + t1 * d;
  if (t0 > 0.0) *a = a0 + t0 * d;
  return true;
}

// Sutherland–Hodgman against the four sides of r.
std::vector<Vec2> ClipPolygon(const Rect& r, std::vector<Vec2> poly) {
  auto clip = [&poly](auto inside, auto intersect) {
    std::vector<Vec2> out;
    out.reserve(poly.size() + 4);
    for (size_t i = 0; i < poly.size(); ++i) {
      const Vec2& cur = poly[i];
      const Vec2& prev = poly[(i + poly.size() - 1) % poly.size()];
      const bool in_cur = inside(cur), in_prev = inside(prev);
      if (in_cur != in_prev) out.push_back(intersect(prev, cur));
      if (in_cur) out.push_back(cur);
    }
    poly = std::move(out);
  };
  auto at_x = [](double x) {
    return
        [x](const Vec2& p, const Vec2& q) { return Vec2(x, p.y() + (q.y() - p.y()) * (x - p.x()) / (q.x() - p.x())); };
  };
  auto at_y = [](double y) {
    return
        [y](const Vec2& p, const Vec2& q) { return Vec2(p.x() + (q.x() - p.x()) * (y - p.y()) / (q.y() - p.y()), y); };
  };
  clip([&](const Vec2& p) { return p.x() >= r.x0; }, at_x(r.x0));
  if (!poly.empty()) clip([&](const Vec2& p) { return p.x() <= r.x1; }, at_x(r.x1));
  if (!poly.empty()) clip([&](const Vec2& p) { return p.y() >= r.y0; }, at_y(r.y0));
  if (!poly.empty()) clip([&](const Vec2& p) { return p.y() <= r.y1; }, at_y(r.y1));
  return poly;
}

// ---------------------------------------------------------------------------------------------
// Drawing.

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
  void operator()(cairo_t* c) const { cairo_destroy(c); }
};
using SurfacePtr = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
using ContextPtr = std::unique_ptr<cairo_t, ContextDeleter>;

class Painter {
 public:
  Painter(cairo_t* cr, const RenderTransform& t) : cr_(cr), t_(t) {
    unit_ = std::max(1.0, std::min(t.width, t.height) / 400.0);
    const double pad = 32.0 * unit_;
    clip_ = {-pad, -pad, t.width + pad, t.height + pad};
  }

  double unit() const { return unit_; }
  Vec2 Px(const Vec2& world) const { return t_.ToPixel(world); }
  double Scale() const { return t_.scale; }

  void SetColor(const Rgb& c, double alpha = 1.0) {
    cairo_set_source_rgba(cr_, c.r / 255.0, c.g / 255.0, c.b / 255.0, alpha);
  }

  // Adds a polyline (pixel coordinates), clipped, as one or more sub-paths.
  void AddPolyline(const std::vector<Vec2>& px) {
    bool pen_down = false;
    Vec2 last = Vec2::Zero();
    for (size_t k = 0; k + 1 < px.size(); ++k) {
      Vec2 a = px[k], b = px[k + 1];
      if (!ClipSegment(clip_, &a, &b)) {
        pen_down = false;
        continue;
      }
      if (!pen_down || a != last) cairo_move_to(cr_, a.x(), a.y());
      cairo_line_to(cr_, b.x(), b.y());
      pen_down = true;
      last = b;
    }
  }

  void StrokePolyline(const std::vector<Vec2>& px, double width) {
    if (px.size() < 2) return;
    cairo_new_path(cr_);
    AddPolyline(px);
    cairo_set_line_width(cr_, width);
    cairo_stroke(cr_);
  }

  void FillPolygon(const std::vector<Vec2>& px) {
    const std::vector<Vec2> poly = ClipPolygon(clip_, px);
    if (poly.size() < 3) return;
    cairo_new_path(cr_);
    cairo_move_to(cr_, poly[0].x(), poly[0].y());
    for (size_t k = 1; k < poly.size(); ++k) cairo_line_to(cr_, poly[k].x(), poly[k].y());
    cairo_close_path(cr_);
    cairo_fill_preserve(cr_);
    cairo_set_line_width(cr_, unit_);
    cairo_stroke(cr_);
  }

  // A circle of radius r pixels around c (pixels); false if it is outside the image.
  bool AddCircle(const Vec2& c, double r) {
    if (clip_.Distance(c) > r) return false;
    cairo_new_path(cr_);
    cairo_arc(cr_, c.x(), c.y(), r, 0.0, 2.0 * std::numbers::pi);
    cairo_close_path(cr_);
    return true;
  }

  bool Visible(const Vec2& c, double r) const { return clip_.Distance(c) <= r; }

  void Text(const std::string& text, const Vec2& anchor, double size, bool centered, const Rgb& color, bool backdrop,
            const Rgb& backdrop_color) {
    if (text.empty()) return;
    cairo_set_font_size(cr_, size);
    cairo_text_extents_t ext;
    cairo_text_extents(cr_, text.c_str(), &ext);
    const double x = centered ? anchor.x() - (ext.x_advance / 2.0) : anchor.x();
    const double y = anchor.y();
    if (backdrop) {
      const double pad = 3.0 * unit_;
      SetColor(backdrop_color, 0.8);
      cairo_new_path(cr_);
      cairo_rectangle(cr_, x + ext.x_bearing - pad, y + ext.y_bearing - pad, ext.width + 2 * pad, ext.height + 2 * pad);
      cairo_fill(cr_);
    }
    SetColor(color);
    cairo_move_to(cr_, x, y);
    cairo_show_text(cr_, text.c_str());
    cairo_new_path(cr_);
  }

  cairo_t* cr() { return cr_; }

 private:
  cairo_t* cr_;
  RenderTransform t_;
  double unit_ = 1.0;
  Rect clip_{};
};

Rgb Darker(const Rgb& c) {
  auto f = [](std::uint8_t v) { return static_cast<std::uint8_t>(v * 6 / 10); };
  return {f(c.r), f(c.g), f(c.b)};
}

std::vector<Rgb> AgentColors(const RenderScene& scene, const RenderPalette& palette) {
  std::vector<Rgb> colors;
  colors.reserve(scene.agents.size());
  size_t human = 0;
  for (const RenderAgent& a : scene.agents) {
    colors.push_back(a.kind == AgentKind::kRobot ? palette.robot : palette.humans[human++ % palette.humans.size()]);
  }
  return colors;
}

std::string LabelText(const RenderFrame& f) {
  std::vector<std::string> parts;
  if (f.round.has_value()) parts.push_back(absl::StrCat("round ", *f.round));
  if (f.step.has_value()) parts.push_back(absl::StrCat("step ", *f.step));
  if (f.time.has_value()) parts.push_back(absl::StrFormat("t = %.2f s", *f.time));
  if (!f.predictor.empty()) parts.push_back(f.predictor);
  if (!f.caption.empty()) parts.push_back(f.caption);
  std::string out;
  for (size_t i = 0; i < parts.size(); ++i) absl::StrAppend(&out, i > 0 ? "   " : "", parts[i]);
  return out;
}

// Draws one frame, back to front: background, grid, bounds, walls, goals, trails, predictions,
// agents, names, label. Each layer is one method; the painter's state (line cap, dash) is
// restored by the layer that changes it.
class FrameDrawer {
 public:
  FrameDrawer(const RenderScene& scene, const RenderFrame& frame, const RenderOptions& o, const RenderTransform& t,
              cairo_t* cr)
      : scene_(scene),
        frame_(frame),
        o_(o),
        pal_(o.palette),
        t_(t),
        cr_(cr),
        p_(cr, t),
        u_(p_.unit()),
        colors_(AgentColors(scene, o.palette)),
        n_(static_cast<int>(scene.agents.size())) {
    const Box& b = scene.bounds;
    bmin_ = p_.Px(Vec2(b.min.x(), b.max.y()));  // top-left
    bmax_ = p_.Px(Vec2(b.max.x(), b.min.y()));  // bottom-right
  }

  void DrawAll() {
    SetUpPen();
    DrawBackground();
    if (o_.draw_grid) DrawGrid();
    DrawBounds();
    DrawWalls();
    if (o_.draw_goals) DrawGoals();
    if (o_.draw_trails && !frame_.trails.empty()) DrawTrails();
    if (o_.draw_predictions && !frame_.predictions.empty()) DrawPredictions();
    DrawAgents();
    if (o_.draw_names) DrawNames();
    if (o_.draw_label) DrawLabel();
  }

 private:
  void SetUpPen() {
    cairo_set_line_join(cr_, CAIRO_LINE_JOIN_ROUND);
    cairo_set_line_cap(cr_, CAIRO_LINE_CAP_ROUND);
    cairo_select_font_face(cr_, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    // Fixed font rendering, independent of the desktop's fontconfig preferences.
    cairo_font_options_t* fo = cairo_font_options_create();
    cairo_font_options_set_antialias(fo, CAIRO_ANTIALIAS_GRAY);
    cairo_font_options_set_hint_style(fo, CAIRO_HINT_STYLE_NONE);
    cairo_font_options_set_hint_metrics(fo, CAIRO_HINT_METRICS_OFF);
    cairo_set_font_options(cr_, fo);
    cairo_font_options_destroy(fo);
  }

  void DrawBackground() {
    p_.SetColor(pal_.background);
    cairo_paint(cr_);
  }

  // 1 m, coarsened ×10 until the lines are ≥ 8 px apart; crisp 1-px lines.
  void DrawGrid() {
    const Box& b = scene_.bounds;
    double spacing = 1.0;
    while (spacing * t_.scale < 8.0) spacing *= 10.0;
    cairo_new_path(cr_);
    // At most ~side/8 lines per axis; the cap only guards against rounding.
    constexpr int kMaxGridLines = kMaxRenderSide;
    const double kx0 = std::ceil(b.min.x() / spacing), ky0 = std::ceil(b.min.y() / spacing);
    for (int k = 0; k < kMaxGridLines && (kx0 + k) * spacing <= b.max.x(); ++k) {
      const double x = std::floor(p_.Px(Vec2((kx0 + k) * spacing, 0)).x()) + 0.5;
      cairo_move_to(cr_, x, bmin_.y());
      cairo_line_to(cr_, x, bmax_.y());
    }
    for (int k = 0; k < kMaxGridLines && (ky0 + k) * spacing <= b.max.y(); ++k) {
      const double y = std::floor(p_.Px(Vec2(0, (ky0 + k) * spacing)).y()) + 0.5;
      cairo_move_to(cr_, bmin_.x(), y);
      cairo_line_to(cr_, bmax_.x(), y);
    }
    cairo_set_line_cap(cr_, CAIRO_LINE_CAP_BUTT);
    cairo_set_line_width(cr_, 1.0);
    p_.SetColor(pal_.grid);
    cairo_stroke(cr_);
    cairo_set_line_cap(cr_, CAIRO_LINE_CAP_ROUND);
  }

  void DrawBounds() {
    cairo_new_path(cr_);
    cairo_rectangle(cr_, bmin_.x(), bmin_.y(), bmax_.x() - bmin_.x(), bmax_.y() - bmin_.y());
    cairo_set_line_width(cr_, 1.5 * u_);
    p_.SetColor(pal_.bounds);
    cairo_stroke(cr_);
  }

  void DrawWalls() {
    p_.SetColor(pal_.wall);
    for (const Polygon& poly : scene_.walls.polygons) {
      std::vector<Vec2> px;
      px.reserve(poly.vertices.size());
      for (const Vec2& v : poly.vertices) px.push_back(p_.Px(v));
      p_.FillPolygon(px);
    }
    for (const Segment& s : scene_.walls.segments) p_.StrokePolyline({p_.Px(s.a), p_.Px(s.b)}, 3.0 * u_);
  }

  // A cross at each goal.
  void DrawGoals() {
    cairo_set_line_width(cr_, 2.0 * u_);
    for (int i = 0; i < n_; ++i) {
      const Vec2 g = p_.Px(scene_.agents[i].goal);
      const double h = std::max(0.5 * scene_.agents[i].radius * t_.scale, 4.0 * u_);
      if (!p_.Visible(g, 2 * h)) continue;
      cairo_new_path(cr_);
      cairo_move_to(cr_, g.x() - h, g.y() - h);
      cairo_line_to(cr_, g.x() + h, g.y() + h);
      cairo_move_to(cr_, g.x() - h, g.y() + h);
      cairo_line_to(cr_, g.x() + h, g.y() - h);
      p_.SetColor(colors_[i]);
      cairo_stroke(cr_);
    }
  }

  // The last trail_length positions (all if 0), up to the current one.
  void DrawTrails() {
    for (int i = 0; i < n_; ++i) {
      const Path2& trail = frame_.trails[i];
      if (trail.empty()) continue;
      size_t first = 0;
      if (o_.trail_length > 0 && trail.size() > static_cast<size_t>(o_.trail_length))
        first = trail.size() - o_.trail_length;
      std::vector<Vec2> px;
      px.reserve(trail.size() - first + 1);
      for (size_t k = first; k < trail.size(); ++k) px.push_back(p_.Px(trail[k]));
      px.push_back(p_.Px(frame_.positions[i]));
      p_.SetColor(colors_[i], 0.45);
      p_.StrokePolyline(px, 2.0 * u_);
    }
  }

  // Humans solid with filled knots; the human-predicted robot dashed, hollow knots.
  void DrawPredictions() {
    for (int i = 0; i < n_; ++i) {
      const Path2& path = frame_.predictions[i];
      if (path.empty()) continue;
      const bool robot = scene_.agents[i].kind == AgentKind::kRobot;
      std::vector<Vec2> px;
      px.reserve(path.size());
      for (const Vec2& q : path) px.push_back(p_.Px(q));
      p_.SetColor(colors_[i], 0.9);
      if (robot) {
        const double dash[] = {6.0 * u_, 4.0 * u_};
        cairo_set_dash(cr_, dash, 2, 0.0);
        cairo_set_line_cap(cr_, CAIRO_LINE_CAP_BUTT);
      }
      p_.StrokePolyline(px, 2.0 * u_);
      cairo_set_dash(cr_, nullptr, 0, 0.0);
      cairo_set_line_cap(cr_, CAIRO_LINE_CAP_ROUND);
      for (size_t k = 1; k < px.size(); ++k) DrawKnot(px[k], colors_[i], robot);
    }
  }

  void DrawKnot(const Vec2& c, const Rgb& color, bool hollow) {
    if (hollow) {
      if (!p_.AddCircle(c, 3.0 * u_)) return;
      p_.SetColor(pal_.background);
      cairo_fill_preserve(cr_);
      p_.SetColor(color);
      cairo_set_line_width(cr_, 1.5 * u_);
      cairo_stroke(cr_);
    } else {
      if (!p_.AddCircle(c, 2.5 * u_)) return;
      p_.SetColor(color);
      cairo_fill(cr_);
    }
  }

  void DrawAgents() {
    for (int i = 0; i < n_; ++i) {
      const Vec2 c = p_.Px(frame_.positions[i]);
      const double r = scene_.agents[i].radius * t_.scale;
      if (!p_.AddCircle(c, r)) continue;
      p_.SetColor(colors_[i]);
      cairo_fill_preserve(cr_);
      const double outline = std::min(1.5 * u_, 0.3 * r);
      cairo_set_line_width(cr_, outline);
      p_.SetColor(Darker(colors_[i]));
      // Stroke inside the circle so the centre pixels keep the fill colour.
      cairo_new_path(cr_);
      cairo_arc(cr_, c.x(), c.y(), std::max(r - 0.5 * outline, 0.0), 0.0, 2.0 * std::numbers::pi);
      cairo_close_path(cr_);
      cairo_stroke(cr_);
    }
  }

  // Names above the circles, after all of them, so no circle covers a name.
  void DrawNames() {
    for (int i = 0; i < n_; ++i) {
      const Vec2 c = p_.Px(frame_.positions[i]);
      const double r = scene_.agents[i].radius * t_.scale;
      if (!p_.Visible(c, r + 200.0 * u_)) continue;
      p_.Text(scene_.agents[i].name, Vec2(c.x(), c.y() - r - 4.0 * u_), 11.0 * u_, /*centered=*/true, pal_.text,
              /*backdrop=*/false, pal_.background);
    }
  }

  void DrawLabel() {
    p_.Text(LabelText(frame_), Vec2(8.0 * u_, 8.0 * u_ + 13.0 * u_), 13.0 * u_, /*centered=*/false, pal_.text,
            /*backdrop=*/true, pal_.background);
  }

  const RenderScene& scene_;
  const RenderFrame& frame_;
  const RenderOptions& o_;
  const RenderPalette& pal_;
  const RenderTransform& t_;
  cairo_t* cr_;
  Painter p_;
  const double u_;
  const std::vector<Rgb> colors_;
  const int n_;
  Vec2 bmin_, bmax_;
};

// Renders into a new RGB24 image surface.
absl::StatusOr<SurfacePtr> RenderSurface(const RenderScene& scene, const RenderFrame& frame, const RenderOptions& o) {
  if (absl::Status s = ValidateRender(scene, frame, o); !s.ok()) return s;
  absl::StatusOr<RenderTransform> t = MakeTransform(scene, o);
  if (!t.ok()) return t.status();
  SurfacePtr surface(cairo_image_surface_create(CAIRO_FORMAT_RGB24, t->width, t->height));
  if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS) {
    return absl::ResourceExhaustedError(absl::StrCat("cairo: cannot create a ", t->width, "x", t->height, " image: ",
                                                     cairo_status_to_string(cairo_surface_status(surface.get()))));
  }
  ContextPtr cr(cairo_create(surface.get()));
  if (cairo_status(cr.get()) != CAIRO_STATUS_SUCCESS) {
    return absl::InternalError(absl::StrCat("cairo: ", cairo_status_to_string(cairo_status(cr.get()))));
  }
  FrameDrawer(scene, frame, o, *t, cr.get()).DrawAll();
  if (cairo_status(cr.get()) != CAIRO_STATUS_SUCCESS) {
    return absl::InternalError(absl::StrCat("cairo: drawing failed: ", cairo_status_to_string(cairo_status(cr.get()))));
  }
  cr.reset();
  cairo_surface_flush(surface.get());
  return surface;
}

cairo_status_t AppendToString(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

}  // namespace

RenderScene RenderSceneFromScenario(const ScenarioSpec& spec) {
  RenderScene scene;
  scene.bounds = Box{spec.bounds.min, spec.bounds.max};
  scene.walls = spec.Obstacles();
  scene.agents.reserve(spec.agents.size());
  for (const AgentSpec& a : spec.agents) scene.agents.push_back({a.name, a.kind, a.radius, a.goal});
  return scene;
}

RenderFrame RenderFrameFromObservation(const Observation& obs, const Prediction* prediction) {
  RenderFrame frame;
  frame.positions.reserve(obs.agents.size());
  for (const AgentObservation& a : obs.agents) frame.positions.push_back(a.position);
  frame.round = obs.round;
  frame.step = obs.step;
  frame.time = obs.time;
  if (prediction != nullptr) frame.predictions = prediction->trajectories;
  return frame;
}

absl::Status ValidateRender(const RenderScene& scene, const RenderFrame& frame, const RenderOptions& options) {
  if (absl::Status s = CheckOptions(options); !s.ok()) return s;
  if (absl::Status s = CheckScene(scene); !s.ok()) return s;
  if (absl::Status s = CheckFrame(frame, scene.agents.size()); !s.ok()) return s;
  return absl::OkStatus();
}

absl::StatusOr<RenderTransform> ComputeRenderTransform(const RenderScene& scene, const RenderOptions& options) {
  if (absl::Status s = CheckOptions(options); !s.ok()) return s;
  if (absl::Status s = CheckScene(scene); !s.ok()) return s;
  return MakeTransform(scene, options);
}

absl::StatusOr<std::string> RenderPng(const RenderScene& scene, const RenderFrame& frame,
                                      const RenderOptions& options) {
  absl::StatusOr<SurfacePtr> surface = RenderSurface(scene, frame, options);
  if (!surface.ok()) return surface.status();
  std::string png;
  const cairo_status_t status = cairo_surface_write_to_png_stream(surface->get(), AppendToString, &png);
  if (status != CAIRO_STATUS_SUCCESS) {
    return absl::InternalError(absl::StrCat("cairo: PNG encoding failed: ", cairo_status_to_string(status)));
  }
  return png;
}

absl::StatusOr<std::vector<std::uint8_t>> RenderRgb(const RenderScene& scene, const RenderFrame& frame,
                                                    const RenderOptions& options) {
  absl::StatusOr<SurfacePtr> surface = RenderSurface(scene, frame, options);
  if (!surface.ok()) return surface.status();
  cairo_surface_t* s = surface->get();
  const int w = cairo_image_surface_get_width(s), h = cairo_image_surface_get_height(s);
  const int stride = cairo_image_surface_get_stride(s);
  const cairo_format_t format = cairo_image_surface_get_format(s);
  const unsigned char* data = cairo_image_surface_get_data(s);
  if (data == nullptr || (format != CAIRO_FORMAT_RGB24 && format != CAIRO_FORMAT_ARGB32)) {
    return absl::InternalError("cairo: unexpected image surface");
  }
  std::vector<std::uint8_t> rgb(static_cast<size_t>(w) * h * 3);
  // Each pixel is one native-endian uint32: (A or unused) << 24 | R << 16 | G << 8 | B, with
  // R, G, B premultiplied by A in ARGB32 (our surface is RGB24: opaque, nothing to undo).
  for (int row = 0; row < h; ++row) {
    const unsigned char* line = data + static_cast<size_t>(row) * stride;
    std::uint8_t* out = rgb.data() + static_cast<size_t>(row) * w * 3;
    for (int col = 0; col < w; ++col) {
      std::uint32_t px;
      std::memcpy(&px, line + 4 * col, sizeof(px));
      std::uint32_t r = (px >> 16) & 0xFF, g = (px >> 8) & 0xFF, b = px & 0xFF;
      if (format == CAIRO_FORMAT_ARGB32) {
        const std::uint32_t a = px >> 24;
        if (a == 0) {
          r = g = b = 0;
        } else if (a < 255) {
          r = (r * 255 + a / 2) / a, g = (g * 255 + a / 2) / a, b = (b * 255 + a / 2) / a;
        }
      }
      out[3 * col + 0] = static_cast<std::uint8_t>(std::min<std::uint32_t>(r, 255));
      out[3 * col + 1] = static_cast<std::uint8_t>(std::min<std::uint32_t>(g, 255));
      out[3 * col + 2] = static_cast<std::uint8_t>(std::min<std::uint32_t>(b, 255));
    }
  }
  return rgb;
}

}  // namespace atom::env
