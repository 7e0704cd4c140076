// Bvh: a static bounding-volume hierarchy (AABB tree) over one mesh's triangles, in the mesh's
// own frame (SPEC §2: a large obstacle costs a particle only the triangles near it).
//
// Build: top-down, each node split at the median of its triangles' centroids along the longest
// axis of the centroids' box (Ericson, Real-Time Collision Detection §6.2.1). The median split
// keeps the tree balanced (depth <= ceil(log2 n) + 1 whatever the mesh, even a long thin strip),
// so the query needs only a small fixed stack. Ties on the split coordinate are broken by
// triangle id, so the tree is a function of the mesh alone (SPEC §5).
// Layout: one flat node array in depth-first order (a node's left child is the next node), and
// the triangles' boxes copied in leaf order so a leaf's boxes are contiguous.
//
// A caller with a body in another frame transforms its box into the mesh frame (transformed()
// in aabb.hpp with the inverse pose) and grows it by the contact range before querying.
#pragma once

#include <cassert>
#include <cstdint>
#include <vector>

#include "tridem/collision/aabb.hpp"
#include "tridem/geometry/triangle_mesh.hpp"

namespace tridem {

class Bvh {
 public:
  struct Node {
    Aabb box;
    std::uint32_t offset;  // leaf: first slot in the leaf order; inner node: right child's index
    std::uint32_t count;   // leaf: number of triangles (>= 1); inner node: 0
    bool is_leaf() const { return count != 0; }
  };

  // Deepest tree the query stack allows; the median split gives at most 34 levels for 2^32 - 1
  // triangles.
  static constexpr int kMaxDepth = 64;

  Bvh() = default;

  // The tree of the mesh's triangles (leaves hold up to leaf_size of them; values < 1 mean 1).
  // Triangles that reference a missing vertex are a bug (asserted): validate meshes on load.
  static Bvh build(const TriangleMesh& mesh, int leaf_size = 4);

  // Appends to `out` the ids of the triangles whose box overlaps `box` (closed boxes: touching
  // counts), in ascending id order. `out`'s existing contents are kept.
  void query(const Aabb& box, std::vector<std::uint32_t>& out) const;

  // Calls f(id) for each triangle whose box overlaps `box`, without allocating. The order is
  // the tree's leaf order: deterministic, but not ascending (use the vector overload for that).
  template <class F>
  void query(const Aabb& box, F&& f) const;

  std::size_t triangle_count() const { return ids_.size(); }
  std::size_t node_count() const { return nodes_.size(); }
  bool empty() const { return nodes_.empty(); }
  // The root box (all triangles); the empty box for a mesh without triangles.
  Aabb bounds() const { return nodes_.empty() ? empty_aabb() : nodes_.front().box; }
  // Levels from the root to the deepest leaf (1 for a single leaf, 0 when empty).
  int depth() const { return depth_; }
  const std::vector<Node>& nodes() const { return nodes_; }

 private:
  std::vector<Node> nodes_;
  std::vector<std::uint32_t> ids_;  // triangle ids in leaf order (ascending inside each leaf)
  std::vector<Aabb> boxes_;         // boxes_[k] is the box of triangle ids_[k]
  int depth_ = 0;
};

template <class F>
void Bvh::query(const Aabb& box, F&& f) const {
  if (nodes_.empty()) return;
  // Iterative depth-first traversal with a fixed stack: no allocation, no recursion.
  std::uint32_t stack[kMaxDepth];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (!overlaps(node.box, box)) continue;
    if (node.is_leaf()) {
      const std::uint32_t end = node.offset + node.count;
      for (std::uint32_t k = node.offset; k < end; ++k) {
        if (overlaps(boxes_[k], box)) f(ids_[k]);
      }
    } else {
      assert(top + 2 <= kMaxDepth);
      const auto self = static_cast<std::uint32_t>(&node - nodes_.data());
      stack[top++] = node.offset;  // right child, visited second
      stack[top++] = self + 1;     // left child
    }
  }
}

}  // namespace tridem
