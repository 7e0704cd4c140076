// Validation of a mesh meant to be a rigid solid (a particle or an obstacle).
#pragma once

#include <string>
#include <string_view>

#include "tridem/core/result.hpp"
#include "tridem/geometry/triangle_mesh.hpp"

namespace tridem {

struct MeshCheck {
  bool closed = false;  // every edge shared by exactly two triangles, in opposite directions
  std::size_t boundary_edges = 0;      // edges used by one triangle only (holes)
  std::size_t non_manifold_edges = 0;  // edges used by three or more triangles
  std::size_t misoriented_edges = 0;   // edges used twice in the same direction
  // Repeated index, or area <= 5e-13 d^2, d the bounding-box diagonal (where the computed normal
  // is at the mercy of round-off; see mesh_validation.cpp).
  std::size_t degenerate_triangles = 0;
  std::size_t bad_indices = 0;          // index past the vertex array
  std::size_t non_finite_vertices = 0;  // NaN or infinite coordinates
  // > 0 for an outward-oriented closed mesh; |V| <= 1e-12 S d (S the surface area) is "zero".
  double signed_volume = 0.0;
  // Empty when the mesh is a valid solid; otherwise the first defect in words, in the priority
  // empty, bad index, non-finite, degenerate, non-manifold, open, misoriented, inverted, zero
  // volume, with its count and an example, e.g.
  // "open: 3 boundary edges (first between vertices 4 and 7, in triangle 12)".
  std::string defect;
};

// Inspects the mesh without refusing anything (mesh-info reports this).
MeshCheck check_mesh(const TriangleMesh& mesh);

// Refuses a mesh that is not a valid solid: empty, non-finite, bad index, degenerate triangle,
// open, non-manifold, inconsistently oriented, inverted (negative volume) or zero volume.
// The message starts with `source` (a file name or a description) and names the defect.
Result<void> validate_solid(const TriangleMesh& mesh, std::string_view source);

}  // namespace tridem
