// TriangleMesh: an indexed triangle mesh (shared vertices, triangles as index triples).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "tridem/geometry/triangle.hpp"
#include "tridem/math/vec3.hpp"

namespace tridem {

struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;

  std::size_t triangle_count() const { return triangles.size(); }
  std::size_t vertex_count() const { return vertices.size(); }
  Triangle triangle(std::size_t i) const {
    const auto& t = triangles[i];
    return {vertices[t[0]], vertices[t[1]], vertices[t[2]]};
  }
};

// Axis-aligned bounds of the vertices; an empty mesh gives min = max = 0.
struct Aabb {
  Vec3 min, max;
};
Aabb bounds(const TriangleMesh& mesh);

// Every vertex mapped by p -> scale * p + offset.
void scale_and_translate(TriangleMesh& mesh, double scale, const Vec3& offset);

// A triangle soup (three corners per triangle) welded into an indexed mesh: corners with
// bit-identical coordinates become one vertex. Order of first appearance is kept.
TriangleMesh weld(const std::vector<Triangle>& soup);

}  // namespace tridem
