// Exact orientation predicates for the triangle-triangle intersection test (private to the
// geometry layer). The sign of a 2x2 or 3x3 orientation determinant of double inputs is decided
// exactly, so "intersecting" never depends on a tolerance:
//  - a floating-point filter answers almost every call: Shewchuk 1997, "Adaptive precision
//    floating-point arithmetic and fast robust geometric predicates", error bounds ccwerrboundA
//    = (3 + 16 eps) eps and o3derrboundA = (7 + 56 eps) eps times the permanent (the same
//    determinant with absolute values), for exactly the evaluation order used below;
//  - the rest are evaluated exactly with floating-point expansions (same paper, §2: Two-Sum,
//    Two-Product, GROW-EXPANSION and SCALE-EXPANSION with zero elimination); the sign of a
//    zero-eliminated non-overlapping expansion is the sign of its last (largest) component.
// Exactness needs round-to-nearest; no fused multiply-add contraction, which Shewchuk's filter
// bounds and Dekker's split do not allow for (-ffp-contract=off is a global flag of the
// project; with hardware FMA, Two-Product uses std::fma); and no underflow in the exact path:
// coordinate differences above ~1e-100 (the filter, which decides all but near-degenerate
// cases, only needs the determinant itself not to underflow).
#pragma once

#include <cmath>

#include "tridem/math/vec3.hpp"

namespace tridem::detail {

inline constexpr double kEpsilon = 0x1p-53;  // half an ulp of 1: Shewchuk's epsilon
inline constexpr double kOrient2dBound = (3.0 + 16.0 * kEpsilon) * kEpsilon;
inline constexpr double kOrient3dBound = (7.0 + 56.0 * kEpsilon) * kEpsilon;

// Error-free transformations (Shewchuk 1997, Theorems 6, 7 and 18 with Dekker's split).
inline void two_sum(double a, double b, double& x, double& y) {
  x = a + b;
  const double bv = x - a;
  const double av = x - bv;
  y = (a - av) + (b - bv);
}
inline void two_diff(double a, double b, double& x, double& y) {
  x = a - b;
  const double bv = a - x;
  const double av = x + bv;
  y = (a - av) + (bv - b);
}
inline void split(double a, double& hi, double& lo) {
  const double c = 134217729.0 * a;  // 2^27 + 1
  const double abig = c - a;
  hi = c - abig;
  lo = a - hi;
}
inline void two_product(double a, double b, double& x, double& y) {
  x = a * b;
#ifdef FP_FAST_FMA
  // Hardware FMA: the error term in one exact operation, immune to contraction.
  y = std::fma(a, b, -x);
#else
  double ahi, alo, bhi, blo;
  split(a, ahi, alo);
  split(b, bhi, blo);
  const double err1 = x - ahi * bhi;
  const double err2 = err1 - alo * bhi;
  const double err3 = err2 - ahi * blo;
  y = alo * blo - err3;
#endif
}

// A non-overlapping expansion of at most N components, increasing magnitude, zeros eliminated.
template <int N>
struct Expansion {
  double c[N];
  int n = 0;
};

// h = e + b (GROW-EXPANSION, Shewchuk Theorem 10). Safe in place (h == e): component i is read
// before any write at index <= i. h needs elen + 1 slots.
inline int grow_expansion(int elen, const double* e, double b, double* h) {
  double q = b;
  int hn = 0;
  for (int i = 0; i < elen; ++i) {
    double qn, hh;
    two_sum(q, e[i], qn, hh);
    q = qn;
    if (hh != 0.0) h[hn++] = hh;
  }
  if (q != 0.0 || hn == 0) h[hn++] = q;
  return hn;
}

// h = b * e (SCALE-EXPANSION, Shewchuk Theorem 19). h needs 2 elen slots, must not alias e.
// Two-Sum replaces the paper's Fast-Two-Sum: same result, no magnitude precondition to trust.
inline int scale_expansion(int elen, const double* e, double b, double* h) {
  double q, hh;
  two_product(e[0], b, q, hh);
  int hn = 0;
  if (hh != 0.0) h[hn++] = hh;
  for (int i = 1; i < elen; ++i) {
    double p1, p0, sum;
    two_product(e[i], b, p1, p0);
    two_sum(q, p0, sum, hh);
    if (hh != 0.0) h[hn++] = hh;
    two_sum(p1, sum, q, hh);
    if (hh != 0.0) h[hn++] = hh;
  }
  if (q != 0.0 || hn == 0) h[hn++] = q;
  return hn;
}

template <int N, int M>
Expansion<N + M> operator+(const Expansion<N>& e, const Expansion<M>& f) {
  Expansion<N + M> h;
  for (int i = 0; i < e.n; ++i) h.c[i] = e.c[i];
  h.n = e.n;
  // EXPANSION-SUM as repeated in-place growth (Shewchuk Theorem 12).
  for (int i = 0; i < f.n; ++i) h.n = grow_expansion(h.n, h.c, f.c[i], h.c);
  return h;
}

template <int N>
Expansion<N> operator-(const Expansion<N>& e) {
  Expansion<N> h = e;
  for (int i = 0; i < h.n; ++i) h.c[i] = -h.c[i];
  return h;
}

template <int N, int M>
Expansion<N + M> operator-(const Expansion<N>& e, const Expansion<M>& f) {
  return e + (-f);
}

template <int N, int M>
Expansion<2 * N * M> operator*(const Expansion<N>& e, const Expansion<M>& f) {
  Expansion<2 * N * M> h;  // h.n == 0: the first growth stores the first component
  for (int j = 0; j < f.n; ++j) {
    double t[2 * N];
    const int tn = scale_expansion(e.n, e.c, f.c[j], t);
    for (int i = 0; i < tn; ++i) h.n = grow_expansion(h.n, h.c, t[i], h.c);
  }
  return h;
}

// a - b exactly, as an expansion of one or two components.
inline Expansion<2> exact_diff(double a, double b) {
  Expansion<2> h;
  double x, y;
  two_diff(a, b, x, y);
  h.n = 0;
  if (y != 0.0) h.c[h.n++] = y;
  h.c[h.n++] = x;
  return h;
}

template <int N>
int sign(const Expansion<N>& e) {
  const double top = e.c[e.n - 1];
  return (top > 0.0) - (top < 0.0);
}

// Sign of (b - a) x (c - a) in the plane, evaluated exactly.
inline int orient2d_exact(double ax, double ay, double bx, double by, double cx, double cy) {
  const auto ux = exact_diff(bx, ax), uy = exact_diff(by, ay);
  const auto vx = exact_diff(cx, ax), vy = exact_diff(cy, ay);
  return sign(ux * vy - uy * vx);
}

// Sign of (d - a) . ((b - a) x (c - a)), evaluated exactly: > 0 when d lies on the side the
// right-handed normal of (a, b, c) points to.
inline int orient3d_exact(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  const auto ux = exact_diff(b.x, a.x), uy = exact_diff(b.y, a.y), uz = exact_diff(b.z, a.z);
  const auto vx = exact_diff(c.x, a.x), vy = exact_diff(c.y, a.y), vz = exact_diff(c.z, a.z);
  const auto wx = exact_diff(d.x, a.x), wy = exact_diff(d.y, a.y), wz = exact_diff(d.z, a.z);
  const auto det = wx * (uy * vz - uz * vy) + wy * (uz * vx - ux * vz) + wz * (ux * vy - uy * vx);
  return sign(det);
}

// A floating-point determinant with its exact sign.
struct Orientation {
  double value;  // the floating-point evaluation (its sign may be wrong, `sign` is not)
  int sign;      // exact sign: -1, 0 or +1
};

inline Orientation orient2d(double ax, double ay, double bx, double by, double cx, double cy) {
  const double ux = bx - ax, uy = by - ay, vx = cx - ax, vy = cy - ay;
  const double left = ux * vy, right = uy * vx;
  const double det = left - right;
  const double bound = kOrient2dBound * (std::fabs(left) + std::fabs(right));
  if (det > bound) return {det, 1};
  if (-det > bound) return {det, -1};
  return {det, orient2d_exact(ax, ay, bx, by, cx, cy)};
}

// Same evaluation order as Shewchuk's orient3d (one point as the origin, three 2x2 minors), so
// o3derrboundA applies.
inline Orientation orient3d(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  const Vec3 u = b - a, v = c - a, w = d - a;
  const double uyvz = u.y * v.z, uzvy = u.z * v.y;
  const double uzvx = u.z * v.x, uxvz = u.x * v.z;
  const double uxvy = u.x * v.y, uyvx = u.y * v.x;
  const double det = (w.x * (uyvz - uzvy) + w.y * (uzvx - uxvz)) + w.z * (uxvy - uyvx);
  const double perm = (std::fabs(w.x) * (std::fabs(uyvz) + std::fabs(uzvy)) +
                       std::fabs(w.y) * (std::fabs(uzvx) + std::fabs(uxvz))) +
                      std::fabs(w.z) * (std::fabs(uxvy) + std::fabs(uyvx));
  const double bound = kOrient3dBound * perm;
  if (det > bound) return {det, 1};
  if (-det > bound) return {det, -1};
  return {det, orient3d_exact(a, b, c, d)};
}

}  // namespace tridem::detail
