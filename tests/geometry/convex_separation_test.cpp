// GJK separation against the exact oracle: the smallest closest_points() distance over all
// triangle pairs of two meshes (closest_points_test holds that one to a long-double brute force).
#include "tridem/geometry/convex_separation.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "tridem/geometry/closest_points.hpp"
#include "tridem/geometry/generators.hpp"
#include "tridem/math/quat.hpp"
#include "tridem/math/random.hpp"

namespace tridem {
namespace {

struct Oracle {
  double distance = std::numeric_limits<double>::infinity();
  bool intersecting = false;
};

Oracle exact_distance(const TriangleMesh& a, const TriangleMesh& b) {
  Oracle o;
  for (std::size_t i = 0; i < a.triangle_count(); ++i)
    for (std::size_t j = 0; j < b.triangle_count(); ++j) {
      const ClosestPoints c = closest_points(a.triangle(i), b.triangle(j));
      o.distance = std::min(o.distance, c.distance);
      o.intersecting |= c.intersecting;
    }
  return o;
}

// Convex meshes also overlap when one lies wholly inside the other (no two triangles meet).
bool inside_convex(const Vec3& p, const TriangleMesh& m) {
  for (std::size_t i = 0; i < m.triangle_count(); ++i) {
    const Triangle t = m.triangle(i);
    if (dot(area_normal(t), p - t.a) > 0.0) return false;
  }
  return true;
}
Oracle exact_convex_distance(const TriangleMesh& a, const TriangleMesh& b) {
  Oracle o = exact_distance(a, b);
  o.intersecting |= inside_convex(a.vertices[0], b) || inside_convex(b.vertices[0], a);
  return o;
}

TriangleMesh placed(TriangleMesh m, const Quat& q, const Vec3& t) {
  for (Vec3& v : m.vertices) v = rotate(q, v) + t;
  return m;
}

Quat random_rotation(Random& rng) {
  return Quat::from_axis_angle(rng.unit_vector(), rng.uniform(0.0, 6.283185307179586));
}

// One pair: the lower bound always, the distance itself when the meshes are convex and apart.
void check_pair(const TriangleMesh& a, const TriangleMesh& b, bool convex, const Vec3& origin,
                double size) {
  const Oracle o = convex ? exact_convex_distance(a, b) : exact_distance(a, b);
  const Separation s = separate(a.vertices, b.vertices, origin, Vec3{1.0, 0.0, 0.0});
  // Round-off of the final dot products: a few eps times |p − origin| (at most a few sizes) and
  // eps·|gap|; 1e-12 of the size is three orders above it.
  const double roundoff = 1e-12 * size;
  if (norm2(s.normal) > 0.0) {
    EXPECT_NEAR(norm(s.normal), 1.0, 1e-15);
    EXPECT_LE(s.gap, o.distance + roundoff) << "not a lower bound";
    if (o.intersecting) {
      EXPECT_LE(s.gap, roundoff);
    }
  }
  if (convex && !o.intersecting && o.distance > roundoff) {
    // Convex and apart: GJK converges to the distance. Its stopping rule (1e-12 relative on the
    // squared distance) gives ~5e-13 relative; near touching, the closest point v of a simplex
    // of size ~size carries a cancellation error ~eps·size, which tilts the normal by
    // eps·size/d and lowers the gap by up to ~eps·size²/d (faces parallel, d ≪ size): 64 eps
    // of that bounds both.
    ASSERT_GT(norm2(s.normal), 0.0) << "no separation found, distance " << o.distance;
    const double tilt = 64 * std::numeric_limits<double>::epsilon() * size * size / o.distance;
    EXPECT_GE(s.gap, o.distance * (1.0 - 1e-9) - tilt - roundoff);
    // Stopping early: once the gap exceeds `enough`, or at a loose tolerance τ on the squared
    // distance (the gap is then at least (1 − τ) of the distance): still a lower bound.
    const Separation early =
        separate(a.vertices, b.vertices, origin, Vec3{1.0, 0.0, 0.0}, 0.5 * o.distance);
    ASSERT_GT(norm2(early.normal), 0.0);
    EXPECT_GT(early.gap, 0.5 * o.distance);
    EXPECT_LE(early.gap, o.distance + roundoff);
    const Separation loose = separate(a.vertices, b.vertices, origin, Vec3{1.0, 0.0, 0.0},
                                      std::numeric_limits<double>::infinity(), 1e-4);
    ASSERT_GT(norm2(loose.normal), 0.0);
    EXPECT_GE(loose.gap, o.distance * (1.0 - 1e-4) - tilt - roundoff);
    EXPECT_LE(loose.gap, o.distance + roundoff);
    EXPECT_LE(loose.iterations, s.iterations);
  }
  if (convex && o.intersecting) {
    EXPECT_TRUE(norm2(s.normal) == 0.0 || s.gap <= roundoff);
  }
}

TEST(ConvexSeparation, GranulatePairsAtEveryDistanceMatchTheExactDistance) {
  Random rng(7);
  int apart = 0, overlapping = 0;
  for (int tri : {10, 20, 60}) {
    for (int k = 0; k < 400; ++k) {
      GranulateParams pa{.radius = 1.0, .triangles = tri, .seed = static_cast<std::uint64_t>(k)};
      GranulateParams pb{.radius = rng.uniform(0.1, 2.0),
                         .triangles = tri,
                         .seed = static_cast<std::uint64_t>(10000 + k)};
      const TriangleMesh ma = make_granulate(pa).value();
      const TriangleMesh mb0 = make_granulate(pb).value();
      // Centre distances from deep overlap to far apart, gaps down to ~1e-9 of the size.
      const double reach = 1.0 + pb.radius;
      const double dist = reach * (k % 4 == 0 ? 1.0 + std::pow(10.0, -rng.uniform(1.0, 9.0))
                                              : rng.uniform(0.3, 2.0));
      const Vec3 offset = rng.unit_vector() * dist;
      const TriangleMesh a = placed(ma, random_rotation(rng), Vec3{});
      const TriangleMesh b = placed(mb0, random_rotation(rng), offset);
      check_pair(a, b, true, offset * 0.5, reach);
      (exact_convex_distance(a, b).intersecting ? overlapping : apart) += 1;
    }
  }
  // Both regimes are exercised.
  EXPECT_GT(apart, 600);
  EXPECT_GT(overlapping, 150);
}

TEST(ConvexSeparation, FarFromTheOriginTheGapKeepsTheBodiesScale) {
  // Two unit granulates 1e4 m from the world origin, 1e-6 m apart along x: relative to a local
  // origin the gap is still found to ~1e-12 of the bodies' size.
  const TriangleMesh box = make_box(Vec3{1.0, 1.0, 1.0}).value();
  const Vec3 far{1e4, -2e4, 3e4};
  const TriangleMesh a = placed(box, Quat{}, far);
  const TriangleMesh b = placed(box, Quat{}, far + Vec3{1.0 + 1e-6, 0.3, -0.2});
  const Separation s = separate(a.vertices, b.vertices, far, Vec3{0.0, 1.0, 0.0});
  ASSERT_GT(norm2(s.normal), 0.0);
  // Parallel faces 1e-6 apart: the normal tilts by ~eps·size/d (see check_pair), the gap
  // drops by that times the faces' extent, ~1e-10 here: far below what a world origin would
  // cost (eps·3e4 = 7e-12 per coordinate, 1e-6 relative of the gap).
  EXPECT_NEAR(s.gap, 1e-6, 64 * std::numeric_limits<double>::epsilon() / 1e-6);
  EXPECT_NEAR(s.normal.x, 1.0, 1e-12);
  check_pair(a, b, true, far, 1.0);
}

TEST(ConvexSeparation, DegenerateSets) {
  const Vec3 o{};
  // Two points.
  {
    const std::vector<Vec3> a{{0, 0, 0}}, b{{3, 4, 0}};
    const Separation s = separate(a, b, o, Vec3{0, 0, 1});
    EXPECT_DOUBLE_EQ(s.gap, 5.0);
    EXPECT_DOUBLE_EQ(s.normal.x, 0.6);
  }
  // A point and a coplanar segment, a segment and a parallel segment.
  {
    const std::vector<Vec3> a{{0, 0, 0}}, b{{-1, 2, 0}, {1, 2, 0}};
    EXPECT_DOUBLE_EQ(separate(a, b, o, Vec3{1, 0, 0}).gap, 2.0);
    const std::vector<Vec3> c{{-1, 0, 0}, {1, 0, 0}};
    EXPECT_DOUBLE_EQ(separate(c, b, o, Vec3{1, 1, 0}).gap, 2.0);
  }
  // Coplanar squares side by side (every simplex flat).
  {
    const std::vector<Vec3> a{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    const std::vector<Vec3> b{{1.5, 0, 0}, {2.5, 0, 0}, {2.5, 1, 0}, {1.5, 1, 0}};
    const Separation s = separate(a, b, o, Vec3{0, 0, 1});
    EXPECT_NEAR(s.gap, 0.5, 1e-15);
  }
  // Touching at a shared vertex, identical sets, one set inside the other: no separation.
  {
    const std::vector<Vec3> a{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    const std::vector<Vec3> b{{0, 0, 0}, {-1, 0, 0}, {0, -1, 0}, {0, 0, -1}};
    const Separation t = separate(a, b, o, Vec3{1, 1, 1});
    EXPECT_TRUE(norm2(t.normal) == 0.0 || t.gap <= 0.0);
    const Separation same = separate(a, a, o, Vec3{1, 0, 0});
    EXPECT_EQ(norm2(same.normal), 0.0);
    const std::vector<Vec3> inner{{0.1, 0.1, 0.1}, {0.2, 0.1, 0.1}};
    EXPECT_EQ(norm2(separate(a, inner, o, Vec3{0, 1, 0}).normal), 0.0);
  }
  // Empty sets and a zero guess.
  {
    const std::vector<Vec3> a{{0, 0, 0}}, none;
    EXPECT_EQ(norm2(separate(a, none, o, Vec3{1, 0, 0}).normal), 0.0);
    const std::vector<Vec3> b{{0, 0, 2}};
    EXPECT_DOUBLE_EQ(separate(a, b, o, Vec3{}).gap, 2.0);
  }
}

TEST(ConvexSeparation, ConcaveMeshesStillGetALowerBound) {
  // The hopper funnel (concave) against granulates around and inside it: whatever the hull
  // gives, the gap never exceeds the true distance between the triangles.
  HopperParams hp;
  const TriangleMesh hopper = make_hopper(hp).value();
  Random rng(3);
  for (int k = 0; k < 60; ++k) {
    GranulateParams gp{.radius = 0.01, .triangles = 20, .seed = static_cast<std::uint64_t>(k)};
    const Vec3 at{rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(-0.1, 0.3)};
    const TriangleMesh g = placed(make_granulate(gp).value(), random_rotation(rng), at);
    check_pair(g, hopper, false, at, 0.2);
    check_pair(hopper, g, false, at, 0.2);
  }
}

}  // namespace
}  // namespace tridem
