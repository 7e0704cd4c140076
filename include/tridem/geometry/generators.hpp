// Mesh generators: granulates, icospheres, boxes, the hopper funnel (SPEC §6) and floor plates.
// Every generator returns a closed, outward-oriented mesh, or an error naming the bad parameter.
#pragma once

#include <cstdint>
#include <optional>

#include "tridem/core/result.hpp"
#include "tridem/geometry/triangle_mesh.hpp"

namespace tridem {

// A granulate: the convex hull (Qhull) of random points at directions uniform on the sphere and
// radii uniform in [0.75, 1] * radius, grown until the hull has exactly `triangles` triangles
// (a triangulated convex polyhedron with V vertices has 2V - 4 triangles, so `triangles` must
// be even, >= 4 and at most 20000): each round adds the missing number of points to the hull
// vertices and drops the points that fell inside (past 16 rounds, more points at once, see
// granulate.cpp). If `volume` is set, the hull is scaled about its centre of mass to that
// volume. The centre of mass is at the origin. Same seed, same mesh, on every platform.
// With 4 triangles the hull of 4 random points can be a sliver (volume / extent^3 down to
// ~1e-6 over 10^4 seeds), which a set `volume` then blows up; 10 or more are well shaped.
struct GranulateParams {
  double radius = 0.005;  // m
  int triangles = 20;
  std::optional<double> volume;  // m^3
  std::uint64_t seed = 1;
};
Result<TriangleMesh> make_granulate(const GranulateParams& params);

// The hull make_granulate starts from, before it is centred and scaled: its vertices are the
// generated points themselves (about the origin, radii in [0.75, 1] * radius), triangles
// outward. params.volume is ignored. make_granulate(p) is this mesh translated by minus its
// centre of mass and, if p.volume is set, scaled about it.
Result<TriangleMesh> make_granulate_hull(const GranulateParams& params);

// An icosahedron subdivided `subdivisions` times (20 * 4^s triangles), vertices on the sphere of
// `radius` centred at the origin.
Result<TriangleMesh> make_icosphere(double radius, int subdivisions);

// A box of edge lengths size.x, size.y, size.z centred at the origin; every face split into
// divisions x divisions squares of two triangles (12 * divisions^2 triangles).
Result<TriangleMesh> make_box(const Vec3& size, int divisions = 1);

// The square hopper funnel of SPEC §6, axis along z: the inner surface is a frustum whose square
// outlet (edge outlet_width) lies in the plane z = 0 and whose square top opening (edge
// top_width) lies in z = height; the wall has thickness wall_thickness measured normal to the
// inner surface, outside it. Triangulated mirror-symmetrically about x = 0 and y = 0 to the bit,
// with no triangle straddling either plane (every trapezoid is cut on it): each triangle's mirror
// image is a triangle of the mesh with mirrored corners, 64 triangles in all.
struct HopperParams {
  double top_width = 0.20;        // m
  double outlet_width = 0.05;     // m
  double height = 0.1333;         // m
  double wall_thickness = 0.005;  // m
};
Result<TriangleMesh> make_hopper(const HopperParams& params);

// How much the wall widens the hopper's horizontal half-width: t L / H, L the slant length
// sqrt(H² + (a1 − a0)²); the outer surface has half-widths a0 + it (outlet) and a1 + it (top).
double hopper_wall_offset(const HopperParams& params);

// A floor plate: a box of width (x) by depth (y) by thickness (z), centred on the z axis, its top
// face in the plane z = 0. Triangulated like the hopper, mirror-symmetrically about x = 0 and
// y = 0 with no triangle straddling them (32 triangles: each face cut into quarters).
Result<TriangleMesh> make_plate(double width, double depth, double thickness);

}  // namespace tridem
