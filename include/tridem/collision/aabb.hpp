// Axis-aligned box helpers for the collision layer. The box type itself is geometry's Aabb
// ({min, max}, SI units); these are the operations the searches need.
//
// Boxes are closed: a box whose min equals its max on some axis (a flat triangle, a point) is a
// valid box, and two boxes that merely touch overlap. The searches are conservative filters, so
// a touching pair is reported and the exact test downstream decides.
#pragma once

#include <cmath>
#include <limits>

#include "tridem/geometry/triangle.hpp"
#include "tridem/geometry/triangle_mesh.hpp"
#include "tridem/math/mat3.hpp"
#include "tridem/math/vec3.hpp"

namespace tridem {

// The empty box (min = +inf, max = -inf): the identity of merged() and overlapping nothing.
constexpr Aabb empty_aabb() {
  constexpr double inf = std::numeric_limits<double>::infinity();
  return {{inf, inf, inf}, {-inf, -inf, -inf}};
}

constexpr bool is_empty(const Aabb& b) {
  return !(b.min.x <= b.max.x && b.min.y <= b.max.y && b.min.z <= b.max.z);
}

// Closed-interval overlap on all three axes (separating-axis test for axis-aligned boxes).
constexpr bool overlaps(const Aabb& a, const Aabb& b) {
  return a.min.x <= b.max.x && b.min.x <= a.max.x && a.min.y <= b.max.y && b.min.y <= a.max.y &&
         a.min.z <= b.max.z && b.min.z <= a.max.z;
}

// True if `inner` lies inside `outer` (closed).
constexpr bool contains(const Aabb& outer, const Aabb& inner) {
  return outer.min.x <= inner.min.x && outer.min.y <= inner.min.y && outer.min.z <= inner.min.z &&
         inner.max.x <= outer.max.x && inner.max.y <= outer.max.y && inner.max.z <= outer.max.z;
}

// Every face moved outward by `margin` (a contact range: boxes within range then overlap).
constexpr Aabb grown(const Aabb& b, double margin) {
  const Vec3 m{margin, margin, margin};
  return {b.min - m, b.max + m};
}

// The union: the smallest box containing both.
constexpr Aabb merged(const Aabb& a, const Aabb& b) {
  return {cwise_min(a.min, b.min), cwise_max(a.max, b.max)};
}

// The smallest box containing point p and box b.
constexpr Aabb merged(const Aabb& b, const Vec3& p) {
  return {cwise_min(b.min, p), cwise_max(b.max, p)};
}

constexpr Vec3 box_centre(const Aabb& b) { return 0.5 * (b.min + b.max); }
constexpr Vec3 half_extents(const Aabb& b) { return 0.5 * (b.max - b.min); }

// The box of a triangle: its corners' extremes (exact, no rounding).
constexpr Aabb bounds(const Triangle& t) {
  return {cwise_min(cwise_min(t.a, t.b), t.c), cwise_max(cwise_max(t.a, t.b), t.c)};
}

// The box of a sphere.
constexpr Aabb sphere_bounds(const Vec3& centre, double radius) {
  const Vec3 r{radius, radius, radius};
  return {centre - r, centre + r};
}

// The world-axis box enclosing the box b carried by p -> rotation * p + translation (an oriented
// box). The image is the oriented box of centre R c + t and half-extents h along R's columns; its
// extent along world axis i is sum_j |R_ij| h_j (Arvo, "Transforming axis-aligned bounding
// boxes", Graphics Gems 1990; Ericson, Real-Time Collision Detection §4.2.6). Tight for a box,
// and never smaller than the image of the eight corners except by round-off (a few ulps); callers
// grow by a contact range anyway.
inline Aabb transformed(const Aabb& b, const Mat3& rotation, const Vec3& translation) {
  const Vec3 c = rotation * box_centre(b) + translation;
  const Vec3 h = half_extents(b);
  Vec3 e{};
  for (int i = 0; i < 3; ++i) {
    e[i] = std::fabs(rotation(i, 0)) * h.x + std::fabs(rotation(i, 1)) * h.y +
           std::fabs(rotation(i, 2)) * h.z;
  }
  return {c - e, c + e};
}

}  // namespace tridem
