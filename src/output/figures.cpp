// Image grids and histogram panels on a Cairo image surface (the layout is documented in
// figures.hpp; the constants below are the ones it names).
#include "tridem/output/figures.hpp"

#include <cairo.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <utility>

#include "../io/atomic_file.hpp"

namespace tridem {

namespace {

constexpr int title_band_px = 36;
constexpr double title_font_px = 20.0;
constexpr int grid_pad_px = 8;
constexpr int grid_label_band_px = 24;
constexpr double grid_label_font_px = 14.0;
constexpr int max_side_px = 32767;  // Cairo's limit for an image surface

constexpr double bar_r = 0x4e / 255.0, bar_g = 0x79 / 255.0, bar_b = 0xa7 / 255.0;

using SurfacePtr = std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)>;
using ContextPtr = std::unique_ptr<cairo_t, decltype(&cairo_destroy)>;

std::string quoted(const std::string& s) { return "'" + s + "'"; }

void put_number(std::string& out, double v, int precision) {
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, precision);
  out.append(buf, r.ptr);
}

std::string number(double v) {
  std::string s;
  put_number(s, v == 0.0 ? 0.0 : v, 4);  // no "-0"
  return s;
}

cairo_status_t append_to_string(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

struct ReadCursor {
  const std::string* bytes;
  std::size_t pos;
};

cairo_status_t read_from_string(void* closure, unsigned char* data, unsigned int length) {
  auto* c = static_cast<ReadCursor*>(closure);
  if (c->bytes->size() - c->pos < length) return CAIRO_STATUS_READ_ERROR;
  std::memcpy(data, c->bytes->data() + c->pos, length);
  c->pos += length;
  return CAIRO_STATUS_SUCCESS;
}

enum class Align { left, centre, right };

// Text with its baseline at y, placed at x by `align`; the font shrinks (to 6 px at least) until
// the text is at most max_width wide, and what is still too wide is clipped to that width.
void text(cairo_t* cr, const std::string& s, double x, double y, Align align, double max_width,
          double font_px) {
  if (s.empty() || max_width <= 0.0) return;
  cairo_set_font_size(cr, font_px);
  cairo_text_extents_t ext;
  cairo_text_extents(cr, s.c_str(), &ext);
  if (ext.x_advance > max_width) {
    font_px = std::max(6.0, std::floor(font_px * max_width / ext.x_advance));
    cairo_set_font_size(cr, font_px);
    cairo_text_extents(cr, s.c_str(), &ext);
  }
  const double w = std::min(ext.x_advance, max_width);
  const double left = align == Align::left ? x : align == Align::centre ? x - 0.5 * w : x - w;
  cairo_save(cr);
  cairo_rectangle(cr, left, y - 2.0 * font_px, w, 3.0 * font_px);
  cairo_clip(cr);
  cairo_move_to(cr, std::round(left), std::round(y));
  cairo_show_text(cr, s.c_str());
  cairo_restore(cr);
}

struct Canvas {
  SurfacePtr surface{nullptr, cairo_surface_destroy};
  ContextPtr cr{nullptr, cairo_destroy};
};

Canvas white_canvas(int width, int height) {
  Canvas c;
  c.surface.reset(cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height));
  c.cr.reset(cairo_create(c.surface.get()));
  cairo_set_source_rgb(c.cr.get(), 1, 1, 1);
  cairo_paint(c.cr.get());
  cairo_select_font_face(c.cr.get(), "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                         CAIRO_FONT_WEIGHT_NORMAL);
  return c;
}

void draw_title(cairo_t* cr, const std::string& title, int width) {
  if (title.empty()) return;
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
  text(cr, title, 0.5 * width, std::round(0.5 * title_band_px + 0.35 * title_font_px),
       Align::centre, width - 16.0, title_font_px);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
}

Result<std::string> encode(const Canvas& c, const char* what) {
  cairo_surface_flush(c.surface.get());
  if (cairo_status(c.cr.get()) != CAIRO_STATUS_SUCCESS)
    return Error{std::string(what) +
                 ": drawing failed: " + cairo_status_to_string(cairo_status(c.cr.get()))};
  std::string png;
  const cairo_status_t status =
      cairo_surface_write_to_png_stream(c.surface.get(), append_to_string, &png);
  if (status != CAIRO_STATUS_SUCCESS)
    return Error{std::string(what) + ": PNG encoding failed: " + cairo_status_to_string(status)};
  return png;
}

struct Layout {
  int columns, rows;
};

Layout layout(std::size_t panels, int columns) {
  const int c = static_cast<int>(std::min<std::size_t>(panels, static_cast<std::size_t>(columns)));
  return {c, static_cast<int>((panels + c - 1) / c)};
}

}  // namespace

Result<std::string> image_grid_png(std::span<const ImagePanel> panels, int columns, int cell_width,
                                   int cell_height, const std::string& title) {
  const auto bad = [](const std::string& what) { return Error{"image grid: " + what}; };
  if (panels.empty()) return bad("no panels");
  if (columns < 1) return bad("columns must be >= 1, not " + std::to_string(columns));
  if (cell_width < 16 || cell_width > 4096 || cell_height < 16 || cell_height > 4096)
    return bad("cell width and height must be 16 to 4096 pixels, not " +
               std::to_string(cell_width) + " x " + std::to_string(cell_height));
  const Layout g = layout(panels.size(), columns);
  const int title_px = title.empty() ? 0 : title_band_px;
  const long long width =
      static_cast<long long>(g.columns) * cell_width + (g.columns + 1LL) * grid_pad_px;
  const long long height = title_px +
                           static_cast<long long>(g.rows) * (cell_height + grid_label_band_px) +
                           (g.rows + 1LL) * grid_pad_px;
  if (width > max_side_px || height > max_side_px)
    return bad("the picture would be " + std::to_string(width) + " x " + std::to_string(height) +
               " pixels, more than " + std::to_string(max_side_px) + " on a side");

  // Decode every panel first: a bad one fails before anything is drawn.
  std::vector<SurfacePtr> images;
  images.reserve(panels.size());
  for (std::size_t i = 0; i < panels.size(); ++i) {
    ReadCursor cursor{&panels[i].png, 0};
    SurfacePtr s(cairo_image_surface_create_from_png_stream(read_from_string, &cursor),
                 cairo_surface_destroy);
    if (cairo_surface_status(s.get()) != CAIRO_STATUS_SUCCESS)
      return bad("panel " + std::to_string(i) + " " + quoted(panels[i].label) +
                 ": its bytes are not a PNG (" +
                 cairo_status_to_string(cairo_surface_status(s.get())) + ")");
    images.push_back(std::move(s));
  }

  const Canvas c = white_canvas(static_cast<int>(width), static_cast<int>(height));
  cairo_t* cr = c.cr.get();
  draw_title(cr, title, static_cast<int>(width));
  for (std::size_t i = 0; i < panels.size(); ++i) {
    const int row = static_cast<int>(i) / g.columns, col = static_cast<int>(i) % g.columns;
    const double cx = grid_pad_px + col * (cell_width + grid_pad_px);
    const double cy =
        title_px + grid_pad_px + row * (cell_height + grid_label_band_px + grid_pad_px);
    cairo_surface_t* img = images[i].get();
    const double iw = cairo_image_surface_get_width(img), ih = cairo_image_surface_get_height(img);
    const double scale = std::min(cell_width / iw, cell_height / ih);
    // Whole pixels, so that the frame and the picture's edges are sharp.
    const double w = std::max(1.0, std::round(iw * scale)),
                 h = std::max(1.0, std::round(ih * scale));
    const double x = cx + std::floor(0.5 * (cell_width - w)),
                 y = cy + std::floor(0.5 * (cell_height - h));

    cairo_save(cr);
    cairo_rectangle(cr, x, y, w, h);
    cairo_clip(cr);
    cairo_translate(cr, x, y);
    cairo_scale(cr, w / iw, h / ih);
    cairo_set_source_surface(cr, img, 0, 0);
    // Pad, not none: the edge pixels keep their colour instead of fading into the background.
    cairo_pattern_set_extend(cairo_get_source(cr), CAIRO_EXTEND_PAD);
    cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_GOOD);
    cairo_paint(cr);
    cairo_restore(cr);

    cairo_set_source_rgb(cr, 0.75, 0.75, 0.75);
    cairo_set_line_width(cr, 1.0);
    cairo_rectangle(cr, x - 0.5, y - 0.5, w + 1.0, h + 1.0);
    cairo_stroke(cr);

    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    text(cr, panels[i].label, cx + 0.5 * cell_width,
         std::round(cy + cell_height + 0.5 * grid_label_band_px + 0.35 * grid_label_font_px),
         Align::centre, cell_width, grid_label_font_px);
  }
  return encode(c, "image grid");
}

Result<void> write_image_grid(std::span<const ImagePanel> panels, int columns, int cell_width,
                              int cell_height, const std::string& title,
                              const std::filesystem::path& path) {
  auto png = image_grid_png(panels, columns, cell_width, cell_height, title);
  if (!png) return Error{path.string() + ": " + png.error().message};
  return io_detail::write_file_atomic(path, *png);
}

Result<std::string> histograms_png(std::span<const HistogramPanel> panels,
                                   const HistogramOptions& o) {
  const auto bad = [](const std::string& what) { return Error{"histograms: " + what}; };
  if (panels.empty()) return bad("no panels");
  if (!std::isfinite(o.lo) || !std::isfinite(o.hi) || !(o.lo < o.hi))
    return bad("the x range must be finite with lo < hi, not [" + number(o.lo) + ", " +
               number(o.hi) + "]");
  if (o.bins < 1 || o.bins > 1000)
    return bad("bins must be 1 to 1000, not " + std::to_string(o.bins));
  if (o.columns < 1) return bad("columns must be >= 1, not " + std::to_string(o.columns));
  if (o.panel_width < 64 || o.panel_width > 4096 || o.panel_height < 64 || o.panel_height > 4096)
    return bad("panel width and height must be 64 to 4096 pixels, not " +
               std::to_string(o.panel_width) + " x " + std::to_string(o.panel_height));
  for (const HistogramPanel& p : panels)
    for (std::size_t i = 0; i < p.values.size(); ++i)
      if (!std::isfinite(p.values[i]))
        return bad("panel " + quoted(p.label) + ": value " + std::to_string(i) + " is " +
                   (std::isnan(p.values[i]) ? "NaN" : "infinite"));
  const Layout g = layout(panels.size(), o.columns);
  const int title_px = o.title.empty() ? 0 : title_band_px;
  const long long width = static_cast<long long>(g.columns) * o.panel_width;
  const long long height = title_px + static_cast<long long>(g.rows) * o.panel_height;
  if (width > max_side_px || height > max_side_px)
    return bad("the picture would be " + std::to_string(width) + " x " + std::to_string(height) +
               " pixels, more than " + std::to_string(max_side_px) + " on a side");

  const Canvas c = white_canvas(static_cast<int>(width), static_cast<int>(height));
  cairo_t* cr = c.cr.get();
  draw_title(cr, o.title, static_cast<int>(width));

  const double f =
      std::clamp(std::round(std::min(o.panel_width, o.panel_height) / 20.0), 8.0, 16.0);
  const double span = o.hi - o.lo;
  const bool zero_inside = o.lo < 0.0 && 0.0 < o.hi;
  std::vector<std::size_t> counts(static_cast<std::size_t>(o.bins));
  for (std::size_t i = 0; i < panels.size(); ++i) {
    const HistogramPanel& p = panels[i];
    std::fill(counts.begin(), counts.end(), 0);
    std::size_t below = 0, above = 0;
    for (const double v : p.values) {
      if (v < o.lo) {
        ++below;
      } else if (v > o.hi) {
        ++above;
      } else {
        const double t = std::floor((v - o.lo) / span * o.bins);
        ++counts[static_cast<std::size_t>(std::clamp(t, 0.0, o.bins - 1.0))];
      }
    }
    const std::size_t max_count = *std::max_element(counts.begin(), counts.end());

    const double px = (static_cast<int>(i) % g.columns) * o.panel_width;
    const double py = title_px + (static_cast<int>(i) / g.columns) * o.panel_height;
    const double x0 = px + 4.0 * f, x1 = px + o.panel_width - f;
    const double y0 = py + 2.0 * f, y1 = py + o.panel_height - 3.0 * f;
    const double bin_px = (x1 - x0) / o.bins;
    const auto x_of = [&](double v) { return x0 + (v - o.lo) / span * (x1 - x0); };

    // Bars: without antialiasing, so that their colour is exact and neighbours tile; a one-pixel
    // gap between bars when the bins are wide enough to afford it.
    cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE);
    cairo_set_source_rgb(cr, bar_r, bar_g, bar_b);
    const double gap = bin_px >= 4.0 ? 0.5 : 0.0;
    for (int j = 0; j < o.bins; ++j) {
      if (counts[j] == 0) continue;
      const double top =
          y1 - (y1 - y0) * static_cast<double>(counts[j]) / static_cast<double>(max_count);
      cairo_rectangle(cr, x0 + j * bin_px + gap, top, bin_px - 2.0 * gap, y1 - top);
    }
    cairo_fill(cr);
    cairo_set_antialias(cr, CAIRO_ANTIALIAS_DEFAULT);

    // Axes, ticks and the zero line, on pixel centres so that they are crisp.
    const auto crisp = [](double v) { return std::floor(v) + 0.5; };
    cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
    cairo_set_line_width(cr, 1.0);
    cairo_move_to(cr, crisp(x0), crisp(y0));
    cairo_line_to(cr, crisp(x0), crisp(y1));
    cairo_line_to(cr, crisp(x1), crisp(y1));
    cairo_stroke(cr);
    std::vector<double> ticks{o.lo};
    if (zero_inside) ticks.push_back(0.0);
    ticks.push_back(o.hi);
    const double tick_px = std::round(0.3 * f);
    for (const double t : ticks) {
      cairo_move_to(cr, crisp(x_of(t)), crisp(y1));
      cairo_line_to(cr, crisp(x_of(t)), crisp(y1) + tick_px);
    }
    cairo_move_to(cr, crisp(x0) - tick_px, crisp(y0));
    cairo_line_to(cr, crisp(x0), crisp(y0));
    cairo_stroke(cr);
    if (zero_inside) {
      cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
      const double dash[] = {4.0, 3.0};
      cairo_set_dash(cr, dash, 2, 0.0);
      cairo_move_to(cr, crisp(x_of(0.0)), y0);
      cairo_line_to(cr, crisp(x_of(0.0)), crisp(y1));
      cairo_stroke(cr);
      cairo_set_dash(cr, nullptr, 0, 0.0);
    }

    // Text: tick labels, the x axis' label, the panel's label and the note.
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    const double small = std::round(0.85 * f);
    const double tick_base = y1 + tick_px + std::round(0.95 * f);
    const double room = zero_inside ? 0.5 * (x1 - x0) : x1 - x0;  // per tick label
    text(cr, number(o.lo), x0, tick_base, Align::left, 0.5 * room, small);
    text(cr, number(o.hi), x1, tick_base, Align::right, 0.5 * room, small);
    if (zero_inside) text(cr, "0", x_of(0.0), tick_base, Align::centre, 0.5 * room, small);
    text(cr, o.x_label, 0.5 * (x0 + x1), py + o.panel_height - std::round(0.3 * f), Align::centre,
         x1 - x0, small);
    const double y_room = 4.0 * f - tick_px - std::round(0.3 * f) - 2.0;
    text(cr, std::to_string(max_count), x0 - tick_px - 2.0, y0 + std::round(0.35 * small),
         Align::right, y_room, small);
    text(cr, "0", x0 - tick_px - 2.0, y1 + std::round(0.35 * small), Align::right, y_room, small);

    std::string note =
        std::to_string(p.values.size()) + (p.values.size() == 1 ? " value" : " values");
    if (below + above > 0)
      note += ", " + std::to_string(below + above) + " outside (" + std::to_string(below) +
              " below, " + std::to_string(above) + " above)";
    // The label takes its width, up to half of the plot's; the note gets the rest.
    const double label_base = py + std::round(1.35 * f);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
    cairo_set_font_size(cr, f);
    cairo_text_extents_t label_ext;
    cairo_text_extents(cr, p.label.c_str(), &label_ext);
    const double label_w = std::min(label_ext.x_advance, 0.5 * (x1 - x0));
    text(cr, p.label, x0, label_base, Align::left, label_w, f);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    if (below + above > 0) cairo_set_source_rgb(cr, 0.75, 0.1, 0.1);  // not to be missed
    text(cr, note, x1, label_base, Align::right, x1 - x0 - label_w - f, small);
  }
  return encode(c, "histograms");
}

Result<void> write_histograms(std::span<const HistogramPanel> panels,
                              const HistogramOptions& options, const std::filesystem::path& path) {
  auto png = histograms_png(panels, options);
  if (!png) return Error{path.string() + ": " + png.error().message};
  return io_detail::write_file_atomic(path, *png);
}

}  // namespace tridem
