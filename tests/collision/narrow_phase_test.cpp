// Narrow phase: contact patches against closed forms, tessellation invariance and a brute-force
// oracle over all triangle pairs (STYLE §11). Unit: metres; bodies of size ~1, ε = 0.01 unless
// said otherwise. Tolerances: "round-off" is a few ulps of the coordinates (~1e-16) amplified
// by the operation; each test says which.
#include "tridem/collision/narrow_phase.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <numbers>
#include <string>
#include <vector>

#include "tridem/geometry/closest_points.hpp"
#include "tridem/geometry/generators.hpp"
#include "tridem/geometry/mesh_validation.hpp"
#include "tridem/math/mat3.hpp"
#include "tridem/math/quat.hpp"
#include "tridem/math/random.hpp"

#include "../counting_new.hpp"

namespace tridem {
namespace {

constexpr double kEps = 0.01;  // contact range used by most tests (bodies of size 1)

// ---------------------------------------------------------------------------------------------
// Fixtures.

struct Body {
  TriangleMesh mesh;
  std::vector<Aabb> boxes;

  std::vector<TrianglePlane> planes;  // the triangles' planes, as the world keeps them

  explicit Body(TriangleMesh m) : mesh(std::move(m)) { update(); }
  void update() {
    boxes.clear();
    planes.clear();
    for (std::size_t i = 0; i < mesh.triangle_count(); ++i) {
      const Triangle t = mesh.triangle(i);
      boxes.push_back({cwise_min(cwise_min(t.a, t.b), t.c), cwise_max(cwise_max(t.a, t.b), t.c)});
      planes.push_back(triangle_plane(t));
    }
  }
  MeshView view() const { return {mesh.vertices, mesh.triangles, boxes}; }
  // The view of a fixed mesh in a world: with its kept planes.
  MeshView view_with_planes() const { return {mesh.vertices, mesh.triangles, boxes, planes}; }
  double min_coordinate(int axis) const {
    double m = mesh.vertices[0][axis];
    for (const Vec3& v : mesh.vertices) m = std::min(m, v[axis]);
    return m;
  }
};

bool boxes_overlap(const Aabb& a, const Aabb& b, double margin) {
  for (int i = 0; i < 3; ++i)
    if (a.min[i] - margin > b.max[i] || b.min[i] - margin > a.max[i]) return false;
  return true;
}

// The caller's candidates: every pair whose range-grown boxes overlap (brute force).
std::vector<TrianglePair> box_pairs(const Body& a, const Body& b, double range) {
  std::vector<TrianglePair> out;
  for (std::uint32_t i = 0; i < a.boxes.size(); ++i)
    for (std::uint32_t j = 0; j < b.boxes.size(); ++j)
      if (boxes_overlap(a.boxes[i], b.boxes[j], range)) out.push_back({i, j});
  return out;
}

std::vector<PatchGeometry> contact(const Body& a, const Body& b, double range,
                                   std::span<const PreviousPatch> previous = {},
                                   double length_scale = 0.0) {
  NarrowPhaseScratch scratch;
  std::vector<PatchGeometry> out;
  const std::vector<TrianglePair> c = box_pairs(a, b, range);
  mesh_mesh(a.view(), b.view(), c, NarrowPhaseParams{range, length_scale}, previous, scratch, out);
  return out;
}

std::vector<PatchGeometry> sphere_contact(const Vec3& c, double r, const Body& b, double range,
                                          std::span<const PreviousPatch> previous = {}) {
  std::vector<std::uint32_t> tris;
  const Aabb sb{c - Vec3{r, r, r}, c + Vec3{r, r, r}};
  for (std::uint32_t j = 0; j < b.boxes.size(); ++j)
    if (boxes_overlap(sb, b.boxes[j], range)) tris.push_back(j);
  NarrowPhaseScratch scratch;
  std::vector<PatchGeometry> out;
  sphere_mesh(c, r, b.view(), tris, NarrowPhaseParams{range, r}, previous, scratch, out);
  return out;
}

std::vector<PreviousPatch> remember(const std::vector<PatchGeometry>& patches) {
  std::vector<PreviousPatch> p;
  for (const PatchGeometry& g : patches) p.push_back({g.normal, g.point, g.distance});
  return p;
}

// Rotation about z applied to x and y only, so that z coordinates stay bit-exact.
void rotate_z(TriangleMesh& m, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  for (Vec3& v : m.vertices) v = {c * v.x - s * v.y, s * v.x + c * v.y, v.z};
}
void transform(TriangleMesh& m, const Mat3& r, const Vec3& t) {
  for (Vec3& v : m.vertices) v = r * v + t;
}
void translate(TriangleMesh& m, const Vec3& t) {
  for (Vec3& v : m.vertices) v += t;
}
Mat3 rotation(const Vec3& axis, double angle) {
  return to_matrix(Quat::from_axis_angle(normalized(axis), angle));
}

// Floors: 4 m x 4 m, top face in z = 0 exactly. Coarse: 2 triangles on top (a box of one
// division; make_plate cuts every face into mirror-symmetric quarters, 8 triangles on top).
// Fine: 20 x 20 squares, 800 triangles on top.
Body coarse_floor(double thickness = 0.5) {
  TriangleMesh m = *make_box({4.0, 4.0, thickness}, 1);
  for (Vec3& v : m.vertices) v.z -= 0.5 * thickness;  // the top lands on 0 exactly
  return Body(std::move(m));
}
Body fine_floor() {
  TriangleMesh m = *make_box({4.0, 4.0, 0.5}, 20);
  for (Vec3& v : m.vertices) v.z -= 0.25;  // {-0.25, 0.25} - 0.25: the top lands on 0 exactly
  return Body(std::move(m));
}

// A unit cube rotated by `angle` about z, its centre at (x, y, 0.5 + lift): the bottom face at
// height ~lift, bit-identical for every tessellation.
Body cube_on_floor(int divisions, double angle, double x, double y, double lift) {
  TriangleMesh m = *make_box({1.0, 1.0, 1.0}, divisions);
  rotate_z(m, angle);
  translate(m, {x, y, 0.5 + lift});
  return Body(std::move(m));
}

// The closed L-shaped prism: the L polygon (0,0) (3,0) (3,1) (1,1) (1,3) (0,3) (area 5, reflex
// corner (1,1)) in the (u, v) plane, extruded over w in [0, 1]; the caps are fanned from the
// reflex corner (every fan triangle lies inside the L). Returned in (x, y, z) = (u, v, w).
TriangleMesh l_prism() {
  const double p[6][2] = {{0, 0}, {3, 0}, {3, 1}, {1, 1}, {1, 3}, {0, 3}};
  auto at = [&](int i, double w) { return Vec3{p[i % 6][0], p[i % 6][1], w}; };
  std::vector<Triangle> soup;
  for (int i : {4, 5, 0, 1}) {                           // fan from corner 3 over (3, i, i+1)
    soup.push_back({at(3, 1), at(i, 1), at(i + 1, 1)});  // top, counter-clockwise from +w
    soup.push_back({at(3, 0), at(i + 1, 0), at(i, 0)});  // bottom, reversed
  }
  for (int i = 0; i < 6; ++i) {  // side quads: outward = right of the counter-clockwise edge
    soup.push_back({at(i, 0), at(i + 1, 0), at(i + 1, 1)});
    soup.push_back({at(i, 0), at(i + 1, 1), at(i, 1)});
  }
  return weld(soup);
}
// The same L with its polygon in the (x, z) plane: (u, v, w) -> (u, -w, v) (a rotation), so the
// horizontal arm's top is z = 1 for x in [1, 3] and the vertical arm's inner face is x = 1 for
// z in [1, 3]; y in [-1, 0].
TriangleMesh l_prism_upright() {
  TriangleMesh m = l_prism();
  for (Vec3& v : m.vertices) v = {v.x, -v.z, v.y};
  return m;
}

// 2D overlap of the rotated unit square (cube bottom) with the floor square [-2, 2]^2, by
// Sutherland-Hodgman in the plane: the oracle for area and centroid.
struct Overlap {
  double area, cx, cy;
};
Overlap square_overlap(double angle, double x, double y) {
  const double c = std::cos(angle), s = std::sin(angle);
  std::vector<std::array<double, 2>> poly;
  for (const auto& q : {std::array<double, 2>{-0.5, -0.5}, {0.5, -0.5}, {0.5, 0.5}, {-0.5, 0.5}})
    poly.push_back({c * q[0] - s * q[1] + x, s * q[0] + c * q[1] + y});
  for (int axis = 0; axis < 2; ++axis)
    for (double sign : {1.0, -1.0}) {  // keep sign * coord <= 2
      std::vector<std::array<double, 2>> out;
      for (std::size_t i = 0; i < poly.size(); ++i) {
        const auto& a = poly[i];
        const auto& b = poly[(i + 1) % poly.size()];
        const double da = sign * a[axis] - 2.0, db = sign * b[axis] - 2.0;
        if (da <= 0) out.push_back(a);
        if ((da <= 0) != (db <= 0)) {
          const double t = da / (da - db);
          out.push_back({a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])});
        }
      }
      poly = out;
    }
  double area = 0, mx = 0, my = 0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const auto& a = poly[i];
    const auto& b = poly[(i + 1) % poly.size()];
    const double cr = a[0] * b[1] - b[0] * a[1];
    area += 0.5 * cr;
    mx += (a[0] + b[0]) * cr / 6.0;
    my += (a[1] + b[1]) * cr / 6.0;
  }
  return {area, mx / area, my / area};
}

void expect_vec_near(const Vec3& a, const Vec3& b, double tol, const char* what) {
  EXPECT_NEAR(a.x, b.x, tol) << what;
  EXPECT_NEAR(a.y, b.y, tol) << what;
  EXPECT_NEAR(a.z, b.z, tol) << what;
}

std::string describe(const std::vector<PatchGeometry>& patches) {
  std::string out;
  char line[256];
  for (const PatchGeometry& p : patches) {
    std::snprintf(line, sizeof line,
                  "\n  n (%.6g %.6g %.6g) p (%.6g %.6g %.6g) d %.9g area %.6g elements %u prev %d",
                  p.normal.x, p.normal.y, p.normal.z, p.point.x, p.point.y, p.point.z, p.distance,
                  p.area, p.elements, p.previous);
    out += line;
  }
  return out;
}

bool same_bits(const PatchGeometry& a, const PatchGeometry& b) {
  return std::memcmp(&a.normal, &b.normal, sizeof(Vec3)) == 0 &&
         std::memcmp(&a.point, &b.point, sizeof(Vec3)) == 0 &&
         std::memcmp(&a.distance, &b.distance, sizeof(double)) == 0 &&
         std::memcmp(&a.area, &b.area, sizeof(double)) == 0 && a.elements == b.elements &&
         a.previous == b.previous;
}

// ---------------------------------------------------------------------------------------------
// Sphere–sphere.

TEST(SphereSphere, ClosedForm) {
  PatchGeometry p;
  // Gap 0.05 along z: point midway between the surfaces z = 1 (B) and z = 1.05 (A). Values are
  // sums of a few doubles: 1e-15.
  ASSERT_TRUE(sphere_sphere({0, 0, 1.55}, 0.5, {0, 0, 0}, 1.0, 0.1, p));
  EXPECT_NEAR(p.distance, 0.05, 1e-15);
  expect_vec_near(p.normal, {0, 0, 1}, 0.0, "normal");
  expect_vec_near(p.point, {0, 0, 1.025}, 1e-15, "point");
  EXPECT_EQ(p.elements, 1u);
  EXPECT_EQ(p.area, 0.0);
  // Overlap 0.3 along a diagonal: d < 0, the point midway between the surfaces.
  const Vec3 u = normalized(Vec3{1, -2, 2});
  ASSERT_TRUE(sphere_sphere(u * 1.2 + Vec3{1, 1, 1}, 0.5, {1, 1, 1}, 1.0, 0.0, p));
  EXPECT_NEAR(p.distance, -0.3, 1e-15);
  expect_vec_near(p.normal, u, 1e-15, "normal");
  expect_vec_near(p.point, Vec3{1, 1, 1} + u * 0.85, 1e-15, "point");
  // Out of range, and touching with ε = 0: no contact.
  EXPECT_FALSE(sphere_sphere({0, 0, 1.7}, 0.5, {0, 0, 0}, 1.0, 0.1, p));
  EXPECT_FALSE(sphere_sphere({0, 0, 1.5}, 0.5, {0, 0, 0}, 1.0, 0.0, p));
}

TEST(SphereSphere, SwapIsExactlyAntisymmetricAndMirrorIsExact) {
  Random rng(7);
  for (int i = 0; i < 2000; ++i) {
    const Vec3 ca{rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)};
    const double ra = rng.uniform(0.1, 1), rb = rng.uniform(0.1, 1);
    const Vec3 cb = ca + rng.unit_vector() * rng.uniform(0.5, 1.5) * (ra + rb);
    PatchGeometry ab, ba;
    const bool hit = sphere_sphere(ca, ra, cb, rb, 2.0, ab);
    ASSERT_EQ(hit, sphere_sphere(cb, rb, ca, ra, 2.0, ba));
    ASSERT_TRUE(hit);
    PatchGeometry neg = ba;
    neg.normal = -ba.normal;
    EXPECT_TRUE(same_bits(ab, neg)) << i;
    // Mirror every coordinate plane in turn: the output mirrors bit for bit.
    for (int axis = 0; axis < 3; ++axis) {
      Vec3 ma = ca, mb = cb;
      ma[axis] = -ma[axis];
      mb[axis] = -mb[axis];
      PatchGeometry m;
      ASSERT_TRUE(sphere_sphere(ma, ra, mb, rb, 2.0, m));
      m.normal[axis] = -m.normal[axis];
      m.point[axis] = -m.point[axis];
      EXPECT_TRUE(same_bits(ab, m)) << i << " axis " << axis;
    }
  }
}

TEST(SphereSphere, SquaredDistanceRejectsOnlyPairsOutOfRange) {
  // The early rejection by |Δ|² must keep every pair that |Δ| − (R_A + R_B) < range keeps. Pairs
  // at the edge of the range, from 1e-9 inside to 1e-9 outside it relative to the reach (and
  // within a few ulps of it), with ε = 0 and ε > 0, at coordinates of 1 and 1e3: the decision
  // equals the direct formula's on every one, and both sides of the edge occur.
  Random rng(8);
  int kept = 0, dropped = 0, wrong = 0;
  for (int i = 0; i < 200000; ++i) {
    const double scale = i % 2 ? 1.0 : 1e3;
    const Vec3 ca = scale * Vec3{rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)};
    const double ra = rng.uniform(0.01, 1), rb = rng.uniform(0.01, 1);
    const double range = i % 3 ? 0.0 : rng.uniform(0.0, 0.1) * (ra + rb);
    const double relative = i % 5 ? rng.uniform(-1e-9, 1e-9) : rng.uniform(-8, 8) * 1e-16;
    const Vec3 cb = ca + rng.unit_vector() * ((ra + rb + range) * (1.0 + relative));
    const bool direct = norm(ca - cb) - (ra + rb) < range;
    PatchGeometry p;
    const bool hit = sphere_sphere(ca, ra, cb, rb, range, p);
    wrong += hit != direct;
    (hit ? kept : dropped) += 1;
  }
  EXPECT_EQ(wrong, 0);
  EXPECT_GT(kept, 10000);
  EXPECT_GT(dropped, 10000);
}

// ---------------------------------------------------------------------------------------------
// Sphere–mesh.

TEST(SphereMesh, OnePatchOnAFloorWhateverTheTessellation) {
  const Body coarse = coarse_floor(), fine = fine_floor();
  // A top vertex of the fine floor near (0.2, 0.4), its +x and diagonal neighbours.
  Vec3 v{};
  double best = 1e9;
  for (const Vec3& p : fine.mesh.vertices)
    if (p.z == 0.0 && distance(p, {0.2, 0.4, 0}) < best) best = distance(p, {0.2, 0.4, 0}), v = p;
  const double h = 0.2;  // grid pitch 4 / 20
  const double r = 0.3, d = 0.4 * kEps;
  struct Spot {
    const char* name;
    Vec3 xy;
    std::uint32_t min_elements_fine;  // triangles at the closest feature of the fine floor
  };
  const Spot spots[] = {{"vertex", v, 6},
                        {"edge", v + Vec3{0.5 * h, 0, 0}, 2},
                        {"diagonal", v + Vec3{0.5 * h, 0.5 * h, 0}, 2},
                        {"face", v + Vec3{2 * h / 3, h / 3, 0}, 1}};
  for (const Spot& s : spots) {
    const Vec3 c{s.xy.x, s.xy.y, r + d};
    const auto pc = sphere_contact(c, r, coarse, kEps);
    const auto pf = sphere_contact(c, r, fine, kEps);
    ASSERT_EQ(pc.size(), 1u) << s.name;
    ASSERT_EQ(pf.size(), 1u) << s.name;
    EXPECT_GE(pf[0].elements, s.min_elements_fine) << s.name;
    // The distance is |c - q| - R with q the exact projection (error ~ulp(1) = 2e-16).
    for (const PatchGeometry& p : {pc[0], pf[0]}) {
      EXPECT_NEAR(p.distance, (r + d) - r, 1e-15) << s.name;
      expect_vec_near(p.normal, {0, 0, 1}, 1e-15, s.name);
      expect_vec_near(p.point, c - Vec3{0, 0, r + 0.5 * p.distance}, 1e-15, s.name);
      EXPECT_EQ(p.area, 0.0);
    }
    EXPECT_NEAR(pc[0].distance, pf[0].distance, 1e-15) << s.name;
    expect_vec_near(pc[0].normal, pf[0].normal, 1e-15, s.name);
  }
}

// A V-groove: two faces meeting along the y axis at the bottom, opening angle 180° − 2α, one
// welded (open) mesh: the faces share the valley's vertices.
Body groove(double alpha) {
  const double t = std::tan(alpha);
  const Vec3 a0{0, -1, 0}, a1{0, 1, 0}, a2{-1, 1, t}, a3{-1, -1, t};
  const Vec3 b1{1, -1, t}, b2{1, 1, t};
  return Body(weld({{a0, a1, a2}, {a0, a2, a3}, {a0, b1, b2}, {a0, b2, a1}}));
}

TEST(SphereMesh, GrooveGivesOnePatchPerFace) {
  // 90° groove (α = 45°: normals 90° apart) and a 150° groove (α = 15°: normals 30° apart, which
  // agree within 60° — they are still two contacts, each face's closest point being interior).
  for (const double alpha : {std::numbers::pi / 4, std::numbers::pi / 12}) {
    const Body g = groove(alpha);
    const double r = 0.25, d = 0.3 * kEps;
    const Vec3 c{0, 0.1, (r + d) / std::cos(alpha)};  // distance r + d to both face planes
    const auto p = sphere_contact(c, r, g, kEps);
    ASSERT_EQ(p.size(), 2u) << alpha;
    // Ordered by smallest triangle: the -x face (triangles 0, 1) first. Normals are the face
    // normals to round-off of the projection (1e-15).
    const Vec3 nl{std::sin(alpha), 0, std::cos(alpha)}, nr{-std::sin(alpha), 0, std::cos(alpha)};
    expect_vec_near(p[0].normal, nl, 1e-15, "left");
    expect_vec_near(p[1].normal, nr, 1e-15, "right");
    EXPECT_NEAR(p[0].distance, d, 1e-15);
    EXPECT_NEAR(p[1].distance, d, 1e-15);
  }
}

// A convex solid from a soup: every triangle turned to face away from an interior point.
TriangleMesh convex_solid(std::vector<Triangle> soup, const Vec3& inside) {
  for (Triangle& t : soup)
    if (dot(area_normal(t), t.a - inside) < 0) std::swap(t.b, t.c);
  return weld(soup);
}

TEST(SphereMesh, SharpEdgeFromOutsideIsNotInside) {
  // A thin wedge along y (half-angle 0.2 rad: face normals 78.5° either side of +z, exterior
  // angle 157°). A centre in the direction 50° from +z towards +x is in the edge's normal cone
  // (closest point on the tip edge for both faces) yet behind the left face's plane. It must get
  // one patch with the outside distance d and the direction to the edge as normal (1e-14: the
  // segment projection's round-off over |v| = 0.105).
  const double a = 0.2;
  const Vec3 t0{0, -1, 0}, t1{0, 1, 0};
  const Vec3 l0{-std::sin(a), -1, -std::cos(a)}, l1{-std::sin(a), 1, -std::cos(a)};
  const Vec3 r0{std::sin(a), -1, -std::cos(a)}, r1{std::sin(a), 1, -std::cos(a)};
  const Body wedge(convex_solid({{t0, l0, l1},
                                 {t0, l1, t1},
                                 {t0, r1, r0},
                                 {t0, t1, r1},
                                 {l0, r0, r1},
                                 {l0, r1, l1},
                                 {t0, r0, l0},
                                 {t1, l1, r1}},
                                {0, 0, -0.5}));
  ASSERT_TRUE(validate_solid(wedge.mesh, "wedge").has_value());
  const double phi = 50.0 * std::numbers::pi / 180.0, r = 0.1, d = 0.5 * kEps;
  const Vec3 u{std::sin(phi), 0, std::cos(phi)};
  const Vec3 c = Vec3{0, 0.1, 0} + u * (r + d);
  const Vec3 nl{-std::cos(a), 0, std::sin(a)};
  ASSERT_LT(dot(c - t0, nl), 0.0);  // behind the left face's plane
  const auto p = sphere_contact(c, r, wedge, kEps);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NEAR(p[0].distance, d, 1e-15);
  expect_vec_near(p[0].normal, u, 1e-14, "normal");
  // Just out of range (gap 1.5ε): no contact, although the centre is still behind the left
  // face's plane (that face's d = −|v| − R would be "in range").
  const Vec3 far = Vec3{0, 0.1, 0} + u * (r + 1.5 * kEps);
  ASSERT_LT(dot(far - t0, nl), 0.0);
  EXPECT_TRUE(sphere_contact(far, r, wedge, kEps).empty())
      << describe(sphere_contact(far, r, wedge, kEps));
}

TEST(SphereMesh, ConvexPairIsOnePatch) {
  // A sphere pressed 2ε into a granulate (convex): with convex_pair one patch, its nearest
  // element; without, possibly more (local minima of the distance on a faceted surface).
  GranulateParams gp;
  gp.radius = 0.5;
  gp.triangles = 60;
  const Body g(*make_granulate(gp));
  Random rng(21);
  for (int trial = 0; trial < 50; ++trial) {
    const Vec3 u = rng.unit_vector();
    double lo = 0, hi = 2;  // bisection: the centre distance along u where the gap is -2ε
    const double r = 0.2;
    auto gap = [&](double s) {
      std::vector<std::uint32_t> all(g.boxes.size());
      for (std::uint32_t i = 0; i < all.size(); ++i) all[i] = i;
      double dmin = 1e9;
      for (std::uint32_t t : all)
        dmin =
            std::min(dmin, distance(u * s, closest_point_on_triangle(u * s, g.mesh.triangle(t))));
      return dmin - r;
    };
    for (int it = 0; it < 50; ++it) (gap(0.5 * (lo + hi)) > -2 * kEps ? hi : lo) = 0.5 * (lo + hi);
    const Vec3 c = u * hi;
    std::vector<std::uint32_t> tris(g.boxes.size());
    for (std::uint32_t i = 0; i < tris.size(); ++i) tris[i] = i;
    NarrowPhaseScratch scratch;
    std::vector<PatchGeometry> out;
    sphere_mesh(c, r, g.view(), tris, NarrowPhaseParams{kEps, r, true}, {}, scratch, out);
    ASSERT_EQ(out.size(), 1u) << trial << describe(out);
    EXPECT_NEAR(out[0].distance, -2 * kEps, 1e-13) << trial;  // bisection to 2^-50 * 2
  }
}

TEST(SphereMesh, SinkingThroughAThinPlateNeverFlips) {
  // The sphere is pushed straight down through a plate 0.02 thick; with memory the normal stays
  // +z and the deepest distance is the top face's, c.z - R, at every step (1e-15: the projection
  // onto z = 0 is exact). Without memory, below the plate the bottom face wins (normal -z): the
  // reason for the memory.
  const Body plate = coarse_floor(0.02);
  const double r = 0.1;
  std::vector<PreviousPatch> prev;
  for (int i = 0; i <= 60; ++i) {
    const Vec3 c{0.3, 0.2, r + 0.5 * kEps - 0.0025 * i};
    const auto p = sphere_contact(c, r, plate, kEps, prev);
    ASSERT_FALSE(p.empty()) << i;
    double dmin = 1e9;
    for (const PatchGeometry& g : p) {
      EXPECT_GT(g.normal.z, 0.999) << i;
      dmin = std::min(dmin, g.distance);
    }
    EXPECT_NEAR(dmin, c.z - r, 1e-15) << i;
    bool continued = false;
    for (const PatchGeometry& g : p) continued |= g.previous >= 0;
    EXPECT_TRUE(continued || i == 0) << i;
    prev = remember(p);
    if (i == 60) {
      const auto fresh = sphere_contact(c, r, plate, kEps);
      ASSERT_EQ(fresh.size(), 1u);
      EXPECT_LT(fresh[0].normal.z, -0.999);
    }
  }
}

TEST(SphereMesh, TrianglePlaneIsOfTheCanonicalCorners) {
  // triangle_plane's fields, as documented, against their definitions on mirror_canonical's
  // corners, for random triangles in every corner order and for needles (two corners nearly
  // equal: not well shaped).
  Random rng(20261214);
  int needles = 0;
  for (int k = 0; k < 2000; ++k) {
    const Vec3 a = rng.unit_vector() * rng.uniform(0.1, 2.0);
    const Vec3 b = rng.unit_vector() * rng.uniform(0.1, 2.0);
    const Vec3 c = k % 4 == 0 ? a + rng.unit_vector() * 1e-7 : rng.unit_vector() * 3.0;
    for (const Triangle& t : {Triangle{a, b, c}, Triangle{c, b, a}, Triangle{b, c, a}}) {
      const TrianglePlane tp = triangle_plane(t);
      bool reversed = false;
      const Triangle m = mirror_canonical(t, reversed);
      EXPECT_EQ(tp.order.reversed, reversed);
      const Vec3 v[3] = {t.a, t.b, t.c};
      EXPECT_EQ(v[tp.order.corner[0]], m.a);
      EXPECT_EQ(v[tp.order.corner[1]], m.b);
      EXPECT_EQ(v[tp.order.corner[2]], m.c);
      EXPECT_EQ(tp.area_normal, area_normal(m));
      EXPECT_EQ(tp.n2, norm2(area_normal(m)));
      EXPECT_EQ(tp.corner_size, std::max({max_abs(m.a), max_abs(m.b), max_abs(m.c)}));
      EXPECT_EQ(tp.well_shaped, tp.n2 > 1e-8 * norm2(m.b - m.a) * norm2(m.c - m.a));
      needles += !tp.well_shaped;
    }
  }
  EXPECT_GT(needles, 300);
}

TEST(SphereMesh, PlaneCullAndKeptPlanesChangeNoPatch) {
  // Skipping the closest point of triangles whose plane alone puts them out of range, and of
  // those with the centre deeper behind their plane than the nearest front triangle is away
  // (unless the memory may keep them), must change nothing, bit for bit: every field of every
  // patch equal with the cull on and off. Nor must the triangle planes a world keeps for a fixed
  // mesh (MeshView::planes), against computing them at each use. Nor must the order of the
  // candidate triangles, or a triangle given twice (sphere_mesh sorts such a list; the world's
  // come sorted, once each, and are used as given). Spheres of
  // several sizes near the thick-walled SPEC funnel (the centre is behind the far face's planes,
  // so the skipped triangles' distances may be needed by the side rule), around a granulate
  // (behind a face's plane outside a sharp edge) and around and inside a thin plate, at random
  // offsets along a random triangle's normal, in and out of range, without memory and with the
  // patches of a nearby earlier position or of one on the other side of the triangle's plane.
  // Counts check that every path ran.
  Random rng(20261213);
  GranulateParams gp;
  gp.radius = 0.01;
  gp.triangles = 20;
  const Body hopper(*make_hopper({})), granulate(*make_granulate(gp)),
      plate(*make_plate(0.1, 0.08, 0.003));
  const Body* bodies[] = {&hopper, &granulate, &plate};
  std::size_t patches = 0, remembered = 0, empty = 0;
  // The patches of a sphere (radius r) at c with the cull off, on, and on with the kept planes,
  // from the triangles whose boxes meet its box grown by r, with the patches it had at
  // *before as memory (none without): every field the same.
  auto expect_same_patches = [&](const Body& b, double range, double r, const Vec3& c,
                                 const Vec3* before, const std::string& label) {
    std::vector<std::uint32_t> tris;
    const Aabb sb{c - Vec3{2 * r, 2 * r, 2 * r}, c + Vec3{2 * r, 2 * r, 2 * r}};
    for (std::uint32_t j = 0; j < b.boxes.size(); ++j)
      if (boxes_overlap(sb, b.boxes[j], range)) tris.push_back(j);
    // The candidates backwards, every other one twice.
    std::vector<std::uint32_t> shuffled;
    for (std::size_t i = tris.size(); i-- > 0;) {
      shuffled.push_back(tris[i]);
      if (i % 2 == 0) shuffled.push_back(tris[i]);
    }
    std::vector<PatchGeometry> out[4];
    for (const int config : {0, 1, 2, 3}) {
      NarrowPhaseParams params{range, r};
      params.plane_cull = config > 0;
      const MeshView view = config == 2 ? b.view_with_planes() : b.view();
      const std::vector<std::uint32_t>& candidates = config == 3 ? shuffled : tris;
      NarrowPhaseScratch scratch;
      std::vector<PatchGeometry> earlier;
      if (before) sphere_mesh(*before, r, view, candidates, params, {}, scratch, earlier);
      const std::vector<PreviousPatch> prev = remember(earlier);
      sphere_mesh(c, r, view, candidates, params, prev, scratch, out[config]);
    }
    for (const int config : {1, 2, 3}) {
      const std::string what = label + (config == 1   ? " (cull)"
                                        : config == 2 ? " (cull, kept planes)"
                                                      : " (cull, candidates shuffled, some twice)");
      ASSERT_EQ(out[0].size(), out[config].size())
          << what << describe(out[0]) << describe(out[config]);
      for (std::size_t k = 0; k < out[0].size(); ++k) {
        const PatchGeometry &x = out[0][k], &y = out[config][k];
        EXPECT_EQ(x.normal, y.normal) << what;
        EXPECT_EQ(x.point, y.point) << what;
        EXPECT_EQ(x.distance, y.distance) << what;
        EXPECT_EQ(x.force_distance, y.force_distance) << what;
        EXPECT_EQ(x.area, y.area) << what;
        EXPECT_EQ(x.elements, y.elements) << what;
        EXPECT_EQ(x.previous, y.previous) << what;
      }
    }
    for (const PatchGeometry& x : out[0]) remembered += x.previous >= 0;
    patches += out[0].size();
    empty += out[0].empty();
  };
  for (const Body* b : bodies)
    for (const double range : {0.0, 5e-4})
      for (int trial = 0; trial < 400; ++trial) {
        const double r = 0.002 + 0.008 * rng.uniform();
        const auto t = static_cast<std::uint32_t>(rng.uniform() * b->mesh.triangle_count());
        const Triangle tri = b->mesh.triangle(t);
        const Vec3 n = normalized(area_normal(tri));
        const double u = rng.uniform(), v = rng.uniform() * (1.0 - u);
        const Vec3 on = tri.a + u * (tri.b - tri.a) + v * (tri.c - tri.a);
        const double offset = (2.0 * rng.uniform() - 0.6) * 2.0 * r;
        const Vec3 c = on + n * offset;
        // Memory from nearby, or from the other side of the triangle's plane (a sphere that
        // went through a thin wall, whose front elements the memory then claims).
        const Vec3 before = trial % 2 ? c + rng.unit_vector() * (0.1 * r)
                                      : on - n * (offset * rng.uniform(0.5, 1.0));
        const std::string label = "trial " + std::to_string(trial);
        expect_same_patches(*b, range, r, c, nullptr, label);
        expect_same_patches(*b, range, r, c, &before, label + " with memory");
      }
  EXPECT_GT(patches, 1000u);
  EXPECT_GT(remembered, 200u);
  EXPECT_GT(empty, 200u);
  // Found by a longer run of the draws above: a sphere that passed through the funnel's wall by
  // its outlet (range 0), with the patches from where it was before. The memory claims its front
  // element, so that element cannot stand for the nearest front when the triangles behind their
  // plane are set aside (sphere_mesh): counting it would drop a behind element that stays.
  const std::size_t patches_before = patches;
  const Vec3 before{0.0008784284691232408, 0.02619057948002413, 0.0078671451691967667};
  expect_same_patches(hopper, 0.0, 0.0055161768265005011,
                      {0.0008784284691232408, 0.033349880830344715, 0.0038390311311319206}, &before,
                      "through the funnel's wall");
  EXPECT_GT(patches, patches_before);
}

// ---------------------------------------------------------------------------------------------
// Mesh–mesh: flat faces.

struct FloorCase {
  const char* name;
  Body floor;
};

TEST(MeshMesh, CubeOnFloorIsOnePatchAtTheOverlapCentroid) {
  // Cube (12 or 1200 triangles) on a floor (2 or 800 triangles on top), gap d = 0.4ε, random
  // rotation about z and shift; fully over the floor or overhanging its edge x = 2. Expected:
  // one patch, normal +z, point (overlap centroid, d/2), area = overlap area, distance d — the
  // same for every tessellation. Tolerances: distance 1e-15 (a vertex-face projection, or an
  // edge-edge pair whose x, y round-off of ~1e-16 changes |gap| by ~1e-30); normal 1e-12 (x, y
  // round-off ~1e-16 of edge-edge closest points divided by d = 4e-3, summed); area and point
  // 1e-12 (sums of up to ~2000 polygon moments of size 1 with relative error ~1e-16 each).
  const Body floors[2] = {coarse_floor(), fine_floor()};
  Random rng(11);
  std::vector<PatchGeometry> reference;
  for (int trial = 0; trial < 6; ++trial) {
    const double angle = rng.uniform(0, 2 * std::numbers::pi);
    const bool overhang = trial >= 3;
    const double x = overhang ? rng.uniform(1.75, 2.25) : rng.uniform(-1.2, 1.2);
    const double y = rng.uniform(-1.2, 1.2);
    const Overlap o = square_overlap(angle, x, y);
    for (const int div : {1, 10}) {
      const Body cube = cube_on_floor(div, angle, x, y, 0.4 * kEps);
      const double d = cube.min_coordinate(2);
      for (const Body& floor : floors) {
        const auto p = contact(cube, floor, kEps);
        ASSERT_EQ(p.size(), 1u) << trial << " div " << div;
        EXPECT_NEAR(p[0].distance, d, 1e-15);
        expect_vec_near(p[0].normal, {0, 0, 1}, 1e-12, "normal");
        EXPECT_NEAR(p[0].area, o.area, 1e-12);
        expect_vec_near(p[0].point, {o.cx, o.cy, 0.5 * d}, 1e-12, "point");
        EXPECT_EQ(p[0].previous, -1);
      }
    }
  }
}

TEST(MeshMesh, TiltedCubeOnAnEdgeOrACorner) {
  // The contact region is the band of height ε over the floor around the lowest edge (corner):
  // the point lies on the edge's perpendicular bisector (symmetric band, round-off 1e-12) within
  // ε / sin θ of the edge horizontally (θ the smallest tilt of a face at the edge: the farthest
  // floor point within ε of a face plane tilted θ), and between the surfaces in z. And it is the
  // same for every tessellation of cube and floor (the polygons' union does not change).
  const Body floors[2] = {coarse_floor(), fine_floor()};
  const double d = 0.3 * kEps;
  {
    const double theta = 0.3;  // about y: the lowest edge is parallel to y
    std::vector<PatchGeometry> all;
    for (const int div : {1, 10}) {
      TriangleMesh m = *make_box({1.0, 1.0, 1.0}, div);
      transform(m, rotation({0, 1, 0}, theta), {0.1, 0.2, 0});
      Body cube(std::move(m));
      translate(cube.mesh, {0, 0, d - cube.min_coordinate(2)});
      cube.update();
      double xe = 0;
      for (const Vec3& v : cube.mesh.vertices)
        if (v.z == cube.min_coordinate(2)) xe = v.x;
      for (const Body& floor : floors) {
        const auto p = contact(cube, floor, kEps);
        ASSERT_EQ(p.size(), 1u);
        EXPECT_NEAR(p[0].distance, cube.min_coordinate(2), 1e-15);
        expect_vec_near(p[0].normal, {0, 0, 1}, 1e-12, "edge normal");
        EXPECT_NEAR(p[0].point.y, 0.2, 1e-12);
        EXPECT_LE(std::fabs(p[0].point.x - xe), kEps / std::sin(theta));
        EXPECT_GE(p[0].point.z, 0.0);
        EXPECT_LE(p[0].point.z, kEps);
        EXPECT_GT(p[0].area, 0.0);
        all.push_back(p[0]);
      }
    }
    for (const PatchGeometry& p : all) expect_vec_near(p.point, all[0].point, 1e-12, "edge tess");
  }
  {
    // About x by 0.3 then y by 0.4: one corner lowest. Bound: ε / sin of the smallest elevation
    // of the three cube edges leaving the corner (no face at the corner is tilted less).
    const Mat3 rot = rotation({0, 1, 0}, 0.4) * rotation({1, 0, 0}, 0.3);
    std::vector<PatchGeometry> all;
    for (const int div : {1, 10}) {
      TriangleMesh m = *make_box({1.0, 1.0, 1.0}, div);
      transform(m, rot, {-0.3, 0.1, 0});
      Body cube(std::move(m));
      translate(cube.mesh, {0, 0, d - cube.min_coordinate(2)});
      cube.update();
      Vec3 corner{};
      for (const Vec3& v : cube.mesh.vertices)
        if (v.z == cube.min_coordinate(2)) corner = v;
      double min_sin = 1;
      for (int axis = 0; axis < 3; ++axis) {
        const Vec3 e = rot.column(axis);
        min_sin = std::min(min_sin, std::fabs(e.z));
      }
      for (const Body& floor : floors) {
        const auto p = contact(cube, floor, kEps);
        ASSERT_EQ(p.size(), 1u);
        EXPECT_NEAR(p[0].distance, cube.min_coordinate(2), 1e-15);
        expect_vec_near(p[0].normal, {0, 0, 1}, 1e-12, "corner normal");
        EXPECT_LE(std::hypot(p[0].point.x - corner.x, p[0].point.y - corner.y), kEps / min_sin);
        EXPECT_GE(p[0].point.z, 0.0);
        EXPECT_LE(p[0].point.z, kEps);
        all.push_back(p[0]);
      }
    }
    for (const PatchGeometry& p : all) expect_vec_near(p.point, all[0].point, 1e-12, "corner tess");
  }
}

// ---------------------------------------------------------------------------------------------
// Mesh–mesh: concave bodies, several patches.

// The upright L standing on both feet (corner up, arms down at 45°), its lowest points `lift`
// above z = 0: the rotation (u, v) -> (-s u + s v, -s (u + v)) about the extrusion axis, s =
// sqrt(1/2) exactly, puts both feet at the same height bit for bit.
Body l_on_both_feet(double lift) {
  TriangleMesh m = l_prism_upright();
  const double s = std::sqrt(0.5);
  for (Vec3& v : m.vertices) v = {-s * v.x + s * v.z, v.y + 0.5, -s * v.x + -s * v.z};
  Body l(std::move(m));
  translate(l.mesh, {0, 0, lift - l.min_coordinate(2)});
  l.update();
  return l;
}

// A random 20-triangle granulate (radius 0.3) in the inner corner of the upright L (floor z = 1
// for x > 1, wall x = 1 for z > 1), 0.4ε above the floor and 0.6ε off the wall.
Body granulate_in_corner(std::uint64_t seed) {
  GranulateParams gp;
  gp.radius = 0.3;
  gp.triangles = 20;
  gp.seed = seed;
  TriangleMesh m = *make_granulate(gp);
  Random rng(seed);
  transform(m, rotation(rng.unit_vector(), rng.uniform(0, 3)), {0, 0, 0});
  Body g(std::move(m));
  translate(g.mesh,
            {1 + 0.6 * kEps - g.min_coordinate(0), -0.5, 1 + 0.4 * kEps - g.min_coordinate(2)});
  g.update();
  return g;
}

TEST(MeshMesh, ConcaveBodies) {
  ASSERT_TRUE(validate_solid(l_prism(), "L").has_value());
  const Body floor = coarse_floor();
  const double d = 0.4 * kEps;
  {
    // The L lying flat on its L face: one concave face contact, area 5, centroid (1.1, 1.1)
    // before the shift (3 x 1 at (1.5, 0.5) and 1 x 2 at (0.5, 2)).
    TriangleMesh m = l_prism();
    translate(m, {-1.5, -1.5, d});
    const auto p = contact(Body(std::move(m)), floor, kEps);
    ASSERT_EQ(p.size(), 1u);
    EXPECT_NEAR(p[0].area, 5.0, 1e-12);
    expect_vec_near(p[0].point, {1.1 - 1.5, 1.1 - 1.5, 0.5 * d}, 1e-12, "flat L");
    expect_vec_near(p[0].normal, {0, 0, 1}, 1e-12, "flat L");
  }
  {
    // The L standing on both feet (corner up, arms down at 45°): the outer corners (3, 1) and
    // (1, 3) of the L polygon are the lowest, at x = -/+ sqrt 2. Two patches, although the fan
    // triangles of the caps reach from each foot to the reflex corner (1, 1) and so share a
    // vertex: the regions do not touch. Both feet are at the same height bit for bit
    // (l_on_both_feet), s = sqrt(1/2) below is its rotation's.
    const Body l = l_on_both_feet(d);
    const double s = std::sqrt(0.5);
    const auto p = contact(l, floor, kEps);
    ASSERT_EQ(p.size(), 2u);
    const double xf[2] = {-3 * s + s, -s + 3 * s};
    int found[2] = {0, 0};
    for (const PatchGeometry& g : p) {
      expect_vec_near(g.normal, {0, 0, 1}, 1e-12, "foot");
      EXPECT_NEAR(g.distance, l.min_coordinate(2), 1e-15);
      EXPECT_NEAR(g.point.y, 0.0, 1e-12);  // the extrusion spans y in [-0.5, 0.5]
      for (int f = 0; f < 2; ++f)
        if (std::fabs(g.point.x - xf[f]) <= kEps / std::sin(std::numbers::pi / 4)) ++found[f];
    }
    EXPECT_EQ(found[0], 1);
    EXPECT_EQ(found[1], 1);
    // Persistence with two patches: the previous patches given in the other order are matched by
    // their points.
    std::vector<PreviousPatch> prev = remember(p);
    std::swap(prev[0], prev[1]);
    const auto q = contact(l, floor, kEps, prev, 1.0);
    ASSERT_EQ(q.size(), 2u);
    EXPECT_EQ(q[0].previous, 1);
    EXPECT_EQ(q[1].previous, 0);
  }
}

TEST(MeshMesh, GranulateWedgedInACornerGivesTwoPatches) {
  // A granulate in the inner corner of the upright L (floor z = 1 for x > 1, wall x = 1 for
  // z > 1), gaps 0.4ε to the floor and 0.6ε to the wall. Two patches, normals +z and +x, the
  // distances the oracle's (closest_points over all pairs against each face, 1e-15).
  const Body l(l_prism_upright());
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const Body g = granulate_in_corner(seed);
    double oracle_floor = 1e9, oracle_wall = 1e9;
    for (std::uint32_t i = 0; i < g.mesh.triangle_count(); ++i)
      for (std::uint32_t j = 0; j < l.mesh.triangle_count(); ++j) {
        const Triangle t = l.mesh.triangle(j);
        const Vec3 n = normalized(area_normal(t));
        const double dd = closest_points(g.mesh.triangle(i), t).distance;
        if (n.z > 0.99 && t.a.z == 1.0) oracle_floor = std::min(oracle_floor, dd);
        if (n.x > 0.99 && t.a.x == 1.0) oracle_wall = std::min(oracle_wall, dd);
      }
    const auto p = contact(g, l, kEps);
    ASSERT_EQ(p.size(), 2u) << seed;
    int floor_patches = 0, wall_patches = 0;
    for (const PatchGeometry& q : p) {
      if (q.normal.z > 1 - 1e-12) {
        ++floor_patches;
        EXPECT_NEAR(q.distance, oracle_floor, 1e-15);
      }
      if (q.normal.x > 1 - 1e-12) {
        ++wall_patches;
        EXPECT_NEAR(q.distance, oracle_wall, 1e-15);
      }
    }
    EXPECT_EQ(floor_patches, 1) << seed;
    EXPECT_EQ(wall_patches, 1) << seed;
  }
}

// ---------------------------------------------------------------------------------------------
// Mesh–mesh: overlap (d < 0) and the remembered normal.

TEST(MeshMesh, PenetrationIsMeasuredAlongTheRememberedNormal) {
  // A cube pushed 0.3ε below the floor: the bottom triangles lie wholly inside the floor. With
  // the remembered normal +z the depth is exactly the bottom's z (min a·n − max b·n with n = +z
  // involves no rounding), the normal exactly +z, and the overlap polygons give area and point.
  const Body floors[2] = {coarse_floor(), fine_floor()};
  Random rng(5);
  for (int trial = 0; trial < 3; ++trial) {
    const double angle = rng.uniform(0, 2 * std::numbers::pi);
    const double x = rng.uniform(-1, 1), y = rng.uniform(-1, 1);
    for (const int div : {1, 10}) {
      const Body cube = cube_on_floor(div, angle, x, y, -0.3 * kEps);
      const double depth = cube.min_coordinate(2);
      const std::vector<PreviousPatch> prev = {{{0, 0, 1}, {x, y, 0}, depth}};
      for (const Body& floor : floors) {
        const auto p = contact(cube, floor, kEps, prev);
        ASSERT_EQ(p.size(), 1u);
        EXPECT_EQ(p[0].distance, depth);
        EXPECT_EQ(p[0].normal, (Vec3{0, 0, 1}));
        EXPECT_EQ(p[0].previous, 0);
        EXPECT_NEAR(p[0].area, 1.0, 1e-12);
        expect_vec_near(p[0].point, {x, y, 0.5 * depth}, 1e-12, "point");
      }
    }
  }
  // Without memory (a fresh overlap) the deep elements vote for the axis most of them accept:
  // the floor's normal, although single side-triangle/floor-triangle pairs have tilted or
  // horizontal SAT axes on the fine floor (and exactly horizontal ones at depth ~0 when a side
  // face lies on a grid line: angle 0, x = -0.7). Same result as with memory.
  for (const double angle : {0.3, 0.0}) {
    const Body cube = cube_on_floor(1, angle, -0.7, 0.1, -0.3 * kEps);
    for (const Body& floor : floors) {
      const auto p = contact(cube, floor, kEps);
      ASSERT_EQ(p.size(), 1u) << describe(p);
      EXPECT_EQ(p[0].distance, cube.min_coordinate(2));
      EXPECT_EQ(p[0].normal, (Vec3{0, 0, 1}));
      EXPECT_NEAR(p[0].area, 1.0, 1e-12);
      expect_vec_near(p[0].point, {-0.7, 0.1, 0.5 * cube.min_coordinate(2)}, 1e-12, "fresh");
      EXPECT_EQ(p[0].previous, -1);
    }
  }
}

TEST(MeshMesh, DepthAlongATiltedRememberedNormalIsLocal) {
  // The remembered normal tilted by θ = 0.01 rad from the floor's (as after a rotation of the
  // bodies). The depth along it of a cube 0.3ε deep is δ / cos θ (the bottom is the deepest part;
  // 1e-15). The 1-D projection min a·n − max b·n would reach the far corner of the 4 m floor
  // triangle: 2 sin θ deeper, ~7δ.
  const Body floor = coarse_floor();
  const Body cube = cube_on_floor(1, 0.3, 0.1, 0.2, -0.3 * kEps);
  const double theta = 0.01, depth = -cube.min_coordinate(2);
  const Vec3 n{std::sin(theta), 0, std::cos(theta)};
  const std::vector<PreviousPatch> prev = {{n, {0.1, 0.2, 0}, -depth}};
  const auto p = contact(cube, floor, kEps, prev);
  ASSERT_EQ(p.size(), 1u) << describe(p);
  EXPECT_NEAR(p[0].distance, -depth / std::cos(theta), 1e-15);
  expect_vec_near(p[0].normal, n, 1e-15, "remembered");
  EXPECT_EQ(p[0].previous, 0);
}

TEST(MeshMesh, TriangleWhollyInsideKeepsItsDepth) {
  const Body floor = coarse_floor();
  // A small tilted triangle 0.3ε to 0.5ε under the floor's top face (inside the plate).
  Body tri(TriangleMesh{{{0.1, 0.1, -0.5 * kEps}, {0.2, 0.1, -0.3 * kEps}, {0.1, 0.2, -0.4 * kEps}},
                        {{0, 1, 2}}});
  const std::vector<PreviousPatch> prev = {{{0, 0, 1}, {0.15, 0.15, 0}, -0.4 * kEps}};
  const auto p = contact(tri, floor, kEps, prev);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].distance, -0.5 * kEps);  // min over the triangle of z, minus 0
  EXPECT_EQ(p[0].normal, (Vec3{0, 0, 1}));
  EXPECT_EQ(p[0].previous, 0);
  // Without memory a triangle wholly inside has no contact (no direction to push it).
  EXPECT_TRUE(contact(tri, floor, kEps).empty());
  // Without memory a single intersecting pair uses its own SAT normal and depth (a tilted
  // triangle within one floor triangle: below the diagonal y = x of the plate's top).
  Body pierce(TriangleMesh{
      {{0.3, 0.1, -0.2 * kEps}, {0.5, 0.1, 0.2 * kEps}, {0.3, 0.25, 0.4 * kEps}}, {{0, 1, 2}}});
  const auto q = contact(pierce, floor, kEps);
  ASSERT_EQ(q.size(), 1u);
  double sat = 1e9;
  Vec3 sat_normal{};
  for (std::uint32_t j = 0; j < floor.mesh.triangle_count(); ++j) {
    const SignedClosestPoints s =
        signed_closest_points(pierce.mesh.triangle(0), floor.mesh.triangle(j));
    if (s.distance < sat) sat = s.distance, sat_normal = s.normal;
  }
  EXPECT_EQ(q[0].distance, sat);
  expect_vec_near(q[0].normal, sat_normal, 1e-15, "SAT normal");
}

TEST(MeshMesh, NewOverlapElsewhereIsNotTheOldContactDeeper) {
  // ε = 0 (overlap contact): a cube resting 1e-3 deep on the floor of the upright L (remembered
  // +z) that also overlaps the wall x = 1 by 2e-3 for the first time. With a length scale the
  // wall pairs — which overlap by the whole wall height along +z — are a new patch along +x
  // (their vote), not the floor contact 2 m deep. (With ε = 0 and boxes grown by 0 the cube's
  // faces wholly inside the floor or the wall are no candidates: both patches have no area.)
  const Body l(l_prism_upright());
  TriangleMesh m = *make_box({0.5, 0.5, 0.5}, 1);
  translate(m, {1.25 - 2e-3, -0.5, 1.25 - 1e-3});
  const Body cube(std::move(m));
  const std::vector<PreviousPatch> prev = {{{0, 0, 1}, {1.25, -0.5, 1.0}, -1e-3}};
  const auto p = contact(cube, l, 0.0, prev, 0.5);
  ASSERT_EQ(p.size(), 2u) << describe(p);
  int floor_patch = -1, wall_patch = -1;
  for (int i = 0; i < 2; ++i) {
    if (p[i].normal.z > 1 - 1e-12) floor_patch = i;
    if (p[i].normal.x > 1 - 1e-12) wall_patch = i;
  }
  ASSERT_GE(floor_patch, 0) << describe(p);
  ASSERT_GE(wall_patch, 0) << describe(p);
  EXPECT_NEAR(p[floor_patch].distance, -1e-3, 1e-15);
  EXPECT_EQ(p[floor_patch].previous, 0);
  EXPECT_NEAR(p[wall_patch].distance, -2e-3, 1e-15);
  EXPECT_EQ(p[wall_patch].previous, -1);
  EXPECT_EQ(p[wall_patch].normal, (Vec3{1, 0, 0}));
}

TEST(MeshMesh, OnlyFacingElementsGrowDeeperThanTheirOwnDepthThroughMemory) {
  // ε = 0, remembered normal +x (a wall's), last distance −2.9 mm, slack 0.1 × 2 mm. A vertical
  // triangle (normal −x) whose apex pokes 10 µm up into the underside of a wall's end face W
  // (normal −z, reaching x = 0 above it): along +x it is 3 mm deep (it must move 3 mm to clear
  // W), its own depth is 10 µm, and the faces do not meet across +x. Measured along the memory
  // it would make the patch 3 mm deep, a little more every step as it slides under the wall (a
  // granulate sliding off the funnel's lower rim did so until the run stopped); it must keep
  // its own depth. A face pressed that deep into a wall face keeps its patch and its depth along
  // the memory.
  const Body a(TriangleMesh{
      {{-0.003, 0.001, -0.002}, {-0.003, -0.001, -0.002}, {-0.003, 0.0, 1e-5}}, {{0, 1, 2}}});
  const Body end_face(
      TriangleMesh{{{-0.02, -0.02, 0.0}, {-0.02, 0.02, 0.0}, {0.0, 0.0, 0.0}}, {{0, 1, 2}}});
  const Body wall_face(
      TriangleMesh{{{0.0, -0.02, -0.02}, {0.0, 0.02, -0.02}, {0.0, 0.0, 0.02}}, {{0, 1, 2}}});
  ASSERT_LT(area_normal(a.mesh.triangle(0)).x, 0.0);
  ASSERT_LT(area_normal(end_face.mesh.triangle(0)).z, 0.0);
  ASSERT_GT(area_normal(wall_face.mesh.triangle(0)).x, 0.0);
  constexpr double kLength = 0.002, kSlack = 0.1 * kLength;  // ε = 0
  const std::vector<PreviousPatch> prev = {{{1, 0, 0}, {0.0, 0.0, 0.0}, -0.0029}};
  const SignedClosestPoints own =
      signed_closest_points(a.mesh.triangle(0), end_face.mesh.triangle(0));
  ASSERT_TRUE(own.intersecting);
  ASSERT_GT(own.distance, -2e-5);  // the 10 µm poke, not the 3 mm along +x
  const auto p = contact(a, end_face, 0.0, prev, kLength);
  ASSERT_EQ(p.size(), 1u) << describe(p);
  // Not the memory's 3 mm: no deeper than its own depth by the slack (in fact its own measure).
  EXPECT_GT(p[0].distance, std::min(own.distance, 0.0) - kSlack) << describe(p);
  EXPECT_GT(p[0].distance, -1e-4) << describe(p);
  // The same triangle tilted to pierce a wall face of normal +x 10 µm near its apex: 3 mm deep
  // along +x too, its own depth 10 µm, but its face meets the wall's across +x.
  const Body pressed(TriangleMesh{
      {{-0.003, 0.001, -0.002}, {-0.003, -0.001, -0.002}, {1e-5, 0.0, 0.001}}, {{0, 1, 2}}});
  ASSERT_LT(area_normal(pressed.mesh.triangle(0)).x, 0.0);
  ASSERT_GT(signed_closest_points(pressed.mesh.triangle(0), wall_face.mesh.triangle(0)).distance,
            -2e-5);
  const auto q = contact(pressed, wall_face, 0.0, prev, kLength);
  ASSERT_EQ(q.size(), 1u) << describe(q);
  EXPECT_EQ(q[0].previous, 0);
  EXPECT_NEAR(q[0].distance, -0.003, 1e-15);
  EXPECT_EQ(q[0].normal, (Vec3{1, 0, 0}));
}

// ---------------------------------------------------------------------------------------------
// Mesh–mesh: persistence.

TEST(MeshMesh, SlidingCubeKeepsItsPatch) {
  // A cube slides 1.3 m and turns across the 800-triangle floor (pitch 0.2 m, so the triangle
  // pairs change every few steps), resting in range (d = 0.4ε) or overlapping (d = -0.3ε). Every
  // step: one patch continuing the previous one, normal +z; overlapping, the depth exactly the
  // bottom's z and the normal exactly +z.
  const Body floor = fine_floor();
  for (const double lift : {0.4 * kEps, -0.3 * kEps}) {
    std::vector<PreviousPatch> prev;
    for (int step = 0; step < 100; ++step) {
      const Body cube = cube_on_floor(1, 0.01 * step, -0.7 + 0.013 * step, 0.1, lift);
      const auto p = contact(cube, floor, kEps, prev);
      ASSERT_EQ(p.size(), 1u) << step;
      EXPECT_EQ(p[0].previous, step == 0 ? -1 : 0) << step;
      expect_vec_near(p[0].normal, {0, 0, 1}, 1e-12, "sliding");
      if (lift < 0 && step > 0) {
        EXPECT_EQ(p[0].distance, cube.min_coordinate(2)) << step;
        EXPECT_EQ(p[0].normal, (Vec3{0, 0, 1})) << step;
      }
      prev = remember(p);
    }
  }
}

TEST(MeshMesh, SinkingThroughAThinPlateNeverFlips) {
  // A cube pushed down through a plate 0.005 thick (half the range), from 0.5ε above to 3ε
  // below the top: with memory every step gives one patch continuing the last, normal exactly
  // +z, distance exactly the bottom's z (the side faces piercing the top face along +z). Without
  // memory the fresh-overlap vote finds the same axis and depth.
  const Body plate = coarse_floor(0.5 * kEps);
  std::vector<PreviousPatch> prev;
  for (int step = 0; step <= 70; ++step) {
    const Body cube = cube_on_floor(1, 0.2, 0.1, 0.1, 0.5 * kEps - 0.05 * kEps * step);
    const auto p = contact(cube, plate, kEps, prev);
    ASSERT_EQ(p.size(), 1u) << step << describe(p);
    EXPECT_EQ(p[0].previous, step == 0 ? -1 : 0);
    EXPECT_NEAR(p[0].distance, cube.min_coordinate(2), 1e-15) << step << describe(p);
    expect_vec_near(p[0].normal, {0, 0, 1}, 1e-12, "sinking");
    prev = remember(p);
    if (step == 70) {
      const auto fresh = contact(cube, plate, kEps);
      ASSERT_EQ(fresh.size(), 1u) << describe(fresh);
      EXPECT_EQ(fresh[0].normal, (Vec3{0, 0, 1}));
      EXPECT_NEAR(fresh[0].distance, cube.min_coordinate(2), 1e-15);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Mesh–mesh: brute-force oracle, order independence, no allocation.

// Places A along direction u from B so that their exact distance is `gap` (bisection on the
// offset with the oracle; the oracle distance is monotone along u for convex bodies far enough).
double oracle_distance(const Body& a, const Body& b) {
  double best = 1e9;
  for (std::uint32_t i = 0; i < a.mesh.triangle_count(); ++i)
    for (std::uint32_t j = 0; j < b.mesh.triangle_count(); ++j)
      best = std::min(best, closest_points(a.mesh.triangle(i), b.mesh.triangle(j)).distance);
  return best;
}

// Moves `m` along the unit vector u until its oracle distance from b is `target` (bisection:
// the distance grows with the offset); a negative target pushes it in by -target past touching.
void place_at_gap(TriangleMesh& m, const Body& b, const Vec3& u, double target) {
  double lo = 0.0, hi = 2.0;
  for (int it = 0; it < 40; ++it) {
    const double mid = 0.5 * (lo + hi);
    TriangleMesh moved = m;
    translate(moved, u * mid);
    const double dd = oracle_distance(Body(std::move(moved)), b);
    (dd > std::max(target, 0.0) ? hi : lo) = mid;
    if (target < 0 && dd == 0.0) lo = mid;
  }
  translate(m, u * (target < 0 ? hi + target : hi));
}

// Two random granulates (20 triangles, radius 0.5, the given seeds) at random orientations, a
// moved along a random direction to an oracle distance drawn from [low, high) from b.
struct BodyPair {
  Body a, b;
};
BodyPair random_granulate_pair(Random& rng, std::uint64_t seed_a, std::uint64_t seed_b, double low,
                               double high) {
  GranulateParams ga, gb;
  ga.radius = gb.radius = 0.5;
  ga.seed = seed_a;
  gb.seed = seed_b;
  TriangleMesh ma = *make_granulate(ga), mb = *make_granulate(gb);
  transform(ma, rotation(rng.unit_vector(), rng.uniform(0, 3)), {0, 0, 0});
  transform(mb, rotation(rng.unit_vector(), rng.uniform(0, 3)), {0, 0, 0});
  Body b(std::move(mb));
  place_at_gap(ma, b, rng.unit_vector(), rng.uniform(low, high));
  return {Body(std::move(ma)), std::move(b)};
}

TEST(MeshMesh, MinimumDistanceMatchesBruteForce) {
  // Random granulate pairs (20 triangles, radius 0.5) at random poses, gaps from overlap to 1.5ε.
  // The smallest patch distance is the minimum of closest_points over ALL triangle pairs when
  // that is below ε (the same kernel: equal to round-off of different feature pairs with the
  // same distance, 1e-15); no patch when it is >= ε; d <= 0 patches when they intersect. Also:
  // all pairs as candidates (shuffled, duplicated) give the same bits as the box-filtered ones.
  const double eps = 0.01;
  Random rng(3);
  int in_range = 0, out_of_range = 0, overlapping = 0, one_patch = 0, with_area = 0;
  NarrowPhaseScratch scratch;
  for (int trial = 0; trial < 150; ++trial) {
    const auto [a, b] =
        random_granulate_pair(rng, 100 + static_cast<std::uint64_t>(trial),
                              1000 + static_cast<std::uint64_t>(trial), -0.3 * eps, 1.5 * eps);
    const double oracle = oracle_distance(a, b);
    std::vector<PatchGeometry> p;
    const auto filtered = box_pairs(a, b, eps);
    mesh_mesh(a.view(), b.view(), filtered, NarrowPhaseParams{eps, 0.5}, {}, scratch, p);
    if (oracle >= eps) {
      EXPECT_TRUE(p.empty()) << trial << " oracle " << oracle;
      ++out_of_range;
    } else if (oracle > 0) {
      ASSERT_FALSE(p.empty()) << trial;
      double dmin = 1e9;
      for (const PatchGeometry& g : p) dmin = std::min(dmin, g.distance);
      EXPECT_NEAR(dmin, oracle, 1e-15) << trial;
      EXPECT_EQ(p.size(), 1u) << trial;  // two convex bodies: one patch
      ++in_range;
    } else {
      ASSERT_FALSE(p.empty()) << trial;
      for (const PatchGeometry& g : p) EXPECT_LE(g.distance, eps);
      double dmin = 1e9;
      for (const PatchGeometry& g : p) dmin = std::min(dmin, g.distance);
      EXPECT_LE(dmin, 0.0) << trial;
      ++overlapping;
    }
    // Both convex: one patch whatever the overlap, with the same least distance; and where the
    // general grouping makes one patch too, the very same patch bit for bit (a convex pair
    // skips the overlap polygons of elements whose faces are not turned towards each other: they
    // must carry nothing).
    std::vector<PatchGeometry> one;
    mesh_mesh(a.view(), b.view(), filtered, NarrowPhaseParams{eps, 0.5, true}, {}, scratch, one);
    ASSERT_EQ(one.size(), p.empty() ? 0u : 1u) << trial;
    if (!p.empty()) {
      double dmin = 1e9;
      for (const PatchGeometry& g : p) dmin = std::min(dmin, g.distance);
      EXPECT_EQ(one[0].distance, dmin);
    }
    if (p.size() == 1) {
      EXPECT_TRUE(same_bits(one[0], p[0])) << trial;
      ++one_patch;
      with_area += p[0].area > 0.0 ? 1 : 0;
    }
    // All pairs, shuffled and with duplicates, as candidates: the same bits.
    std::vector<TrianglePair> all;
    for (std::uint32_t i = 0; i < a.mesh.triangle_count(); ++i)
      for (std::uint32_t j = 0; j < b.mesh.triangle_count(); ++j) all.push_back({i, j});
    for (std::size_t i = all.size() - 1; i > 0; --i)
      std::swap(all[i], all[rng.next_u64() % (i + 1)]);
    all.push_back(all[0]);
    all.push_back(all[7]);
    std::vector<PatchGeometry> q;
    mesh_mesh(a.view(), b.view(), all, NarrowPhaseParams{eps, 0.5}, {}, scratch, q);
    ASSERT_EQ(p.size(), q.size()) << trial;
    for (std::size_t i = 0; i < p.size(); ++i) EXPECT_TRUE(same_bits(p[i], q[i])) << trial;
  }
  // The draws cover all three cases.
  EXPECT_GT(in_range, 40);
  EXPECT_GT(out_of_range, 10);
  EXPECT_GT(overlapping, 10);
  EXPECT_GT(one_patch, 60);  // 108 of the 150 draws
  EXPECT_GT(with_area, 60);
}

TEST(MeshMesh, StagesOverOneSharedBatchGiveEachPairsPatchesBitForBit) {
  // The world runs the kernel once over the triangle pairs of many body pairs
  // (mesh_mesh_collect, measure_pairs, mesh_mesh_patches). Forty random granulate pairs, from
  // apart to overlapping, collected into one batch: every body pair's patches are those of
  // mesh_mesh() on it alone, bit for bit and in the same number (the kernel's lanes are
  // independent, and a slice must be read at its own place in the batch).
  const double eps = 0.01;
  Random rng(11);
  std::vector<BodyPair> bodies;
  for (int i = 0; i < 40; ++i)
    bodies.push_back(random_granulate_pair(rng, 500 + static_cast<std::uint64_t>(i),
                                           600 + static_cast<std::uint64_t>(i), -0.3 * eps,
                                           1.2 * eps));
  NarrowPhaseScratch scratch;
  TrianglePairBatch batch;
  std::vector<std::array<std::size_t, 2>> slices;
  for (const BodyPair& p : bodies) {
    const std::size_t begin =
        mesh_mesh_collect(p.a.view(), p.b.view(), box_pairs(p.a, p.b, eps), eps, scratch, batch);
    slices.push_back({begin, batch.size()});
  }
  measure_pairs(batch);
  int with_patches = 0;
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    const BodyPair& p = bodies[i];
    const NarrowPhaseParams params{eps, 0.5, true};
    std::vector<PatchGeometry> staged, alone;
    mesh_mesh_patches(p.a.view(), p.b.view(), batch, slices[i][0], slices[i][1], params, {},
                      scratch, staged);
    mesh_mesh(p.a.view(), p.b.view(), box_pairs(p.a, p.b, eps), params, {}, scratch, alone);
    ASSERT_EQ(staged.size(), alone.size()) << i;
    for (std::size_t j = 0; j < alone.size(); ++j) EXPECT_TRUE(same_bits(staged[j], alone[j])) << i;
    with_patches += alone.empty() ? 0 : 1;
  }
  EXPECT_GT(with_patches, 20);  // most of the forty touch
  EXPECT_LT(with_patches, 40);  // and some do not
}

TEST(MeshMesh, VertexKeysSortedByCountingOrBySortGiveTheSamePatches) {
  // The grouping reads the (vertex, element) keys of a pair in sorted order. Up to 512 vertices
  // in the two meshes they are sorted by counting, above by std::sort. The same pairs with their
  // vertex lists padded by 600 unused vertices take the other path: the patches must be the same
  // bit for bit. The pairs: the upright L on both feet and granulates wedged in its corner (two
  // patches each, which the grouping by shared vertices separates), the L flat on its face and
  // cubes on a floor (one patch each, which it joins), and random granulate pairs not treated as
  // convex, from apart to overlapping by 2ε (fresh deep elements vote).
  const double eps = kEps;
  std::vector<std::pair<Body, Body>> pairs;
  pairs.emplace_back(l_on_both_feet(0.4 * eps), coarse_floor());
  {
    TriangleMesh m = l_prism();  // lying flat on its L face: one patch over both arms
    translate(m, {-1.5, -1.5, 0.4 * eps});
    pairs.emplace_back(Body(std::move(m)), coarse_floor());
  }
  for (const int divisions : {1, 3})
    pairs.emplace_back(cube_on_floor(divisions, 0.3, 0.2, -0.1, 0.4 * eps), coarse_floor());
  for (std::uint64_t seed = 1; seed <= 5; ++seed)
    pairs.emplace_back(granulate_in_corner(seed), Body(l_prism_upright()));
  Random rng(12);
  for (int trial = 0; trial < 60; ++trial) {
    auto [a, b] =
        random_granulate_pair(rng, 700 + static_cast<std::uint64_t>(trial),
                              800 + static_cast<std::uint64_t>(trial), -2.0 * eps, 1.2 * eps);
    pairs.emplace_back(std::move(a), std::move(b));
  }
  NarrowPhaseScratch scratch;
  int with_patches = 0, two_patches = 0;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const Body &a = pairs[i].first, &b = pairs[i].second;
    auto padded = [](const Body& body) {
      std::vector<Vec3> v = body.mesh.vertices;
      v.resize(v.size() + 600, v[0]);
      return v;
    };
    const std::vector<Vec3> va = padded(a), vb = padded(b);
    const MeshView wide_a{va, a.mesh.triangles, a.boxes}, wide_b{vb, b.mesh.triangles, b.boxes};
    ASSERT_LE(a.mesh.vertices.size() + b.mesh.vertices.size(), 512u);
    const NarrowPhaseParams params{eps, 0.5, false};
    std::vector<PatchGeometry> counted, sorted;
    const auto candidates = box_pairs(a, b, eps);
    mesh_mesh(a.view(), b.view(), candidates, params, {}, scratch, counted);
    mesh_mesh(wide_a, wide_b, candidates, params, {}, scratch, sorted);
    ASSERT_EQ(counted.size(), sorted.size()) << i;
    for (std::size_t j = 0; j < sorted.size(); ++j)
      EXPECT_TRUE(same_bits(counted[j], sorted[j])) << i;
    with_patches += counted.empty() ? 0 : 1;
    two_patches += counted.size() == 2 ? 1 : 0;
  }
  EXPECT_GE(two_patches, 6);  // the L's feet and the five wedged granulates
  EXPECT_GT(with_patches, 40);
}

TEST(MeshMesh, KeepPairsWithinKeepsThePairsNearerThanTheLimitInOrder) {
  // The pair cache's filter. Random granulate pairs (20 triangles, radius 0.5) at random poses
  // and gaps from overlap to 3ε, every triangle pair as a candidate in a shuffled order: exactly
  // the pairs that closest_points() (the oracle, all pairs) finds intersecting or nearer than the
  // limit stay, in their order, and mesh_mesh() at a range below the limit gives the same bits
  // on them as on all pairs. Exact comparisons: the kernel's distance is closest_points()'s bit
  // for bit (triangle_batch_test), so no tolerance applies. Also without triangle boxes, and at
  // a limit of 0, which keeps exactly the intersecting pairs.
  const double eps = 0.01, limit = 1.5 * eps;
  Random rng(11);
  NarrowPhaseScratch scratch;
  std::size_t kept_total = 0, dropped_total = 0, intersecting_total = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const auto [a, b] =
        random_granulate_pair(rng, 300 + static_cast<std::uint64_t>(trial),
                              3000 + static_cast<std::uint64_t>(trial), -0.3 * eps, 3.0 * eps);
    std::vector<TrianglePair> all;
    for (std::uint32_t i = 0; i < a.mesh.triangle_count(); ++i)
      for (std::uint32_t j = 0; j < b.mesh.triangle_count(); ++j) all.push_back({i, j});
    for (std::size_t i = all.size() - 1; i > 0; --i)
      std::swap(all[i], all[rng.next_u64() % (i + 1)]);
    std::vector<TrianglePair> expected;
    std::vector<double> expected_distance;
    for (const TrianglePair& c : all) {
      const ClosestPoints q = closest_points(a.mesh.triangle(c.a), b.mesh.triangle(c.b));
      if (q.intersecting || q.distance < limit) {
        expected.push_back(c);
        expected_distance.push_back(q.distance);
      }
      intersecting_total += q.intersecting;
    }
    for (const bool boxes : {true, false}) {
      MeshView va = a.view(), vb = b.view();
      if (!boxes) va.triangle_boxes = vb.triangle_boxes = {};
      std::vector<TrianglePair> kept = all;
      std::vector<double> distances;
      keep_pairs_within(va, vb, kept, limit, scratch, distances);
      ASSERT_EQ(kept.size(), expected.size()) << trial;
      ASSERT_EQ(distances.size(), expected.size()) << trial;
      for (std::size_t i = 0; i < kept.size(); ++i) {
        EXPECT_EQ(kept[i].a, expected[i].a) << trial;
        EXPECT_EQ(kept[i].b, expected[i].b) << trial;
        EXPECT_EQ(distances[i], expected_distance[i]) << trial;
      }
      std::vector<PatchGeometry> p, q;
      mesh_mesh(va, vb, all, NarrowPhaseParams{eps, 0.5}, {}, scratch, p);
      mesh_mesh(va, vb, kept, NarrowPhaseParams{eps, 0.5}, {}, scratch, q);
      ASSERT_EQ(p.size(), q.size()) << trial;
      for (std::size_t i = 0; i < p.size(); ++i) EXPECT_TRUE(same_bits(p[i], q[i])) << trial;
    }
    std::vector<TrianglePair> touching = all, expected_touching;
    for (const TrianglePair& c : all)
      if (closest_points(a.mesh.triangle(c.a), b.mesh.triangle(c.b)).intersecting)
        expected_touching.push_back(c);
    std::vector<double> zeros;
    keep_pairs_within(a.view(), b.view(), touching, 0.0, scratch, zeros);
    ASSERT_EQ(touching.size(), expected_touching.size()) << trial;
    for (std::size_t i = 0; i < touching.size(); ++i) {
      EXPECT_EQ(touching[i].a, expected_touching[i].a) << trial;
      EXPECT_EQ(touching[i].b, expected_touching[i].b) << trial;
      EXPECT_EQ(zeros[i], 0.0) << trial;
    }
    kept_total += expected.size();
    dropped_total += all.size() - expected.size();
  }
  // The draws keep some pairs, drop most, and include intersecting ones.
  EXPECT_GT(kept_total, 100u);
  EXPECT_GT(dropped_total, 10 * kept_total);
  EXPECT_GT(intersecting_total, 20u);
}

TEST(NarrowPhase, NoAllocationAfterWarmUp) {
  const Body floor = fine_floor();
  const Body cube = cube_on_floor(10, 0.4, 0.3, -0.2, 0.4 * kEps);
  const auto pairs = box_pairs(cube, floor, kEps);
  NarrowPhaseScratch scratch;
  std::vector<PatchGeometry> out;
  mesh_mesh(cube.view(), floor.view(), pairs, NarrowPhaseParams{kEps, 1}, {}, scratch, out);
  const std::vector<PreviousPatch> prev = remember(out);
  out.clear();
  mesh_mesh(cube.view(), floor.view(), pairs, NarrowPhaseParams{kEps, 1}, prev, scratch, out);
  out.clear();
  long before = g_allocations.load();
  mesh_mesh(cube.view(), floor.view(), pairs, NarrowPhaseParams{kEps, 1}, prev, scratch, out);
  EXPECT_EQ(g_allocations.load() - before, 0);
  ASSERT_EQ(out.size(), 1u);

  std::vector<std::uint32_t> tris(floor.boxes.size());
  for (std::uint32_t i = 0; i < tris.size(); ++i) tris[i] = i;
  const Vec3 c{0.1, 0.2, 0.3 + 0.4 * kEps};
  out.clear();
  sphere_mesh(c, 0.3, floor.view(), tris, NarrowPhaseParams{kEps, 0.3}, prev, scratch, out);
  out.clear();
  before = g_allocations.load();
  sphere_mesh(c, 0.3, floor.view(), tris, NarrowPhaseParams{kEps, 0.3}, prev, scratch, out);
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_EQ(out.size(), 1u);
}

// Not a check: the cost per call of typical cases, printed for the lead (Release build).
TEST(NarrowPhase, CostPerCall) {
  auto time_us = [](auto&& f, int reps) {
    f();
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < reps; ++i) f();
    const auto t1 = std::chrono::steady_clock::now();
    return std::chrono::duration<double, std::micro>(t1 - t0).count() / reps;
  };
  NarrowPhaseScratch scratch;
  std::vector<PatchGeometry> out;
  {
    GranulateParams ga, gb;
    ga.radius = gb.radius = 0.5;
    ga.seed = 5;
    gb.seed = 6;
    TriangleMesh ma = *make_granulate(ga);
    const Body b(*make_granulate(gb));
    // In range: move A along +x until the oracle distance is ~0.5ε.
    double lo = 0, hi = 2;
    for (int it = 0; it < 40; ++it) {
      TriangleMesh m = ma;
      translate(m, {0.5 * (lo + hi), 0, 0});
      (oracle_distance(Body(std::move(m)), b) > 0.5 * kEps ? hi : lo) = 0.5 * (lo + hi);
    }
    translate(ma, {hi, 0, 0});
    const Body a(std::move(ma));
    const auto pairs = box_pairs(a, b, kEps);
    const double us = time_us(
        [&] {
          out.clear();
          mesh_mesh(a.view(), b.view(), pairs, NarrowPhaseParams{kEps, 0.5}, {}, scratch, out);
        },
        20000);
    std::printf(
        "granulate-granulate (20 + 20 triangles, %zu candidate pairs, %zu patch): %.2f us\n",
        pairs.size(), out.size(), us);
  }
  for (const int div : {1, 10}) {
    const Body floor = div == 1 ? coarse_floor() : fine_floor();
    const Body cube = cube_on_floor(div, 0.4, 0.3, -0.2, 0.4 * kEps);
    const auto pairs = box_pairs(cube, floor, kEps);
    const double us = time_us(
        [&] {
          out.clear();
          mesh_mesh(cube.view(), floor.view(), pairs, NarrowPhaseParams{kEps, 1}, {}, scratch, out);
        },
        div == 1 ? 20000 : 20);
    std::printf("cube (%zu triangles) on floor (%zu), %zu candidate pairs: %.2f us\n",
                cube.mesh.triangle_count(), floor.mesh.triangle_count(), pairs.size(), us);
  }
  {
    const Body floor = fine_floor();
    std::vector<std::uint32_t> tris;
    const Vec3 c{0.11, 0.23, 0.3 + 0.4 * kEps};
    const Aabb sb{c - Vec3{0.3, 0.3, 0.3}, c + Vec3{0.3, 0.3, 0.3}};
    for (std::uint32_t j = 0; j < floor.boxes.size(); ++j)
      if (boxes_overlap(sb, floor.boxes[j], kEps)) tris.push_back(j);
    const double us = time_us(
        [&] {
          out.clear();
          sphere_mesh(c, 0.3, floor.view(), tris, NarrowPhaseParams{kEps, 0.3}, {}, scratch, out);
        },
        20000);
    std::printf("sphere on 800-triangle floor (%zu candidate triangles): %.2f us\n", tris.size(),
                us);
  }
}

TEST(MeshMesh, AnElementAtTheEndOfOneWallIsNotMeasuredAlongTheOtherWallsNormal) {
  // A regression case from a study run (Triangle 10, seed 3, step 280 727): a 10-triangle
  // granulate wedged in a corner of the SPEC §6 funnel's outlet, touching the x+ wall and the y−
  // wall, slides down past the walls' lower rim. Its two patches of the last step are the
  // memory. Its pairs with the x+ wall are weightless (behind a face) and measured along their
  // own patch's normal at ~ε; one of its triangles also faces the y− wall, so they were grouped
  // with that contact, re-measured along the y− wall's normal, and the patch came out 23 mm deep
  // (the real overlap is microns), which stopped the run. The granulate's world vertices and the
  // memory as the world had them, to the last bit.
  // The funnel is the SPEC §6 default (make_hopper, as the scenario's `shape = "hopper"` builds
  // it: the same 32 vertices and 64 triangles to the bit), fixed in place.
  const Result<TriangleMesh> hopper = make_hopper(HopperParams{});
  ASSERT_TRUE(hopper.has_value());
  const TriangleMesh& funnel = *hopper;
  TriangleMesh grain;
  grain.vertices = {
      {0.026592741912923441, -0.020286848370202899, 0.0086686474020509913},
      {0.020505614998767782, -0.025298730322685661, -0.010020382097613674},
      {0.02114094478459333, -0.027792275048377654, -0.0092617340947968654},
      {0.014512942743728493, -0.020184834843657989, 0.0089319859570780591},
      {0.013901176611514004, -0.027229879473600161, -0.0079635896290009191},
      {0.02038330896531668, -0.01479476695838923, 0.0045447089326063851},
      {0.021688775311084037, -0.012257128898004189, 0.00088904740027230262},
  };
  grain.triangles = {
      {0, 1, 6}, {0, 2, 1}, {0, 3, 2}, {0, 5, 3}, {0, 6, 5},
      {1, 2, 4}, {1, 4, 6}, {2, 3, 4}, {3, 5, 6}, {3, 6, 4},
  };
  const Body a(funnel), b(grain);
  const std::vector<PreviousPatch> previous = {
      {{0.95675955415321678, -6.2664318695615506e-05, -0.29087996082528755},
       {0.024522598010243174, -0.023793982086645397, 0.00014502167317331598},
       0.0009978834670380226},
      {{-5.2205755299294943e-06, -0.92259576400367771, 0.3857681378953115},
       {0.018885922430508496, -0.025000661667436749, 5.7913147283393095e-07},
       0.00099678220157417997},
  };
  constexpr double kRange = 0.001, kLength = 0.012109742276174305;  // ε, the granulate's radius
  NarrowPhaseScratch scratch;
  std::vector<PatchGeometry> out;
  std::vector<TrianglePair> pairs;
  for (std::uint32_t i = 0; i < funnel.triangle_count(); ++i)
    for (std::uint32_t j = 0; j < grain.triangle_count(); ++j) pairs.push_back({i, j});
  mesh_mesh(a.view(), b.view(), pairs, NarrowPhaseParams{kRange, kLength}, previous, scratch, out);
  ASSERT_FALSE(out.empty());
  // The real overlap: the granulate's vertices lie at most microns inside the walls, so no
  // patch may be deeper than the memory's slack allows a step to add (ε + 0.1 R = 2.2 mm);
  // measured along the wrong wall it was 22 mm.
  for (const PatchGeometry& p : out)
    EXPECT_GT(p.distance, -(kRange + 0.1 * kLength))
        << p.normal.x << " " << p.normal.y << " " << p.normal.z;
}

}  // namespace
}  // namespace tridem
