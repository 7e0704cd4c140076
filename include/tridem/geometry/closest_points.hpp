// Exact closest points between features: point-triangle, segment-segment, triangle-triangle.
// These are the ground truth the engine is held to (SPEC §2): the triangle-triangle query is the
// 15-feature test (9 edge-edge pairs, 6 vertex-face pairs) plus an intersection test.
//
// Guarantees (tests/geometry/closest_points_test.cpp):
//  - "intersecting" is decided exactly for the double inputs (filtered exact orientation
//    predicates, no tolerance): triangles that touch in floating point intersect, a gap of
//    1e-300 m does not. Triangles are closed sets; needles and points are handled as such.
//  - Distances and points are within a few eps x (largest |coordinate|) of the exact answer for
//    well-shaped triangles, at any scale (no absolute epsilon anywhere). Slivers (smallest
//    corner angle theta) lose ~eps / sin(theta) in the face-region candidates.
//  - Exactness assumes finite inputs whose coordinate differences stay within ~1e-100 .. 1e100.
// Pure functions, no allocation; thread-safe.
#pragma once

#include "tridem/geometry/triangle.hpp"
#include "tridem/math/vec3.hpp"

namespace tridem {

struct ClosestPoints {
  double distance = 0.0;      // >= 0; 0 when the triangles touch or intersect
  Vec3 on_a{};                // closest point on the first triangle
  Vec3 on_b{};                // closest point on the second triangle
  bool intersecting = false;  // true when the triangles share at least one point
};

// Closest point on triangle t to point p (Ericson, Real-Time Collision Detection, §5.1.5).
// Degenerate triangles (needles, points) are handled as their segments or point.
Vec3 closest_point_on_triangle(const Vec3& p, const Triangle& t);
// The same for a triangle already in its canonical corner order (mirror_canonical), which
// closest_point_on_triangle sorts its corners into first: the same point, bit for bit.
Vec3 closest_point_on_canonical_triangle(const Vec3& p, const Triangle& t);

// Closest points between segments [p0, p1] and [q0, q1] (Ericson §5.1.9), degenerate segments
// included. Returns the squared distance; s and t are the segment parameters of the points.
struct SegmentClosestPoints {
  double distance2 = 0.0;
  double s = 0.0, t = 0.0;
  Vec3 on_p{}, on_q{};
};
SegmentClosestPoints closest_points_segments(const Vec3& p0, const Vec3& p1, const Vec3& q0,
                                             const Vec3& q1);

// Exact closest points between two triangles. Intersecting (or touching) triangles give
// distance 0, intersecting = true and a common point in on_a == on_b (a point of the
// intersection on an edge of one of them, within round-off of both). Separated ones give
// |on_a - on_b| == distance, which is > 0 unless the gap is below the round-off of the points.
ClosestPoints closest_points(const Triangle& a, const Triangle& b);

// Signed variant for the contact model (SPEC §2): for separated triangles the distance and a
// unit normal (on_a - on_b)/distance; for intersecting ones a penetration depth and direction
// from the minimum separating-axis overlap over the 2 face normals and the 9 edge-edge cross
// products: translating a by depth * normal makes the pair touch without overlap (for coplanar
// overlapping triangles that depth is 0 along the common normal). Nearly parallel edge pairs
// (sin^2 of their angle below 1e-16) are skipped as axes; with no axis at all (two points) the
// normal is the direction between centroids, else +z: always a unit vector, never NaN.
struct SignedClosestPoints {
  double distance = 0.0;  // > 0 apart; <= 0 intersecting: -(penetration depth)
  Vec3 normal{};          // unit, from b towards a
  Vec3 on_a{}, on_b{};    // closest points (apart) or a common point (intersecting)
  bool intersecting = false;
};
SignedClosestPoints signed_closest_points(const Triangle& a, const Triangle& b);

}  // namespace tridem
