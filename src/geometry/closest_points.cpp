// Exact closest points between triangles (SPEC §2), the ground truth of the contact detection.
//
// Triangle-triangle = an exact intersection test, then the 15-feature minimum:
//  - the triangles are closed sets; they share a point iff an edge of one meets the other
//    (the intersection of two triangles, if not empty, is a convex set whose extreme points lie
//    on edges; a degenerate triangle is the union of its edges). Each segment-triangle test is
//    decided with exact orientation signs (exact_predicates.hpp), so touching in floating point
//    is intersecting and a gap of 1e-300 is not: the decision has no tolerance at all;
//  - separated triangles have their closest pair among 9 edge-edge pairs (Ericson, Real-Time
//    Collision Detection, §5.1.9) and 6 vertex-face pairs (§5.1.5, face region only: a vertex
//    whose nearest face point lies on an edge is already an edge-edge candidate). Every candidate
//    is a pair of points on the triangles, so the minimum can only err by round-off.
// Degenerate triangles need no special distance code: a needle or a point is the union of its
// (possibly zero-length) edges, which the segment kernel handles; their face candidates are
// dropped when the normal is not a trustworthy direction (kSin2Min).
#include "tridem/geometry/closest_points.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "exact_predicates.hpp"

namespace tridem {
namespace {

using detail::Orientation;

// A cross product u x v of floating-point vectors carries an absolute error ~eps |u||v| per
// component, i.e. a relative direction error ~eps / sin(angle). Below sin^2 = 1e-16 (angle 1e-8)
// that error exceeds 1e-8 and the direction is noise; there the thin triangle (or the nearly
// parallel edge pair) is at most ~1e-8 x its size away from its edges, which the edge-edge
// candidates cover. 1e-16 balances the two errors (both ~sqrt(eps)); it is scale-free.
constexpr double kSin2Min = 1e-16;

// Clamp to [0, 1]; NaN (only from a subnormal length's infinite reciprocal) maps to 0. Written
// as the max/min patterns the compiler turns into branch-free maxsd/minsd.
inline double clamp01(double x) {
  const double y = x > 0.0 ? x : 0.0;
  return y < 1.0 ? y : 1.0;
}

// 1/x for a squared length, 0 for a zero-length segment (whose parameter is then 0).
inline double safe_inverse(double x) { return x > 0.0 ? 1.0 / x : 0.0; }

// |v| without underflow: squared lengths below ~1e-290 lose digits (and gaps below 1e-154
// square to 0), so tiny vectors take the scaled hypot. Branch taken only for such gaps.
inline double robust_norm(const Vec3& v) {
  const double n2 = norm2(v);
  if (n2 > 0x1p-960) return std::sqrt(n2);
  return std::hypot(v.x, v.y, v.z);
}

// Segment parameters of the closest points of p0 + s d1 and q0 + t d2 (s, t in [0, 1]), given
// inv_a = 1/|d1|^2 and inv_e = 1/|d2|^2 (0 for a zero-length segment).
//
// Ericson §5.1.9 (ClosestPtSegmentSegment): s of the closest points of the two lines, clamped;
// t of the point of the second segment closest to P(s), clamped; s re-projected from Q(t). Two
// departures, both for robustness:
//  - the determinant a e - b^2 and the numerator b f - c e are evaluated through Lagrange's
//    identity as |d1 x d2|^2 and (d1 x d2).(d2 x r): relative error eps / sin(angle) instead of
//    eps / sin^2(angle), which keeps nearly parallel edges accurate;
//  - the re-projection of s is unconditional (Ericson does it only when t was clamped): a
//    projection never increases the distance, so the result is still optimal, and the kernel
//    has no data-dependent branch. Exactly parallel segments take s = 0 first, then the two
//    projections land on a closest pair of the overlap.
// Zero-length segments are detected by exact zeros, not an absolute epsilon: the kernel is
// scale-free, and a tiny non-zero length is harmless because every parameter is clamped.
struct SegmentParameters {
  double s, t;
};
inline SegmentParameters segment_parameters(const Vec3& p0, const Vec3& d1, double inv_a,
                                            const Vec3& q0, const Vec3& d2, double inv_e) {
  const Vec3 r = p0 - q0;
  const double b = dot(d1, d2), c = dot(d1, r), f = dot(d2, r);
  const Vec3 n = cross(d1, d2);
  const double denom = norm2(n);
  const double s_line = denom > 0.0 ? dot(n, cross(d2, r)) / denom : 0.0;
  const double t = clamp01((b * clamp01(s_line) + f) * inv_e);
  const double s = clamp01((b * t - c) * inv_a);
  return {s, t};
}

inline SegmentClosestPoints segment_segment(const Vec3& p0, const Vec3& d1, double inv_a,
                                            const Vec3& q0, const Vec3& d2, double inv_e) {
  const SegmentParameters st = segment_parameters(p0, d1, inv_a, q0, d2, inv_e);
  const Vec3 on_p = p0 + d1 * st.s;
  const Vec3 on_q = q0 + d2 * st.t;
  return {norm2(on_p - on_q), st.s, st.t, on_p, on_q};
}

inline Vec3 closest_on_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double l2 = norm2(ab);
  const double t = l2 > 0.0 ? clamp01(dot(p - a, ab) / l2) : 0.0;
  return a + ab * t;
}

// The closest point to p on the segment [a, b], as a symmetric function of its ends: from the
// midpoint m along the half-edge h, s = (p − m)·h / h·h clamped to [−1, 1]. Swapping a and b
// negates h and s exactly and leaves m (a commutative sum) alone, so both triangles that share
// an edge give the same point bit for bit, whatever their corner orders.
inline Vec3 closest_on_edge(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 m = 0.5 * (a + b), h = 0.5 * (b - a);
  const double h2 = norm2(h);
  if (!(h2 > 0.0)) return m;
  const double s = std::clamp(dot(p - m, h) / h2, -1.0, 1.0);
  return m + h * s;
}

// A degenerate (or sliver) triangle is its three edges, to within its width.
Vec3 closest_on_edges(const Vec3& p, const Triangle& t) {
  const Vec3 c0 = closest_on_segment(p, t.a, t.b);
  const Vec3 c1 = closest_on_segment(p, t.b, t.c);
  const Vec3 c2 = closest_on_segment(p, t.c, t.a);
  const double d0 = norm2(p - c0), d1 = norm2(p - c1), d2 = norm2(p - c2);
  if (d0 <= d1 && d0 <= d2) return c0;
  return d1 <= d2 ? c1 : c2;
}

// Per-triangle data shared by the intersection test, the 15 features and the SAT depth.
struct Prep {
  Vec3 v[3];         // corners
  Vec3 e[3];         // edges e[i] = v[i+1] - v[i]
  double e2[3];      // |e[i]|^2
  double inv_e2[3];  // 1 / |e[i]|^2, 0 for a zero-length edge
  Vec3 n;            // (v1 - v0) x (v2 - v0), evaluated as the orientation filter expects
  Vec3 nperm;        // permanents of the three 2x2 minors of n (filter error bounds)
  Vec3 g[3];         // n x e[i]: in-plane inward edge normals (vertex-face inside test)
  double inv_n2;     // 1 / |n|^2 when face_ok
  bool face_ok;      // normal trustworthy as a direction (sin^2 > kSin2Min)
  bool degenerate;   // corners exactly collinear (decided by exact predicates)
  int axis;          // coordinate dropped by the 2D (coplanar) tests: projection is injective
  int axis_sign;     // orientation of the projected triangle
};

struct Point2 {
  double x, y;
};

// Drop coordinate k, keeping a cyclic order so that orient2d of the projection equals n[k].
inline Point2 project(const Vec3& p, int k) {
  if (k == 0) return {p.y, p.z};
  if (k == 1) return {p.z, p.x};
  return {p.x, p.y};
}

inline Orientation orient2d(const Point2& a, const Point2& b, const Point2& c) {
  return detail::orient2d(a.x, a.y, b.x, b.y, c.x, c.y);
}

void prepare(const Triangle& t, Prep& p) {
  p.v[0] = t.a;
  p.v[1] = t.b;
  p.v[2] = t.c;
  p.e[0] = t.b - t.a;
  p.e[1] = t.c - t.b;
  p.e[2] = t.a - t.c;
  for (int i = 0; i < 3; ++i) {
    p.e2[i] = norm2(p.e[i]);
    p.inv_e2[i] = safe_inverse(p.e2[i]);
  }
  const Vec3 u = p.e[0];
  const Vec3 w = t.c - t.a;  // == -e[2] exactly (IEEE subtraction is antisymmetric)
  const double uyvz = u.y * w.z, uzvy = u.z * w.y;
  const double uzvx = u.z * w.x, uxvz = u.x * w.z;
  const double uxvy = u.x * w.y, uyvx = u.y * w.x;
  p.n = {uyvz - uzvy, uzvx - uxvz, uxvy - uyvx};
  p.nperm = {std::fabs(uyvz) + std::fabs(uzvy), std::fabs(uzvx) + std::fabs(uxvz),
             std::fabs(uxvy) + std::fabs(uyvx)};
  for (int i = 0; i < 3; ++i) p.g[i] = cross(p.n, p.e[i]);

  // Projection axis: the largest normal component whose sign the 2D filter certifies (then the
  // projected triangle is non-degenerate); otherwise ask the exact predicate per axis. No axis
  // at all means the corners are exactly collinear.
  p.axis = -1;
  p.axis_sign = 0;
  double best = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double nk = std::fabs(p.n[k]);
    if (nk > detail::kOrient2dBound * p.nperm[k] && nk > best) {
      best = nk;
      p.axis = k;
    }
  }
  if (p.axis >= 0) {
    p.axis_sign = p.n[p.axis] > 0.0 ? 1 : -1;
  } else {
    for (int k = 0; k < 3 && p.axis < 0; ++k) {
      const int s = orient2d(project(t.a, k), project(t.b, k), project(t.c, k)).sign;
      if (s != 0) {
        p.axis = k;
        p.axis_sign = s;
      }
    }
  }
  p.degenerate = p.axis < 0;
  const double n2 = norm2(p.n);
  p.face_ok = !p.degenerate && n2 > kSin2Min * p.e2[0] * p.e2[2];
  p.inv_n2 = p.face_ok ? 1.0 / n2 : 0.0;
}

// Exact side of p w.r.t. the plane of t (t not degenerate); value = (p - v0) . n in floating
// point. Same evaluation order as detail::orient3d, so o3derrboundA applies.
inline Orientation plane_side(const Prep& t, const Vec3& p) {
  const double dx = p.x - t.v[0].x, dy = p.y - t.v[0].y, dz = p.z - t.v[0].z;
  const double det = (dx * t.n.x + dy * t.n.y) + dz * t.n.z;
  const double perm =
      (std::fabs(dx) * t.nperm.x + std::fabs(dy) * t.nperm.y) + std::fabs(dz) * t.nperm.z;
  const double bound = detail::kOrient3dBound * perm;
  if (det > bound) return {det, 1};
  if (-det > bound) return {det, -1};
  return {det, detail::orient3d_exact(t.v[0], t.v[1], t.v[2], p)};
}

inline bool in_box(const Point2& a, const Point2& b, const Point2& x) {
  return std::fmin(a.x, b.x) <= x.x && x.x <= std::fmax(a.x, b.x) && std::fmin(a.y, b.y) <= x.y &&
         x.y <= std::fmax(a.y, b.y);
}

// Closed 2D segments [p, q] and [r, s] (CLRS §33.1, SEGMENTS-INTERSECT, with exact orientation
// signs, so collinear and zero-length cases are exact). The 3D points p3.. are the originals of
// the projections; common receives a shared point.
bool segments_intersect_2d(const Point2& p, const Point2& q, const Point2& r, const Point2& s,
                           const Vec3& p3, const Vec3& q3, const Vec3& r3, const Vec3& s3,
                           Vec3& common) {
  const Orientation d1 = orient2d(r, s, p), d2 = orient2d(r, s, q);
  const Orientation d3 = orient2d(p, q, r), d4 = orient2d(p, q, s);
  if (d1.sign * d2.sign < 0 && d3.sign * d4.sign < 0) {
    // Proper crossing: the orientation w.r.t. rs is affine along pq.
    const double den = d1.value - d2.value;
    common = p3 + (q3 - p3) * clamp01(den != 0.0 ? d1.value / den : 0.5);
    return true;
  }
  if (d3.sign == 0 && in_box(p, q, r)) {
    common = r3;
    return true;
  }
  if (d4.sign == 0 && in_box(p, q, s)) {
    common = s3;
    return true;
  }
  if (d1.sign == 0 && in_box(r, s, p)) {
    common = p3;
    return true;
  }
  if (d2.sign == 0 && in_box(r, s, q)) {
    common = q3;
    return true;
  }
  return false;
}

// Segment [p, q] lying exactly in the plane of non-degenerate t: a 2D test in the projection
// dropping t.axis, injective on the plane, hence exact. The segment meets the closed triangle iff
// an endpoint is inside or it meets an edge.
bool coplanar_segment_hits_triangle(const Vec3& p, const Vec3& q, const Prep& t, Vec3& common) {
  const int k = t.axis;
  const Point2 pp = project(p, k), qq = project(q, k);
  const Point2 tt[3] = {project(t.v[0], k), project(t.v[1], k), project(t.v[2], k)};
  const auto inside = [&](const Point2& x) {
    for (int i = 0; i < 3; ++i)
      if (orient2d(tt[i], tt[(i + 1) % 3], x).sign * t.axis_sign < 0) return false;
    return true;
  };
  if (inside(pp)) {
    common = p;
    return true;
  }
  if (inside(qq)) {
    common = q;
    return true;
  }
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    if (segments_intersect_2d(pp, qq, tt[i], tt[j], p, q, t.v[i], t.v[j], common)) return true;
  }
  return false;
}

// Segment [p, q] against non-degenerate t, given the exact sides of p and q w.r.t. t's plane.
bool segment_hits_triangle(const Vec3& p, const Vec3& q, const Orientation& op,
                           const Orientation& oq, const Prep& t, Vec3& common) {
  if (op.sign == oq.sign && op.sign != 0) return false;
  if (op.sign == 0 && oq.sign == 0) return coplanar_segment_hits_triangle(p, q, t, common);
  // Exactly one point of the segment lies in the plane; it is in t iff the line pq passes the
  // three edges on the same side: signs of the triple products (Ericson §5.3.4), zeros allowed
  // (the line through an edge or a corner touches the closed triangle).
  const int s0 = detail::orient3d(p, q, t.v[0], t.v[1]).sign;
  const int s1 = detail::orient3d(p, q, t.v[1], t.v[2]).sign;
  const int s2 = detail::orient3d(p, q, t.v[2], t.v[0]).sign;
  if ((s0 < 0 || s1 < 0 || s2 < 0) && (s0 > 0 || s1 > 0 || s2 > 0)) return false;
  if (op.sign == 0) {
    common = p;
  } else if (oq.sign == 0) {
    common = q;
  } else {
    const double den = op.value - oq.value;
    common = p + (q - p) * clamp01(den != 0.0 ? op.value / den : 0.5);
  }
  return true;
}

// Both triangles degenerate: segments meet iff coplanar and every coordinate projection meets
// (necessary; sufficient because at least one projection is injective on their common plane or
// line).
bool segments_intersect_3d(const Vec3& p, const Vec3& q, const Vec3& r, const Vec3& s,
                           Vec3& common) {
  if (detail::orient3d(p, q, r, s).sign != 0) return false;
  for (int k = 0; k < 3; ++k) {
    Vec3 unused;
    if (!segments_intersect_2d(project(p, k), project(q, k), project(r, k), project(s, k), p, q, r,
                               s, unused))
      return false;
  }
  const SegmentClosestPoints c =
      segment_segment(p, q - p, safe_inverse(norm2(q - p)), r, s - r, safe_inverse(norm2(s - r)));
  common = 0.5 * (c.on_p + c.on_q);
  return true;
}

// sa[i]: side of A's corner i w.r.t. B's plane (when B is not degenerate), sb likewise.
bool triangles_intersect(const Prep& A, const Prep& B, const Orientation* sa, const Orientation* sb,
                         Vec3& common) {
  // Möller 1997 early rejection: all corners of one strictly on one side of the other's plane.
  if (!B.degenerate && sa[0].sign == sa[1].sign && sa[1].sign == sa[2].sign && sa[0].sign != 0)
    return false;
  if (!A.degenerate && sb[0].sign == sb[1].sign && sb[1].sign == sb[2].sign && sb[0].sign != 0)
    return false;
  if (!B.degenerate)
    for (int i = 0; i < 3; ++i) {
      const int j = (i + 1) % 3;
      if (segment_hits_triangle(A.v[i], A.v[j], sa[i], sa[j], B, common)) return true;
    }
  if (!A.degenerate)
    for (int i = 0; i < 3; ++i) {
      const int j = (i + 1) % 3;
      if (segment_hits_triangle(B.v[i], B.v[j], sb[i], sb[j], A, common)) return true;
    }
  if (A.degenerate && B.degenerate)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (segments_intersect_3d(A.v[i], A.v[(i + 1) % 3], B.v[j], B.v[(j + 1) % 3], common))
          return true;
  return false;
}

// Vertex p over the interior of face t (Ericson §5.1.5, face region): on the inner side of the
// three edge planes through n, i.e. the smallest of the three edge tests is >= 0 (a min, not
// three branches).
inline bool over_face(const Prep& t, const Vec3& p) {
  const double d0 = dot(t.g[0], p - t.v[0]), d1 = dot(t.g[1], p - t.v[1]),
               d2 = dot(t.g[2], p - t.v[2]);
  const double m = d0 < d1 ? d0 : d1;
  return (m < d2 ? m : d2) >= 0.0;
}

// The 15-feature minimum for separated triangles: all squared distances first, then the
// argmin, then the points of the winner only (branch-light, the shape a vectorised version
// keeps). Ties go to the first candidate, vertex-face before edge-edge.
ClosestPoints feature_minimum(const Prep& A, const Prep& B, const Orientation* sa,
                              const Orientation* sb) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double d2[15];
  for (int i = 0; i < 3; ++i) {
    // Height h = value / |n|, so h^2 = value^2 / |n|^2.
    d2[i] = B.face_ok && over_face(B, A.v[i]) ? sa[i].value * sa[i].value * B.inv_n2 : kInf;
    d2[3 + i] = A.face_ok && over_face(A, B.v[i]) ? sb[i].value * sb[i].value * A.inv_n2 : kInf;
  }
  SegmentParameters st[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const int k = 3 * i + j;
      st[k] = segment_parameters(A.v[i], A.e[i], A.inv_e2[i], B.v[j], B.e[j], B.inv_e2[j]);
      d2[6 + k] = norm2((A.v[i] + A.e[i] * st[k].s) - (B.v[j] + B.e[j] * st[k].t));
    }
  int best = 0;
  for (int k = 1; k < 15; ++k) best = d2[k] < d2[best] ? k : best;

  Vec3 pa, pb;
  if (best < 3) {
    pa = A.v[best];
    pb = pa - B.n * (sa[best].value * B.inv_n2);
  } else if (best < 6) {
    pb = B.v[best - 3];
    pa = pb - A.n * (sb[best - 3].value * A.inv_n2);
  } else {
    const int i = (best - 6) / 3, j = (best - 6) % 3;
    pa = A.v[i] + A.e[i] * st[best - 6].s;
    pb = B.v[j] + B.e[j] * st[best - 6].t;
  }
  return {robust_norm(pa - pb), pa, pb, false};
}

struct Prepared {
  Prep A, B;
  Orientation sa[3], sb[3];
  Vec3 common;
  bool intersecting;
};

void prepare_pair(const Triangle& a, const Triangle& b, Prepared& p) {
  prepare(a, p.A);
  prepare(b, p.B);
  for (int i = 0; i < 3; ++i) {
    p.sa[i] = p.B.degenerate ? Orientation{0.0, 0} : plane_side(p.B, p.A.v[i]);
    p.sb[i] = p.A.degenerate ? Orientation{0.0, 0} : plane_side(p.A, p.B.v[i]);
  }
  p.intersecting = triangles_intersect(p.A, p.B, p.sa, p.sb, p.common);
}

// Minimum translation of A over the separating-axis candidates: the 2 face normals and the 9
// edge x edge directions (the facet normals of the Minkowski difference of two triangles, so
// for intersecting ones the minimum is the penetration depth). depth = the smallest distance
// A must move along +normal for the projections on that axis to just touch; depth < 0 means
// the projections are already apart by -depth on that axis.
struct AxisTranslation {
  double depth;
  Vec3 normal;
  bool found;
};

AxisTranslation minimum_translation(const Prep& A, const Prep& B) {
  // Projections relative to A's first corner: no cancellation against far-away coordinates.
  const Vec3 o = A.v[0];
  const Vec3 ar[3] = {Vec3{0.0, 0.0, 0.0}, A.v[1] - o, A.v[2] - o};
  const Vec3 br[3] = {B.v[0] - o, B.v[1] - o, B.v[2] - o};
  AxisTranslation r{std::numeric_limits<double>::infinity(), Vec3{0.0, 0.0, 0.0}, false};
  const auto test = [&](const Vec3& m) {
    const double len = norm(m);
    const double a0 = dot(m, ar[0]), a1 = dot(m, ar[1]), a2 = dot(m, ar[2]);
    const double b0 = dot(m, br[0]), b1 = dot(m, br[1]), b2 = dot(m, br[2]);
    const double amin = std::fmin(a0, std::fmin(a1, a2)), amax = std::fmax(a0, std::fmax(a1, a2));
    const double bmin = std::fmin(b0, std::fmin(b1, b2)), bmax = std::fmax(b0, std::fmax(b1, b2));
    const double up = (bmax - amin) / len;    // move A along +m until its min meets B's max
    const double down = (amax - bmin) / len;  // or along -m
    if (up < r.depth) r = {up, m / len, true};
    if (down < r.depth) r = {down, -m / len, true};
  };
  if (A.face_ok) test(A.n);
  if (B.face_ok) test(B.n);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const Vec3 m = cross(A.e[i], B.e[j]);
      // Nearly parallel edges: the direction is noise (kSin2Min) and the Minkowski facet they
      // span is a sliver whose neighbours give the depth.
      if (norm2(m) > kSin2Min * A.e2[i] * B.e2[j]) test(m);
    }
  return r;
}

// Deterministic unit direction from b towards a when no better one exists.
Vec3 fallback_normal(const Prep& A, const Prep& B) {
  const AxisTranslation t = minimum_translation(A, B);
  if (t.found) return t.normal;
  const Vec3 d = (A.v[0] + A.v[1] + A.v[2]) - (B.v[0] + B.v[1] + B.v[2]);
  const double len = robust_norm(d);
  if (len > 0.0 && std::isfinite(len)) return d / len;
  return {0.0, 0.0, 1.0};
}

}  // namespace

Vec3 closest_point_on_triangle(const Vec3& p, const Triangle& triangle) {
  // On the canonical corner order, so that the mirror image of the query gives the mirror image
  // of the answer bit for bit (SPEC §5: a symmetric hopper stays symmetric); points on an edge
  // are computed from the edge alone (closest_on_edge), so the two triangles sharing it agree.
  bool reversed = false;
  return closest_point_on_canonical_triangle(p, mirror_canonical(triangle, reversed));
}

Vec3 closest_point_on_canonical_triangle(const Vec3& p, const Triangle& t) {
  const Vec3 ab = t.b - t.a, ac = t.c - t.a, ap = p - t.a;
  const Vec3 n = cross(ab, ac);
  const double n2 = norm2(n);
  // Needles, points and slivers: Ericson's region tests divide by zero or by noise there.
  if (!(n2 > kSin2Min * norm2(ab) * norm2(ac))) return closest_on_edges(p, t);

  // Ericson §5.1.5 (ClosestPtPointTriangle): Voronoi regions of the corners, then the edges.
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0.0 && d2 <= 0.0) return t.a;
  const Vec3 bp = p - t.b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0.0 && d4 <= d3) return t.b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return closest_on_edge(p, t.a, t.b);
  const Vec3 cp = p - t.c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0.0 && d5 <= d6) return t.c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return closest_on_edge(p, t.a, t.c);
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) return closest_on_edge(p, t.b, t.c);
  // Face region. Ericson's barycentrics va, vb, vc cancel (products of size |ab|^2 |ap|^2 summing
  // to |n|^2), so project along the normal instead: error eps |ap| rather than eps |ap|^2 / |ab|.
  return p - n * (dot(n, ap) / n2);
}

SegmentClosestPoints closest_points_segments(const Vec3& p0, const Vec3& p1, const Vec3& q0,
                                             const Vec3& q1) {
  const Vec3 d1 = p1 - p0, d2 = q1 - q0;
  return segment_segment(p0, d1, safe_inverse(norm2(d1)), q0, d2, safe_inverse(norm2(d2)));
}

ClosestPoints closest_points(const Triangle& a, const Triangle& b) {
  Prepared p;
  prepare_pair(a, b, p);
  if (p.intersecting) return {0.0, p.common, p.common, true};
  return feature_minimum(p.A, p.B, p.sa, p.sb);
}

SignedClosestPoints signed_closest_points(const Triangle& a, const Triangle& b) {
  Prepared p;
  prepare_pair(a, b, p);
  if (!p.intersecting) {
    const ClosestPoints c = feature_minimum(p.A, p.B, p.sa, p.sb);
    Vec3 normal = c.distance > 0.0 ? (c.on_a - c.on_b) / c.distance : Vec3{0.0, 0.0, 0.0};
    // A gap below round-off can leave on_a == on_b although the exact test found no contact.
    if (!(c.distance > 0.0) || !is_finite(normal)) normal = fallback_normal(p.A, p.B);
    return {c.distance, normal, c.on_a, c.on_b, false};
  }
  const AxisTranslation t = minimum_translation(p.A, p.B);
  // Touching pairs can show a round-off-sized negative overlap: the depth is never below 0.
  const double depth = t.found && t.depth > 0.0 ? t.depth : 0.0;
  const Vec3 normal = t.found ? t.normal : fallback_normal(p.A, p.B);
  return {depth > 0.0 ? -depth : 0.0, normal, p.common, p.common, true};
}

}  // namespace tridem
