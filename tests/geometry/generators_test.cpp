// Generators: every output is a valid solid with the documented counts, sizes and symmetries.
#include "tridem/geometry/generators.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <set>
#include <string>
#include <tuple>

#include "tridem/geometry/mass_properties.hpp"
#include "tridem/geometry/mesh_validation.hpp"

namespace tridem {
namespace {

void expect_solid(const TriangleMesh& m, const std::string& what) {
  Result<void> ok = validate_solid(m, what);
  EXPECT_TRUE(ok) << ok.error().message;
}

bool mentions(const Error& e, const std::string& word) {
  return e.message.find(word) != std::string::npos;
}

// ---------------------------------------------------------------------------------------------
// Icosphere

TEST(Icosphere, CountsAndRadius) {
  const double r = 0.25;
  for (int s = 0; s <= 5; ++s) {
    Result<TriangleMesh> m = make_icosphere(r, s);
    ASSERT_TRUE(m);
    const std::size_t four_s = std::size_t{1} << (2 * s);
    EXPECT_EQ(m->triangle_count(), 20 * four_s) << s;
    EXPECT_EQ(m->vertex_count(), 10 * four_s + 2) << s;  // Euler: V = F / 2 + 2
    expect_solid(*m, "icosphere " + std::to_string(s));
    // On the sphere to round-off: the normalisation (a sqrt and three divisions), the product
    // by r and the norm taken here each err by an ulp or two; 2e-15 r is ~9 ulp.
    for (const Vec3& v : m->vertices) EXPECT_NEAR(norm(v), r, 2e-15 * r);
  }
}

TEST(Icosphere, RefusesBadParameters) {
  EXPECT_FALSE(make_icosphere(0.0, 1));
  EXPECT_FALSE(make_icosphere(-1.0, 1));
  EXPECT_FALSE(make_icosphere(std::nan(""), 1));
  EXPECT_FALSE(make_icosphere(1.0, -1));
  Result<TriangleMesh> too_fine = make_icosphere(1.0, 9);
  ASSERT_FALSE(too_fine);
  EXPECT_TRUE(mentions(too_fine.error(), "subdivisions")) << too_fine.error().message;
}

// ---------------------------------------------------------------------------------------------
// Box and plate

TEST(Box, CountsVolumeAndBounds) {
  const Vec3 size{0.3, 1.7, 0.05};
  for (int n : {1, 2, 3, 7}) {
    Result<TriangleMesh> m = make_box(size, n);
    ASSERT_TRUE(m);
    EXPECT_EQ(m->triangle_count(), static_cast<std::size_t>(12 * n * n)) << n;
    EXPECT_EQ(m->vertex_count(), static_cast<std::size_t>(6 * n * n + 2)) << n;  // welded
    expect_solid(*m, "box");
    // The volume of a box is a product of three doubles: exact up to a few roundings (1e-15);
    // 1e-14 relative allows the sum over 12 n^2 triangles.
    const MassProperties mp = mass_properties(*m);
    const double v = size.x * size.y * size.z;
    EXPECT_NEAR(mp.volume, v, 1e-14 * v) << n;
    const Aabb b = bounds(*m);
    EXPECT_EQ(b.min, -0.5 * size);
    EXPECT_EQ(b.max, 0.5 * size);
  }
}

TEST(Box, MirrorSymmetricToTheBit) {
  Result<TriangleMesh> m = make_box({0.3, 0.7, 1.1}, 5);
  ASSERT_TRUE(m);
  std::set<std::tuple<double, double, double>> vs;
  for (const Vec3& v : m->vertices) vs.insert({v.x, v.y, v.z});
  for (const Vec3& v : m->vertices) {
    EXPECT_TRUE(vs.count({-v.x, v.y, v.z}));
    EXPECT_TRUE(vs.count({v.x, -v.y, v.z}));
    EXPECT_TRUE(vs.count({v.x, v.y, -v.z}));
  }
}

TEST(Box, RefusesBadParameters) {
  EXPECT_FALSE(make_box({1, 0, 1}, 1));
  EXPECT_FALSE(make_box({1, 1, -1}, 1));
  EXPECT_FALSE(make_box({1, 1, INFINITY}, 1));
  Result<TriangleMesh> none = make_box({1, 1, 1}, 0);
  ASSERT_FALSE(none);
  EXPECT_TRUE(mentions(none.error(), "divisions"));
}

TEST(Plate, TopAtZeroCentredOnTheAxis) {
  Result<TriangleMesh> m = make_plate(0.32, 0.32, 0.01);
  ASSERT_TRUE(m);
  expect_solid(*m, "plate");
  EXPECT_EQ(m->triangle_count(), 32u);  // every face cut into mirror-symmetric quarters
  EXPECT_NEAR(mass_properties(*m).volume, 0.32 * 0.32 * 0.01, 1e-15);
  const Aabb b = bounds(*m);
  EXPECT_EQ(b.max.z, 0.0);
  EXPECT_EQ(b.min.z, -0.01);
  EXPECT_EQ(b.min.x, -0.16);
  EXPECT_EQ(b.max.x, 0.16);
  EXPECT_EQ(b.min.y, -0.16);
  EXPECT_EQ(b.max.y, 0.16);
  EXPECT_FALSE(make_plate(0.0, 1.0, 1.0));
  EXPECT_FALSE(make_plate(1.0, -1.0, 1.0));
  EXPECT_FALSE(make_plate(1.0, 1.0, std::nan("")));
}

// ---------------------------------------------------------------------------------------------
// Hopper

// The volume of a square frustum of half-widths a (bottom) and b (top), height h:
// V = h / 3 (A1 + A2 + sqrt(A1 A2)) with A1 = 4a^2, A2 = 4b^2.
double frustum(double a, double b, double h) {
  const double a1 = 4 * a * a, a2 = 4 * b * b;
  return h / 3 * (a1 + a2 + std::sqrt(a1 * a2));
}

TEST(Hopper, SpecFunnel) {
  const HopperParams p;  // SPEC §6: top 0.20 m, outlet 0.05 m, height 0.1333 m, wall 5 mm
  Result<TriangleMesh> m = make_hopper(p);
  ASSERT_TRUE(m);
  expect_solid(*m, "hopper");
  // 16 trapezoids (inner, outer, top rim, bottom rim on four sides), each cut in half on its
  // mirror plane, each half in 2 triangles; 16 corners + 16 midpoints on the mirror planes. Euler
  // characteristic V - E + F = 32 - 96 + 64 = 0: one handle (the funnel's hole), as a closed ring
  // must have.
  EXPECT_EQ(m->triangle_count(), 64u);
  EXPECT_EQ(m->vertex_count(), 32u);
  const long euler = static_cast<long>(m->vertex_count()) -
                     static_cast<long>(3 * m->triangle_count() / 2) +
                     static_cast<long>(m->triangle_count());
  EXPECT_EQ(euler, 0);

  // The wall, offset by t normal to the inner face, widens every horizontal section by
  // t L / H, L the slant length: the solid is the outer frustum less the inner one. Both are
  // evaluated in a few operations, so 1e-12 relative is round-off with a margin of 1000.
  const double a0 = p.outlet_width / 2, a1 = p.top_width / 2, h = p.height;
  const double off = p.wall_thickness * std::hypot(h, a1 - a0) / h;
  const double v = frustum(a0 + off, a1 + off, h) - frustum(a0, a1, h);
  const MassProperties mp = mass_properties(*m);
  EXPECT_NEAR(mp.volume, v, 1e-12 * v);
  // Symmetric about the z axis: the centre of mass on it (to round-off of the 0.1 m size).
  EXPECT_NEAR(mp.center_of_mass.x, 0.0, 1e-15);
  EXPECT_NEAR(mp.center_of_mass.y, 0.0, 1e-15);

  // Mirror-symmetric to the bit about x = 0 and y = 0.
  std::set<std::tuple<double, double, double>> vs;
  for (const Vec3& q : m->vertices) vs.insert({q.x, q.y, q.z});
  for (const Vec3& q : m->vertices) {
    EXPECT_TRUE(vs.count({-q.x, q.y, q.z})) << q.x << " " << q.y << " " << q.z;
    EXPECT_TRUE(vs.count({q.x, -q.y, q.z})) << q.x << " " << q.y << " " << q.z;
  }

  // Rims horizontal at z = 0 and z = H; the inner opening (the smallest square) at each rim has
  // the requested half-width, exactly.
  double inner_bottom = INFINITY, inner_top = INFINITY;
  for (const Vec3& q : m->vertices) {
    EXPECT_TRUE(q.z == 0.0 || q.z == h || (q.z > 0.0 && q.z < h)) << q.z;
    const double half = std::fmax(std::abs(q.x), std::abs(q.y));
    if (q.z == 0.0) inner_bottom = std::fmin(inner_bottom, half);
    if (q.z == h) inner_top = std::fmin(inner_top, half);
  }
  EXPECT_EQ(inner_bottom, a0);
  EXPECT_EQ(inner_top, a1);
  const Aabb b = bounds(*m);
  EXPECT_EQ(b.min.z, 0.0);
  EXPECT_EQ(b.max.z, h);

  // The wall thickness, measured normal to the inner face: the distance from an outer corner to
  // the inner +x plane, n . (q - (a0, 0, 0)) with n = (h, 0, -(a1 - a0)) / L.
  const double l = std::hypot(h, a1 - a0);
  const Vec3 n{h / l, 0, -(a1 - a0) / l};
  EXPECT_NEAR(dot(n, Vec3{a0 + off, 0, 0} - Vec3{a0, 0, 0}), p.wall_thickness, 1e-17);
  EXPECT_NEAR(dot(n, Vec3{a1 + off, 0, h} - Vec3{a0, 0, 0}), p.wall_thickness, 1e-17);
  EXPECT_EQ(b.max.x, a1 + off);
}

// SPEC §5: every triangle's mirror image about x = 0 and about y = 0 is a triangle of the mesh
// with the mirrored corners in reversed order (so its normal is the mirrored normal), and no
// triangle straddles a mirror plane (closest_point_on_triangle is mirror-exact only then).
void expect_mirror_triangulated(const TriangleMesh& m, const char* what) {
  using Key = std::tuple<double, double, double>;
  auto key = [](const Vec3& v) { return Key{v.x, v.y, v.z}; };
  // A triangle as its cyclic sequence starting at the smallest corner.
  auto cyclic = [&](Key a, Key b, Key c) {
    std::array<Key, 3> k{a, b, c};
    const auto i = static_cast<std::size_t>(std::min_element(k.begin(), k.end()) - k.begin());
    return std::array<Key, 3>{k[i], k[(i + 1) % 3], k[(i + 2) % 3]};
  };
  std::set<std::array<Key, 3>> tris;
  for (std::size_t t = 0; t < m.triangle_count(); ++t) {
    const Triangle tri = m.triangle(t);
    tris.insert(cyclic(key(tri.a), key(tri.b), key(tri.c)));
  }
  for (std::size_t t = 0; t < m.triangle_count(); ++t) {
    const Triangle tri = m.triangle(t);
    const Vec3 v[3] = {tri.a, tri.b, tri.c};
    for (int axis = 0; axis < 2; ++axis) {
      auto mirror = [&](Vec3 p) {
        p[axis] = -p[axis];
        return key(p);
      };
      EXPECT_TRUE(tris.count(cyclic(mirror(v[0]), mirror(v[2]), mirror(v[1]))))
          << what << " triangle " << t << " has no mirror image about axis " << axis;
      const double lo = std::min({v[0][axis], v[1][axis], v[2][axis]});
      const double hi = std::max({v[0][axis], v[1][axis], v[2][axis]});
      EXPECT_FALSE(lo < 0.0 && hi > 0.0) << what << " triangle " << t << " straddles " << axis;
    }
  }
}

TEST(Hopper, MirrorTriangulatedWithoutStraddlingTriangles) {
  expect_mirror_triangulated(*make_hopper(HopperParams{}), "hopper");
  expect_mirror_triangulated(*make_plate(0.32, 0.3, 0.01), "plate");
}

TEST(Hopper, RefusesBadParameters) {
  HopperParams p;
  p.outlet_width = p.top_width;
  Result<TriangleMesh> r = make_hopper(p);
  ASSERT_FALSE(r);
  EXPECT_TRUE(mentions(r.error(), "outlet_width")) << r.error().message;
  p = {};
  p.outlet_width = 0.3;
  EXPECT_FALSE(make_hopper(p));
  p = {};
  p.height = 0.0;
  EXPECT_FALSE(make_hopper(p));
  p = {};
  p.wall_thickness = -0.001;
  EXPECT_FALSE(make_hopper(p));
  p = {};
  p.top_width = std::nan("");
  EXPECT_FALSE(make_hopper(p));
  p = {};
  p.outlet_width = 0.0;
  EXPECT_FALSE(make_hopper(p));
}

// ---------------------------------------------------------------------------------------------
// Granulate

// No vertex in front of any face plane (beyond round-off): the mesh is convex, as a hull is.
void expect_convex(const TriangleMesh& m, double size) {
  for (std::size_t t = 0; t < m.triangle_count(); ++t) {
    const Triangle tri = m.triangle(t);
    const Vec3 n = normalized(area_normal(tri));
    for (const Vec3& v : m.vertices) ASSERT_LE(dot(n, v - tri.a), 1e-14 * size) << "face " << t;
  }
}

TEST(Granulate, ExactTriangleCountAndVolume) {
  for (int triangles : {4, 10, 20, 40, 60, 100}) {
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      GranulateParams p;
      p.radius = 0.005;
      p.triangles = triangles;
      p.volume = 7e-7;
      p.seed = seed;
      Result<TriangleMesh> m = make_granulate(p);
      ASSERT_TRUE(m) << m.error().message;
      const std::string what =
          "granulate T=" + std::to_string(triangles) + " seed " + std::to_string(seed);
      EXPECT_EQ(m->triangle_count(), static_cast<std::size_t>(triangles)) << what;
      EXPECT_EQ(m->vertex_count(), static_cast<std::size_t>(triangles / 2 + 2)) << what;
      expect_solid(*m, what);
      expect_convex(*m, p.radius);
      // The scale factor is a cube root and a product per coordinate: the volume is exact to a
      // few ulp (measured < 1e-15); 1e-12 relative is the requirement.
      const MassProperties mp = mass_properties(*m);
      EXPECT_NEAR(mp.volume, *p.volume, 1e-12 * *p.volume) << what;
      // The centre of mass at the origin to round-off of the size d: measured <= 2e-16 d for
      // T >= 10 and up to 2e-13 d for the flattest of 10^4 tetrahedra (T = 4, volume / d^3
      // ~ 1e-6, which divides the first moments by a small volume); these seeds stay below
      // 1e-14 d.
      const Aabb box = bounds(*m);
      EXPECT_LT(norm(mp.center_of_mass), 1e-14 * norm(box.max - box.min)) << what;
    }
  }
}

TEST(Granulate, PointsLieInTheShell) {
  // The hull's vertices are the drawn points: radius uniform in [0.75, 1] * r about the origin.
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    GranulateParams p;
    p.radius = 2.0;
    p.triangles = 60;
    p.seed = seed;
    Result<TriangleMesh> hull = make_granulate_hull(p);
    ASSERT_TRUE(hull);
    expect_solid(*hull, "hull");
    for (const Vec3& v : hull->vertices) {
      // Drawn as uniform(0.75, 1) * r * unit: a product of three roundings (<= 4 ulp).
      EXPECT_GE(norm(v), 0.75 * p.radius * (1 - 1e-15));
      EXPECT_LE(norm(v), p.radius * (1 + 1e-15));
    }
    // Without a volume, make_granulate is the hull moved by minus its centre of mass.
    Result<TriangleMesh> g = make_granulate(p);
    ASSERT_TRUE(g);
    const Vec3 c = mass_properties(*hull).center_of_mass;
    ASSERT_EQ(g->triangles, hull->triangles);
    for (std::size_t i = 0; i < g->vertex_count(); ++i)
      EXPECT_EQ(g->vertices[i], hull->vertices[i] - c);
  }
}

TEST(Granulate, DeterministicPerSeedDifferentAcrossSeeds) {
  GranulateParams p;
  p.triangles = 20;
  p.volume = 1e-6;
  p.seed = 12345;
  Result<TriangleMesh> a = make_granulate(p), b = make_granulate(p);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->vertices, b->vertices);  // bit for bit
  EXPECT_EQ(a->triangles, b->triangles);
  p.seed = 12346;
  Result<TriangleMesh> c = make_granulate(p);
  ASSERT_TRUE(c);
  EXPECT_NE(a->vertices, c->vertices);
}

// FNV-1a over the bits of the vertices and the indices.
std::uint64_t mesh_hash(const TriangleMesh& m) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  auto mix = [&](std::uint64_t w) {
    for (int i = 0; i < 8; ++i) h = (h ^ ((w >> (8 * i)) & 0xff)) * 0x100000001b3ULL;
  };
  for (const Vec3& v : m.vertices)
    for (int k = 0; k < 3; ++k) mix(std::bit_cast<std::uint64_t>(v[k]));
  for (const auto& t : m.triangles)
    for (std::uint32_t i : t) mix(i);
  return h;
}

TEST(Granulate, PinnedBits) {
  // Seed 1, 20 triangles, unit radius and volume: a regression pin of the exact bits (SPEC §5:
  // same seed, same mesh, on every platform). Any change to the draw order, the shell, the
  // growth rule, the canonical ordering or the scaling changes it; update it only on purpose.
  GranulateParams p;
  p.radius = 1.0;
  p.triangles = 20;
  p.volume = 1.0;
  Result<TriangleMesh> m = make_granulate(p);
  ASSERT_TRUE(m);
  EXPECT_EQ(mesh_hash(*m), 0xaf5832554a90c1e6ULL);
}

TEST(Granulate, RefusesBadParameters) {
  GranulateParams p;
  p.triangles = 21;
  Result<TriangleMesh> odd = make_granulate(p);
  ASSERT_FALSE(odd);
  EXPECT_TRUE(mentions(odd.error(), "2V - 4")) << odd.error().message;
  p.triangles = 2;
  EXPECT_FALSE(make_granulate(p));
  p.triangles = 0;
  EXPECT_FALSE(make_granulate(p));
  p = {};
  p.radius = 0.0;
  EXPECT_FALSE(make_granulate(p));
  p.radius = std::nan("");
  EXPECT_FALSE(make_granulate(p));
  p = {};
  p.volume = -1.0;
  EXPECT_FALSE(make_granulate(p));
  p.volume = INFINITY;
  EXPECT_FALSE(make_granulate(p));
}

TEST(Granulate, ThousandForTheHopper) {
  // SPEC §6's run: 1000 granulates of 20 triangles, each its own seed. Timed for the record.
  const auto start = std::chrono::steady_clock::now();
  GranulateParams p;
  p.radius = 0.0056;
  p.triangles = 20;
  p.volume = 4.0 / 3.0 * std::numbers::pi * 0.0056 * 0.0056 * 0.0056;
  for (std::uint64_t seed = 0; seed < 1000; ++seed) {
    p.seed = seed;
    Result<TriangleMesh> m = make_granulate(p);
    ASSERT_TRUE(m) << m.error().message;
    ASSERT_EQ(m->triangle_count(), 20u);
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  RecordProperty("seconds_for_1000_granulates_T20", std::to_string(seconds));
  std::printf("1000 granulates of 20 triangles: %.3f s\n", seconds);
}

}  // namespace
}  // namespace tridem
