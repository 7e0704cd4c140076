// GJK distance between the convex hulls of two point sets (Gilbert, Johnson & Keerthi 1988), with
// the closest point of each simplex found by region tests (Ericson, Real-Time Collision
// Detection, §5.1.5 and §9.5). Only the normal it ends with matters for the guarantee: the gap
// is recomputed from it over all points (convex_separation.hpp).
#include "tridem/geometry/convex_separation.hpp"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>

namespace tridem {

namespace {

constexpr int kMaxIterations = 64;
constexpr double kRoundoff = 8 * std::numeric_limits<double>::epsilon();

// The simplex: up to 4 points of the Minkowski difference a − b, newest last.
struct Simplex {
  Vec3 p[4];
  int n = 0;
  void keep(std::initializer_list<int> idx) {
    Vec3 q[4];
    int k = 0;
    for (int i : idx) q[k++] = p[i];
    for (int i = 0; i < k; ++i) p[i] = q[i];
    n = k;
  }
};

// Closest point to the origin on segment [p0, p1]; keeps its support in s.
Vec3 closest_segment(Simplex& s, int i0, int i1) {
  const Vec3 a = s.p[i0], b = s.p[i1];
  const Vec3 ab = b - a;
  const double t = -dot(a, ab);
  if (t <= 0.0) {
    s.keep({i0});
    return a;
  }
  const double l = norm2(ab);
  if (t >= l) {
    s.keep({i1});
    return b;
  }
  s.keep({i0, i1});
  return a + ab * (t / l);
}

// Closest point to the origin on triangle (p0, p1, p2) by Voronoi regions (Ericson §5.1.5);
// keeps its support in s. A degenerate triangle falls back to the best of its edges.
Vec3 closest_triangle(Simplex& s, int i0, int i1, int i2) {
  const Vec3 a = s.p[i0], b = s.p[i1], c = s.p[i2];
  const Vec3 ab = b - a, ac = c - a;
  const double d1 = -dot(ab, a), d2 = -dot(ac, a);
  if (d1 <= 0.0 && d2 <= 0.0) {
    s.keep({i0});
    return a;
  }
  const double d3 = -dot(ab, b), d4 = -dot(ac, b);
  if (d3 >= 0.0 && d4 <= d3) {
    s.keep({i1});
    return b;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    s.keep({i0, i1});
    return a + ab * (d1 / (d1 - d3));
  }
  const double d5 = -dot(ab, c), d6 = -dot(ac, c);
  if (d6 >= 0.0 && d5 <= d6) {
    s.keep({i2});
    return c;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    s.keep({i0, i2});
    return a + ac * (d2 / (d2 - d6));
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0) {
    s.keep({i1, i2});
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  }
  const double sum = va + vb + vc;
  if (!(sum > 0.0)) {  // collinear corners: the closest of the three edges
    Simplex best;
    Vec3 v{};
    double dv = std::numeric_limits<double>::infinity();
    const int e[3][2] = {{i0, i1}, {i1, i2}, {i0, i2}};
    for (const auto& ed : e) {
      Simplex t = s;
      const Vec3 w = closest_segment(t, ed[0], ed[1]);
      if (norm2(w) < dv) {
        dv = norm2(w);
        v = w;
        best = t;
      }
    }
    s = best;
    return v;
  }
  s.keep({i0, i1, i2});
  return a + ab * (vb / sum) + ac * (vc / sum);
}

// Closest point to the origin on the tetrahedron s (4 points): the best over the faces whose
// plane has the origin on its outer side. Sets `inside` when no face does (the hulls overlap).
Vec3 closest_tetrahedron(Simplex& s, bool& inside) {
  static constexpr int faces[4][4] = {{0, 1, 2, 3}, {0, 1, 3, 2}, {0, 2, 3, 1}, {1, 2, 3, 0}};
  inside = true;
  Simplex best;
  Vec3 v{};
  double dv = std::numeric_limits<double>::infinity();
  for (const auto& f : faces) {
    const Vec3 a = s.p[f[0]];
    const Vec3 n = cross(s.p[f[1]] - a, s.p[f[2]] - a);
    const double side_origin = -dot(n, a), side_other = dot(n, s.p[f[3]] - a);
    // Outside this face, or a flat tetrahedron (then every face is tried).
    if (side_other != 0.0 && (side_origin > 0.0) == (side_other > 0.0) && side_origin != 0.0)
      continue;
    inside = false;
    Simplex t = s;
    const Vec3 w = closest_triangle(t, f[0], f[1], f[2]);
    if (norm2(w) < dv) {
      dv = norm2(w);
      v = w;
      best = t;
    }
  }
  if (!inside) s = best;
  return v;
}

}  // namespace

Separation separate(std::span<const Vec3> a, std::span<const Vec3> b, const Vec3& origin,
                    const Vec3& guess, double enough, double tolerance) {
  Separation out;
  if (a.empty() || b.empty()) return out;
  // The point of a − b with the smallest v·x: a's point with the smallest v·p minus b's point with
  // the largest v·q (relative to the origin).
  auto support = [&](const Vec3& v) {
    Vec3 pa = a[0] - origin, qb = b[0] - origin;
    double da = dot(v, pa), db = dot(v, qb);
    for (std::size_t i = 1; i < a.size(); ++i) {
      const Vec3 p = a[i] - origin;
      const double d = dot(v, p);
      if (d < da) {
        da = d;
        pa = p;
      }
    }
    for (std::size_t i = 1; i < b.size(); ++i) {
      const Vec3 q = b[i] - origin;
      const double d = dot(v, q);
      if (d > db) {
        db = d;
        qb = q;
      }
    }
    return pa - qb;
  };

  Vec3 v = -guess;
  if (!(norm2(v) > 0.0)) v = (a[0] - origin) - (b[0] - origin);
  if (!(norm2(v) > 0.0)) return out;
  Simplex s;
  int it = 0;
  for (; it < kMaxIterations; ++it) {
    const Vec3 w = support(v);
    const double vv = norm2(v);
    const double vw = dot(v, w);
    // The gap along −v is v·w/|v| (w is the support point): far enough apart for the caller.
    if (vw > 0.0 && vw * vw > enough * enough * vv) break;
    // Converged: the lower bound v·w/|v| meets the upper bound |v| to the tolerance, or to the
    // round-off of v·w (v itself carries eps·|w| of cancellation when the bodies nearly touch).
    if (s.n > 0 && vv - vw <= tolerance * vv + kRoundoff * std::sqrt(vv) * norm(w)) break;
    bool seen = false;
    for (int i = 0; i < s.n; ++i) seen |= s.p[i] == w;
    if (seen) break;  // no progress: v is as close as these points get
    const Simplex before = s;
    s.p[s.n++] = w;
    bool inside = false;
    Vec3 next;
    switch (s.n) {
      case 1:
        next = w;
        break;
      case 2:
        next = closest_segment(s, 0, 1);
        break;
      case 3:
        next = closest_triangle(s, 0, 1, 2);
        break;
      default:
        next = closest_tetrahedron(s, inside);
        break;
    }
    if (inside || !(norm2(next) > 0.0)) return out;  // the hulls overlap or touch
    if (s.n > 1 && !(norm2(next) < vv)) {            // round-off stalls the descent: keep the best
      s = before;
      break;
    }
    v = next;
  }
  out.iterations = it;
  const Vec3 n = v * (-1.0 / norm(v));
  double hi = -std::numeric_limits<double>::infinity();
  double lo = std::numeric_limits<double>::infinity();
  for (const Vec3& p : a) hi = std::max(hi, dot(n, p - origin));
  for (const Vec3& q : b) lo = std::min(lo, dot(n, q - origin));
  out.normal = n;
  out.gap = lo - hi;
  return out;
}

}  // namespace tridem
