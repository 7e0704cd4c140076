// render_png: the picture decodes, has the requested size, shows the particles in their colours
// and in the right depth order, and is the same bytes every time. Also writes example pictures
// of a small scene into the build folder (png_renderer_example_*.png) to look at.
// Cairo's folder is not on this target's include path (tridem_output links Cairo privately), but
// it sits under /usr/include, and the link line gets Cairo from tridem_output.
#include <cairo/cairo.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "tridem/math/quat.hpp"
#include "tridem/output/png_renderer.hpp"

namespace fs = std::filesystem;
using namespace tridem;

// Under TRIDEM_SANITIZE: fontconfig (Cairo's text) keeps its configuration in process-wide caches
// that it frees only in FcFini(), which Cairo never calls; LeakSanitizer would report them. Not
// ours, so not reported. Without a sanitizer this function is never called.
extern "C" const char* __lsan_default_suppressions() { return "leak:libfontconfig.so\n"; }

namespace {

// Body colours of the renderer's palette (Tableau 10): body id % 10.
constexpr std::uint32_t palette_hex[10] = {0x4e79a7, 0xf28e2b, 0xe15759, 0x76b7b2, 0x59a14f,
                                           0xedc948, 0xb07aa1, 0xff9da7, 0x9c755f, 0x8cd17d};

FrameMesh box(std::uint32_t body, bool obstacle, const Vec3& lo, const Vec3& hi,
              const Quat& q = {}) {
  FrameMesh m{};
  m.body = body;
  m.obstacle = obstacle;
  m.centre = 0.5 * (lo + hi);
  for (int k = 0; k < 8; ++k) {
    const Vec3 p{k & 1 ? hi.x : lo.x, k & 2 ? hi.y : lo.y, k & 4 ? hi.z : lo.z};
    m.vertices.push_back(m.centre + rotate(q, p - m.centre));
  }
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  m.velocity = m.angular_velocity = {0, 0, 0};
  return m;
}

FrameSphere sphere(std::uint32_t body, const Vec3& c, double r, const Vec3& v = {0, 0, 0}) {
  return {body, c, r, v, {0, 0, 0}};
}

// 50 spheres and a few turned cubes above a box floor (the example picture).
Frame small_scene() {
  Frame f;
  f.time = 0.125;
  f.step = 12500;
  f.meshes.push_back(box(0, true, {-0.6, -0.6, -0.05}, {0.6, 0.6, 0.0}));
  for (int i = 0; i < 4; ++i) {
    const double x = -0.35 + 0.23 * i;
    const Quat q = Quat::from_axis_angle({1.0, 0.5 * i, 0.3}, 0.4 + 0.5 * i);
    FrameMesh c = box(1 + i, false, {x - 0.07, -0.07, 0.08}, {x + 0.07, 0.07, 0.22}, q);
    c.velocity = {0, 0, -0.3 * i};
    f.meshes.push_back(c);
  }
  std::uint32_t id = 10;
  for (int layer = 0; layer < 2; ++layer)
    for (int j = 0; j < 5; ++j)
      for (int i = 0; i < 5; ++i) {
        const Vec3 c{-0.4 + 0.2 * i + 0.05 * layer, -0.4 + 0.2 * j + 0.05 * layer,
                     0.05 + 0.3 + 0.12 * layer + 0.01 * ((i * 7 + j * 3) % 5)};
        f.spheres.push_back(sphere(id, c, 0.05, {0, 0, -0.1 * (i + j)}));
        ++id;
      }
  return f;
}

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint32_t> rgb;  // 0xRRGGBB, row by row
  std::uint32_t at(int x, int y) const { return rgb[static_cast<std::size_t>(y * width + x)]; }
};

// Decodes with Cairo's own PNG reader, as a user's viewer would.
bool decode(const fs::path& p, Image& img) {
  cairo_surface_t* s = cairo_image_surface_create_from_png(p.c_str());
  const std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> guard(
      s, cairo_surface_destroy);
  if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) return false;
  img.width = cairo_image_surface_get_width(s);
  img.height = cairo_image_surface_get_height(s);
  const int stride = cairo_image_surface_get_stride(s);
  const unsigned char* data = cairo_image_surface_get_data(s);
  img.rgb.clear();
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      std::uint32_t px;
      std::memcpy(&px, data + y * stride + 4 * x, 4);
      img.rgb.push_back(px & 0xffffff);
    }
  return true;
}

double channel(std::uint32_t c, int shift) { return static_cast<double>((c >> shift) & 0xff); }

// A shade of `base` (the same colour darker or lighter, as Lambert shading makes it): the
// chromaticities agree.
bool shade_of(std::uint32_t px, std::uint32_t base, double tol = 0.025) {
  const double r = channel(px, 16), g = channel(px, 8), b = channel(px, 0);
  const double R = channel(base, 16), G = channel(base, 8), B = channel(base, 0);
  const double s = r + g + b, S = R + G + B;
  if (s < 60.0 || s > 740.0) return false;  // too dark or too white to tell
  return std::abs(r / s - R / S) < tol && std::abs(g / s - G / S) < tol &&
         std::abs(b / s - B / S) < tol;
}

std::size_t count(const Image& img, auto pred, int y0 = 0) {
  std::size_t n = 0;
  for (int y = y0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) n += pred(img.at(x, y)) ? 1 : 0;
  return n;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class Render : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("tridem_png_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  Image render(const Frame& f, const RenderOptions& o, const std::string& name = "p.png") {
    const auto r = render_png(f, o, dir_ / name);
    EXPECT_TRUE(r) << (r ? "" : r.error().message);
    Image img;
    EXPECT_TRUE(decode(dir_ / name, img)) << name;
    return img;
  }
  fs::path dir_;
};

TEST_F(Render, DecodesAtTheRequestedSizeAndIsNotBlank) {
  RenderOptions o;
  o.width = 640;
  o.height = 400;
  const Image img = render(small_scene(), o);
  EXPECT_EQ(img.width, 640);
  EXPECT_EQ(img.height, 400);
  const std::size_t drawn = count(img, [](std::uint32_t c) { return c != 0xffffff; });
  EXPECT_GT(drawn, img.rgb.size() / 10) << drawn;
  // Every palette colour in use shows: spheres 10..59 use all ten, the cubes 1..4.
  for (int k = 0; k < 10; ++k) {
    const std::size_t n = count(img, [&](std::uint32_t c) { return shade_of(c, palette_hex[k]); });
    EXPECT_GT(n, 100u) << "palette colour " << k;
  }
  // The default size.
  const Image big = render(small_scene(), RenderOptions{}, "big.png");
  EXPECT_EQ(big.width, 1024);
  EXPECT_EQ(big.height, 768);
}

TEST_F(Render, SameFrameSameBytes) {
  const Frame f = small_scene();
  for (const RenderView v : {RenderView::front, RenderView::iso, RenderView::top}) {
    RenderOptions o;
    o.view = v;
    o.width = 320;
    o.height = 240;
    ASSERT_TRUE(render_png(f, o, dir_ / "a.png"));
    ASSERT_TRUE(render_png(f, o, dir_ / "b.png"));
    const std::string a = read_file(dir_ / "a.png");
    EXPECT_GT(a.size(), 1000u);
    EXPECT_EQ(a, read_file(dir_ / "b.png"));
    auto bytes = render_png_bytes(f, o);
    ASSERT_TRUE(bytes);
    EXPECT_EQ(*bytes, a);
  }
  // ... and the views are different pictures.
  RenderOptions front, top;
  top.view = RenderView::top;
  EXPECT_NE(*render_png_bytes(f, front), *render_png_bytes(f, top));
}

// Two spheres on one line of sight: the near one (body 2, red) must cover the far one (body 0,
// blue), whichever order the frame lists them in. Same for two cubes.
TEST_F(Render, NearHidesFar) {
  for (int order = 0; order < 2; ++order) {
    Frame f;
    FrameSphere near_s = sphere(2, {0, -1, 0}, 0.5), far_s = sphere(0, {0, 1, 0}, 0.5);
    f.spheres = order == 0 ? std::vector{near_s, far_s} : std::vector{far_s, near_s};
    RenderOptions o;
    o.width = o.height = 200;
    o.caption = false;
    const Image img = render(f, o);
    EXPECT_TRUE(shade_of(img.at(130, 130), palette_hex[2], 0.06)) << std::hex << img.at(130, 130);
    EXPECT_EQ(count(img, [](std::uint32_t c) { return shade_of(c, palette_hex[0]); }), 0u);

    Frame g;
    FrameMesh near_c = box(2, false, {-1, -2, -1}, {1, -1, 1});
    FrameMesh far_c = box(0, false, {-1.2, 1, -1.2}, {1.2, 2, 1.2});  // a blue rim shows
    g.meshes = order == 0 ? std::vector{near_c, far_c} : std::vector{far_c, near_c};
    const Image cubes = render(g, o);
    EXPECT_TRUE(shade_of(cubes.at(100, 100), palette_hex[2], 0.06));
    EXPECT_GT(count(cubes, [](std::uint32_t c) { return shade_of(c, palette_hex[0]); }), 0u);
  }
}

// A sphere standing on the far half of a big opaque floor, seen from above at an angle: the
// floor's one big top triangle pair has its centroid nearer than the sphere, so an uncut
// painter's algorithm would paint the floor over it.
TEST_F(Render, BigTrianglesDoNotCoverWhatStandsOnThem) {
  Frame f;
  f.meshes.push_back(box(0, true, {-5, -5, -0.1}, {5, 5, 0}));
  f.spheres.push_back(sphere(2, {-4, 4, 0.3}, 0.3));  // far corner seen from the iso camera
  RenderOptions o;
  o.view = RenderView::iso;
  o.obstacle_opacity = 1.0;
  o.width = 400;
  o.height = 300;
  const Image img = render(f, o);
  EXPECT_GT(count(img, [](std::uint32_t c) { return shade_of(c, palette_hex[2]); }), 30u);
}

TEST_F(Render, ColourBySpeedUsesTheWholeScale) {
  Frame f;
  f.spheres = {sphere(0, {-1, 0, 0}, 0.4, {0, 0, 0}), sphere(1, {1, 0, 0}, 0.4, {0, 0, -3})};
  RenderOptions o;
  o.colour = RenderColour::speed;
  o.width = 300;
  o.height = 200;
  const Image img = render(f, o);
  // Viridis: the slow sphere dark purple (0x440154 shades), the fast one yellow (0xfde725).
  EXPECT_GT(count(img, [](std::uint32_t c) { return shade_of(c, 0x440154, 0.05); }), 50u);
  EXPECT_GT(count(img, [](std::uint32_t c) { return shade_of(c, 0xfde725, 0.05); }), 50u);
  EXPECT_EQ(count(img, [](std::uint32_t c) { return shade_of(c, palette_hex[0]); }), 0u);
}

TEST_F(Render, CaptionAndEmptyFrame) {
  RenderOptions o;
  o.width = 400;
  o.height = 300;
  const Image with = render(Frame{}, o, "with.png");
  EXPECT_GT(count(with, [](std::uint32_t c) { return c != 0xffffff; }), 50u);  // the text
  o.caption = false;
  const Image without = render(Frame{}, o, "without.png");
  EXPECT_EQ(count(without, [](std::uint32_t c) { return c != 0xffffff; }), 0u);
}

TEST_F(Render, NonFiniteGeometryIsSkippedNotFatal) {
  Frame f = small_scene();
  f.spheres[3].centre.x = NAN;
  f.meshes[1].vertices[0].z = INFINITY;
  f.meshes[2].triangles[0][0] = 1000;  // a bad index: that mesh is left out
  RenderOptions o;
  o.width = 320;
  o.height = 240;
  const Image img = render(f, o);
  EXPECT_GT(count(img, [](std::uint32_t c) { return c != 0xffffff; }), img.rgb.size() / 20);
}

TEST_F(Render, ErrorsNameTheProblem) {
  RenderOptions o;
  o.width = 0;
  auto r = render_png_bytes(Frame{}, o);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("width"), std::string::npos);
  o = {};
  o.fit_box = std::array<Vec3, 2>{Vec3{1, 0, 0}, Vec3{0, 1, 1}};
  EXPECT_FALSE(render_png_bytes(Frame{}, o));
  std::ofstream(dir_ / "plain_file") << "x";
  auto w = render_png(Frame{}, RenderOptions{}, dir_ / "plain_file" / "x.png");
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().message.find("plain_file/x.png"), std::string::npos) << w.error().message;
}

TEST_F(Render, FitBoxKeepsTheCameraStill) {
  // The same sphere at two places inside one fit box: the pictures differ (it moved); with
  // auto-fit both would be the same centred disc.
  Frame a, b;
  a.spheres = {sphere(0, {-1, 0, 0}, 0.2)};
  b.spheres = {sphere(0, {1, 0, 0}, 0.2)};
  RenderOptions o;
  o.caption = false;
  o.width = o.height = 100;
  EXPECT_EQ(*render_png_bytes(a, o), *render_png_bytes(b, o));
  o.fit_box = std::array<Vec3, 2>{Vec3{-2, -2, -2}, Vec3{2, 2, 2}};
  EXPECT_NE(*render_png_bytes(a, o), *render_png_bytes(b, o));
}

// Pictures to look at (not compared): the small scene from the front, iso and top, coloured
// by body and by speed.
TEST(RenderExample, WritesPicturesIntoTheBuildFolder) {
  const fs::path out = fs::path(TRIDEM_BINARY_DIR) / "png_renderer_example";
  fs::create_directories(out);
  const Frame f = small_scene();
  for (const auto& [name, view] : {std::pair{"front", RenderView::front},
                                   {"iso", RenderView::iso},
                                   {"top", RenderView::top}}) {
    RenderOptions o;
    o.view = view;
    ASSERT_TRUE(render_png(f, o, out / (std::string(name) + ".png")));
  }
  RenderOptions speed;
  speed.view = RenderView::iso;
  speed.colour = RenderColour::speed;
  ASSERT_TRUE(render_png(f, speed, out / "iso_speed.png"));
}

}  // namespace
