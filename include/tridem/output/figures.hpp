// Figures for studies: a grid of pictures (e.g. renders of several runs side by side) and panels
// of histograms on a common x range (e.g. where the particles that left a hopper landed).
//
// Drawn with Cairo, like png_renderer.hpp, into an in-memory RGB image encoded as PNG. The output
// is deterministic: the same arguments give the same bytes on one machine (no clock, no threads);
// the text's glyphs come from the machine's fonts (fontconfig), so another machine may draw the
// text differently.
//
// Both figures lay their panels out row by row, c = min(columns, number of panels) per row and
// rows = ceil(panels / c); panel i sits in row i / c, column i % c. A non-empty title adds a band
// of title_band_px = 36 pixels across the top (text 20 px); an empty title adds nothing. The
// background is white. Sizes in pixels:
//
// Image grid: pad = 8, label band = 24 (text 14 px).
//   width  = c * cell_width + (c + 1) * pad
//   height = title band + rows * (cell_height + label band) + (rows + 1) * pad
//   cell (row r, column k): x = pad + k * (cell_width + pad),
//                           y = title band + pad + r * (cell_height + label band + pad);
//   the picture is scaled (up or down) to the largest size that fits cell_width x cell_height
//   keeping its aspect ratio, centred in the cell, with a thin grey frame; the label is centred
//   in the band under the cell (its font shrinks to fit the cell's width).
//
// Histograms: each panel is panel_width x panel_height, with no gap between panels:
//   width = c * panel_width, height = title band + rows * panel_height.
//   Inside a panel at (px, py): font size f = clamp(round(min(panel_width, panel_height) / 20),
//   8, 16); the plot area is the panel less margins of 4f on the left (y tick labels), f on the
//   right, 2f on top (the panel's label and the note) and 3f at the bottom (x tick labels and
//   x_label): x0 = px + 4f, x1 = px + panel_width - f, y0 = py + 2f, y1 = py + panel_height - 3f.
//   Bin j (0-based) spans [x0 + j (x1 - x0) / bins, x0 + (j + 1) (x1 - x0) / bins]; its bar, in
//   #4e79a7, rises from y1 to y1 - (y1 - y0) * count / max count, so the fullest bin reaches y0.
//   A value v belongs to bin floor((v - lo) / (hi - lo) * bins), hi itself to the last bin;
//   values below lo or above hi are left out of the bars and counted in the note at the top
//   right ("N values, n outside (b below, a above)", the part after the comma only when n > 0).
//   Axes: the x axis along y1 with ticks and labels at lo, hi and, when lo < 0 < hi, at 0, where
//   a vertical dark line also marks x = 0 across the plot; the y axis along x0 labelled 0 and the
//   maximum count.
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "tridem/core/result.hpp"

namespace tridem {

// One picture of a grid: PNG bytes (e.g. from render_png_bytes) and a caption drawn under it.
struct ImagePanel {
  std::string label;
  std::string png;
};

// The panels side by side, `columns` per row (rows as needed), each scaled to fit a cell of
// cell_width x cell_height pixels keeping its aspect ratio, with its label under it and an
// optional title on top; white background (layout above). Returns the PNG file's bytes.
// Errors: no panels, columns < 1, cell sizes outside 16..4096, a picture larger than 32767
// pixels on a side, a panel whose bytes are not a PNG (naming the panel's label and index), a
// Cairo failure.
Result<std::string> image_grid_png(std::span<const ImagePanel> panels, int columns, int cell_width,
                                   int cell_height, const std::string& title);

// image_grid_png written atomically to `path` (temporary file and rename). Errors as
// image_grid_png's and those of writing, all naming the path.
Result<void> write_image_grid(std::span<const ImagePanel> panels, int columns, int cell_width,
                              int cell_height, const std::string& title,
                              const std::filesystem::path& path);

// Histograms of values, one panel per data set, on a common x range [lo, hi] with `bins` equal
// bins (values outside the range are counted in a note "n outside" in the panel, not dropped
// silently); bars show counts; each panel has its label, the x axis with tick labels at lo, 0 (if
// inside) and hi, and the y axis with its maximum count; a vertical line marks x = 0 when inside.
struct HistogramPanel {
  std::string label;
  std::vector<double> values;  // in the unit of x_label; an empty data set draws empty axes
};

struct HistogramOptions {
  double lo = -0.16, hi = 0.16;               // x range, finite, lo < hi
  int bins = 32;                              // 1..1000
  int columns = 3;                            // panels per row, >= 1
  int panel_width = 420, panel_height = 280;  // pixels, 64..4096
  std::string x_label = "x [m]";              // under each panel's x axis
  std::string title;                          // across the top; empty: no title band
};

// The PNG file's bytes (layout above). Errors: no panels, lo >= hi or not finite, bins, columns
// or panel sizes out of range, a picture larger than 32767 pixels on a side, a non-finite value
// (naming the panel's label and the value's index), a Cairo failure.
Result<std::string> histograms_png(std::span<const HistogramPanel> panels,
                                   const HistogramOptions& options);

// histograms_png written atomically to `path` (temporary file and rename). Errors as
// histograms_png's and those of writing, all naming the path.
Result<void> write_histograms(std::span<const HistogramPanel> panels,
                              const HistogramOptions& options, const std::filesystem::path& path);

}  // namespace tridem
