// PNG pictures of a Frame: a shaded 3-D view drawn without a display or a GPU.
//
// Library: Cairo (2-D vector graphics into an in-memory image surface, its own PNG encoder).
// It is well kept, packaged by Debian (libcairo2-dev), runs headless and draws antialiased
// polygons, gradients and text; it is dual-licensed LGPL-2.1 / MPL-1.1 and we use it under the
// MPL, dynamically linked, which is compatible with tridem's MIT licence. VTK's own off-screen
// rendering was the alternative, but it needs an OpenGL context (a GPU, or Mesa's OSMesa/EGL
// build) that a bare compute server lacks.
//
// How the picture is made (painter's algorithm): the front faces of the mesh particles (closed and
// outward oriented) and of closed obstacles, both faces of open obstacles (an STL wall), the
// obstacles' feature edges (boundary edges and creases sharper than 30 degrees) and one disc per
// sphere are projected by an orthographic camera, sorted back to front by the depth of their
// centroid, and filled in that order.
// Triangles and edges whose projection is longer than a few dozen pixels are first cut into
// smaller pieces, so that a big floor triangle does not get one depth for its whole extent and
// paint over the particles standing on its far half. Sorting is not exact hidden-surface removal:
// where two pieces of similar depth overlap the order can be wrong by a sliver.
//
// Shading: flat, Lambert plus ambient, from a light above-left behind the viewer; spheres are
// discs with a radial gradient that imitates the same light. Particles are coloured by body id
// (a fixed 10-colour palette) or by speed (the viridis colour map); obstacles are grey and
// semi-transparent, so that particles inside a hopper show through its walls. A caption gives
// the time, the step and the counts.
//
// The output is deterministic: the same frame and options give the same bytes on one machine
// (depth ties broken by insertion order, no clock, no threads). The caption's glyphs come from
// the machine's fonts (fontconfig), so another machine may draw the text differently.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>

#include "tridem/core/result.hpp"
#include "tridem/math/vec3.hpp"
#include "tridem/output/frame.hpp"

namespace tridem {

enum class RenderView {
  front,  // looking along +y, z up: the view that shows a hopper
  iso,    // from the front-right and above, looking along (-1, 1, -1), z up
  top,    // looking down along -z, y up
};

enum class RenderColour { body, speed };

struct RenderOptions {
  int width = 1024;  // pixels, 16 to 16384
  int height = 768;
  RenderView view = RenderView::front;
  RenderColour colour = RenderColour::body;
  double max_speed = 0.0;         // m/s at the top of the speed scale; 0: the fastest body
  double margin = 0.05;           // empty border, fraction of the smaller picture side, <= 0.45
  double obstacle_opacity = 0.3;  // 0 (invisible) to 1 (opaque)
  bool caption = true;            // time, step and counts along the top
  // The box the camera frames, {min, max}, instead of the frame's own bounds: a steady camera
  // for the pictures of a movie.
  std::optional<std::array<Vec3, 2>> fit_box;
};

// The PNG file's bytes. Errors: options out of range, a Cairo failure.
Result<std::string> render_png_bytes(const Frame& frame, const RenderOptions& options);

// Renders and writes the picture atomically (temporary file and rename). Errors name the path.
Result<void> render_png(const Frame& frame, const RenderOptions& options,
                        const std::filesystem::path& path);

}  // namespace tridem
