// A painter's-algorithm renderer on a Cairo image surface (the method is described in
// png_renderer.hpp; this file explains the choices made along the way).
#include "tridem/output/png_renderer.hpp"

#include <cairo.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <utility>
#include <vector>

#include "../io/atomic_file.hpp"

namespace tridem {

namespace {

struct Rgb {
  double r, g, b;
};

Rgb operator*(const Rgb& c, double s) { return {c.r * s, c.g * s, c.b * s}; }
Rgb mix(const Rgb& a, const Rgb& b, double t) {
  return {a.r + (b.r - a.r) * t, a.g + (b.g - a.g) * t, a.b + (b.b - a.b) * t};
}
constexpr Rgb hex(std::uint32_t v) {
  return {static_cast<double>((v >> 16) & 0xff) / 255.0,
          static_cast<double>((v >> 8) & 0xff) / 255.0, static_cast<double>(v & 0xff) / 255.0};
}

// Tableau 10 with its grey swapped for a light green: grey is the obstacles' colour.
constexpr Rgb palette[10] = {hex(0x4e79a7), hex(0xf28e2b), hex(0xe15759), hex(0x76b7b2),
                             hex(0x59a14f), hex(0xedc948), hex(0xb07aa1), hex(0xff9da7),
                             hex(0x9c755f), hex(0x8cd17d)};

// Viridis at 0, 0.1, ..., 1: perceptually uniform and readable in grey print.
constexpr Rgb viridis[11] = {hex(0x440154), hex(0x482475), hex(0x414487), hex(0x355f8d),
                             hex(0x2a788e), hex(0x21918c), hex(0x22a884), hex(0x44bf70),
                             hex(0x7ad151), hex(0xbddf26), hex(0xfde725)};

Rgb colour_map(double t) {
  t = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0) * 10.0;
  const int i = std::min(static_cast<int>(t), 9);
  return mix(viridis[i], viridis[i + 1], t - i);
}

constexpr Rgb obstacle_grey{0.62, 0.62, 0.64};
constexpr Rgb edge_grey{0.25, 0.25, 0.27};
constexpr double ambient = 0.3;
// Pieces longer than this on screen are cut before sorting (pixels).
constexpr double max_piece_px = 24.0;
constexpr int max_cuts = 6;  // 4^6 pieces at most per triangle

struct Camera {
  Vec3 right, up, dir;  // dir points into the picture
  Vec3 light;           // towards the light, unit
};

Camera make_camera(RenderView view) {
  Vec3 dir{0, 1, 0}, world_up{0, 0, 1};
  if (view == RenderView::iso) dir = normalized(Vec3{-1, 1, -1});
  if (view == RenderView::top) dir = {0, 0, -1}, world_up = {0, 1, 0};
  const Vec3 right = normalized(cross(dir, world_up));
  const Vec3 up = cross(right, dir);
  // Above-left and behind the viewer: faces turned to the viewer are lit, their tops the most.
  const Vec3 light = normalized(-0.35 * right + 0.6 * up - 0.7 * dir);
  return {right, up, dir, light};
}

struct Screen {
  double x, y, depth;
};

struct Transform {
  Camera cam;
  double scale, uc, vc, cx, cy;
  Screen operator()(const Vec3& p) const {
    return {cx + (dot(p, cam.right) - uc) * scale, cy - (dot(p, cam.up) - vc) * scale,
            dot(p, cam.dir)};
  }
};

enum class Kind : std::uint8_t { particle, obstacle, edge, disc };

// One thing to paint. Triangles use all three corners, edges two, discs one (radius in r_px).
struct Item {
  double depth;
  std::uint32_t order;  // insertion order: breaks depth ties the same way every time
  Kind kind;
  Rgb colour;
  double x[3], y[3];
  double r_px;
};

double shade(const Vec3& normal, const Camera& cam) {
  return ambient + (1.0 - ambient) * std::max(0.0, dot(normal, cam.light));
}

bool finite(const Vec3& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

class Scene {
 public:
  explicit Scene(const Transform& t) : t_(t) {}

  // A triangle, cut in four (recursively, in world space: the camera is orthographic, so
  // screen midpoints are projected midpoints) while it is long on screen.
  void triangle(const Vec3& a, const Vec3& b, const Vec3& c, Kind kind, const Rgb& colour,
                int cuts = 0) {
    const Screen sa = t_(a), sb = t_(b), sc = t_(c);
    const double longest =
        std::max({std::hypot(sa.x - sb.x, sa.y - sb.y), std::hypot(sb.x - sc.x, sb.y - sc.y),
                  std::hypot(sc.x - sa.x, sc.y - sa.y)});
    if (longest > max_piece_px && cuts < max_cuts) {
      const Vec3 ab = 0.5 * (a + b), bc = 0.5 * (b + c), ca = 0.5 * (c + a);
      triangle(a, ab, ca, kind, colour, cuts + 1);
      triangle(ab, b, bc, kind, colour, cuts + 1);
      triangle(ca, bc, c, kind, colour, cuts + 1);
      triangle(ab, bc, ca, kind, colour, cuts + 1);
      return;
    }
    items_.push_back({(sa.depth + sb.depth + sc.depth) / 3.0,
                      next(),
                      kind,
                      colour,
                      {sa.x, sb.x, sc.x},
                      {sa.y, sb.y, sc.y},
                      0.0});
  }

  void edge(const Vec3& a, const Vec3& b) {
    const Screen sa = t_(a), sb = t_(b);
    const double length = std::hypot(sa.x - sb.x, sa.y - sb.y);
    const int pieces = std::clamp(static_cast<int>(std::ceil(length / max_piece_px)), 1, 64);
    for (int i = 0; i < pieces; ++i) {
      const Vec3 p = a + (b - a) * (static_cast<double>(i) / pieces);
      const Vec3 q = a + (b - a) * (static_cast<double>(i + 1) / pieces);
      const Screen sp = t_(p), sq = t_(q);
      items_.push_back({0.5 * (sp.depth + sq.depth),
                        next(),
                        Kind::edge,
                        edge_grey,
                        {sp.x, sq.x, 0.0},
                        {sp.y, sq.y, 0.0},
                        0.0});
    }
  }

  void disc(const Vec3& centre, double radius, const Rgb& colour) {
    const Screen s = t_(centre);
    items_.push_back(
        {s.depth, next(), Kind::disc, colour, {s.x, 0, 0}, {s.y, 0, 0}, radius * t_.scale});
  }

  // Far to near; equal depths in insertion order.
  std::vector<Item>& sorted() {
    std::sort(items_.begin(), items_.end(), [](const Item& p, const Item& q) {
      if (p.depth != q.depth) return p.depth > q.depth;
      return p.order < q.order;
    });
    return items_;
  }

 private:
  std::uint32_t next() { return counter_++; }
  Transform t_;
  std::vector<Item> items_;
  std::uint32_t counter_ = 0;
};

// What an obstacle's edges tell: whether it is closed and consistently oriented (every edge
// shared by two triangles that run along it in opposite directions), and its feature edges:
// boundary edges, edges of more than two triangles and creases sharper than 30 degrees, the
// outline that gives a semi-transparent obstacle its shape.
struct Outline {
  bool closed = true;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> features;
};

Outline outline(const FrameMesh& mesh) {
  struct EdgeUse {
    std::vector<Vec3> normals;
    int direction = 0;  // +1 for each triangle that runs low -> high index, -1 for high -> low
  };
  std::map<std::pair<std::uint32_t, std::uint32_t>, EdgeUse> edges;
  for (const auto& t : mesh.triangles) {
    const Vec3 n = normalized(cross(mesh.vertices[t[1]] - mesh.vertices[t[0]],
                                    mesh.vertices[t[2]] - mesh.vertices[t[0]]));
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t i = t[k], j = t[(k + 1) % 3];
      EdgeUse& use = edges[{std::min(i, j), std::max(i, j)}];
      use.normals.push_back(n);
      use.direction += i < j ? 1 : -1;
    }
  }
  const double cos_crease = std::cos(30.0 * 3.14159265358979323846 / 180.0);
  Outline out;
  out.closed = !edges.empty();
  for (const auto& [e, use] : edges) {
    const auto& ns = use.normals;
    if (ns.size() != 2 || use.direction != 0) out.closed = false;
    if (ns.size() != 2 || std::abs(dot(ns[0], ns[1])) < cos_crease) out.features.push_back(e);
  }
  return out;
}

bool valid_mesh(const FrameMesh& mesh) {
  for (const auto& t : mesh.triangles)
    for (const std::uint32_t i : t)
      if (i >= mesh.vertices.size()) return false;
  return true;
}

void put_number(std::string& out, double v, int precision) {
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, precision);
  out.append(buf, r.ptr);
}

std::string plural(std::size_t n, const char* word) {
  return std::to_string(n) + " " + word + (n == 1 ? "" : "s");
}

cairo_status_t append_to_string(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

void set_rgb(cairo_t* cr, const Rgb& c, double alpha = 1.0) {
  cairo_set_source_rgba(cr, std::clamp(c.r, 0.0, 1.0), std::clamp(c.g, 0.0, 1.0),
                        std::clamp(c.b, 0.0, 1.0), alpha);
}

Result<void> check(const RenderOptions& o) {
  const auto bad = [](const std::string& what) { return Error{"render options: " + what}; };
  if (o.width < 16 || o.width > 16384 || o.height < 16 || o.height > 16384)
    return bad("width and height must be 16 to 16384 pixels, not " + std::to_string(o.width) +
               " x " + std::to_string(o.height));
  if (!(o.margin >= 0.0 && o.margin <= 0.45)) return bad("margin must be 0 to 0.45");
  if (!(o.obstacle_opacity >= 0.0 && o.obstacle_opacity <= 1.0))
    return bad("obstacle_opacity must be 0 to 1");
  if (!(o.max_speed >= 0.0 && std::isfinite(o.max_speed)))
    return bad("max_speed must be finite and >= 0");
  if (o.fit_box) {
    const auto& [lo, hi] = *o.fit_box;
    if (!finite(lo) || !finite(hi) || lo.x > hi.x || lo.y > hi.y || lo.z > hi.z)
      return bad("fit_box must be finite with min <= max");
  }
  return {};
}

}  // namespace

Result<std::string> render_png_bytes(const Frame& frame, const RenderOptions& options) {
  if (auto ok = check(options); !ok) return ok.error();
  const Camera cam = make_camera(options.view);
  const double width = options.width, height = options.height;

  // What is drawn: finite geometry only, so that a picture of a run that blew up still shows
  // the rest (the caption counts what was left out).
  std::size_t skipped = 0, n_particles = 0, n_obstacles = 0, n_spheres = 0;
  std::vector<const FrameMesh*> meshes;
  for (const FrameMesh& m : frame.meshes) {
    (m.obstacle ? n_obstacles : n_particles)++;
    if (valid_mesh(m)) {
      meshes.push_back(&m);
    } else {
      ++skipped;
    }
  }
  std::vector<const FrameSphere*> spheres;
  for (const FrameSphere& s : frame.spheres) {
    ++n_spheres;
    if (finite(s.centre) && std::isfinite(s.radius) && s.radius > 0.0) {
      spheres.push_back(&s);
    } else {
      ++skipped;
    }
  }

  // Bounds in camera coordinates (u right, v up).
  double u0 = INFINITY, u1 = -INFINITY, v0 = INFINITY, v1 = -INFINITY;
  const auto grow = [&](const Vec3& p, double r) {
    const double u = dot(p, cam.right), v = dot(p, cam.up);
    u0 = std::min(u0, u - r), u1 = std::max(u1, u + r);
    v0 = std::min(v0, v - r), v1 = std::max(v1, v + r);
  };
  if (options.fit_box) {
    const auto& [lo, hi] = *options.fit_box;
    for (int k = 0; k < 8; ++k)
      grow({k & 1 ? hi.x : lo.x, k & 2 ? hi.y : lo.y, k & 4 ? hi.z : lo.z}, 0.0);
  } else {
    for (const FrameMesh* m : meshes)
      for (const auto& t : m->triangles)
        for (const std::uint32_t i : t)
          if (finite(m->vertices[i])) grow(m->vertices[i], 0.0);
    for (const FrameSphere* s : spheres) grow(s->centre, s->radius);
  }
  if (!(u0 <= u1)) u0 = -0.5, u1 = 0.5, v0 = -0.5, v1 = 0.5;  // nothing to frame

  const double font_px = std::max(11.0, std::round(height / 48.0));
  const double caption_px = options.caption ? std::round(font_px * 1.8) : 0.0;
  const double plot_h = height - caption_px;
  const double margin_px = options.margin * std::min(width, plot_h);
  const double extent_u = std::max(u1 - u0, 1e-12 * std::max(1.0, std::abs(u0)));
  const double extent_v = std::max(v1 - v0, 1e-12 * std::max(1.0, std::abs(v0)));
  double scale =
      std::min((width - 2.0 * margin_px) / extent_u, (plot_h - 2.0 * margin_px) / extent_v);
  if (!(scale > 0.0) || !std::isfinite(scale)) scale = 1.0;
  const Transform transform{
      cam, scale, 0.5 * (u0 + u1), 0.5 * (v0 + v1), 0.5 * width, caption_px + 0.5 * plot_h};

  // Colours by body id or by speed (particles and spheres: obstacles set no scale).
  double max_speed = options.max_speed;
  if (options.colour == RenderColour::speed && max_speed == 0.0) {
    for (const FrameMesh* m : meshes)
      if (!m->obstacle && finite(m->velocity)) max_speed = std::max(max_speed, norm(m->velocity));
    for (const FrameSphere* s : spheres)
      if (finite(s->velocity)) max_speed = std::max(max_speed, norm(s->velocity));
  }
  const auto body_colour = [&](std::uint32_t body, const Vec3& velocity) {
    if (options.colour == RenderColour::body) return palette[body % 10];
    return colour_map(max_speed > 0.0 ? norm(velocity) / max_speed : 0.0);
  };

  Scene scene(transform);
  for (const FrameMesh* m : meshes) {
    const Rgb base = m->obstacle ? obstacle_grey : body_colour(m->body, m->velocity);
    // Particles are closed (validated before they are simulated), obstacles may be open
    // surfaces. Closed meshes show only their front faces: a thick hopper wall is then one
    // veil over the particles, not two. Open ones are drawn from both sides.
    const Outline edges = m->obstacle ? outline(*m) : Outline{};
    const bool two_sided = !edges.closed;
    for (const auto& t : m->triangles) {
      const Vec3 &a = m->vertices[t[0]], &b = m->vertices[t[1]], &c = m->vertices[t[2]];
      if (!finite(a) || !finite(b) || !finite(c)) continue;
      Vec3 n = normalized(cross(b - a, c - a));
      const double facing = dot(n, cam.dir);
      if (two_sided && facing > 0.0) n = -n;  // light the side that faces the viewer
      // Back faces, and faces seen edge-on or degenerate (no area on screen), are skipped.
      if (!(dot(n, cam.dir) < 0.0)) continue;
      scene.triangle(a, b, c, m->obstacle ? Kind::obstacle : Kind::particle, base * shade(n, cam));
    }
    for (const auto& [i, j] : edges.features)
      if (finite(m->vertices[i]) && finite(m->vertices[j]))
        scene.edge(m->vertices[i], m->vertices[j]);
  }
  for (const FrameSphere* s : spheres)
    scene.disc(s->centre, s->radius, body_colour(s->body, s->velocity));

  cairo_surface_t* surface =
      cairo_image_surface_create(CAIRO_FORMAT_RGB24, options.width, options.height);
  const std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> surface_guard(
      surface, cairo_surface_destroy);
  cairo_t* cr = cairo_create(surface);
  const std::unique_ptr<cairo_t, decltype(&cairo_destroy)> cr_guard(cr, cairo_destroy);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);

  // Highlight of the sphere discs: where the light's direction meets the screen.
  const double light_x = dot(cam.light, cam.right), light_y = -dot(cam.light, cam.up);
  const double edge_px = std::max(1.0, width / 1024.0);
  for (const Item& it : scene.sorted()) {
    switch (it.kind) {
      case Kind::particle:
        // Filled and stroked in the same colour: the stroke covers the hairline seams that
        // antialiasing leaves between neighbouring triangles.
        cairo_move_to(cr, it.x[0], it.y[0]);
        cairo_line_to(cr, it.x[1], it.y[1]);
        cairo_line_to(cr, it.x[2], it.y[2]);
        cairo_close_path(cr);
        set_rgb(cr, it.colour);
        cairo_fill_preserve(cr);
        cairo_set_line_width(cr, 1.0);
        cairo_stroke(cr);
        break;
      case Kind::obstacle:
        // Semi-transparent pieces cannot be stroked (overlaps would show darker), so they are
        // filled without antialiasing: pixel-centre sampling tiles shared edges exactly.
        cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE);
        cairo_move_to(cr, it.x[0], it.y[0]);
        cairo_line_to(cr, it.x[1], it.y[1]);
        cairo_line_to(cr, it.x[2], it.y[2]);
        cairo_close_path(cr);
        set_rgb(cr, it.colour, options.obstacle_opacity);
        cairo_fill(cr);
        cairo_set_antialias(cr, CAIRO_ANTIALIAS_DEFAULT);
        break;
      case Kind::edge:
        cairo_move_to(cr, it.x[0], it.y[0]);
        cairo_line_to(cr, it.x[1], it.y[1]);
        set_rgb(cr, it.colour, std::min(1.0, 0.3 + options.obstacle_opacity));
        cairo_set_line_width(cr, edge_px);
        cairo_stroke(cr);
        break;
      case Kind::disc: {
        const double r = std::max(it.r_px, 0.75);
        const double hx = it.x[0] + 0.45 * r * light_x, hy = it.y[0] + 0.45 * r * light_y;
        cairo_pattern_t* g = cairo_pattern_create_radial(hx, hy, 0.0, it.x[0], it.y[0], r);
        const Rgb lit = it.colour * (ambient + (1.0 - ambient));
        cairo_pattern_add_color_stop_rgb(g, 0.0, std::min(1.0, lit.r * 0.7 + 0.3),
                                         std::min(1.0, lit.g * 0.7 + 0.3),
                                         std::min(1.0, lit.b * 0.7 + 0.3));
        cairo_pattern_add_color_stop_rgb(g, 0.55, it.colour.r * 0.9, it.colour.g * 0.9,
                                         it.colour.b * 0.9);
        cairo_pattern_add_color_stop_rgb(g, 1.0, it.colour.r * ambient * 1.2,
                                         it.colour.g * ambient * 1.2, it.colour.b * ambient * 1.2);
        cairo_set_source(cr, g);
        cairo_arc(cr, it.x[0], it.y[0], r, 0.0, 2.0 * 3.14159265358979323846);
        cairo_fill(cr);
        cairo_pattern_destroy(g);
        break;
      }
    }
  }

  if (options.caption) {
    std::string text = "t = ";
    put_number(text, frame.time, 6);
    text += " s   step " + std::to_string(frame.step) + "   " +
            plural(n_particles, "mesh particle") + ", " + plural(n_spheres, "sphere") + ", " +
            plural(n_obstacles, "obstacle");
    if (skipped > 0) text += "   (" + std::to_string(skipped) + " not drawn: non-finite or bad)";
    // An opaque band, so that a particle under the caption cannot make it unreadable.
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_rectangle(cr, 0, 0, width, caption_px);
    cairo_fill(cr);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, font_px);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    const double baseline = std::round(0.5 * caption_px + 0.35 * font_px);
    cairo_move_to(cr, std::round(0.6 * font_px), baseline);
    cairo_show_text(cr, text.c_str());
    cairo_text_extents_t text_ext;
    cairo_text_extents(cr, text.c_str(), &text_ext);
    const double text_end = std::round(0.6 * font_px) + text_ext.x_advance;
    if (options.colour == RenderColour::speed) {
      // The colour scale at the right end of the caption: 0 ... max_speed m/s.
      std::string hi;
      put_number(hi, max_speed, 3);
      hi += " m/s";
      cairo_text_extents_t ext;
      cairo_text_extents(cr, hi.c_str(), &ext);
      const double bar_w = std::round(8.0 * font_px), bar_h = std::round(0.8 * font_px);
      const double x1 = width - std::round(0.6 * font_px) - ext.x_advance;
      const double bar_x = x1 - std::round(0.4 * font_px) - bar_w;
      cairo_text_extents_t zero_ext;
      cairo_text_extents(cr, "0", &zero_ext);
      const double zero_x = bar_x - std::round(0.4 * font_px) - zero_ext.x_advance;
      // In a narrow picture the caption wins and the scale is left out.
      if (zero_x >= text_end + font_px) {
        cairo_move_to(cr, zero_x, baseline);
        cairo_show_text(cr, "0");
        cairo_move_to(cr, x1, baseline);
        cairo_show_text(cr, hi.c_str());
        cairo_pattern_t* g = cairo_pattern_create_linear(bar_x, 0, bar_x + bar_w, 0);
        for (int i = 0; i <= 10; ++i)
          cairo_pattern_add_color_stop_rgb(g, i / 10.0, viridis[i].r, viridis[i].g, viridis[i].b);
        cairo_set_source(cr, g);
        cairo_rectangle(cr, bar_x, baseline - bar_h, bar_w, bar_h);
        cairo_fill(cr);
        cairo_pattern_destroy(g);
      }
    }
  }

  cairo_surface_flush(surface);
  if (cairo_status(cr) != CAIRO_STATUS_SUCCESS)
    return Error{std::string("PNG rendering failed: ") + cairo_status_to_string(cairo_status(cr))};
  std::string png;
  const cairo_status_t status = cairo_surface_write_to_png_stream(surface, append_to_string, &png);
  if (status != CAIRO_STATUS_SUCCESS)
    return Error{std::string("PNG encoding failed: ") + cairo_status_to_string(status)};
  return png;
}

Result<void> render_png(const Frame& frame, const RenderOptions& options,
                        const std::filesystem::path& path) {
  auto png = render_png_bytes(frame, options);
  if (!png) return Error{path.string() + ": " + png.error().message};
  return io_detail::write_file_atomic(path, *png);
}

}  // namespace tridem
