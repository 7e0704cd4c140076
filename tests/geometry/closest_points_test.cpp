// Exact closest points (SPEC §2) against hand-computed cases of every feature type, an exact
// integer oracle for the intersection decision and an independent long-double brute force on
// random pairs (STYLE §11: exact geometry for every fast kernel).
#include "tridem/geometry/closest_points.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "../../src/geometry/exact_predicates.hpp"  // white-box test of the exact predicates
#include "tridem/math/random.hpp"

namespace tridem {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();  // 2.2e-16

// ---------------------------------------------------------------------------------------------
// Independent oracle, long double (64-bit mantissa: 2^11 times finer than double, so its own
// round-off is negligible against the kernel's). Different methods from the kernel throughout:
//  - point-triangle: minimum over the three point-segment distances and the interior projection
//    solved from the 2x2 Gram system by Cramer's rule (no Voronoi-region logic);
//  - segment-segment: enumeration of the Karush-Kuhn-Tucker candidates of the convex quadratic
//    over [0,1]^2 (interior stationary point + the four edges of the square), no clamping chain;
//  - intersection: the separating-axis theorem over 17 axes (2 face normals, 9 edge x edge,
//    6 in-plane edge normals, which make it complete for coplanar pairs too); margin > 0 is the
//    largest separation found, <= 0 means the triangles share a point.
// ---------------------------------------------------------------------------------------------
using LD = long double;
static_assert(std::numeric_limits<LD>::digits >= 64, "the oracle needs extended precision");
struct L3 {
  LD x, y, z;
};
L3 l3(const Vec3& v) { return {v.x, v.y, v.z}; }
L3 operator+(const L3& a, const L3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
L3 operator-(const L3& a, const L3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
L3 operator*(const L3& a, LD s) { return {a.x * s, a.y * s, a.z * s}; }
LD ldot(const L3& a, const L3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
L3 lcross(const L3& a, const L3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
LD ln2(const L3& a) { return ldot(a, a); }

struct LPair {
  LD d2;
  L3 p, q;
};

L3 ld_on_segment(const L3& p, const L3& a, const L3& b) {
  const L3 ab = b - a;
  const LD l2 = ln2(ab);
  LD t = l2 > 0 ? ldot(p - a, ab) / l2 : 0;
  t = t < 0 ? 0 : (t > 1 ? 1 : t);
  return a + ab * t;
}

// Closest point of triangle t to p, brute force.
L3 ld_point_triangle(const L3& p, const std::array<L3, 3>& t) {
  L3 best = ld_on_segment(p, t[0], t[1]);
  for (int i = 1; i < 3; ++i) {
    const L3 q = ld_on_segment(p, t[i], t[(i + 1) % 3]);
    if (ln2(p - q) < ln2(p - best)) best = q;
  }
  const L3 u = t[1] - t[0], v = t[2] - t[0], w = p - t[0];
  const LD uu = ldot(u, u), uv = ldot(u, v), vv = ldot(v, v), uw = ldot(u, w), vw = ldot(v, w);
  const LD det = uu * vv - uv * uv;
  if (det > 0) {
    const LD beta = (vv * uw - uv * vw) / det, gamma = (uu * vw - uv * uw) / det;
    if (beta >= 0 && gamma >= 0 && beta + gamma <= 1) {
      const L3 q = t[0] + u * beta + v * gamma;
      if (ln2(p - q) < ln2(p - best)) best = q;
    }
  }
  return best;
}

LPair ld_segment_segment(const L3& p0, const L3& p1, const L3& q0, const L3& q1) {
  LPair best{std::numeric_limits<LD>::infinity(), {}, {}};
  const auto take = [&](const L3& p, const L3& q) {
    const LD d2 = ln2(p - q);
    if (d2 < best.d2) best = {d2, p, q};
  };
  take(p0, ld_on_segment(p0, q0, q1));
  take(p1, ld_on_segment(p1, q0, q1));
  take(ld_on_segment(q0, p0, p1), q0);
  take(ld_on_segment(q1, p0, p1), q1);
  const L3 d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const LD a = ldot(d1, d1), e = ldot(d2, d2), b = ldot(d1, d2), c = ldot(d1, r), f = ldot(d2, r);
  const LD det = a * e - b * b;
  if (det > 0) {
    const LD s = (b * f - c * e) / det, t = (a * f - b * c) / det;
    if (s >= 0 && s <= 1 && t >= 0 && t <= 1) take(p0 + d1 * s, q0 + d2 * t);
  }
  return best;
}

std::array<L3, 3> corners(const Triangle& t) { return {l3(t.a), l3(t.b), l3(t.c)}; }

struct Oracle {
  bool intersecting;
  LD margin;    // largest separation over the 17 axes (> 0: disjoint)
  LD depth;     // smallest translation over the 11 contact axes (SAT penetration depth)
  LD distance;  // 15-feature brute force (meaningful when disjoint)
  L3 pa, pb;
};

Oracle oracle(const Triangle& a, const Triangle& b) {
  const auto A = corners(a), B = corners(b);
  Oracle o{};
  o.margin = -std::numeric_limits<LD>::infinity();
  o.depth = std::numeric_limits<LD>::infinity();
  const L3 org = A[0];
  const auto axis = [&](const L3& m, bool contact_axis) {
    const LD len2 = ln2(m);
    if (!(len2 > 0)) return;
    const LD len = std::sqrt(len2);
    LD amin = std::numeric_limits<LD>::infinity(), amax = -amin, bmin = amin, bmax = -amin;
    for (int k = 0; k < 3; ++k) {
      const LD pa = ldot(m, A[k] - org), pb = ldot(m, B[k] - org);
      amin = std::min(amin, pa), amax = std::max(amax, pa);
      bmin = std::min(bmin, pb), bmax = std::max(bmax, pb);
    }
    o.margin = std::max(o.margin, std::max(bmin - amax, amin - bmax) / len);
    if (contact_axis) o.depth = std::min(o.depth, std::min(bmax - amin, amax - bmin) / len);
  };
  const L3 na = lcross(A[1] - A[0], A[2] - A[0]), nb = lcross(B[1] - B[0], B[2] - B[0]);
  axis(na, true);
  axis(nb, true);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) axis(lcross(A[(i + 1) % 3] - A[i], B[(j + 1) % 3] - B[j]), true);
  for (int i = 0; i < 3; ++i) {
    axis(lcross(na, A[(i + 1) % 3] - A[i]), false);
    axis(lcross(nb, B[(i + 1) % 3] - B[i]), false);
  }
  o.intersecting = !(o.margin > 0);

  LD best = std::numeric_limits<LD>::infinity();
  for (int i = 0; i < 3; ++i) {
    const L3 qb = ld_point_triangle(A[i], B);
    if (ln2(A[i] - qb) < best) best = ln2(A[i] - qb), o.pa = A[i], o.pb = qb;
    const L3 qa = ld_point_triangle(B[i], A);
    if (ln2(B[i] - qa) < best) best = ln2(B[i] - qa), o.pa = qa, o.pb = B[i];
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const LPair c = ld_segment_segment(A[i], A[(i + 1) % 3], B[j], B[(j + 1) % 3]);
      if (c.d2 < best) best = c.d2, o.pa = c.p, o.pb = c.q;
    }
  o.distance = o.intersecting ? 0 : std::sqrt(best);
  return o;
}

// Distance from p to triangle t, by the oracle.
double off_triangle(const Vec3& p, const Triangle& t) {
  const L3 q = l3(p);
  return static_cast<double>(std::sqrt(ln2(q - ld_point_triangle(q, corners(t)))));
}

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------
Triangle with_corners(const Vec3& p, const Vec3& q, const Vec3& r, int first) {
  // Places p at corner `first`, then q and r cyclically: rotates which corner / edge index a
  // feature sits at without changing the orientation.
  Vec3 c[3];
  c[first % 3] = p;
  c[(first + 1) % 3] = q;
  c[(first + 2) % 3] = r;
  return {c[0], c[1], c[2]};
}

// The 6 orderings of the corners (3 cyclic, 3 reversed).
Triangle permuted(const Triangle& t, int k) {
  const Vec3 c[3] = {t.a, t.b, t.c};
  const int o = k % 3;
  if (k < 3) return {c[o], c[(o + 1) % 3], c[(o + 2) % 3]};
  return {c[o], c[(o + 2) % 3], c[(o + 1) % 3]};
}

Triangle translated(const Triangle& t, const Vec3& d) { return {t.a + d, t.b + d, t.c + d}; }

double extent(const Triangle& a, const Triangle& b) {
  double m = 0.0;
  for (const Vec3& p : {a.a, a.b, a.c, b.a, b.b, b.c})
    m = std::fmax(m, std::fmax(std::fabs(p.x), std::fmax(std::fabs(p.y), std::fabs(p.z))));
  return m;
}

std::string show(const Vec3& v) {
  std::ostringstream s;
  s.precision(17);
  s << "{" << v.x << ", " << v.y << ", " << v.z << "}";
  return s.str();
}
std::string show(const Triangle& t) {
  std::ostringstream s;
  s << "{" << show(t.a) << ", " << show(t.b) << ", " << show(t.c) << "}";
  return s.str();
}

// A rigid frame for the hand-computed cases: scale s, optionally a generic rotation (so that no
// coordinate is special and every kernel branch sees rounded inputs).
struct Frame {
  double scale;
  bool rotate;
};
std::ostream& operator<<(std::ostream& os, const Frame& f) {
  return os << "scale " << f.scale << (f.rotate ? " rotated" : "");
}

Vec3 apply(const Frame& f, const Vec3& p) {
  Vec3 q = p;
  if (f.rotate) {
    // Rodrigues, axis (1, 2, 3)/sqrt(14), angle 0.7 rad.
    const Vec3 k = normalized(Vec3{1.0, 2.0, 3.0});
    const double c = std::cos(0.7), s = std::sin(0.7);
    q = p * c + cross(k, p) * s + k * (dot(k, p) * (1.0 - c));
  }
  return q * f.scale;
}
Triangle apply(const Frame& f, const Triangle& t) {
  return {apply(f, t.a), apply(f, t.b), apply(f, t.c)};
}

// ---------------------------------------------------------------------------------------------
// Hand-computed cases, each in 6 frames: scales 1, 1e-6 m and 1e3 m, axis-aligned and rotated.
// Tolerance: coordinates are O(1) x scale; the frame rounds each input once (<= 3 eps x scale
// with the rotation) and each kernel evaluates a few dozen floating-point operations on
// differences of O(scale), each adding <= eps x scale; 1e-14 x scale (45 eps) covers both with
// margin, while a wrong feature, sign or formula errs by >= 1e-2 x scale in these constructions.
// ---------------------------------------------------------------------------------------------
constexpr double kHand = 1e-14;

class HandCases : public ::testing::TestWithParam<Frame> {
 protected:
  double s() const { return GetParam().scale; }
  double tol() const { return kHand * s(); }
  Triangle T(const Triangle& t) const { return apply(GetParam(), t); }
  Vec3 P(const Vec3& p) const { return apply(GetParam(), p); }

  // Separated pair with a unique closest pair (pa, pb) at distance d (unit-scale inputs).
  void expect_separated(const Triangle& a0, const Triangle& b0, double d, const Vec3& pa0,
                        const Vec3& pb0) const {
    const Triangle a = T(a0), b = T(b0);
    const Vec3 pa = P(pa0), pb = P(pb0);
    for (int k = 0; k < 6; ++k)
      for (int swap = 0; swap < 2; ++swap) {
        // Every corner order of a (k) or of b (k via the swapped call) and both argument orders.
        const Triangle x = swap ? b : permuted(a, k), y = swap ? permuted(a, k) : b;
        const ClosestPoints c = closest_points(x, y);
        SCOPED_TRACE(::testing::Message() << "perm " << k << " swapped " << swap);
        EXPECT_FALSE(c.intersecting);
        EXPECT_NEAR(c.distance, d * s(), tol());
        EXPECT_LE(distance(c.on_a, swap ? pb : pa), tol()) << show(c.on_a);
        EXPECT_LE(distance(c.on_b, swap ? pa : pb), tol()) << show(c.on_b);
      }
  }

  // Separated pair whose closest pairs are not unique: any valid pair at distance d.
  void expect_gap(const Triangle& a0, const Triangle& b0, double d) const {
    const Triangle a = T(a0), b = T(b0);
    for (int k = 0; k < 6; ++k) {
      const ClosestPoints c = closest_points(permuted(a, k), permuted(b, 5 - k));
      SCOPED_TRACE(::testing::Message() << "perm " << k);
      EXPECT_FALSE(c.intersecting);
      EXPECT_NEAR(c.distance, d * s(), tol());
      EXPECT_LE(off_triangle(c.on_a, a), tol());
      EXPECT_LE(off_triangle(c.on_b, b), tol());
      EXPECT_NEAR(distance(c.on_a, c.on_b), c.distance, 4 * kEps * c.distance);
    }
  }

  // Intersecting (or touching) pair: distance 0 and a common point on both triangles.
  void expect_intersecting(const Triangle& a0, const Triangle& b0) const {
    const Triangle a = T(a0), b = T(b0);
    for (int k = 0; k < 6; ++k)
      for (int swap = 0; swap < 2; ++swap) {
        const Triangle x = swap ? b : permuted(a, k), y = swap ? permuted(a, k) : b;
        const ClosestPoints c = closest_points(x, y);
        SCOPED_TRACE(::testing::Message() << "perm " << k << " swapped " << swap);
        EXPECT_TRUE(c.intersecting);
        EXPECT_EQ(c.distance, 0.0);
        EXPECT_EQ(c.on_a, c.on_b);
        EXPECT_LE(off_triangle(c.on_a, a), tol()) << show(c.on_a);
        EXPECT_LE(off_triangle(c.on_a, b), tol()) << show(c.on_a);
      }
  }
};

// b in the plane z = 0, normal +z: the reference face of most cases.
const Triangle kFace{{0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}};

// Vertex i of a over the interior of face b: a's other corners are higher, so its lowest point
// is the vertex alone and the closest pair is the vertex and its foot (0.2, 0.3, 0).
TEST_P(HandCases, VertexOfAOverFaceOfB) {
  const Vec3 p{0.2, 0.3, 0.5};
  for (int i = 0; i < 3; ++i) {
    SCOPED_TRACE(::testing::Message() << "vertex " << i);
    const Triangle a = with_corners(p, p + Vec3{-1.0, 0.4, 1.0}, p + Vec3{0.7, -0.9, 1.5}, i);
    for (int j = 0; j < 3; ++j)
      expect_separated(a, with_corners(kFace.a, kFace.b, kFace.c, j), 0.5, p, {0.2, 0.3, 0.0});
  }
}

// Vertex j of b under the interior of face a (mirror image of the case above).
TEST_P(HandCases, VertexOfBUnderFaceOfA) {
  const Vec3 p{0.2, 0.3, -0.5};
  for (int j = 0; j < 3; ++j) {
    SCOPED_TRACE(::testing::Message() << "vertex " << j);
    const Triangle b = with_corners(p, p + Vec3{-1.0, 0.4, -1.0}, p + Vec3{0.7, -0.9, -1.5}, j);
    expect_separated(kFace, b, 0.5, {0.2, 0.3, 0.0}, p);
  }
}

// Edge i of a (at z = h, along x) over edge j of b (at z = 0, direction (0.3, 1, 0)); each
// triangle's third corner leaves its plane away from the other, so the two edges are each
// triangle's only points at z = h and z = 0 and their projections cross once, at (0.4, 0.2):
// the unique closest pair is (0.4, 0.2, h) - (0.4, 0.2, 0) for every (i, j).
TEST_P(HandCases, EdgeOfAOverEdgeOfBAllNinePairs) {
  const double h = 0.5;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      SCOPED_TRACE(::testing::Message() << "edge " << i << " x edge " << j);
      const Triangle a = with_corners({-0.6, 0.2, h}, {1.4, 0.2, h}, {0.3, 1.0, h + 1.0}, i);
      const Triangle b = with_corners({0.22, -0.4, 0.0}, {0.73, 1.3, 0.0}, {1.0, 0.3, -1.0}, j);
      expect_separated(a, b, h, {0.4, 0.2, h}, {0.4, 0.2, 0.0});
    }
}

// An edge of a through the interior of b. All of a projects inside b with margin, so every edge-
// edge pair is >= 0.247 apart and the deepest vertex is 0.2 under b: the 15 features alone give
// 0.2, the value the study's code reported for such a pair. The answer is 0.
TEST_P(HandCases, EdgePiercingFace) {
  const Triangle a{{0.3, 0.3, -0.2}, {0.2, 0.2, 1.0}, {0.45, 0.2, 1.0}};
  expect_intersecting(a, kFace);
}

// Two triangles in perpendicular planes, each cutting through the other: the intersection is
// the segment x = y = 0, z in [0, 1], with one end on an edge of each triangle.
TEST_P(HandCases, CrossingInAnX) {
  const Triangle a{{-1.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, {0.0, 0.0, 2.0}};
  const Triangle b{{0.0, -1.0, 1.0}, {0.0, 1.0, 1.0}, {0.0, 0.0, -1.0}};
  expect_intersecting(a, b);
  const ClosestPoints c = closest_points(T(a), T(b));
  const Vec3 q{0.0, 0.0, 0.5};  // mid of the intersection segment, which has half-length 0.5
  EXPECT_LE(distance(c.on_a, P(q)), 0.5 * s() + tol());
}

// Coplanar (exactly, in the axis-aligned frames) overlapping: a hexagram (each triangle's
// corners outside the other, six edge crossings) and a small triangle inside a large one.
TEST_P(HandCases, CoplanarOverlapping) {
  const double r = 1.0, c = 0.5 * r, h = 0.8660254037844386 * r;
  const Triangle up{{0.0, r, 0.0}, {-h, -c, 0.0}, {h, -c, 0.0}};
  const Triangle down{{0.0, -r, 0.0}, {h, c, 0.0}, {-h, c, 0.0}};
  const Triangle inner{{0.1, 0.1, 0.0}, {0.3, 0.1, 0.0}, {0.1, 0.25, 0.0}};
  if (GetParam().rotate) {
    // Rotated, the corners round off the common plane by ~eps: touching at round-off, so only
    // the distance is defined (intersecting either way).
    EXPECT_LE(closest_points(T(up), T(down)).distance, tol());
    EXPECT_LE(closest_points(T(inner), T(kFace)).distance, tol());
    return;
  }
  expect_intersecting(up, down);
  expect_intersecting(inner, kFace);
}

// Coplanar and apart: a's nearest corner (0.6, 0.6) faces b's hypotenuse x + y = 1 at
// (0.5, 0.5), distance 0.2 / sqrt(2).
TEST_P(HandCases, CoplanarDisjoint) {
  const Triangle a{{0.6, 0.6, 0.0}, {1.6, 0.6, 0.0}, {0.6, 1.6, 0.0}};
  expect_separated(a, kFace, 0.2 / std::sqrt(2.0), {0.6, 0.6, 0.0}, {0.5, 0.5, 0.0});
}

// Parallel faces stacked at a gap of 0.25: a continuum of closest pairs, any one will do.
TEST_P(HandCases, ParallelFacesStacked) {
  expect_gap(translated(kFace, {0.3, 0.2, 0.25}), kFace, 0.25);
  expect_gap(translated(kFace, {0.0, 0.0, 0.25}), kFace, 0.25);
  // Opposite orientation (a face-down over b face-up), partly overlapping in projection.
  const Triangle flipped{{0.5, 0.5, 0.25}, {-0.5, 0.5, 0.25}, {0.5, -0.5, 0.25}};
  expect_gap(flipped, kFace, 0.25);
}

// Degenerate triangles: three collinear corners (needles) and all corners equal (points).
TEST_P(HandCases, DegenerateNeedles) {
  // Vertical needle over the face, its middle corner listed last.
  const Triangle vertical{{0.25, 0.25, 1.0}, {0.25, 0.25, 3.0}, {0.25, 0.25, 2.0}};
  expect_separated(vertical, kFace, 1.0, {0.25, 0.25, 1.0}, {0.25, 0.25, 0.0});
  // Needle parallel to the face at height 0.5: a continuum of closest pairs.
  const Triangle level{{-1.0, 0.3, 0.5}, {1.0, 0.3, 0.5}, {0.0, 0.3, 0.5}};
  expect_gap(level, kFace, 0.5);
  // Needle with two equal corners.
  const Triangle doubled{{0.25, 0.25, 1.0}, {0.25, 0.25, 1.0}, {0.25, 0.25, 2.0}};
  expect_separated(doubled, kFace, 1.0, {0.25, 0.25, 1.0}, {0.25, 0.25, 0.0});
  // Needle against needle, skew: along x at z = 1 over along y at z = 0.
  const Triangle nx{{-1.0, 0.0, 1.0}, {1.0, 0.0, 1.0}, {0.5, 0.0, 1.0}};
  const Triangle ny{{0.0, -1.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.5, 0.0}};
  expect_separated(nx, ny, 1.0, {0.0, 0.0, 1.0}, {0.0, 0.0, 0.0});
  // Needle through the face.
  const Triangle through{{0.25, 0.25, -1.0}, {0.25, 0.25, 1.0}, {0.25, 0.25, 0.5}};
  expect_intersecting(through, kFace);
  // Needles crossing each other (exactly, in the axis-aligned frames).
  if (!GetParam().rotate) expect_intersecting(translated(nx, {0.0, 0.0, -1.0}), ny);
}

TEST_P(HandCases, DegeneratePoints) {
  const Vec3 p{0.2, 0.3, 0.7};
  const Triangle point{p, p, p};
  expect_separated(point, kFace, 0.7, p, {0.2, 0.3, 0.0});
  // Point beside the face: nearest to corner (1, 0, 0).
  const Vec3 q{1.3, -0.4, 0.0};
  expect_separated({q, q, q}, kFace, 0.5, q, {1.0, 0.0, 0.0});
  // Point against point and against a needle.
  const Vec3 r{0.2, 0.3, -0.5};
  expect_separated(point, {r, r, r}, 1.2, p, r);
  const Triangle needle{{-1.0, 0.3, 0.0}, {1.0, 0.3, 0.0}, {0.0, 0.3, 0.0}};
  expect_separated(point, needle, 0.7, p, {0.2, 0.3, 0.0});
  // A point on a point touches in every frame; a point in the face only while exact.
  expect_intersecting(point, point);
  const Triangle in_face{{0.2, 0.3, 0.0}, {0.2, 0.3, 0.0}, {0.2, 0.3, 0.0}};
  if (GetParam().rotate)
    EXPECT_LE(closest_points(T(in_face), T(kFace)).distance, tol());
  else
    expect_intersecting(in_face, kFace);
}

// Near touching at a 1e-12 gap (x scale): still separated, the gap measured to round-off.
TEST_P(HandCases, NearTouchingAt1e12) {
  const double g = 1e-12;
  const Vec3 p{0.2, 0.3, g};
  const Triangle a = with_corners(p, p + Vec3{-1.0, 0.4, 1.0}, p + Vec3{0.7, -0.9, 1.5}, 0);
  expect_separated(a, kFace, g, p, {0.2, 0.3, 0.0});
  const Triangle ea{{-0.6, 0.2, g}, {1.4, 0.2, g}, {0.3, 1.0, g + 1.0}};
  const Triangle eb{{0.22, -0.4, 0.0}, {0.73, 1.3, 0.0}, {1.0, 0.3, -1.0}};
  expect_separated(ea, eb, g, {0.4, 0.2, g}, {0.4, 0.2, 0.0});
}

// Exactly touching in floating point (axis-aligned frames keep the zeros exact): distance 0.
// Cases that need exact zeros run in the axis-aligned frames only: a rotation rounds an exact
// contact into round-off and cannot represent a 1e-300 gap.
class AxisAlignedCases : public HandCases {};

TEST_P(AxisAlignedCases, ExactlyTouching) {
  const Vec3 p{0.2, 0.3, 0.0};
  expect_intersecting(with_corners(p, p + Vec3{-1.0, 0.4, 1.0}, p + Vec3{0.7, -0.9, 1.5}, 0),
                      kFace);  // vertex
  const Triangle ea{{-0.6, 0.2, 0.0}, {1.4, 0.2, 0.0}, {0.3, 1.0, 1.0}};
  const Triangle eb{{0.22, -0.4, 0.0}, {0.73, 1.3, 0.0}, {1.0, 0.3, -1.0}};
  expect_intersecting(ea, eb);  // edge on edge
  const Triangle shared{{1.0, 0.0, 0.0}, {1.0, 1.0, 0.0}, {0.0, 1.0, 0.0}};
  expect_intersecting(shared, kFace);  // coplanar, common hypotenuse
  const Triangle hinge{{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.5, 0.5, 1.0}};
  expect_intersecting(hinge, kFace);  // common edge, planes at an angle
  const Triangle corner{{1.0, 0.0, 0.0}, {2.0, 0.0, 1.0}, {2.0, 1.0, 0.0}};
  expect_intersecting(corner, kFace);  // common corner only
}

// A gap far below any tolerance (1e-300 x scale) is still a gap: the decision has no tolerance.
TEST_P(AxisAlignedCases, GapOf1e300IsNotContact) {
  const double g = 1e-300 * s();
  const Vec3 p{0.2 * s(), 0.3 * s(), g};
  const Triangle a{p, p + Vec3{-1.0, 0.4, 1.0} * s(), p + Vec3{0.7, -0.9, 1.5} * s()};
  const ClosestPoints c = closest_points(a, T(kFace));
  EXPECT_FALSE(c.intersecting);
  EXPECT_GT(c.distance, 0.0);
  // Subnormal intermediates at the smallest scale keep ~5 digits: 1e-3 relative is ample.
  EXPECT_NEAR(c.distance, g, 1e-3 * g);
  const SignedClosestPoints sc = signed_closest_points(a, T(kFace));
  EXPECT_FALSE(sc.intersecting);
  EXPECT_NEAR(sc.normal.z, 1.0, 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Frames, HandCases,
                         ::testing::Values(Frame{1.0, false}, Frame{1e-6, false}, Frame{1e3, false},
                                           Frame{1.0, true}, Frame{1e-6, true}, Frame{1e3, true}));
INSTANTIATE_TEST_SUITE_P(Frames, AxisAlignedCases,
                         ::testing::Values(Frame{1.0, false}, Frame{1e-6, false},
                                           Frame{1e3, false}));

// ---------------------------------------------------------------------------------------------
// Point-triangle and segment-segment kernels on their own.
// ---------------------------------------------------------------------------------------------

// Ericson's seven Voronoi regions, then degenerate triangles (which his divisions cannot take).
TEST(ClosestPointOnTriangle, EveryRegionAndDegenerateTriangles) {
  const Triangle t = kFace;
  const auto near = [](const Vec3& a, const Vec3& b) { return distance(a, b) <= 1e-15; };
  EXPECT_TRUE(near(closest_point_on_triangle({-1.0, -2.0, 3.0}, t), {0.0, 0.0, 0.0}));
  EXPECT_TRUE(near(closest_point_on_triangle({2.0, -0.5, 1.0}, t), {1.0, 0.0, 0.0}));
  EXPECT_TRUE(near(closest_point_on_triangle({-0.5, 2.0, -1.0}, t), {0.0, 1.0, 0.0}));
  EXPECT_TRUE(near(closest_point_on_triangle({0.4, -1.0, 0.3}, t), {0.4, 0.0, 0.0}));
  EXPECT_TRUE(near(closest_point_on_triangle({-1.0, 0.7, 0.3}, t), {0.0, 0.7, 0.0}));
  EXPECT_TRUE(near(closest_point_on_triangle({1.0, 0.6, -2.0}, t), {0.7, 0.3, 0.0}));
  EXPECT_TRUE(near(closest_point_on_triangle({0.2, 0.3, -2.0}, t), {0.2, 0.3, 0.0}));
  // Needle a == b: Ericson's edge-AB branch would return a (0/0 guarded); the answer is on ac.
  const Triangle ab{{0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, {0.0, 2.0, 0.0}};
  EXPECT_TRUE(near(closest_point_on_triangle({1.0, 1.0, 0.0}, ab), {0.0, 1.0, 0.0}));
  const Triangle collinear{{0.0, 0.0, 0.0}, {0.0, 2.0, 0.0}, {0.0, 1.0, 0.0}};
  EXPECT_TRUE(near(closest_point_on_triangle({1.0, 1.5, 0.0}, collinear), {0.0, 1.5, 0.0}));
  const Vec3 q{1.0, 2.0, 3.0};
  EXPECT_EQ(closest_point_on_triangle({0.0, 0.0, 0.0}, {q, q, q}), q);
}

TEST(ClosestPointsSegments, SkewParallelAndDegenerate) {
  // Skew, interior: x-axis segment vs a y-direction segment at z = 1, crossing at x = 0.25.
  SegmentClosestPoints c =
      closest_points_segments({0, 0, 0}, {1, 0, 0}, {0.25, -1, 1}, {0.25, 3, 1});
  EXPECT_NEAR(c.distance2, 1.0, 1e-15);
  EXPECT_NEAR(c.s, 0.25, 1e-15);
  EXPECT_NEAR(c.t, 0.25, 1e-15);
  // Parallel and overlapping: distance 1 from any pair of the overlap [0.5, 1] in x.
  c = closest_points_segments({0, 0, 0}, {1, 0, 0}, {0.5, 1, 0}, {2, 1, 0});
  EXPECT_NEAR(c.distance2, 1.0, 1e-15);
  EXPECT_GE(c.on_p.x, 0.5 - 1e-15);
  // Parallel, disjoint in projection: end to end.
  c = closest_points_segments({0, 0, 0}, {1, 0, 0}, {3, 1, 0}, {2, 1, 0});
  EXPECT_NEAR(c.distance2, 2.0, 1e-15);
  EXPECT_EQ(c.on_p, (Vec3{1, 0, 0}));
  EXPECT_EQ(c.on_q, (Vec3{2, 1, 0}));
  // Zero-length segments (points), each side and both, at tiny and huge scales: no NaN.
  for (const double s : {1e-6, 1.0, 1e3}) {
    c = closest_points_segments(Vec3{1, 1, 1} * s, Vec3{1, 1, 1} * s, Vec3{0, 0, 0},
                                Vec3{2, 0, 0} * s);
    EXPECT_NEAR(c.distance2, 2.0 * s * s, 1e-14 * s * s);
    c = closest_points_segments(Vec3{0, 0, 0}, Vec3{2, 0, 0} * s, Vec3{1, 1, 1} * s,
                                Vec3{1, 1, 1} * s);
    EXPECT_NEAR(c.distance2, 2.0 * s * s, 1e-14 * s * s);
    c = closest_points_segments(Vec3{0, 0, 0}, Vec3{0, 0, 0}, Vec3{0, 3, 4} * s, Vec3{0, 3, 4} * s);
    EXPECT_NEAR(c.distance2, 25.0 * s * s, 1e-14 * s * s);
    EXPECT_TRUE(std::isfinite(c.s) && std::isfinite(c.t));
  }
  // Nearly parallel (2e-6 rad) and crossing in projection at a 1e-12 gap: the closest pair is
  // (0.5, 0, 0) - (0.5, 0, 1e-12). The textbook determinant a e - b^2 loses eps / sin^2 = 3e-5
  // of s there, a lateral miss of 6e-11 that swamps the gap; Lagrange's identity keeps s to
  // eps / sin, the miss to ~1e-16 and the distance to 1e-4 of the gap.
  c = closest_points_segments({0, 0, 0}, {1, 0, 0}, {0, -1e-6, 1e-12}, {1, 1e-6, 1e-12});
  EXPECT_NEAR(std::sqrt(c.distance2), 1e-12, 1e-16);
  EXPECT_NEAR(c.s, 0.5, 1e-9);
  // Nearly parallel (1e-9 rad): Lagrange's identity keeps the answer to round-off.
  c = closest_points_segments({0, 0, 0}, {1, 0, 0}, {0.3, 1, 0}, {1.3, 1 + 1e-9, 0});
  EXPECT_NEAR(c.distance2, 1.0, 1e-14);
}

// Random segments and points against the oracle: every branch of Ericson's clamping (each
// parameter below, inside and above [0, 1]), exactly parallel and zero-length segments, and
// degenerate triangles. Tolerance: differences of O(L) coordinates, a few dozen operations,
// 1e-14 L = 45 eps L (see kDist below).
TEST(ClosestPointsSegments, RandomAgainstKktEnumeration) {
  Random rng(5);
  int fails = 0;
  std::string first;
  for (int k = 0; k < 100000; ++k) {
    const double L = k % 3 == 0 ? 1e-6 : (k % 3 == 1 ? 1.0 : 1e3);
    const auto rp = [&] {
      return Vec3{rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)} * L;
    };
    Vec3 p0 = rp(), p1 = rp(), q0 = rp(), q1 = rp();
    const int kind = k % 10;
    if (kind == 0) p1 = p0;                    // point vs segment
    if (kind == 1) q1 = q0;                    // segment vs point
    if (kind == 2) p1 = p0, q1 = q0;           // point vs point
    if (kind == 3) q1 = q0 + (p1 - p0) * 0.5;  // exactly parallel, same direction
    if (kind == 4) q1 = q0 - (p1 - p0) * 2.0;  // exactly parallel, opposite
    const SegmentClosestPoints c = closest_points_segments(p0, p1, q0, q1);
    const LPair o = ld_segment_segment(l3(p0), l3(p1), l3(q0), l3(q1));
    const double err = std::fabs(std::sqrt(c.distance2) - static_cast<double>(std::sqrt(o.d2)));
    const bool ok = err <= 1e-14 * L && c.s >= 0 && c.s <= 1 && c.t >= 0 && c.t <= 1 &&
                    distance(c.on_p, p0 + (p1 - p0) * c.s) <= 1e-15 * L &&
                    distance(c.on_q, q0 + (q1 - q0) * c.t) <= 1e-15 * L &&
                    std::fabs(norm2(c.on_p - c.on_q) - c.distance2) <= 1e-15 * L * L;
    if (!ok && fails++ == 0)
      first = "kind " + std::to_string(kind) + " " + show(p0) + show(p1) + show(q0) + show(q1);
  }
  EXPECT_EQ(fails, 0) << first;
}

TEST(ClosestPointOnTriangle, RandomAgainstBruteForce) {
  Random rng(6);
  int fails = 0;
  std::string first;
  for (int k = 0; k < 100000; ++k) {
    const double L = k % 3 == 0 ? 1e-6 : (k % 3 == 1 ? 1.0 : 1e3);
    const auto rp = [&] {
      return Vec3{rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)} * L;
    };
    Triangle t{rp(), rp(), rp()};
    const int kind = k % 10;
    if (kind == 0) t.c = t.a;                      // two corners equal
    if (kind == 1) t.b = t.c = t.a;                // a point
    if (kind == 2) t.c = t.a + (t.b - t.a) * 0.5;  // collinear to round-off
    if (kind == 3) t.a = t.b + (t.b - t.c) * 2.0;  // collinear, outside the segment
    const Vec3 p = rp() * 1.5;
    const Vec3 q = closest_point_on_triangle(p, t);
    const L3 o = ld_point_triangle(l3(p), corners(t));
    const double err = std::fabs(distance(p, q) - static_cast<double>(std::sqrt(ln2(l3(p) - o))));
    if ((err > 1e-14 * L || off_triangle(q, t) > 1e-14 * L) && fails++ == 0)
      first = "kind " + std::to_string(kind) + " " + show(t) + show(p);
  }
  EXPECT_EQ(fails, 0) << first;
}

// SPEC §5: a mirror-symmetric scene stays symmetric only if the mirror image of a query gives the
// mirror image of its answer bit for bit. Triangles in x > 0 (so not straddling x = 0) and their
// mirror images with reversed corners (as a mirrored mesh holds them), every corner order, and
// queries in every region: bitwise equality, no tolerance. Also: two triangles sharing an edge
// give the same point on it bit for bit (the sphere–mesh patch rule compares their distances).
TEST(ClosestPointOnTriangle, MirrorImagesAndCornerOrdersAgreeBitForBit) {
  Random rng(11);
  const auto mx = [](const Vec3& v) { return Vec3{-v.x, v.y, v.z}; };
  const auto my = [](const Vec3& v) { return Vec3{v.x, -v.y, v.z}; };
  int fails = 0;
  std::string first;
  for (int k = 0; k < 20000; ++k) {
    const double L = k % 2 == 0 ? 0.1 : 1e3;
    const auto rp = [&] {
      return Vec3{rng.uniform(0.01, 1), rng.uniform(0.01, 1), rng.uniform(-1, 1)} * L;
    };
    const Triangle t{rp(), rp(), rp()};
    const Vec3 p = Vec3{rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2)} * L;
    const Vec3 q = closest_point_on_triangle(p, t);
    const Triangle perms[6] = {{t.a, t.b, t.c}, {t.b, t.c, t.a}, {t.c, t.a, t.b},
                               {t.a, t.c, t.b}, {t.c, t.b, t.a}, {t.b, t.a, t.c}};
    bool ok = true;
    for (const Triangle& u : perms) {
      ok &= closest_point_on_triangle(p, u) == q;
      ok &= closest_point_on_triangle(mx(p), {mx(u.a), mx(u.c), mx(u.b)}) == mx(q);
      ok &= closest_point_on_triangle(my(p), {my(u.a), my(u.c), my(u.b)}) == my(q);
    }
    // A neighbour across edge ab (its third corner mirrored through the edge's midpoint): for a
    // query whose closest point lies on that edge, both give the same point.
    const Triangle n{t.b, t.a, t.a + t.b - t.c};
    const Vec3 qn = closest_point_on_triangle(p, n);
    const Vec3 ab = t.b - t.a;
    const double s = dot(q - t.a, ab) / dot(ab, ab);
    if (s > 0.01 && s < 0.99 && distance(q, t.a + ab * s) < 1e-12 * L &&
        distance(qn, t.a + ab * s) < 1e-12 * L)
      ok &= qn == q;
    if (!ok && fails++ == 0) first = show(t) + show(p);
  }
  EXPECT_EQ(fails, 0) << first;
}

// A fixed mesh keeps its triangles' canonical corner orders (mirror_canonical_order) instead of
// sorting the corners at every query: the order must give mirror_canonical's corners and parity
// bit for bit. Coordinates from {-1, -0.5, 0, 0.5, 1} make ties in |x|, |y| and z common (and
// repeated corners), so every comparison of the order decides some draws; every corner order of
// each triangle. The canonical triangle's closest point is closest_point_on_triangle's.
TEST(MirrorCanonicalOrder, GivesMirrorCanonicalsCornersAndParity) {
  Random rng(20261213);
  const auto coordinate = [&] { return 0.5 * static_cast<double>(rng.next_u64() % 5) - 1.0; };
  const auto corner = [&] { return Vec3{coordinate(), coordinate(), coordinate()}; };
  int reversed_count = 0, tie_x = 0;
  for (int k = 0; k < 5000; ++k) {
    const Triangle t{corner(), corner(), corner()};
    const Triangle perms[6] = {{t.a, t.b, t.c}, {t.b, t.c, t.a}, {t.c, t.a, t.b},
                               {t.a, t.c, t.b}, {t.c, t.b, t.a}, {t.b, t.a, t.c}};
    for (const Triangle& u : perms) {
      bool reversed = false;
      const Triangle c = mirror_canonical(u, reversed);
      const CornerOrder o = mirror_canonical_order(u);
      const Vec3 v[3] = {u.a, u.b, u.c};
      EXPECT_EQ(v[o.corner[0]], c.a) << k;
      EXPECT_EQ(v[o.corner[1]], c.b) << k;
      EXPECT_EQ(v[o.corner[2]], c.c) << k;
      EXPECT_EQ(o.reversed, reversed) << k;
      // A permutation of the corners: its parity is `reversed`.
      const int inversions =
          (o.corner[0] > o.corner[1]) + (o.corner[0] > o.corner[2]) + (o.corner[1] > o.corner[2]);
      EXPECT_EQ(inversions % 2 == 1, o.reversed) << k;
      const Vec3 p{rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2)};
      EXPECT_EQ(closest_point_on_canonical_triangle(p, c), closest_point_on_triangle(p, u)) << k;
      reversed_count += o.reversed;
      tie_x += std::fabs(c.a.x) == std::fabs(c.b.x);
    }
  }
  EXPECT_GT(reversed_count, 5000);
  EXPECT_GT(tie_x, 2000);
}

// ---------------------------------------------------------------------------------------------
// Exact predicates and the intersection decision against exact integer arithmetic.
// ---------------------------------------------------------------------------------------------
__extension__ typedef __int128 I128;
struct I3 {
  I128 x, y, z;
};
I3 i3(const Vec3& v) {
  return {static_cast<I128>(v.x), static_cast<I128>(v.y), static_cast<I128>(v.z)};
}
I3 operator-(const I3& a, const I3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
I128 idot(const I3& a, const I3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
I3 icross(const I3& a, const I3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
int isign(I128 v) { return (v > 0) - (v < 0); }

// Random integer in [-m, m] as a double (exact for m < 2^53).
double rand_int(Random& rng, std::int64_t m) {
  return static_cast<double>(static_cast<std::int64_t>(rng.next_u64() % (2 * m + 1)) - m);
}
Vec3 rand_ivec(Random& rng, std::int64_t m) {
  return {rand_int(rng, m), rand_int(rng, m), rand_int(rng, m)};
}

// Near-degenerate determinants (|det| tiny against the permanent) defeat the floating-point
// filter and reach the expansion arithmetic; int128 gives the exact sign (coordinates < 2^38:
// the determinant stays below 6 (2^40)^3 < 2^126).
TEST(ExactPredicates, Orient3dAndOrient2dMatchInt128) {
  Random rng(7);
  int exact_path = 0, exact_path_2d = 0;
  for (int k = 0; k < 20000; ++k) {
    const std::int64_t m = std::int64_t{1} << (10 + k % 27);  // 2^10 .. 2^36
    const Vec3 a = rand_ivec(rng, m);
    const Vec3 u = rand_ivec(rng, m / 8) * 8.0, v = rand_ivec(rng, m / 8) * 8.0;
    const Vec3 b = a + u, c = a + v;
    // d in the plane (i u + j v) / 8, then nudged by -1, 0 or +1 per coordinate.
    const double i = rand_int(rng, 8), j = rand_int(rng, 8);
    const Vec3 d = a + (u * i + v * j) / 8.0 + rand_ivec(rng, 1);
    const int want = isign(idot(i3(d) - i3(a), icross(i3(b) - i3(a), i3(c) - i3(a))));
    const detail::Orientation o = detail::orient3d(a, b, c, d);
    ASSERT_EQ(o.sign, want) << show(a) << show(b) << show(c) << show(d);
    ASSERT_EQ(detail::orient3d_exact(a, b, c, d), want);
    // Exact scaling by a power of two keeps the sign (far from the input magnitude 1).
    ASSERT_EQ(detail::orient3d(a * 0x1p-60, b * 0x1p-60, c * 0x1p-60, d * 0x1p-60).sign, want);
    const double mm = static_cast<double>(m);
    if (std::fabs(o.value) <= 1e-6 * mm * mm * mm) ++exact_path;
    // 2D: e on the line ab (i u / 8), nudged by -1, 0 or +1 per coordinate.
    const Vec3 e = a + u * (i / 8.0) + rand_ivec(rng, 1);
    const I3 ia = i3(a), ib = i3(b), ie = i3(e);
    const int want2 = isign((ib.x - ia.x) * (ie.y - ia.y) - (ib.y - ia.y) * (ie.x - ia.x));
    const detail::Orientation o2 = detail::orient2d(a.x, a.y, b.x, b.y, e.x, e.y);
    ASSERT_EQ(o2.sign, want2) << show(a) << show(b) << show(e);
    ASSERT_EQ(detail::orient2d_exact(a.x, a.y, b.x, b.y, e.x, e.y), want2);
    if (std::fabs(o2.value) <= 1e-6 * mm * mm) ++exact_path_2d;
  }
  // The test really exercises the expansion arithmetic.
  EXPECT_GT(exact_path, 1000);
  EXPECT_GT(exact_path_2d, 1000);
}

// Kettner et al. 2008, "Classroom examples of robustness problems in geometric computations":
// orient2d(p, q, r) for q = (12, 12), r = (24, 24) and p on a 256 x 256 grid of ulps around
// (0.5, 0.5). Plain floating point gets a checkerboard of wrong signs there. Scaled by 2^53
// every coordinate is an integer below 2^58, so int128 gives the truth. The same points lifted
// to 3D (a vertical plane through q r) test orient3d: orient3d(q0, r0, q1, p) = -orient2d(q, r, p).
TEST(ExactPredicates, ClassroomExamplesGrid) {
  const double u = 0x1p-53;
  const double qx = 12.0, qy = 12.0, rx = 24.0, ry = 24.0;
  const auto scaled = [](double v) { return static_cast<I128>(std::ldexp(v, 53)); };
  int zeros = 0, positives = 0;
  for (int i = 0; i < 256; ++i)
    for (int j = 0; j < 256; ++j) {
      const double px = 0.5 + i * u, py = 0.5 + j * u;
      const I128 want = (scaled(rx) - scaled(qx)) * (scaled(py) - scaled(qy)) -
                        (scaled(ry) - scaled(qy)) * (scaled(px) - scaled(qx));
      const int w = isign(want);
      zeros += w == 0;
      positives += w > 0;
      // Both cyclic orders: differences taken from p are the ones plain floating point gets
      // wrong; from q it only loses them to zero.
      ASSERT_EQ(detail::orient2d(qx, qy, rx, ry, px, py).sign, w) << i << " " << j;
      ASSERT_EQ(detail::orient2d(px, py, qx, qy, rx, ry).sign, w) << i << " " << j;
      const Vec3 a{qx, qy, 0.0}, b{rx, ry, 0.0}, c{qx, qy, 1.0}, d{px, py, 0.5};
      ASSERT_EQ(detail::orient3d(a, b, c, d).sign, -w) << i << " " << j;
      ASSERT_EQ(detail::orient3d(d, c, b, a).sign, -w) << i << " " << j;  // even permutation
    }
  EXPECT_GT(zeros, 0);  // the grid straddles the line: all three answers occur
  EXPECT_GT(positives, 0);
}

// Exact separating-axis test on integer corners (|coordinate| <= 2^20, so every projection fits
// in 2^90): the 17 axes make it complete for non-degenerate triangles, coplanar ones included.
bool exact_intersecting(const Triangle& a, const Triangle& b) {
  const I3 A[3] = {i3(a.a), i3(a.b), i3(a.c)}, B[3] = {i3(b.a), i3(b.b), i3(b.c)};
  const auto separates = [&](const I3& m) {
    if (m.x == 0 && m.y == 0 && m.z == 0) return false;
    I128 amin = idot(m, A[0]), amax = amin, bmin = idot(m, B[0]), bmax = bmin;
    for (int k = 1; k < 3; ++k) {
      const I128 pa = idot(m, A[k]), pb = idot(m, B[k]);
      amin = pa < amin ? pa : amin, amax = pa > amax ? pa : amax;
      bmin = pb < bmin ? pb : bmin, bmax = pb > bmax ? pb : bmax;
    }
    return amax < bmin || bmax < amin;
  };
  const I3 na = icross(A[1] - A[0], A[2] - A[0]), nb = icross(B[1] - B[0], B[2] - B[0]);
  if (separates(na) || separates(nb)) return false;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (separates(icross(A[(i + 1) % 3] - A[i], B[(j + 1) % 3] - B[j]))) return false;
  for (int i = 0; i < 3; ++i)
    if (separates(icross(na, A[(i + 1) % 3] - A[i])) ||
        separates(icross(nb, B[(i + 1) % 3] - B[i])))
      return false;
  return true;
}

bool degenerate_int(const Triangle& t) {
  const I3 n = icross(i3(t.b) - i3(t.a), i3(t.c) - i3(t.a));
  return n.x == 0 && n.y == 0 && n.z == 0;
}

// Touching configurations built exactly on the integer grid: a corner of a on a point of b
// (inside, on an edge, on a corner, in the plane outside), an edge of a through a point of b's
// edge, coplanar pairs, and the same nudged by one unit; random pairs in between.
TEST(ExactIntersection, TouchingConfigurationsMatchExactSat) {
  Random rng(11);
  int touching = 0, disjoint = 0, crossing = 0;
  for (int k = 0; k < 40000; ++k) {
    const std::int64_t m = std::int64_t{1} << (4 + k % 15);  // 2^4 .. 2^18
    const Vec3 o = rand_ivec(rng, m);
    const Vec3 u = rand_ivec(rng, m / 4) * 4.0, v = rand_ivec(rng, m / 4) * 4.0;
    Triangle b{o, o + u, o + v};
    const double i = rand_int(rng, 5), j = rand_int(rng, 5);
    Vec3 x = o + (u * i + v * j) / 4.0;  // in b's plane; in b when i, j >= 0, i + j <= 4
    const int kind = static_cast<int>(rng.next_u64() % 5);
    Triangle a;
    if (kind == 0) {  // corner of a at x
      a = {x, x + rand_ivec(rng, m), x + rand_ivec(rng, m)};
    } else if (kind == 1) {  // edge of a through x
      const Vec3 w = rand_ivec(rng, m);
      a = {x + w, x - w, x + rand_ivec(rng, m)};
    } else if (kind == 2) {  // coplanar: all corners in z = const
      b.a.z = b.b.z = b.c.z = o.z;
      x.z = o.z;
      const Vec3 w = rand_ivec(rng, m), y = rand_ivec(rng, m);
      a = {x, {x.x + w.x, x.y + w.y, o.z}, {x.x + y.x, x.y + y.y, o.z}};
    } else if (kind == 3) {  // nudged by one unit
      a = {x + rand_ivec(rng, 1), x + rand_ivec(rng, m), x + rand_ivec(rng, m)};
    } else {  // random
      a = {rand_ivec(rng, m), rand_ivec(rng, m), rand_ivec(rng, m)};
    }
    if (degenerate_int(a) || degenerate_int(b)) continue;
    const bool want = exact_intersecting(a, b);
    const ClosestPoints c = closest_points(a, b);
    ASSERT_EQ(c.intersecting, want) << "kind " << kind << " a " << show(a) << " b " << show(b);
    ASSERT_EQ(closest_points(b, a).intersecting, want);
    if (want) {
      ASSERT_EQ(c.distance, 0.0);
      ++(kind <= 2 ? touching : crossing);
    } else {
      ASSERT_GT(c.distance, 0.0) << show(a) << show(b);
      ++disjoint;
    }
  }
  // The construction must produce all three outcomes in quantity, or the test proves little.
  EXPECT_GT(touching, 5000);
  EXPECT_GT(disjoint, 5000);
  EXPECT_GT(crossing, 1000);
}

// ---------------------------------------------------------------------------------------------
// Random pairs against the long-double oracle.
// ---------------------------------------------------------------------------------------------
Triangle random_triangle(Random& rng, const Vec3& centre, double size) {
  const auto corner = [&] { return centre + rng.unit_vector() * (size * rng.uniform(0.3, 1.0)); };
  const Vec3 p = corner(), q = corner(), r = corner();
  return {p, q, r};
}

struct RandomPair {
  Triangle a, b;
  int kind;
};

// Configurations (kind): 0 far apart; 1 centres within 0.8 sizes (mixed); 6 both containing a
// common random point (deep crossings); 2 near touching (a moved along its closest direction to
// a gap of 1e-14 .. 1e-2 x the distance) and 3 just past touching (same amounts); 4 coplanar;
// 5 parallel (translated copies). Sizes 1e-6 m .. 1e3 m, positions up to 10 sizes from the
// origin.
RandomPair random_pair(Random& rng) {
  static constexpr double kScales[] = {1e-6, 1e-3, 1.0, 1e3};
  const double size = kScales[rng.next_u64() % 4];
  const Vec3 ca = rng.unit_vector() * (10.0 * size * rng.uniform());
  const int slot = static_cast<int>(rng.next_u64() % 20);
  Triangle a = random_triangle(rng, ca, size);
  const auto near_a = [&](double lo, double hi) {
    return random_triangle(rng, ca + rng.unit_vector() * (size * rng.uniform(lo, hi)), size);
  };
  if (slot < 4) return {a, near_a(2.5, 6.0), 0};
  if (slot < 7) return {a, near_a(0.0, 0.8), 1};
  if (slot < 10) {
    // x = a convex combination of a's corners; b built around x the same way.
    const auto inside = [&](const Triangle& t) {
      const double u = rng.uniform(0.05, 1.0), v = rng.uniform(0.05, 1.0),
                   w = rng.uniform(0.05, 1.0);
      return (t.a * u + t.b * v + t.c * w) / (u + v + w);
    };
    const Vec3 x = inside(a);
    const Triangle b0 = random_triangle(rng, Vec3{0.0, 0.0, 0.0}, size);
    return {a, translated(b0, x - inside(b0)), 6};
  }
  if (slot < 17) {
    Triangle b;
    Oracle o;
    do {
      b = near_a(1.0, 2.5);
      o = oracle(a, b);
    } while (o.intersecting);
    const double lambda = std::pow(10.0, rng.uniform(-14.0, -2.0));
    const bool past = slot >= 14;
    const L3 d = o.pa - o.pb;
    const double f = past ? 1.0 + lambda : 1.0 - lambda;
    const Vec3 t{static_cast<double>(d.x), static_cast<double>(d.y), static_cast<double>(d.z)};
    return {translated(a, t * -f), b, past ? 3 : 2};
  }
  if (slot < 19) {
    // Coplanar: every corner in z = ca.z exactly.
    const auto flat = [&](Triangle t) {
      t.a.z = t.b.z = t.c.z = ca.z;
      return t;
    };
    const Vec3 off = rng.unit_vector() * (size * rng.uniform(0.0, 1.5));
    return {flat(a), flat(random_triangle(rng, ca + Vec3{off.x, off.y, 0.0}, size)), 4};
  }
  const Vec3 off = rng.unit_vector() * (size * rng.uniform(0.0, 1.0));
  return {a, translated(a, off), 5};
}

// Tolerances of the random comparison, all relative to L = the largest |coordinate| of the pair:
//  - kDist: the kernel takes differences of coordinates of size L (each rounded by eps L) and
//    chains a few dozen operations on them, each adding <= eps L; the distance is 1-Lipschitz in
//    the points, so with well-shaped random triangles the error stays a few eps L (the worst seen
//    is 4.6e-16 L = 2 eps L). 1e-14 L = 45 eps L leaves a margin of 20 and is still far below
//    what a wrong feature, a wrong clamp or a missed intersection costs (>= 1e-3 L typically).
//  - kTouch: the kernel's decision is exact, the oracle's is not: its separating margin carries
//    a long-double error ~1e-19 L. Within 1e-15 L of zero (1e4 x that) the oracle cannot be
//    trusted and either decision is admitted; the number of such pairs, and of disagreements
//    among them, is printed (no disagreement so far even there).
constexpr double kDist = 1e-14;
constexpr double kTouch = 1e-15;

struct Failures {
  int count = 0;
  std::string first;
  void add(const std::string& what, const RandomPair& p) {
    if (count++ == 0)
      first = what + " kind " + std::to_string(p.kind) + " a " + show(p.a) + " b " + show(p.b);
  }
};

TEST(ClosestPointsOracle, RandomPairsAgreeWithBruteForce) {
  Random rng(20240611);
  Failures fail;
  int intersecting = 0, zone = 0, zone_disagree = 0;
  int per_kind[7][2] = {};
  double worst = 0.0;
  for (int k = 0; k < 100000; ++k) {
    const RandomPair p = random_pair(rng);
    const double L = extent(p.a, p.b);
    const Oracle o = oracle(p.a, p.b);
    const ClosestPoints c = closest_points(p.a, p.b);
    const bool in_zone = std::fabs(static_cast<double>(o.margin)) <= kTouch * L;
    zone += in_zone;
    zone_disagree += in_zone && c.intersecting != o.intersecting;
    ++per_kind[p.kind][c.intersecting];
    if (c.intersecting != o.intersecting && !in_zone) fail.add("decision", p);
    if (c.intersecting) {
      ++intersecting;
      if (c.distance != 0.0 || !(c.on_a == c.on_b)) fail.add("intersecting output", p);
      if (off_triangle(c.on_a, p.a) > kDist * L || off_triangle(c.on_a, p.b) > kDist * L)
        fail.add("common point off a triangle", p);
    } else {
      const double err = std::fabs(c.distance - static_cast<double>(o.distance));
      worst = std::fmax(worst, err / L);
      if (err > kDist * L) fail.add("distance " + std::to_string(err / L), p);
      if (off_triangle(c.on_a, p.a) > kDist * L || off_triangle(c.on_b, p.b) > kDist * L)
        fail.add("closest point off its triangle", p);
      if (std::fabs(distance(c.on_a, c.on_b) - c.distance) > 4 * kEps * c.distance)
        fail.add("|on_a - on_b| != distance", p);
    }
  }
  EXPECT_EQ(fail.count, 0) << fail.first;
  std::printf("  %d of 1e5 intersecting (per kind apart/intersecting:", intersecting);
  for (int k = 0; k < 7; ++k) std::printf(" %d/%d", per_kind[k][0], per_kind[k][1]);
  std::printf(
      "), %d within round-off of touching (%d decided differently from the oracle),"
      " worst distance error %.1e L\n",
      zone, zone_disagree, worst);
  EXPECT_GT(intersecting, 20000);  // the mix really contains both outcomes
  EXPECT_LT(intersecting, 80000);
}

// closest_points(a, b) and (b, a) agree; so do all 36 corner orderings of the pair.
TEST(ClosestPointsOracle, SymmetryAndCornerPermutations) {
  Random rng(99);
  Failures fail;
  for (int k = 0; k < 5000; ++k) {
    const RandomPair p = random_pair(rng);
    const double L = extent(p.a, p.b);
    const ClosestPoints c = closest_points(p.a, p.b);
    const ClosestPoints r = closest_points(p.b, p.a);
    // The decision is exact, hence identical; distances within round-off.
    if (r.intersecting != c.intersecting) fail.add("swap decision", p);
    if (std::fabs(r.distance - c.distance) > kDist * L) fail.add("swap distance", p);
    // Swapped points: the closest pair of random separated triangles is unique, and its
    // position is conditioned by 1/sin(angle between the closest features), > 1e-2 here: 1e-12 L
    // is 100 x eps L / 1e-2 (the worst seen is 3.4e-16 L).
    if (!c.intersecting && p.kind <= 3 &&
        (distance(r.on_a, c.on_b) > 1e-12 * L || distance(r.on_b, c.on_a) > 1e-12 * L))
      fail.add("swap points", p);
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) {
        const ClosestPoints q = closest_points(permuted(p.a, i), permuted(p.b, j));
        if (q.intersecting != c.intersecting) fail.add("permutation decision", p);
        if (std::fabs(q.distance - c.distance) > kDist * L) fail.add("permutation distance", p);
      }
  }
  EXPECT_EQ(fail.count, 0) << fail.first;
}

// ---------------------------------------------------------------------------------------------
// Signed variant: separated pairs carry the unsigned answer and a unit normal; intersecting
// pairs carry the SAT depth, which must equal the brute-force minimum over the 11 axes, and
// translating a by (depth + tau) along the normal separates the pair while (depth - tau) does
// not. tau = 1e-9 L is far above the round-off of the depth (~1e-15 L) and of the translation
// (eps L), and far below the depths of generic random pairs.
// ---------------------------------------------------------------------------------------------
TEST(SignedClosestPoints, DepthNormalAndSeparation) {
  Random rng(4242);
  Failures fail;
  int checked = 0;
  for (int k = 0; k < 20000; ++k) {
    const RandomPair p = random_pair(rng);
    if (p.kind == 4 || p.kind == 5) continue;  // coplanar, parallel: no generic depth
    const double L = extent(p.a, p.b);
    const SignedClosestPoints sc = signed_closest_points(p.a, p.b);
    const ClosestPoints c = closest_points(p.a, p.b);
    if (sc.intersecting != c.intersecting) fail.add("decision differs from closest_points", p);
    if (std::fabs(norm(sc.normal) - 1.0) > 1e-14) fail.add("normal not unit", p);
    if (!sc.intersecting) {
      if (sc.distance != c.distance) fail.add("signed distance", p);
      if (distance(sc.normal * sc.distance, c.on_a - c.on_b) > 4 * kEps * L)
        fail.add("normal != (on_a - on_b) / distance", p);
      continue;
    }
    const double depth = -sc.distance;
    const Oracle o = oracle(p.a, p.b);
    if (std::fabs(depth - static_cast<double>(o.depth)) > kDist * L) fail.add("depth", p);
    const double tau = 1e-9 * L;
    if (depth <= 2 * tau) continue;
    ++checked;
    if (closest_points(translated(p.a, sc.normal * (depth + tau)), p.b).intersecting)
      fail.add("depth + tau still intersecting", p);
    if (!closest_points(translated(p.a, sc.normal * (depth - tau)), p.b).intersecting)
      fail.add("depth - tau separated", p);
  }
  EXPECT_EQ(fail.count, 0) << fail.first;
  EXPECT_GT(checked, 3000);
}

TEST(SignedClosestPoints, HandCases) {
  // Vertex 0.2 under the face: depth 0.2 along +z (push a up), or less along an edge axis.
  const Triangle a{{0.3, 0.3, -0.2}, {0.2, 0.2, 1.0}, {0.45, 0.2, 1.0}};
  const SignedClosestPoints s = signed_closest_points(a, kFace);
  EXPECT_TRUE(s.intersecting);
  EXPECT_NEAR(s.distance, -0.2, 1e-15);
  EXPECT_NEAR(s.normal.z, 1.0, 1e-15);
  // Separated: the unsigned answer, normal from b towards a.
  const Triangle up = translated(kFace, {0.0, 0.0, 0.25});
  const SignedClosestPoints t = signed_closest_points(up, kFace);
  EXPECT_FALSE(t.intersecting);
  EXPECT_NEAR(t.distance, 0.25, 1e-15);
  EXPECT_NEAR(t.normal.z, 1.0, 1e-15);
  // Coplanar overlap (the hexagram): depth 0 along the common normal.
  const double h = 0.8660254037844386;
  const Triangle star_up{{0.0, 1.0, 0.0}, {-h, -0.5, 0.0}, {h, -0.5, 0.0}};
  const Triangle star_down{{0.0, -1.0, 0.0}, {h, 0.5, 0.0}, {-h, 0.5, 0.0}};
  const SignedClosestPoints w = signed_closest_points(star_up, star_down);
  EXPECT_TRUE(w.intersecting);
  EXPECT_EQ(w.distance, 0.0);
  EXPECT_NEAR(std::fabs(w.normal.z), 1.0, 1e-15);
  // Degenerate: two coincident points have no axis at all; still a unit normal, no NaN.
  const Vec3 q{1.0, 2.0, 3.0};
  const SignedClosestPoints u = signed_closest_points({q, q, q}, {q, q, q});
  EXPECT_TRUE(u.intersecting);
  EXPECT_EQ(u.distance, 0.0);
  EXPECT_NEAR(norm(u.normal), 1.0, 1e-15);
}

}  // namespace
}  // namespace tridem
