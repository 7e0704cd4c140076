// Triangle: three corners, counter-clockwise seen from outside (the normal points out).
#pragma once

#include <array>
#include <cstdint>
#include <utility>

#include "tridem/math/vec3.hpp"

namespace tridem {

struct Triangle {
  Vec3 a, b, c;
};

// Unnormalised normal (b - a) x (c - a); its length is twice the area.
constexpr Vec3 area_normal(const Triangle& t) { return cross(t.b - t.a, t.c - t.a); }
inline double area(const Triangle& t) { return 0.5 * norm(area_normal(t)); }
constexpr Vec3 centroid(const Triangle& t) { return (t.a + t.b + t.c) / 3.0; }

// The canonical corner order of mirror_canonical below: p before q by (|x|, |y|, z), ties broken
// by (x, y).
constexpr bool mirror_less(const Vec3& p, const Vec3& q) {
  const double px = p.x < 0 ? -p.x : p.x, qx = q.x < 0 ? -q.x : q.x;
  const double py = p.y < 0 ? -p.y : p.y, qy = q.y < 0 ? -q.y : q.y;
  if (px != qx) return px < qx;
  if (py != qy) return py < qy;
  if (p.z != q.z) return p.z < q.z;
  if (p.x != q.x) return p.x < q.x;
  return p.y < q.y;
}

// The same triangle with its corners in a canonical order that commutes with the mirrors
// x -> -x and y -> -y: sorted by (|x|, |y|, z), ties broken by (x, y). `reversed` tells whether
// the order is an odd permutation of (a, b, c), i.e. area_normal of the result points inward.
// Computations done on the canonical corners (componentwise arithmetic, fixed order) give the
// mirror image of their result for the mirror image of a triangle, bit for bit, as long as the
// triangle does not straddle the mirror plane (then the tie-break by sign reorders its mirror
// pair of corners). The hopper and plate generators never make such triangles (SPEC §5).
constexpr Triangle mirror_canonical(const Triangle& t, bool& reversed) {
  Vec3 v[3] = {t.a, t.b, t.c};
  reversed = false;
  auto order = [&](int i, int j) {
    if (mirror_less(v[j], v[i])) {
      const Vec3 w = v[i];
      v[i] = v[j];
      v[j] = w;
      reversed = !reversed;
    }
  };
  order(0, 1);
  order(1, 2);
  order(0, 1);
  return {v[0], v[1], v[2]};
}

// mirror_canonical's order as a permutation, kept for a mesh that does not move (an obstacle's
// triangles are measured against spheres every step): corner k of the canonical triangle is
// corner `corner[k]` (0, 1, 2 for a, b, c) of the triangle, and `reversed` is its parity. The
// same comparisons in the same sequence as mirror_canonical, so the same order.
struct CornerOrder {
  std::array<std::uint8_t, 3> corner{0, 1, 2};
  bool reversed = false;
};
constexpr CornerOrder mirror_canonical_order(const Triangle& t) {
  const Vec3 v[3] = {t.a, t.b, t.c};
  CornerOrder o;
  auto order = [&](int i, int j) {
    if (mirror_less(v[o.corner[j]], v[o.corner[i]])) {
      std::swap(o.corner[i], o.corner[j]);
      o.reversed = !o.reversed;
    }
  };
  order(0, 1);
  order(1, 2);
  order(0, 1);
  return o;
}

}  // namespace tridem
