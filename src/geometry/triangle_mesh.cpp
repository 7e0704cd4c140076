#include "tridem/geometry/triangle_mesh.hpp"

#include <cstring>
#include <unordered_map>

namespace tridem {

Aabb bounds(const TriangleMesh& mesh) {
  if (mesh.vertices.empty()) return {{0, 0, 0}, {0, 0, 0}};
  Aabb box{mesh.vertices.front(), mesh.vertices.front()};
  for (const Vec3& v : mesh.vertices) {
    box.min = cwise_min(box.min, v);
    box.max = cwise_max(box.max, v);
  }
  return box;
}

void scale_and_translate(TriangleMesh& mesh, double scale, const Vec3& offset) {
  for (Vec3& v : mesh.vertices) v = scale * v + offset;
}

namespace {
// Hash and equality on the bit patterns of the coordinates: welding is exact, and -0.0 and +0.0
// are normalised to one vertex.
struct BitKey {
  std::uint64_t x, y, z;
  bool operator==(const BitKey&) const = default;
};
std::uint64_t bits(double d) {
  if (d == 0.0) d = 0.0;
  std::uint64_t u;
  std::memcpy(&u, &d, sizeof u);
  return u;
}
struct BitKeyHash {
  std::size_t operator()(const BitKey& k) const {
    std::uint64_t h = k.x * 0x9e3779b97f4a7c15ULL;
    h ^= k.y + 0x7f4a7c159e3779b9ULL + (h << 6) + (h >> 2);
    h ^= k.z + 0x94d049bb133111ebULL + (h << 6) + (h >> 2);
    return static_cast<std::size_t>(h);
  }
};
}  // namespace

TriangleMesh weld(const std::vector<Triangle>& soup) {
  TriangleMesh mesh;
  mesh.triangles.reserve(soup.size());
  std::unordered_map<BitKey, std::uint32_t, BitKeyHash> index;
  index.reserve(soup.size() * 3 / 2 + 1);
  auto vertex = [&](const Vec3& p) {
    const BitKey key{bits(p.x), bits(p.y), bits(p.z)};
    auto [it, inserted] = index.try_emplace(key, static_cast<std::uint32_t>(mesh.vertices.size()));
    if (inserted) mesh.vertices.push_back(p);
    return it->second;
  };
  for (const Triangle& t : soup) mesh.triangles.push_back({vertex(t.a), vertex(t.b), vertex(t.c)});
  return mesh;
}

}  // namespace tridem
