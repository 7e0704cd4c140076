// The batched triangle-triangle kernel, written once with GCC/Clang vector extensions and
// compiled once per instruction set (triangle_batch_{scalar,avx2,avx512}.cpp define
// TRIDEM_KERNEL_LANES and TRIDEM_KERNEL_ENTRY, then include this file). Lanes are pairs.
//
// Every lane repeats, operation for operation and in the same order, what the scalar reference
// (closest_points.cpp: prepare, plane_side, triangles_intersect, feature_minimum) computes, with
// selects instead of branches. IEEE arithmetic is per element the same in a vector register as in
// a scalar one, and -ffp-contract=off (global) forbids fused multiply-adds, so every distance
// this kernel returns is bit for bit the reference's, at every level. What the kernel cannot
// repeat without branches is the reference's exact fallback; it flags such lanes instead
// (kFlagNeedsExact) and the caller resolves them with the reference:
//  - the intersection decision uses the reference's own floating-point filters with Shewchuk's
//    forward error bounds (exact_predicates.hpp): an orientation determinant det of the points
//    p, q, r, s, evaluated as below, satisfies |det - exact| <= (7 + 56 eps) eps * perm, perm
//    being the same expression with absolute values (o3derrboundA, Shewchuk 1997 §4.3); a 2x2
//    minor likewise with (3 + 16 eps) eps (ccwerrboundA). A sign is certified when
//    |det| > bound; a lane whose decision rests on an uncertified sign is flagged. The decision
//    itself: the six corner-plane signs of the reference (plane_side, bit for bit), then, unless
//    one triangle lies strictly on one side of the other's plane, the two orientation signs of
//    Devillers & Guigue (2002). With every sign it uses certified non-zero the pair is in general
//    position and the decision is exact, hence the reference's (which is exact everywhere);
//  - a triangle whose non-degeneracy no 2x2 minor certifies (needles, points, underflow) is
//    flagged: the reference decides it with exact arithmetic;
//  - a squared distance that is not > 2^-960 (gaps below 1e-144, NaN) is flagged: the reference
//    takes the scaled hypot there.
// The distance is the reference's, so the caller's "distance < range" is the reference's too:
// no margin around a threshold is needed.
//
// No standard-library call and no inline function shared with other translation units: the code
// below is compiled with ISA flags the baseline may not have, and a shared inline function
// could be emitted with them and picked by the linker for every caller.
#include <cstddef>
#include <cstdint>

#ifndef TRIDEM_KERNEL_LANES
#error "define TRIDEM_KERNEL_LANES and TRIDEM_KERNEL_ENTRY before including this file"
#endif

namespace tridem::detail {
namespace {

constexpr int W = TRIDEM_KERNEL_LANES;
typedef double V __attribute__((vector_size(8 * W)));
typedef decltype(V{} < V{}) M;  // signed 64-bit lanes: -1 true, 0 false

constexpr double kEps = 0x1p-53;
constexpr double kB2 = (3.0 + 16.0 * kEps) * kEps;  // = detail::kOrient2dBound
constexpr double kB3 = (7.0 + 56.0 * kEps) * kEps;  // = detail::kOrient3dBound
constexpr double kSin2 = 1e-16;                     // = kSin2Min of closest_points.cpp
constexpr double kTiny2 = 0x1p-960;                 // robust_norm's sqrt threshold
constexpr std::uint8_t kFlagIntersecting = 1, kFlagNeedsExact = 2;

inline V splat(double x) { return V{} + x; }
inline V sel(M m, V a, V b) { return m ? a : b; }
inline V vabs(V x) { return (V)((M)x & 0x7fffffffffffffffLL); }
inline bool any(M m) {
  bool r = false;
  for (int l = 0; l < W; ++l) r |= m[l] != 0;
  return r;
}

struct P {
  V x, y, z;
};
inline P operator+(const P& a, const P& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline P operator-(const P& a, const P& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline P operator*(const P& a, V s) { return {a.x * s, a.y * s, a.z * s}; }
inline V dot(const P& a, const P& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline P cross(const P& a, const P& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline V norm2(const P& a) { return dot(a, a); }
inline P psel(M m, const P& a, const P& b) {
  return {sel(m, a.x, b.x), sel(m, a.y, b.y), sel(m, a.z, b.z)};
}
// a > b ? a : b and a < b ? a : b, NaN giving b: exactly x86's max/min instructions, which the
// per-ISA files supply (TRIDEM_KERNEL_MAX/MIN) where the compiler does not match the selects.
#ifdef TRIDEM_KERNEL_MAX
inline V vmax(V a, V b) { return TRIDEM_KERNEL_MAX(a, b); }
inline V vmin(V a, V b) { return TRIDEM_KERNEL_MIN(a, b); }
#else
inline V vmax(V a, V b) { return sel(a > b, a, b); }
inline V vmin(V a, V b) { return sel(a < b, a, b); }
#endif
// clamp01 of the reference (x > 0 ? x : 0, then y < 1 ? y : 1): NaN maps to 0.
inline V clamp01(V x) { return vmin(vmax(x, splat(0.0)), splat(1.0)); }
inline V safe_inverse(V x) { return sel(x > 0.0, 1.0 / x, splat(0.0)); }

// prepare() of the reference, minus the exact fallback (flagged instead).
struct Tri {
  P v[3], e[3], n, nperm, g[3];
  V inv_e2[3], inv_n2;
  M face_ok;
};
inline void prepare(const P& a, const P& b, const P& c, Tri& t, M& needs_exact) {
  t.v[0] = a;
  t.v[1] = b;
  t.v[2] = c;
  t.e[0] = b - a;
  t.e[1] = c - b;
  t.e[2] = a - c;
  V e2[3];
  for (int i = 0; i < 3; ++i) {
    e2[i] = norm2(t.e[i]);
    t.inv_e2[i] = safe_inverse(e2[i]);
  }
  const P u = t.e[0];
  const P w = c - a;
  const V uyvz = u.y * w.z, uzvy = u.z * w.y;
  const V uzvx = u.z * w.x, uxvz = u.x * w.z;
  const V uxvy = u.x * w.y, uyvx = u.y * w.x;
  t.n = {uyvz - uzvy, uzvx - uxvz, uxvy - uyvx};
  t.nperm = {vabs(uyvz) + vabs(uzvy), vabs(uzvx) + vabs(uxvz), vabs(uxvy) + vabs(uyvx)};
  for (int i = 0; i < 3; ++i) t.g[i] = cross(t.n, t.e[i]);
  // Certified non-degenerate: the reference then finds a projection axis by the same filter.
  const M certified = (vabs(t.n.x) > kB2 * t.nperm.x) | (vabs(t.n.y) > kB2 * t.nperm.y) |
                      (vabs(t.n.z) > kB2 * t.nperm.z);
  needs_exact |= ~certified;
  const V n2 = norm2(t.n);
  t.face_ok = n2 > kSin2 * e2[0] * e2[2];
  t.inv_n2 = sel(t.face_ok, 1.0 / n2, splat(0.0));
}

// plane_side() of the reference: value and certified signs.
inline V plane_side(const Tri& t, const P& p, M& pos, M& neg) {
  const V dx = p.x - t.v[0].x, dy = p.y - t.v[0].y, dz = p.z - t.v[0].z;
  const V det = (dx * t.n.x + dy * t.n.y) + dz * t.n.z;
  const V perm = (vabs(dx) * t.nperm.x + vabs(dy) * t.nperm.y) + vabs(dz) * t.nperm.z;
  const V bound = kB3 * perm;
  pos = det > bound;
  neg = -det > bound;
  return det;
}

// Certified sign of orient3d(a, b, c, d) = (d - a) . ((b - a) x (c - a)), in detail::orient3d's
// evaluation order (a as the origin), so o3derrboundA applies.
inline void orient3d_sign(const P& a, const P& b, const P& c, const P& d, M& pos, M& neg) {
  const P u = b - a, v = c - a, w = d - a;
  const V uyvz = u.y * v.z, uzvy = u.z * v.y;
  const V uzvx = u.z * v.x, uxvz = u.x * v.z;
  const V uxvy = u.x * v.y, uyvx = u.y * v.x;
  const V det = (w.x * (uyvz - uzvy) + w.y * (uzvx - uxvz)) + w.z * (uxvy - uyvx);
  const V perm = (vabs(w.x) * (vabs(uyvz) + vabs(uzvy)) + vabs(w.y) * (vabs(uzvx) + vabs(uxvz))) +
                 vabs(w.z) * (vabs(uxvy) + vabs(uyvx));
  const V bound = kB3 * perm;
  pos = det > bound;
  neg = -det > bound;
}

// The corners of t rotated so that the first is the one alone on its side of the other plane
// (`pos`: certified positive sides; all three signs certified, not all equal).
inline void lone_first(const Tri& t, const M pos[3], P& p1, P& p2, P& p3, M& p1_pos) {
  const M lone0 = (pos[0] ^ pos[1]) & (pos[0] ^ pos[2]);
  const M lone1 = (pos[1] ^ pos[0]) & (pos[1] ^ pos[2]);
  p1 = psel(lone0, t.v[0], psel(lone1, t.v[1], t.v[2]));
  p2 = psel(lone0, t.v[1], psel(lone1, t.v[2], t.v[0]));
  p3 = psel(lone0, t.v[2], psel(lone1, t.v[0], t.v[1]));
  p1_pos = lone0 ? pos[0] : (lone1 ? pos[1] : pos[2]);
}

// Devillers & Guigue, "Faster triangle-triangle intersection tests" (INRIA RR-4488, 2002), for
// two triangles whose six corner-plane signs are all certified non-zero and neither of which lies
// on one side of the other's plane: with a1 (b1) the corner of A (B) alone on its side of the
// other's plane, and b2, b3 (a2, a3) swapped when a1 (b1) lies on the negative side, both
// triangles cross the line where the planes meet and they intersect iff their two intervals on
// it overlap, i.e. iff orient3d(a1, a2, b1, b2) <= 0 and orient3d(a1, a3, b1, b3) >= 0. Zero is
// never certified, so lanes decided here are in general position, where the test is exact.
inline void planes_crossing_test(const Tri& A, const M apos[3], const Tri& B, const M bpos[3],
                                 M& hit, M& decided) {
  P a1, a2, a3, b1, b2, b3;
  M a1_pos, b1_pos;
  lone_first(A, apos, a1, a2, a3, a1_pos);
  lone_first(B, bpos, b1, b2, b3, b1_pos);
  const P sb2 = psel(a1_pos, b2, b3), sb3 = psel(a1_pos, b3, b2);
  const P sa2 = psel(b1_pos, a2, a3), sa3 = psel(b1_pos, a3, a2);
  M xpos, xneg, ypos, yneg;
  orient3d_sign(a1, sa2, b1, sb2, xpos, xneg);
  orient3d_sign(a1, sa3, b1, sb3, ypos, yneg);
  hit = xneg & ypos;
  decided = (xpos | xneg) & (ypos | yneg);
}

// over_face() of the reference.
inline M over_face(const Tri& t, const P& p) {
  const V d0 = dot(t.g[0], p - t.v[0]), d1 = dot(t.g[1], p - t.v[1]), d2 = dot(t.g[2], p - t.v[2]);
  return vmin(vmin(d0, d1), d2) >= 0.0;
}

// One chunk of W pairs.
inline void chunk(const double* const* ca, const double* const* cb, std::size_t base,
                  double* distance, std::uint8_t* flags, double* points) {
  P pa[3], pb[3];
  for (int k = 0; k < 3; ++k) {
    V* qa[3] = {&pa[k].x, &pa[k].y, &pa[k].z};
    V* qb[3] = {&pb[k].x, &pb[k].y, &pb[k].z};
    for (int d = 0; d < 3; ++d) {
      __builtin_memcpy(qa[d], ca[3 * k + d] + base, sizeof(V));
      __builtin_memcpy(qb[d], cb[3 * k + d] + base, sizeof(V));
    }
  }
  M needs_exact = M{};
  Tri A, B;
  prepare(pa[0], pa[1], pa[2], A, needs_exact);
  prepare(pb[0], pb[1], pb[2], B, needs_exact);

  // Intersection (triangles_intersect of the reference, general position only).
  V sa[3], sb[3];
  M apos[3], aneg[3], bpos[3], bneg[3];
  for (int k = 0; k < 3; ++k) {
    sa[k] = plane_side(B, A.v[k], apos[k], aneg[k]);
    sb[k] = plane_side(A, B.v[k], bpos[k], bneg[k]);
  }
  const M separated = (apos[0] & apos[1] & apos[2]) | (aneg[0] & aneg[1] & aneg[2]) |
                      (bpos[0] & bpos[1] & bpos[2]) | (bneg[0] & bneg[1] & bneg[2]);
  const M todo = ~separated & ~needs_exact;
  M sides_certified = M{} - 1;
  for (int k = 0; k < 3; ++k) sides_certified &= (apos[k] | aneg[k]) & (bpos[k] | bneg[k]);
  M intersecting = M{};
  if (any(todo)) {
    M hit, decided;
    planes_crossing_test(A, apos, B, bpos, hit, decided);
    decided &= sides_certified;
    intersecting = todo & decided & hit;
    needs_exact |= todo & ~decided;
  }

  // The 15-feature minimum (feature_minimum of the reference): squared distances in the
  // reference's candidate order, the first strict minimum wins, and the distance is the norm of
  // the winner's on_a - on_b. For a vertex-face winner that norm is not its d2, so the vertex-face
  // winner's difference vector is kept; for an edge-edge winner it is its d2 bit for bit (the same
  // operations), so the edge-edge candidates only keep their minimum.
  // Starting from +inf with a strict < is the reference's "best = 0" except when candidate 0 is
  // NaN (the reference then keeps it): such lanes (overflowing inputs) are flagged.
  constexpr double kInf = __builtin_inf();
  // The winner's closest points are kept too (the reference's on_a, on_b: the same operations).
  V best = splat(kInf);
  P diff = {splat(0.0), splat(0.0), splat(0.0)};
  P win_a = diff, win_b = diff;
  const auto take = [&](V d2, const P& on_a, const P& on_b) {
    const M m = d2 < best;
    best = vmin(d2, best);
    diff = psel(m, on_a - on_b, diff);
    if (points) {
      win_a = psel(m, on_a, win_a);
      win_b = psel(m, on_b, win_b);
    }
  };
  for (int i = 0; i < 3; ++i) {
    const V d2 = sel(B.face_ok & over_face(B, A.v[i]), sa[i] * sa[i] * B.inv_n2, splat(kInf));
    if (i == 0) needs_exact |= d2 != d2;
    const P on_b = A.v[i] - B.n * (sa[i] * B.inv_n2);
    take(d2, A.v[i], on_b);
  }
  for (int i = 0; i < 3; ++i) {
    const V d2 = sel(A.face_ok & over_face(A, B.v[i]), sb[i] * sb[i] * A.inv_n2, splat(kInf));
    const P on_a = B.v[i] - A.n * (sb[i] * A.inv_n2);
    take(d2, on_a, B.v[i]);
  }
  V best_ee = splat(kInf);
  P ee_a = diff, ee_b = diff;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      // segment_parameters of the reference.
      const P& p0 = A.v[i];
      const P& d1 = A.e[i];
      const P& q0 = B.v[j];
      const P& d2v = B.e[j];
      const P r = p0 - q0;
      const V b = dot(d1, d2v), c = dot(d1, r), f = dot(d2v, r);
      const P n = cross(d1, d2v);
      const V denom = norm2(n);
      const V s_line = sel(denom > 0.0, dot(n, cross(d2v, r)) / denom, splat(0.0));
      const V t = clamp01((b * clamp01(s_line) + f) * B.inv_e2[j]);
      const V s = clamp01((b * t - c) * A.inv_e2[i]);
      const P on_a = p0 + d1 * s, on_b = q0 + d2v * t;
      const V e2 = norm2(on_a - on_b);
      if (points) {  // the first strict minimum, as the reference's argmin
        const M m = e2 < best_ee;
        ee_a = psel(m, on_a, ee_a);
        ee_b = psel(m, on_b, ee_b);
      }
      best_ee = vmin(e2, best_ee);
    }
  // Ties go to the earlier candidate: a vertex-face one.
  const M ee_wins = best_ee < best;
  const V n2 = sel(ee_wins, best_ee, norm2(diff));
  const M normal = n2 > kTiny2;
  needs_exact |= ~intersecting & ~normal;  // also NaN: n2 > kTiny2 is false
  const V root_in = sel(normal, n2, splat(0.0));
  if (points) {
    const P pa = psel(ee_wins, ee_a, win_a), pb = psel(ee_wins, ee_b, win_b);
    for (int l = 0; l < W; ++l) {
      double* q = points + 6 * (base + l);
      q[0] = pa.x[l], q[1] = pa.y[l], q[2] = pa.z[l];
      q[3] = pb.x[l], q[4] = pb.y[l], q[5] = pb.z[l];
    }
  }
  for (int l = 0; l < W; ++l) {
    const double d = intersecting[l] ? 0.0 : __builtin_sqrt(root_in[l]);
    distance[base + l] = d;
    flags[base + l] = static_cast<std::uint8_t>((intersecting[l] ? kFlagIntersecting : 0) |
                                                (needs_exact[l] ? kFlagNeedsExact : 0));
  }
}

}  // namespace

// Returns the lane count, so callers (and tests) can tell which build ran.
int TRIDEM_KERNEL_ENTRY(const double* const* ca, const double* const* cb, std::size_t n,
                        double* distance, std::uint8_t* flags, double* points) {
  std::size_t i = 0;
  for (; i + W <= n; i += W) chunk(ca, cb, i, distance, flags, points);
  if (i < n) {
    // Tail: a padded copy (the padding repeats the last pair; its results are dropped).
    double ta[9][W], tb[9][W];
    const double* pa[9];
    const double* pb[9];
    for (int c = 0; c < 9; ++c) {
      for (int l = 0; l < W; ++l) {
        const std::size_t k = i + l < n ? i + l : n - 1;
        ta[c][l] = ca[c][k];
        tb[c][l] = cb[c][k];
      }
      pa[c] = ta[c];
      pb[c] = tb[c];
    }
    double d[W];
    std::uint8_t f[W];
    double q[6 * W];
    chunk(pa, pb, 0, d, f, points ? q : nullptr);
    for (std::size_t l = 0; i + l < n; ++l) {
      distance[i + l] = d[l];
      flags[i + l] = f[l];
      if (points)
        for (int k = 0; k < 6; ++k) points[6 * (i + l) + k] = q[6 * l + k];
    }
  }
  return W;
}

}  // namespace tridem::detail
