// Mesh validation: every defect class is found, named and counted; valid solids pass.
#include "tridem/geometry/mesh_validation.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include "tridem/geometry/generators.hpp"

namespace tridem {
namespace {

// The tetrahedron (0,0,0), (1,0,0), (0,1,0), (0,0,1), outward.
TriangleMesh tetrahedron() {
  TriangleMesh t;
  t.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  t.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return t;
}

TriangleMesh cube() {
  Result<TriangleMesh> box = make_box({1, 1, 1}, 2);
  EXPECT_TRUE(box);
  return *box;
}

void flip(std::array<std::uint32_t, 3>& t) { std::swap(t[1], t[2]); }

// The message of validate_solid, checked to start with the source and the defect's name.
std::string defect_of(const TriangleMesh& m) {
  Result<void> r = validate_solid(m, "part.stl");
  if (r) return {};
  const std::string& msg = r.error().message;
  EXPECT_EQ(msg.rfind("part.stl: ", 0), 0u) << msg;
  return msg.substr(10);
}

TEST(MeshValidation, ValidSolidsPass) {
  for (const TriangleMesh& m : {tetrahedron(), cube()}) {
    const MeshCheck c = check_mesh(m);
    EXPECT_TRUE(c.closed);
    EXPECT_EQ(c.defect, "");
    EXPECT_EQ(c.boundary_edges + c.non_manifold_edges + c.misoriented_edges, 0u);
    EXPECT_EQ(c.degenerate_triangles + c.bad_indices + c.non_finite_vertices, 0u);
    EXPECT_GT(c.signed_volume, 0.0);
    EXPECT_TRUE(validate_solid(m, "ok"));
  }
  // Signed volume exact for the corner tetrahedron (1/6) and the unit cube (1), to round-off.
  EXPECT_NEAR(check_mesh(tetrahedron()).signed_volume, 1.0 / 6.0, 1e-15);
  EXPECT_NEAR(check_mesh(cube()).signed_volume, 1.0, 1e-14);
}

TEST(MeshValidation, Empty) {
  EXPECT_EQ(defect_of(TriangleMesh{}), "empty: no triangles");
  TriangleMesh no_vertices;
  no_vertices.triangles = {{0, 1, 2}};
  // No vertices at all is "empty", before the (then inevitable) bad indices.
  EXPECT_EQ(defect_of(no_vertices), "empty: no vertices");
}

TEST(MeshValidation, BadIndex) {
  TriangleMesh m = tetrahedron();
  m.triangles[2][1] = 99;
  m.triangles[3][0] = 4;
  const MeshCheck c = check_mesh(m);
  EXPECT_EQ(c.bad_indices, 2u);
  EXPECT_FALSE(c.closed);
  EXPECT_EQ(defect_of(m),
            "bad index: 2 indices past the 4 vertices (first: triangle 2, corner 1, index 99)");
}

TEST(MeshValidation, NonFiniteVertex) {
  TriangleMesh m = tetrahedron();
  m.vertices[2].y = std::numeric_limits<double>::quiet_NaN();
  m.vertices[3].z = std::numeric_limits<double>::infinity();
  EXPECT_EQ(check_mesh(m).non_finite_vertices, 2u);
  EXPECT_EQ(defect_of(m),
            "non-finite: 2 vertices with NaN or infinite coordinates (first: vertex 2)");
  // A bad index outranks it.
  m.triangles[0][0] = 7;
  EXPECT_EQ(defect_of(m).rfind("bad index: 1 index", 0), 0u);
}

TEST(MeshValidation, DegenerateRepeatedIndex) {
  TriangleMesh m = tetrahedron();
  m.triangles.push_back({1, 1, 3});
  EXPECT_EQ(check_mesh(m).degenerate_triangles, 1u);
  EXPECT_EQ(defect_of(m), "degenerate: 1 triangle (first: triangle 4, a repeated vertex index)");
}

// The tetrahedron with vertex 4 near the midpoint of edge 0-1, `lift` below it: face (0,2,1)
// split at it, and the sliver (0,4,1) closing the other side of the edge (in the face y = 0).
// With lift = 0 the mesh is closed and manifold but the sliver has zero area.
TriangleMesh tetrahedron_with_sliver(double lift) {
  TriangleMesh m = tetrahedron();
  m.vertices.push_back({0.5, 0, -lift});
  m.triangles[0] = {0, 2, 4};
  m.triangles.push_back({4, 2, 1});
  m.triangles.push_back({0, 4, 1});
  return m;
}

TEST(MeshValidation, DegenerateZeroArea) {
  // Exactly collinear, and 1e-14 off the line (area 5e-15 against the threshold 5e-13 * d^2
  // = 1.5e-12, d^2 = 3): both degenerate. 1e-3 off the line is a proper (thin) triangle.
  for (double lift : {0.0, 1e-14}) {
    const TriangleMesh m = tetrahedron_with_sliver(lift);
    const MeshCheck c = check_mesh(m);
    EXPECT_TRUE(c.closed) << lift;
    EXPECT_EQ(c.degenerate_triangles, 1u) << lift;
    EXPECT_EQ(defect_of(m).rfind("degenerate: 1 triangle (first: triangle 5, area ", 0), 0u)
        << defect_of(m);
  }
  // 1e-11 off (area 5e-12, 3x the threshold) passes: the threshold is not looser than stated.
  EXPECT_EQ(defect_of(tetrahedron_with_sliver(1e-11)), "");
  EXPECT_EQ(defect_of(tetrahedron_with_sliver(1e-3)), "");
}

TEST(MeshValidation, NonManifold) {
  TriangleMesh m = tetrahedron();
  m.vertices.push_back({1, 1, -1});
  m.triangles.push_back({0, 1, 4});  // a fin on edge 0-1: three triangles share it
  const MeshCheck c = check_mesh(m);
  EXPECT_EQ(c.non_manifold_edges, 1u);
  EXPECT_EQ(c.boundary_edges, 2u);  // the fin's free edges; non-manifold is reported first
  EXPECT_EQ(defect_of(m),
            "non-manifold: 1 edge shared by more than two triangles (first between vertices 0 "
            "and 1, used 3 times)");
}

TEST(MeshValidation, Open) {
  TriangleMesh m = cube();
  const auto removed = m.triangles[5];
  m.triangles.erase(m.triangles.begin() + 5);
  const MeshCheck c = check_mesh(m);
  EXPECT_FALSE(c.closed);
  EXPECT_EQ(c.boundary_edges, 3u);
  EXPECT_EQ(c.misoriented_edges, 0u);
  const std::uint32_t lo = std::min({removed[0], removed[1], removed[2]});
  const std::string msg = defect_of(m);
  EXPECT_EQ(
      msg.rfind("open: 3 boundary edges (first between vertices " + std::to_string(lo) + " and ",
                0),
      0u)
      << msg;
}

TEST(MeshValidation, Misoriented) {
  TriangleMesh m = tetrahedron();
  flip(m.triangles[3]);
  const MeshCheck c = check_mesh(m);
  EXPECT_FALSE(c.closed);
  EXPECT_EQ(c.boundary_edges, 0u);
  EXPECT_EQ(c.misoriented_edges, 3u);  // each edge of the flipped triangle
  EXPECT_EQ(defect_of(m),
            "misoriented: 3 edges used twice in the same direction (first between vertices 1 and "
            "2, by triangles 0 and 3)");
}

TEST(MeshValidation, Inverted) {
  TriangleMesh m = cube();
  for (auto& t : m.triangles) flip(t);
  const MeshCheck c = check_mesh(m);
  EXPECT_TRUE(c.closed);
  EXPECT_NEAR(c.signed_volume, -1.0, 1e-14);
  EXPECT_EQ(defect_of(m), "inverted: normals point inward (signed volume -1)");
}

TEST(MeshValidation, ZeroVolume) {
  // Two coincident triangles back to back: closed, manifold, consistently oriented, volume 0.
  TriangleMesh pair;
  pair.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  pair.triangles = {{0, 1, 2}, {0, 2, 1}};
  EXPECT_TRUE(check_mesh(pair).closed);
  EXPECT_EQ(defect_of(pair).rfind("zero volume: signed volume 0 is negligible", 0), 0u)
      << defect_of(pair);

  // A flat closed "pillow": a square triangulated along one diagonal on top and the other
  // underneath; no two triangles coincide, still no volume. Tilted so that the volume terms
  // are rounded, not exactly zero.
  TriangleMesh pillow;
  pillow.vertices = {{0, 0, 0}, {1, 0, 0.3}, {1, 1, 0.7}, {0, 1, 0.4}};
  pillow.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 3, 1}, {1, 3, 2}};
  const MeshCheck c = check_mesh(pillow);
  EXPECT_TRUE(c.closed);
  EXPECT_EQ(c.degenerate_triangles, 0u);
  EXPECT_LT(std::abs(c.signed_volume), 1e-15);
  EXPECT_EQ(defect_of(pillow).rfind("zero volume: ", 0), 0u) << defect_of(pillow);
}

TEST(MeshValidation, FarFromTheOrigin) {
  // The volume is summed about the bounding-box centre: about the origin the terms of a unit
  // mesh 2e3 away would be ~(2e3)^3 and their round-off (~2e-6) would swamp the zero-volume
  // threshold (~3e-12 here) and the volume itself.
  const Vec3 far{1e3, -2e3, 5e2};
  TriangleMesh pillow;
  pillow.vertices = {{0, 0, 0}, {1, 0, 0.3}, {1, 1, 0.7}, {0, 1, 0.4}};
  pillow.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 3, 1}, {1, 3, 2}};
  scale_and_translate(pillow, 1.0, far);
  EXPECT_EQ(defect_of(pillow).rfind("zero volume: ", 0), 0u) << defect_of(pillow);
  TriangleMesh box = cube();
  scale_and_translate(box, 1.0, far);
  const MeshCheck c = check_mesh(box);
  EXPECT_EQ(c.defect, "");
  EXPECT_NEAR(c.signed_volume, 1.0, 1e-12);  // exact coordinates: halves plus integers
}

TEST(MeshValidation, ThinButRealSolidPasses) {
  // A plate 1e-6 as thick as it is wide is a solid (V / (S d) ~ 3.5e-7, far above 1e-12).
  Result<TriangleMesh> plate = make_plate(1.0, 1.0, 1e-6);
  ASSERT_TRUE(plate);
  EXPECT_EQ(defect_of(*plate), "");
}

TEST(MeshValidation, LargeMeshInLinearithmicTime) {
  // 327680 triangles (icosphere level 7). An O(n^2) edge search would take tens of minutes; the
  // sorted edges take ~0.1 s (1.3e6 triangles: 0.5 s, measured). The bound, 10 s, only fails a
  // quadratic method, not a slow machine.
  Result<TriangleMesh> sphere = make_icosphere(1.0, 7);
  ASSERT_TRUE(sphere);
  const auto start = std::chrono::steady_clock::now();
  const MeshCheck c = check_mesh(*sphere);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(c.defect, "");
  EXPECT_LT(seconds, 10.0);
  RecordProperty("check_mesh_seconds", std::to_string(seconds));
}

}  // namespace
}  // namespace tridem
