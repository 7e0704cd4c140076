// Figures: the image grid and the histograms decode at the size figures.hpp documents, show
// their panels where its layout formulas put them, count values outside the range instead of
// binning them, reject bad arguments with messages that name the problem, and are written
// atomically. Also writes example figures into the build folder (figures_example_*.png).
#include <cairo.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "tridem/output/figures.hpp"
#include "tridem/output/png_renderer.hpp"

namespace fs = std::filesystem;
using namespace tridem;

// Under TRIDEM_SANITIZE: fontconfig keeps process-wide caches that only FcFini() frees, which
// Cairo never calls (see png_renderer_test.cpp). Without a sanitizer this is never called.
extern "C" const char* __lsan_default_suppressions() { return "leak:libfontconfig.so\n"; }

namespace {

// The layout constants of figures.hpp.
constexpr int title_band = 36;
constexpr int pad = 8;
constexpr int label_band = 24;
constexpr std::uint32_t bar_colour = 0x4e79a7;

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint32_t> rgb;
  std::uint32_t at(int x, int y) const { return rgb[static_cast<std::size_t>(y) * width + x]; }
};

struct Cursor {
  const std::string* bytes;
  std::size_t pos;
};

cairo_status_t read_bytes(void* closure, unsigned char* data, unsigned int length) {
  auto* c = static_cast<Cursor*>(closure);
  if (c->bytes->size() - c->pos < length) return CAIRO_STATUS_READ_ERROR;
  std::memcpy(data, c->bytes->data() + c->pos, length);
  c->pos += length;
  return CAIRO_STATUS_SUCCESS;
}

cairo_status_t append_bytes(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

bool decode(const std::string& png, Image& img) {
  Cursor cursor{&png, 0};
  cairo_surface_t* s = cairo_image_surface_create_from_png_stream(read_bytes, &cursor);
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

Image decoded(const std::string& png) {
  Image img;
  EXPECT_TRUE(decode(png, img));
  return img;
}

// A width x height PNG of one colour, made with Cairo.
std::string solid_png(int width, int height, double r, double g, double b) {
  cairo_surface_t* s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height);
  cairo_t* cr = cairo_create(s);
  cairo_set_source_rgb(cr, r, g, b);
  cairo_paint(cr);
  cairo_destroy(cr);
  std::string png;
  EXPECT_EQ(cairo_surface_write_to_png_stream(s, append_bytes, &png), CAIRO_STATUS_SUCCESS);
  cairo_surface_destroy(s);
  return png;
}

bool red(std::uint32_t c) {
  const int r = (c >> 16) & 0xff, g = (c >> 8) & 0xff, b = c & 0xff;
  return r > 200 && g < 60 && b < 60;
}
bool blue(std::uint32_t c) { return c == 0x0000ff; }
bool reddish(std::uint32_t c) {
  const int r = (c >> 16) & 0xff, g = (c >> 8) & 0xff;
  return r > g + 60;
}

// Pixels in [x0, x1) x [y0, y1) that satisfy pred.
std::size_t count(const Image& img, int x0, int y0, int x1, int y1, auto pred) {
  std::size_t n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) n += pred(img.at(x, y)) ? 1 : 0;
  return n;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

bool mentions(const Error& e, const std::string& what) {
  return e.message.find(what) != std::string::npos;
}

// Where figures.hpp puts the plot area of histogram panel (row, col).
struct Plot {
  double x0, x1, y0, y1;
  double bin_left(int j, int bins) const { return x0 + j * (x1 - x0) / bins; }
  int bin_centre(int j, int bins) const {
    return static_cast<int>(std::floor(x0 + (j + 0.5) * (x1 - x0) / bins));
  }
};

Plot plot_area(const HistogramOptions& o, int row, int col) {
  const double f =
      std::clamp(std::round(std::min(o.panel_width, o.panel_height) / 20.0), 8.0, 16.0);
  const double px = col * o.panel_width;
  const double py = (o.title.empty() ? 0 : title_band) + row * o.panel_height;
  return {px + 4 * f, px + o.panel_width - f, py + 2 * f, py + o.panel_height - 3 * f};
}

// Pixels of the bar colour in the column x between the plot's top and bottom (2 px inside).
std::size_t bar_pixels(const Image& img, int x, const Plot& p) {
  return count(img, x, static_cast<int>(p.y0) + 2, x + 1, static_cast<int>(p.y1) - 1,
               [](std::uint32_t c) { return c == bar_colour; });
}

class Figures : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("tridem_figures_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(Figures, GridHasTheDocumentedSizeAndPlacesEachPanelInItsCell) {
  const int cw = 120, ch = 90, columns = 2;
  // Red, a wide blue picture (letterboxed), red; the fourth cell stays empty.
  const std::vector<ImagePanel> panels{{"red one", solid_png(10, 10, 1, 0, 0)},
                                       {"blue", solid_png(20, 10, 0, 0, 1)},
                                       {"red two", solid_png(10, 10, 1, 0, 0)}};
  for (const std::string title : {"", "A title"}) {
    SCOPED_TRACE(title);
    const auto png = image_grid_png(panels, columns, cw, ch, title);
    ASSERT_TRUE(png) << png.error().message;
    const Image img = decoded(*png);
    const int t = title.empty() ? 0 : title_band, rows = 2;
    ASSERT_EQ(img.width, columns * cw + (columns + 1) * pad);
    ASSERT_EQ(img.height, t + rows * (ch + label_band) + (rows + 1) * pad);
    const auto cell_x = [&](int col) { return pad + col * (cw + pad); };
    const auto cell_y = [&](int row) { return t + pad + row * (ch + label_band + pad); };
    // The square red panel is scaled to 90 x 90, centred: red across its middle, white at the
    // cell's left and right ends.
    const int x0 = cell_x(0), y0 = cell_y(0);
    EXPECT_EQ(count(img, x0 + 20, y0 + 5, x0 + 100, y0 + 85, red), 80u * 80u);
    EXPECT_EQ(img.at(x0 + 5, y0 + 45), 0xffffffu);
    EXPECT_EQ(img.at(x0 + 114, y0 + 45), 0xffffffu);
    // Row 1, column 0: the second red panel.
    EXPECT_EQ(count(img, cell_x(0) + 20, cell_y(1) + 5, cell_x(0) + 100, cell_y(1) + 85, red),
              80u * 80u);
    // The blue 2:1 picture fills the cell's width and 60 of its 90 rows.
    const int bx = cell_x(1), by = cell_y(0);
    EXPECT_EQ(count(img, bx + 2, by + 17, bx + cw - 2, by + ch - 17, blue), 116u * 56u);
    EXPECT_EQ(img.at(bx + 60, by + 5), 0xffffffu);
    EXPECT_EQ(count(img, bx, by, bx + cw, by + ch + label_band, red), 0u);
    // The empty cell and its label band: no red, nothing at all but white.
    const int ex = cell_x(1), ey = cell_y(1);
    EXPECT_EQ(count(img, ex, ey, ex + cw, ey + ch + label_band, red), 0u);
    EXPECT_EQ(count(img, ex, ey, ex + cw, ey + ch + label_band,
                    [](std::uint32_t c) { return c != 0xffffff; }),
              0u);
    // Labels: dark pixels in the band under a panel.
    EXPECT_GT(count(img, x0, y0 + ch, x0 + cw, y0 + ch + label_band,
                    [](std::uint32_t c) { return (c & 0xff) < 100; }),
              20u);
    // The title: dark pixels in the band on top; without one, the top pad is white.
    const std::size_t top = count(img, 0, 0, img.width, title.empty() ? pad : title_band,
                                  [](std::uint32_t c) { return (c & 0xff) < 100; });
    if (title.empty()) {
      EXPECT_EQ(top, 0u);
    } else {
      EXPECT_GT(top, 30u);
    }
  }
}

TEST_F(Figures, GridWithFewerPanelsThanColumnsIsOneRowOfThem) {
  const std::vector<ImagePanel> panels{{"a", solid_png(10, 10, 1, 0, 0)}};
  const auto png = image_grid_png(panels, 4, 64, 32, "");
  ASSERT_TRUE(png) << png.error().message;
  const Image img = decoded(*png);
  EXPECT_EQ(img.width, 64 + 2 * pad);
  EXPECT_EQ(img.height, 32 + label_band + 2 * pad);
}

TEST_F(Figures, SameArgumentsSameBytes) {
  const std::vector<ImagePanel> panels{{"a", solid_png(10, 10, 1, 0, 0)},
                                       {"b", solid_png(7, 13, 0, 1, 0)}};
  const auto a = image_grid_png(panels, 2, 80, 60, "t"), b = image_grid_png(panels, 2, 80, 60, "t");
  ASSERT_TRUE(a && b);
  EXPECT_EQ(*a, *b);
  const std::vector<HistogramPanel> h{{"x", {0.01, -0.02, 0.1}}};
  const auto c = histograms_png(h, {}), d = histograms_png(h, {});
  ASSERT_TRUE(c && d);
  EXPECT_EQ(*c, *d);
}

TEST_F(Figures, GridErrorsNameTheProblem) {
  const std::vector<ImagePanel> good{{"fine", solid_png(10, 10, 1, 0, 0)}};
  auto r = image_grid_png({}, 2, 100, 100, "");
  ASSERT_FALSE(r);
  EXPECT_TRUE(mentions(r.error(), "no panels")) << r.error().message;
  r = image_grid_png(good, 0, 100, 100, "");
  ASSERT_FALSE(r);
  EXPECT_TRUE(mentions(r.error(), "columns")) << r.error().message;
  for (const auto& [w, h] : {std::pair{15, 100}, {100, 15}, {4097, 100}, {100, 4097}}) {
    r = image_grid_png(good, 1, w, h, "");
    ASSERT_FALSE(r) << w << " x " << h;
    EXPECT_TRUE(mentions(r.error(), "cell width and height")) << r.error().message;
  }
  std::vector<ImagePanel> many(10, good[0]);
  r = image_grid_png(many, 10, 4096, 100, "");
  ASSERT_FALSE(r);
  EXPECT_TRUE(mentions(r.error(), "32767")) << r.error().message;
  // Not a PNG: garbage, nothing, and a PNG cut short; the message names label and index.
  const std::string whole = good[0].png;
  for (const std::string bytes :
       {std::string("not a png at all"), std::string(), whole.substr(0, whole.size() / 2)}) {
    const std::vector<ImagePanel> panels{good[0], {"broken panel", bytes}};
    r = image_grid_png(panels, 2, 100, 100, "");
    ASSERT_FALSE(r);
    EXPECT_TRUE(mentions(r.error(), "'broken panel'")) << r.error().message;
    EXPECT_TRUE(mentions(r.error(), "panel 1")) << r.error().message;
    EXPECT_TRUE(mentions(r.error(), "not a PNG")) << r.error().message;
  }
  // write_image_grid: argument errors and write errors both name the path.
  auto w = write_image_grid({}, 2, 100, 100, "", dir_ / "grid.png");
  ASSERT_FALSE(w);
  EXPECT_TRUE(mentions(w.error(), (dir_ / "grid.png").string())) << w.error().message;
  EXPECT_TRUE(mentions(w.error(), "no panels")) << w.error().message;
  EXPECT_FALSE(fs::exists(dir_ / "grid.png"));
}

TEST_F(Figures, HistogramOfValuesInOneBinHasOneBar) {
  HistogramOptions o;  // 420 x 280 panels, 32 bins on [-0.16, 0.16], 3 columns
  o.title = "one bin each";
  // Panel 0: all values in bin 21 ([0.05, 0.06)); panel 1: all in bin 3; panel 3 (row 1,
  // column 0): all in bin 30.
  const std::vector<HistogramPanel> panels{{"bin 21", std::vector<double>(7, 0.055)},
                                           {"bin 3", std::vector<double>(3, -0.125)},
                                           {"empty", {}},
                                           {"bin 30", std::vector<double>(50, 0.145)}};
  const auto png = histograms_png(panels, o);
  ASSERT_TRUE(png) << png.error().message;
  const Image img = decoded(*png);
  ASSERT_EQ(img.width, 3 * 420);
  ASSERT_EQ(img.height, title_band + 2 * 280);
  struct Case {
    int row, col, bin;
  };
  for (const Case c : {Case{0, 0, 21}, Case{0, 1, 3}, Case{1, 0, 30}}) {
    SCOPED_TRACE(std::to_string(c.row) + ", " + std::to_string(c.col));
    const Plot p = plot_area(o, c.row, c.col);
    // The full bin: bar colour from the plot's top to its bottom.
    const int x = p.bin_centre(c.bin, o.bins);
    EXPECT_EQ(bar_pixels(img, x, p), static_cast<std::size_t>(p.y1) - 1 - (p.y0 + 2));
    // Far bins: none.
    for (const int far : {0, 10, 16, 31})
      if (std::abs(far - c.bin) > 2) EXPECT_EQ(bar_pixels(img, p.bin_centre(far, o.bins), p), 0u);
    // No bar colour anywhere outside the full bin's span (1 px slack for rounding).
    const int left = static_cast<int>(p.bin_left(c.bin, o.bins)) - 1;
    const int right = static_cast<int>(std::ceil(p.bin_left(c.bin + 1, o.bins))) + 1;
    EXPECT_EQ(count(img, static_cast<int>(p.x0), static_cast<int>(p.y0), left,
                    static_cast<int>(p.y1), [](std::uint32_t v) { return v == bar_colour; }),
              0u);
    EXPECT_EQ(count(img, right, static_cast<int>(p.y0), static_cast<int>(p.x1),
                    static_cast<int>(p.y1), [](std::uint32_t v) { return v == bar_colour; }),
              0u);
    // The zero line: dark pixels down the column of x = 0 (bin 16's left edge).
    const int zx = static_cast<int>(std::floor(p.bin_left(16, o.bins)));
    EXPECT_GT(count(img, zx, static_cast<int>(p.y0), zx + 1, static_cast<int>(p.y1),
                    [](std::uint32_t v) { return (v & 0xff) < 100 && ((v >> 16) & 0xff) < 100; }),
              static_cast<std::size_t>((p.y1 - p.y0) / 3));
  }
  // The empty panel: no bars at all.
  const Plot e = plot_area(o, 0, 2);
  EXPECT_EQ(count(img, static_cast<int>(e.x0), static_cast<int>(e.y0), static_cast<int>(e.x1),
                  static_cast<int>(e.y1), [](std::uint32_t v) { return v == bar_colour; }),
            0u);
}

TEST_F(Figures, HistogramBarHeightsAreProportionalToCounts) {
  HistogramOptions o;
  o.lo = 0.0, o.hi = 1.0, o.bins = 4, o.columns = 1, o.panel_width = 300, o.panel_height = 200;
  // Bin 0: 4 values, bin 2: 1 value (the range's ends go in: lo in bin 0, hi in the last bin).
  const std::vector<HistogramPanel> panels{{"counts", {0.0, 0.1, 0.2, 0.24, 0.6, 1.0, 1.0}}};
  const auto png = histograms_png(panels, o);
  ASSERT_TRUE(png) << png.error().message;
  const Image img = decoded(*png);
  const Plot p = plot_area(o, 0, 0);
  const double h = p.y1 - p.y0;
  const auto bar_top = [&](int bin) {
    const int x = p.bin_centre(bin, o.bins);
    for (int y = static_cast<int>(p.y0) - 2; y < static_cast<int>(p.y1); ++y)
      if (img.at(x, y) == bar_colour) return static_cast<double>(y);
    return p.y1;
  };
  EXPECT_NEAR(bar_top(0), p.y0, 1.0);
  EXPECT_NEAR(bar_top(1), p.y1, 1.0);  // empty
  EXPECT_NEAR(bar_top(2), p.y1 - h / 4, 1.0);
  EXPECT_NEAR(bar_top(3), p.y1 - h / 2, 1.0);  // the two values at hi
}

TEST_F(Figures, ValuesOutsideTheRangeAreCountedNotBinned) {
  HistogramOptions o;
  o.columns = 2;
  std::vector<double> inside(10, 0.055);
  std::vector<double> with_outside = inside;
  with_outside.insert(with_outside.end(), 20, -1.0);  // would make a tall bar in bin 0 if clamped
  with_outside.insert(with_outside.end(), 20, 2.5);   // and in bin 31
  const std::vector<HistogramPanel> panels{{"inside only", inside}, {"with outside", with_outside}};
  const auto png = histograms_png(panels, o);
  ASSERT_TRUE(png) << png.error().message;
  const Image img = decoded(*png);
  for (int col = 0; col < 2; ++col) {
    SCOPED_TRACE(col);
    const Plot p = plot_area(o, 0, col);
    // Both panels alike: bin 21 full height, the end bins empty.
    EXPECT_EQ(bar_pixels(img, p.bin_centre(21, o.bins), p),
              static_cast<std::size_t>(p.y1) - 1 - (p.y0 + 2));
    EXPECT_EQ(bar_pixels(img, p.bin_centre(0, o.bins), p), 0u);
    EXPECT_EQ(bar_pixels(img, p.bin_centre(31, o.bins), p), 0u);
  }
  // The note: red text ("... 40 outside ...") above the second plot only.
  const Plot p0 = plot_area(o, 0, 0), p1 = plot_area(o, 0, 1);
  EXPECT_EQ(count(img, static_cast<int>(p0.x0), 0, static_cast<int>(p0.x1) + 1,
                  static_cast<int>(p0.y0), reddish),
            0u);
  EXPECT_GT(count(img, static_cast<int>(p1.x0), 0, static_cast<int>(p1.x1) + 1,
                  static_cast<int>(p1.y0), reddish),
            20u);
}

TEST_F(Figures, HistogramErrorsNameTheProblem) {
  const std::vector<HistogramPanel> good{{"good", {0.0}}};
  const auto fails = [&](const HistogramOptions& o, const std::string& what) {
    const auto r = histograms_png(good, o);
    ASSERT_FALSE(r) << what;
    EXPECT_TRUE(mentions(r.error(), what)) << r.error().message;
  };
  auto r = histograms_png({}, {});
  ASSERT_FALSE(r);
  EXPECT_TRUE(mentions(r.error(), "no panels")) << r.error().message;
  HistogramOptions o;
  o.lo = 0.1, o.hi = 0.1;
  fails(o, "lo < hi");
  o.lo = 0.2;
  fails(o, "lo < hi");
  o.lo = NAN;
  fails(o, "finite");
  o = {};
  o.hi = INFINITY;
  fails(o, "finite");
  for (const int bins : {0, 1001}) {
    o = {};
    o.bins = bins;
    fails(o, "bins");
  }
  o = {};
  o.columns = 0;
  fails(o, "columns");
  for (const auto& [w, h] : {std::pair{63, 280}, {420, 63}, {4097, 280}, {420, 4097}}) {
    o = {};
    o.panel_width = w, o.panel_height = h;
    fails(o, "panel width and height");
  }
  for (const double bad : {NAN, INFINITY, -INFINITY}) {
    const std::vector<HistogramPanel> panels{good[0], {"bad data", {0.0, 0.01, 0.02, bad}}};
    r = histograms_png(panels, {});
    ASSERT_FALSE(r);
    EXPECT_TRUE(mentions(r.error(), "'bad data'")) << r.error().message;
    EXPECT_TRUE(mentions(r.error(), "value 3")) << r.error().message;
  }
  auto w = write_histograms({}, {}, dir_ / "h.png");
  ASSERT_FALSE(w);
  EXPECT_TRUE(mentions(w.error(), (dir_ / "h.png").string())) << w.error().message;
  EXPECT_FALSE(fs::exists(dir_ / "h.png"));
}

TEST_F(Figures, WritesAreAtomicAndNameAnUnwritablePath) {
  const std::vector<ImagePanel> grid{{"a", solid_png(10, 10, 1, 0, 0)}};
  const std::vector<HistogramPanel> hist{{"x", {0.0, 0.05}}};
  // An old file is replaced by the whole new one, and no temporary file is left behind.
  std::ofstream(dir_ / "grid.png") << "old";
  std::ofstream(dir_ / "hist.png") << "old";
  auto w = write_image_grid(grid, 1, 50, 50, "g", dir_ / "grid.png");
  ASSERT_TRUE(w) << w.error().message;
  w = write_histograms(hist, {}, dir_ / "hist.png");
  ASSERT_TRUE(w) << w.error().message;
  EXPECT_EQ(read_file(dir_ / "grid.png"), *image_grid_png(grid, 1, 50, 50, "g"));
  EXPECT_EQ(read_file(dir_ / "hist.png"), *histograms_png(hist, {}));
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"grid.png", "hist.png"}));
  // Unwritable: a folder that is a plain file.
  std::ofstream(dir_ / "plain_file") << "x";
  w = write_image_grid(grid, 1, 50, 50, "", dir_ / "plain_file" / "g.png");
  ASSERT_FALSE(w);
  EXPECT_TRUE(mentions(w.error(), "plain_file/g.png")) << w.error().message;
  w = write_histograms(hist, {}, dir_ / "plain_file" / "h.png");
  ASSERT_FALSE(w);
  EXPECT_TRUE(mentions(w.error(), "plain_file/h.png")) << w.error().message;
  EXPECT_EQ(read_file(dir_ / "plain_file"), "x");
}

// Example figures to look at: renders of a small scene side by side and landing positions.
TEST(FiguresExample, WritesFiguresIntoTheBuildFolder) {
  std::vector<ImagePanel> grid;
  for (int k = 0; k < 4; ++k) {
    Frame f;
    f.time = 0.1 * k;
    f.step = 100 * k;
    for (int i = 0; i < 20; ++i)
      f.spheres.push_back({static_cast<std::uint32_t>(i),
                           {0.02 * (i % 5) - 0.04, 0.0, 0.02 * (i / 5) + 0.01 * k},
                           0.009,
                           {0, 0, 0},
                           {0, 0, 0}});
    RenderOptions ro;
    ro.width = 400, ro.height = 300;
    auto png = render_png_bytes(f, ro);
    ASSERT_TRUE(png) << png.error().message;
    grid.push_back({"run " + std::to_string(k) + (k % 2 ? " (nonuniform)" : " (uniform)"), *png});
  }
  const fs::path dir = TRIDEM_BINARY_DIR;
  auto w = write_image_grid(grid, 3, 320, 240, "Hopper runs", dir / "figures_example_grid.png");
  ASSERT_TRUE(w) << w.error().message;

  std::vector<HistogramPanel> hist;
  std::uint64_t state = 12345;
  const auto uniform = [&] {  // a fixed LCG: the example is the same every time
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) / 9007199254740992.0;
  };
  for (int k = 0; k < 4; ++k) {
    HistogramPanel p{"run " + std::to_string(k), {}};
    for (int i = 0; i < 400; ++i) {
      const double g = uniform() + uniform() + uniform() - 1.5;  // about normal, sd 0.5
      p.values.push_back(0.02 * k - 0.03 + 0.08 * g);
    }
    if (k == 3) p.values.insert(p.values.end(), {0.2, 0.25, -0.3});  // the note shows them
    hist.push_back(std::move(p));
  }
  HistogramOptions o;
  o.title = "Landing positions";
  w = write_histograms(hist, o, dir / "figures_example_histograms.png");
  ASSERT_TRUE(w) << w.error().message;
}

}  // namespace
