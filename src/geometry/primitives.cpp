// Primitive meshes: icosphere, box, floor plate and the hopper funnel of SPEC §6.
#include "tridem/geometry/generators.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace tridem {

namespace {

bool positive_finite(double v) { return std::isfinite(v) && v > 0.0; }

std::string field_error(const char* generator, const char* field, const std::string& why) {
  return std::string(generator) + ": " + field + " " + why;
}

// An axis-aligned grid of a box face: the coordinate of grid line k of n along an edge of
// length s, as s * (2k - n) / (2n). Integer numerators make line n - k the exact negative of
// line k (rounding is symmetric), so the box is mirror-symmetric to the bit, and the two ends
// are set to +-s/2 exactly so that faces meeting at an edge share their vertices bit for bit.
std::vector<double> grid_lines(double s, int n) {
  std::vector<double> g(static_cast<std::size_t>(n) + 1);
  for (int k = 0; k <= n; ++k)
    g[k] = s * static_cast<double>(2 * k - n) / static_cast<double>(2 * n);
  g.front() = -0.5 * s;
  g.back() = 0.5 * s;
  return g;
}

// Appends the quadrilateral q0 q1 q2 q3 (planar, counter-clockwise seen from outside, lying in the
// quadrant x >= 0, y >= 0) as the triangles (q0, q1, q2), (q0, q2, q3), and their images under
// the mirrors x -> -x, y -> -y and both (a mirror reverses the corner order, so that normals
// still point outward). Mirror images are exact in floating point, so a mesh assembled this way
// is symmetric to the bit about x = 0 and y = 0, and no triangle straddles either plane: every
// triangle's mirror image is another triangle with its corners in the mirrored order, which is
// what a mirror-symmetric simulation needs (SPEC §5).
void add_mirrored_quad(std::vector<Triangle>& soup, const Vec3 (&q)[4]) {
  const Triangle t[2] = {{q[0], q[1], q[2]}, {q[0], q[2], q[3]}};
  for (const Triangle& tri : t) {
    const auto mx = [](const Vec3& p) { return Vec3{-p.x, p.y, p.z}; };
    const auto my = [](const Vec3& p) { return Vec3{p.x, -p.y, p.z}; };
    const auto mxy = [](const Vec3& p) { return Vec3{-p.x, -p.y, p.z}; };
    soup.push_back(tri);
    soup.push_back({mx(tri.a), mx(tri.c), mx(tri.b)});
    soup.push_back({my(tri.a), my(tri.c), my(tri.b)});
    soup.push_back({mxy(tri.a), mxy(tri.b), mxy(tri.c)});
  }
}

}  // namespace

Result<TriangleMesh> make_icosphere(double radius, int subdivisions) {
  if (!positive_finite(radius))
    return Error{field_error("icosphere", "radius", "must be finite and > 0")};
  if (subdivisions < 0 || subdivisions > 8)
    return Error{field_error("icosphere", "subdivisions",
                             "must be in 0..8 (20 * 4^8 = 1.3 million triangles at 8), not " +
                                 std::to_string(subdivisions))};

  // The icosahedron: the cyclic permutations of (0, +-1, +-phi), on the unit sphere.
  const double phi = std::numbers::phi;
  std::vector<Vec3> v = {{-1, phi, 0}, {1, phi, 0}, {-1, -phi, 0}, {1, -phi, 0},
                         {0, -1, phi}, {0, 1, phi}, {0, -1, -phi}, {0, 1, -phi},
                         {phi, 0, -1}, {phi, 0, 1}, {-phi, 0, -1}, {-phi, 0, 1}};
  for (Vec3& p : v) p = normalized(p);
  std::vector<std::array<std::uint32_t, 3>> f = {
      {0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
      {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
      {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};

  // Loop subdivision without smoothing: every triangle into four through its edge midpoints,
  // pushed onto the sphere. The midpoint of an edge is made once (a map on the vertex pair), so
  // the mesh stays welded; vertices are numbered in order of creation, which is deterministic.
  for (int s = 0; s < subdivisions; ++s) {
    std::unordered_map<std::uint64_t, std::uint32_t> mid;
    mid.reserve(3 * f.size() / 2);  // E = 3F / 2 on a closed triangle mesh
    auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
      const std::uint64_t key = (std::uint64_t{std::min(a, b)} << 32) | std::max(a, b);
      auto [it, inserted] = mid.try_emplace(key, static_cast<std::uint32_t>(v.size()));
      if (inserted) v.push_back(normalized(v[a] + v[b]));
      return it->second;
    };
    std::vector<std::array<std::uint32_t, 3>> g;
    g.reserve(4 * f.size());
    for (const auto& t : f) {
      const std::uint32_t ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]),
                          ca = midpoint(t[2], t[0]);
      g.push_back({t[0], ab, ca});
      g.push_back({t[1], bc, ab});
      g.push_back({t[2], ca, bc});
      g.push_back({ab, bc, ca});
    }
    f = std::move(g);
  }
  TriangleMesh mesh;
  mesh.vertices = std::move(v);
  for (Vec3& p : mesh.vertices) p *= radius;
  mesh.triangles = std::move(f);
  return mesh;
}

Result<TriangleMesh> make_box(const Vec3& size, int divisions) {
  if (!positive_finite(size.x) || !positive_finite(size.y) || !positive_finite(size.z))
    return Error{field_error("box", "size", "must be finite and > 0 along x, y and z")};
  if (divisions < 1 || divisions > 1024)
    return Error{
        field_error("box", "divisions", "must be in 1..1024, not " + std::to_string(divisions))};
  const int n = divisions;
  const std::vector<double> g[3] = {grid_lines(size.x, n), grid_lines(size.y, n),
                                    grid_lines(size.z, n)};
  std::vector<Triangle> soup;
  soup.reserve(12 * static_cast<std::size_t>(n) * static_cast<std::size_t>(n));
  // Each face: its normal axis w and side, and in-plane axes (u, v) with u x v along the
  // outward normal, so counter-clockwise in (u, v) is counter-clockwise from outside.
  struct Face {
    int w, u, v;
    bool high;
  };
  const Face faces[6] = {{0, 1, 2, true},  {0, 2, 1, false}, {1, 2, 0, true},
                         {1, 0, 2, false}, {2, 0, 1, true},  {2, 1, 0, false}};
  for (const Face& face : faces) {
    const double w = face.high ? g[face.w].back() : g[face.w].front();
    auto point = [&](int i, int j) {
      Vec3 p{0, 0, 0};
      p[face.w] = w;
      p[face.u] = g[face.u][i];
      p[face.v] = g[face.v][j];
      return p;
    };
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        const Vec3 p00 = point(i, j), p10 = point(i + 1, j), p11 = point(i + 1, j + 1),
                   p01 = point(i, j + 1);
        soup.push_back({p00, p10, p11});
        soup.push_back({p00, p11, p01});
      }
    }
  }
  return weld(soup);
}

Result<TriangleMesh> make_plate(double width, double depth, double thickness) {
  if (!positive_finite(width))
    return Error{field_error("plate", "width", "must be finite and > 0")};
  if (!positive_finite(depth))
    return Error{field_error("plate", "depth", "must be finite and > 0")};
  if (!positive_finite(thickness))
    return Error{field_error("plate", "thickness", "must be finite and > 0")};
  // The quarter x >= 0, y >= 0 of each face, mirrored into the other three (add_mirrored_quad):
  // 8 triangles per horizontal face, 4 per side, 32 in all. Top in z = 0, bottom in z = -t.
  const double w = 0.5 * width, d = 0.5 * depth, t = -thickness;
  const Vec3 quarter[4][4] = {{{0, 0, 0}, {w, 0, 0}, {w, d, 0}, {0, d, 0}},   // top, normal +z
                              {{0, 0, t}, {0, d, t}, {w, d, t}, {w, 0, t}},   // bottom, normal -z
                              {{w, 0, t}, {w, d, t}, {w, d, 0}, {w, 0, 0}},   // +x side
                              {{0, d, t}, {0, d, 0}, {w, d, 0}, {w, d, t}}};  // +y side
  std::vector<Triangle> soup;
  soup.reserve(32);
  for (const auto& q : quarter) add_mirrored_quad(soup, q);
  return weld(soup);
}

double hopper_wall_offset(const HopperParams& h) {
  const double a0 = 0.5 * h.outlet_width, a1 = 0.5 * h.top_width;
  return h.wall_thickness * std::hypot(h.height, a1 - a0) / h.height;
}

Result<TriangleMesh> make_hopper(const HopperParams& params) {
  const HopperParams& h = params;
  if (!positive_finite(h.top_width))
    return Error{field_error("hopper", "top_width", "must be finite and > 0")};
  if (!positive_finite(h.outlet_width))
    return Error{field_error("hopper", "outlet_width", "must be finite and > 0")};
  if (!positive_finite(h.height))
    return Error{field_error("hopper", "height", "must be finite and > 0")};
  if (!positive_finite(h.wall_thickness))
    return Error{field_error("hopper", "wall_thickness", "must be finite and > 0")};
  if (!(h.outlet_width < h.top_width))
    return Error{field_error("hopper", "outlet_width",
                             "must be smaller than top_width (a funnel narrows downward)")};

  // Inner half-widths a0 (outlet, z = 0) and a1 (top, z = H). The +x inner wall is the plane
  // H x - (a1 - a0) z = H a0, unit normal n = (H, 0, -(a1 - a0)) / L, L = sqrt(H^2 + (a1-a0)^2);
  // moving it by t along n adds t L / H to x at every height, so the outer surface is the square
  // frustum of half-widths b0 = a0 + t L / H and b1 = a1 + t L / H over the same heights (the
  // offset planes of adjacent walls meet on the diagonal: a mitred corner), and both rims are
  // horizontal.
  const double a0 = 0.5 * h.outlet_width, a1 = 0.5 * h.top_width, H = h.height;
  const double off = hopper_wall_offset(h);
  const double b0 = a0 + off, b1 = a1 + off;

  // The four trapezoids of the +x side, cut at y = 0; their halves with y >= 0 (corners
  // counter-clockwise seen from outside the solid) and the images of those under the diagonal
  // mirror x <-> y (the +y side) make the quadrant x >= 0, y >= 0; add_mirrored_quad mirrors it
  // into the other three, so the mesh is symmetric to the bit about x = 0, y = 0 (and x = y).
  const Vec3 half[4][4] = {
      // inner wall: the outward normal of the solid points to the axis (into the hollow)
      {{a0, 0, 0}, {a1, 0, H}, {a1, a1, H}, {a0, a0, 0}},
      // outer wall
      {{b0, 0, 0}, {b0, b0, 0}, {b1, b1, H}, {b1, 0, H}},
      // top rim, z = H, normal +z
      {{a1, 0, H}, {b1, 0, H}, {b1, b1, H}, {a1, a1, H}},
      // bottom rim, z = 0, normal -z
      {{a0, 0, 0}, {a0, a0, 0}, {b0, b0, 0}, {b0, 0, 0}}};
  std::vector<Triangle> soup;
  soup.reserve(64);
  for (const auto& quad : half) {
    add_mirrored_quad(soup, quad);
    // The diagonal mirror reverses the orientation: swapped coordinates, reversed corners.
    Vec3 swapped[4];
    for (int i = 0; i < 4; ++i) swapped[i] = Vec3{quad[3 - i].y, quad[3 - i].x, quad[3 - i].z};
    add_mirrored_quad(soup, swapped);
  }
  return weld(soup);
}

}  // namespace tridem
