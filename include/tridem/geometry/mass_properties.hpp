// Mass properties of a closed, outward-oriented triangle mesh of uniform density, by exact
// volume integration (divergence theorem: Eberly, "Polyhedral Mass Properties (Revisited)", 2002,
// after Mirtich 1996). Exact up to floating-point round-off for any closed polyhedron, convex or
// not.
#pragma once

#include "tridem/geometry/triangle_mesh.hpp"
#include "tridem/math/mat3.hpp"
#include "tridem/math/vec3.hpp"

namespace tridem {

struct MassProperties {
  double volume = 0.0;          // m^3
  double mass = 0.0;            // kg, = density * volume
  Vec3 center_of_mass{};        // m, in the mesh's frame
  Mat3 inertia = Mat3::zero();  // kg m^2, about the centre of mass, in the mesh's frame
  Vec3 principal_moments{};     // kg m^2, ascending
  // Columns are the principal axes (unit, right-handed: det = +1), in the order of the moments:
  // inertia = principal_axes * diag(principal_moments) * principal_axes^T. The signs are fixed:
  // the largest component of the first two axes is positive, the third is their cross product.
  Mat3 principal_axes = Mat3::identity();
};

// The mesh must be closed and outward-oriented (validate_solid); for other meshes the result
// is meaningless. density in kg/m^3.
MassProperties mass_properties(const TriangleMesh& mesh, double density = 1.0);

}  // namespace tridem
