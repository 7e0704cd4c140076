// Narrow phase: contact patches between two bodies (SPEC §2). Pure functions: geometry in,
// patches out. The world owns the bodies, the candidate search and the patches' history.
//
// A contact *element* is a triangle pair (or a sphere and a triangle, or two spheres) within the
// contact range ε. Elements of one body pair are grouped into *patches*: connected contact regions
// (elements whose triangles share a vertex and whose normals agree within 60 degrees). Each patch
// is one contact for the force law: one normal (from B towards A), one point, one signed
// distance d (penetration δ = ε − d).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "tridem/geometry/triangle.hpp"
#include "tridem/geometry/triangle_mesh.hpp"
#include "tridem/math/vec3.hpp"

namespace tridem {

struct PatchGeometry {
  Vec3 normal{};          // unit, from B towards A
  Vec3 point{};           // world; in the gap, about d/2 off each surface
  double distance = 0.0;  // signed gap d: min over the patch's elements (< 0: surfaces overlap)
  double area = 0.0;      // projected overlap area of near-parallel faces (0 for a point contact)
  std::uint32_t elements = 0;  // contact elements merged into the patch
  // Index into the `previous` patches passed in that this patch continues, or -1 for a new one.
  std::int32_t previous = -1;
};

// The previous step's patches of the same body pair: a patch is continued when it lies near and
// points the same way. A continued patch measures overlap (d < 0) along its remembered normal,
// so its normal never flips and its depth grows smoothly (SPEC §2).
struct PreviousPatch {
  Vec3 normal{};
  Vec3 point{};
};

// A mesh placed in the world: world-space vertices and per-triangle world boxes (computed once per
// step by the world), and the body's topology.
struct MeshView {
  std::span<const Vec3> vertices;                            // world frame
  std::span<const std::array<std::uint32_t, 3>> triangles;   // indices into vertices
  std::span<const Aabb> triangle_boxes;                      // world frame, not grown
  Triangle triangle(std::uint32_t t) const {
    const auto& i = triangles[t];
    return {vertices[i[0]], vertices[i[1]], vertices[i[2]]};
  }
};

// Scratch memory reused between calls (no allocation in the step after warm-up).
struct NarrowPhaseScratch;

// Two spheres: at most one patch.
bool sphere_sphere(const Vec3& centre_a, double radius_a, const Vec3& centre_b, double radius_b,
                   double range, PatchGeometry& out);

// A sphere (A) against the candidate triangles of a mesh (B). Appends patches to `out`.
void sphere_mesh(const Vec3& centre, double radius, const MeshView& mesh,
                 std::span<const std::uint32_t> candidate_triangles, double range,
                 std::span<const PreviousPatch> previous, NarrowPhaseScratch& scratch,
                 std::vector<PatchGeometry>& out);

// Two meshes: candidate triangle pairs (a, b) whose range-grown boxes overlap. Appends patches.
struct TrianglePair {
  std::uint32_t a, b;
};
void mesh_mesh(const MeshView& mesh_a, const MeshView& mesh_b,
               std::span<const TrianglePair> candidates, double range,
               std::span<const PreviousPatch> previous, NarrowPhaseScratch& scratch,
               std::vector<PatchGeometry>& out);

}  // namespace tridem
