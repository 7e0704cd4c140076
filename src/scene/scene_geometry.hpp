// Internal to the scene layer: the real geometry of a scenario's bodies in their initial pose,
// for the initial-overlap check and the random packing. Implemented in build_world.cpp.
#pragma once

#include <cstdint>
#include <optional>
#include <unordered_map>
#include <vector>

#include "tridem/collision/aabb.hpp"
#include "tridem/collision/bvh.hpp"
#include "tridem/geometry/triangle_mesh.hpp"
#include "tridem/scene/scenario.hpp"

namespace tridem::scene_detail {

// A body placed in the world.
struct PosedBody {
  bool sphere = true;
  Vec3 centre{};        // sphere centre, or the mesh's bounding-box centre
  double radius = 0.0;  // sphere radius, or the mesh's bounding radius about `centre`
  bool closed = true;   // mesh: a closed solid (containment can be tested)
  TriangleMesh mesh;    // world frame (meshes only)
  Bvh bvh;              // over `mesh`
  Aabb box{};
};

// The longest extent of a point set: the difference q − p of its two points farthest apart (the
// first such pair in index order; zero for fewer than two points). Its length is the set's
// diameter: a particle's longest extent (hopper metrics, upright lattices).
inline Vec3 longest_extent(const std::vector<Vec3>& v) {
  double best = -1.0;
  Vec3 d{0, 0, 0};
  for (std::size_t i = 0; i < v.size(); ++i)
    for (std::size_t j = i + 1; j < v.size(); ++j)
      if (norm2(v[j] - v[i]) > best) best = norm2(v[j] - v[i]), d = v[j] - v[i];
  return d;
}

PosedBody pose_body(const Scenario& scenario, const ScenarioBody& body);
PosedBody pose_sphere(const Vec3& centre, double radius);

// How two bodies intersect: depth > 0 (m) when their real surfaces overlap by more than a
// round-off tolerance; `contained` when one lies wholly inside the other (closed) body.
struct Overlap {
  bool overlapping = false;
  bool contained = false;
  double depth = 0.0;
};
Overlap overlap(const PosedBody& a, const PosedBody& b);

// True when the real surfaces of a and b come closer than `gap` (>= 0), or intersect, or one
// lies inside the other.
bool closer_than(const PosedBody& a, const PosedBody& b, double gap);

// The winding number of a closed outward mesh about p: 1 inside, 0 outside (solid angles,
// Van Oosterom & Strackee 1983).
double winding_number(const TriangleMesh& mesh, const Vec3& p);

// A hash grid of points with a cell edge, for neighbour queries among bounding spheres.
class PointGrid {
 public:
  explicit PointGrid(double cell) : cell_(cell > 0.0 ? cell : 1.0) {}
  void insert(std::uint32_t id, const Vec3& p);
  // Ids inserted within the 27 cells around p (every point closer than one cell edge is found).
  template <class F>
  void for_near(const Vec3& p, F&& f) const {
    const auto [i, j, k] = cell_of(p);
    for (std::int64_t di = -1; di <= 1; ++di)
      for (std::int64_t dj = -1; dj <= 1; ++dj)
        for (std::int64_t dk = -1; dk <= 1; ++dk) {
          auto it = cells_.find(key(i + di, j + dj, k + dk));
          if (it == cells_.end()) continue;
          for (std::uint32_t id : it->second) f(id);
        }
  }
  double cell() const { return cell_; }

 private:
  struct Cell {
    std::int64_t i, j, k;
  };
  Cell cell_of(const Vec3& p) const;
  static std::uint64_t key(std::int64_t i, std::int64_t j, std::int64_t k);
  double cell_;
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> cells_;
};

}  // namespace tridem::scene_detail
