// Triangle: three corners, counter-clockwise seen from outside (the normal points out).
#pragma once

#include "tridem/math/vec3.hpp"

namespace tridem {

struct Triangle {
  Vec3 a, b, c;
};

// Unnormalised normal (b - a) x (c - a); its length is twice the area.
constexpr Vec3 area_normal(const Triangle& t) { return cross(t.b - t.a, t.c - t.a); }
inline double area(const Triangle& t) { return 0.5 * norm(area_normal(t)); }
constexpr Vec3 centroid(const Triangle& t) { return (t.a + t.b + t.c) / 3.0; }

// The same triangle with its corners in a canonical order that commutes with the mirrors
// x -> -x and y -> -y: sorted by (|x|, |y|, z), ties broken by (x, y). `reversed` tells whether
// the order is an odd permutation of (a, b, c), i.e. area_normal of the result points inward.
// Computations done on the canonical corners (componentwise arithmetic, fixed order) give the
// mirror image of their result for the mirror image of a triangle, bit for bit, as long as the
// triangle does not straddle the mirror plane (then the tie-break by sign reorders its mirror
// pair of corners). The hopper and plate generators never make such triangles (SPEC §5).
constexpr Triangle mirror_canonical(const Triangle& t, bool& reversed) {
  auto less = [](const Vec3& p, const Vec3& q) {
    const double px = p.x < 0 ? -p.x : p.x, qx = q.x < 0 ? -q.x : q.x;
    const double py = p.y < 0 ? -p.y : p.y, qy = q.y < 0 ? -q.y : q.y;
    if (px != qx) return px < qx;
    if (py != qy) return py < qy;
    if (p.z != q.z) return p.z < q.z;
    if (p.x != q.x) return p.x < q.x;
    return p.y < q.y;
  };
  Vec3 v[3] = {t.a, t.b, t.c};
  reversed = false;
  auto order = [&](int i, int j) {
    if (less(v[j], v[i])) {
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

}  // namespace tridem
