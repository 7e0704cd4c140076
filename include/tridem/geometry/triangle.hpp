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

}  // namespace tridem
