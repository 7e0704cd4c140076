// Bvh construction: top-down median split (see bvh.hpp for the method and why).
#include "tridem/collision/bvh.hpp"

#include <algorithm>
#include <numeric>

namespace tridem {

namespace {

struct Builder {
  const std::vector<Aabb>& boxes;      // by triangle id
  const std::vector<Vec3>& centroids;  // by triangle id
  std::vector<std::uint32_t>& ids;     // permuted in place into leaf order
  std::vector<Bvh::Node>& nodes;
  std::uint32_t leaf_size;
  int depth = 0;

  // Builds the subtree over ids[begin, end) and returns its node index. Recursion depth is the
  // tree depth, at most ceil(log2 n) + 1 thanks to the median split.
  std::uint32_t build(std::uint32_t begin, std::uint32_t end, int level) {
    depth = std::max(depth, level);
    const auto index = static_cast<std::uint32_t>(nodes.size());
    nodes.push_back({empty_aabb(), 0, 0});
    Aabb box = empty_aabb();
    Aabb centre_box = empty_aabb();
    for (std::uint32_t k = begin; k < end; ++k) {
      box = merged(box, boxes[ids[k]]);
      centre_box = merged(centre_box, centroids[ids[k]]);
    }
    nodes[index].box = box;
    const std::uint32_t n = end - begin;
    if (n <= leaf_size) {
      // Ascending ids inside a leaf: the leaf order is then a function of the leaf's set alone.
      std::sort(ids.begin() + begin, ids.begin() + end);
      nodes[index].offset = begin;
      nodes[index].count = n;
      return index;
    }
    // Longest axis of the centroids' box (the first on a tie), split at the median. The order
    // (coordinate, id) is total, so the two halves are the same sets on every platform even
    // though nth_element's internal order is not specified.
    const Vec3 extent = centre_box.max - centre_box.min;
    int axis = 0;
    if (extent.y > extent[axis]) axis = 1;
    if (extent.z > extent[axis]) axis = 2;
    const std::uint32_t mid = begin + n / 2;
    std::nth_element(ids.begin() + begin, ids.begin() + mid, ids.begin() + end,
                     [&](std::uint32_t a, std::uint32_t b) {
                       const double ca = centroids[a][axis], cb = centroids[b][axis];
                       return ca < cb || (ca == cb && a < b);
                     });
    build(begin, mid, level + 1);  // left child is index + 1 (depth-first layout)
    const std::uint32_t right = build(mid, end, level + 1);
    nodes[index].offset = right;
    return index;
  }
};

}  // namespace

Bvh Bvh::build(const TriangleMesh& mesh, int leaf_size) {
  Bvh bvh;
  const std::size_t n = mesh.triangle_count();
  if (n == 0) return bvh;
  assert(n < std::size_t{0xffffffffu});
  std::vector<Aabb> boxes(n);
  std::vector<Vec3> centroids(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::uint32_t v : mesh.triangles[i]) {
      assert(v < mesh.vertices.size());
      (void)v;
    }
    const Triangle t = mesh.triangle(i);
    boxes[i] = tridem::bounds(t);
    centroids[i] = centroid(t);
  }
  bvh.ids_.resize(n);
  std::iota(bvh.ids_.begin(), bvh.ids_.end(), std::uint32_t{0});
  const auto leaf = static_cast<std::uint32_t>(std::max(leaf_size, 1));
  // A balanced binary tree over ceil(n / leaf) leaves has fewer than twice as many nodes.
  bvh.nodes_.reserve(2 * (n / leaf + 1));
  Builder builder{boxes, centroids, bvh.ids_, bvh.nodes_, leaf};
  builder.build(0, static_cast<std::uint32_t>(n), 1);
  bvh.depth_ = builder.depth;
  assert(bvh.depth_ < kMaxDepth);
  bvh.boxes_.resize(n);
  for (std::size_t k = 0; k < n; ++k) bvh.boxes_[k] = boxes[bvh.ids_[k]];
  return bvh;
}

void Bvh::query(const Aabb& box, std::vector<std::uint32_t>& out) const {
  const std::size_t first = out.size();
  query(box, [&out](std::uint32_t id) { out.push_back(id); });
  // Hits are few (the triangles near one particle), so sorting them is cheap; the ascending
  // order makes the narrow phase's pair order independent of the tree's shape (SPEC §5).
  std::sort(out.begin() + static_cast<std::ptrdiff_t>(first), out.end());
}

}  // namespace tridem
