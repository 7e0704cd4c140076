// A separating plane between two point sets: GJK (Gilbert, Johnson & Keerthi 1988) on their
// convex hulls. The narrow phase uses it to skip triangle pairs that cannot be in range.
//
// What it guarantees does not depend on GJK converging: the gap is computed, at the end, from
// the returned normal alone, as min over b of n·q minus max over a of n·p. Every point of hull(a)
// then lies at or below a plane and every point of hull(b) at or above a parallel plane `gap`
// further along n, so `gap` is a lower bound of the distance between any point of a triangle
// whose corners are in a and any point of one whose corners are in b — for any two meshes,
// convex or not — up to the round-off of the dot products (a few eps times the points' distance
// from `origin`, plus eps·|gap| from n's length; callers keep a margin far above it).
// For two convex meshes, GJK converges (by default to 1e-12 relative on the squared distance) and
// the gap is their distance (tests/geometry/convex_separation_test.cpp checks both against the
// exact triangle-pair distance). Pure function, no allocation; thread-safe.
#pragma once

#include <limits>
#include <span>

#include "tridem/math/vec3.hpp"

namespace tridem {

struct Separation {
  Vec3 normal{};     // unit, from a towards b; zero when the hulls touch or overlap
  double gap = 0.0;  // min_q n·(q − origin) − max_p n·(p − origin); 0 with a zero normal
  int iterations = 0;
};

// `origin`: a point near both sets (the dot products are taken relative to it, which keeps their
// round-off at the scale of the bodies, not of the domain). `guess`: a direction from a towards
// b to start from (e.g. between the centres; the last step's normal); any non-zero vector works.
// GJK stops once the gap along its current direction exceeds `enough` (a caller that only asks
// "further apart than this?"), or once |v|² − v·w, the difference between the upper and lower
// bounds of the squared distance, is below `tolerance`·|v|² (1e-12: the distance to ~5e-13
// relative; a looser one gives a plane that is less tight by that fraction, still a valid one).
Separation separate(std::span<const Vec3> a, std::span<const Vec3> b, const Vec3& origin,
                    const Vec3& guess, double enough = std::numeric_limits<double>::infinity(),
                    double tolerance = 1e-12);

}  // namespace tridem
