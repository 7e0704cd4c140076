// Exact polyhedral mass properties: Eberly, "Polyhedral Mass Properties (Revisited)", Geometric
// Tools 2002 (the divergence-theorem reduction of Mirtich, JGT 1(2), 1996, to one pass over the
// triangles). For each triangle the surface integrals of the monomials 1, x, y, z, x^2, y^2,
// z^2, xy, yz, zx are closed-form polynomials of its corners; summed they give the volume
// integrals exactly (up to round-off) for any closed polyhedron, convex or not.
#include "tridem/geometry/mass_properties.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace tridem {

namespace {

// Eberly's "Subexpressions": for the corner coordinates w0, w1, w2 along one axis,
// f1 = sum w_i, f2 = sum_{i<=j} w_i w_j, f3 = sum_{i<=j<=k} w_i w_j w_k and
// g_i = f2 + w_i (f1 + w_i).
struct Sub {
  double f1, f2, f3, g0, g1, g2;
};
Sub subexpressions(double w0, double w1, double w2) {
  const double t0 = w0 + w1;
  const double t1 = w0 * w0;
  const double t2 = t1 + w1 * t0;
  Sub s;
  s.f1 = t0 + w2;
  s.f2 = t2 + w2 * s.f1;
  s.f3 = w0 * t1 + w1 * t2 + w2 * s.f2;
  s.g0 = s.f2 + w0 * (s.f1 + w0);
  s.g1 = s.f2 + w1 * (s.f1 + w1);
  s.g2 = s.f2 + w2 * (s.f1 + w2);
  return s;
}

}  // namespace

MassProperties mass_properties(const TriangleMesh& mesh, double density) {
  MassProperties mp;
  const std::size_t nv = mesh.vertices.size();
  if (nv == 0) return mp;

  // Integrate about the vertex mean r, not the origin: the integrands are cubic in the
  // coordinates, so for a mesh of size L at distance D the terms would be ~D^3 while the result
  // is ~L^3 (first moments) or L^5 (inertia), losing log10((D/L)^2) digits to cancellation.
  Vec3 r{0, 0, 0};
  for (const Vec3& v : mesh.vertices) r += v;
  r /= static_cast<double>(nv);

  // intg = {1, x, y, z, x^2, y^2, z^2, xy, yz, zx} integrated over the volume (times 6, 24, ...).
  double intg[10] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  for (const auto& t : mesh.triangles) {
    if (t[0] >= nv || t[1] >= nv || t[2] >= nv) continue;  // not a solid; see the header
    const Vec3 p0 = mesh.vertices[t[0]] - r;
    const Vec3 p1 = mesh.vertices[t[1]] - r;
    const Vec3 p2 = mesh.vertices[t[2]] - r;
    // d = (p1 - p0) x (p2 - p0): the area normal (outward for a counter-clockwise triangle).
    const Vec3 d = cross(p1 - p0, p2 - p0);
    const Sub sx = subexpressions(p0.x, p1.x, p2.x);
    const Sub sy = subexpressions(p0.y, p1.y, p2.y);
    const Sub sz = subexpressions(p0.z, p1.z, p2.z);
    intg[0] += d.x * sx.f1;
    intg[1] += d.x * sx.f2;
    intg[2] += d.y * sy.f2;
    intg[3] += d.z * sz.f2;
    intg[4] += d.x * sx.f3;
    intg[5] += d.y * sy.f3;
    intg[6] += d.z * sz.f3;
    intg[7] += d.x * (p0.y * sx.g0 + p1.y * sx.g1 + p2.y * sx.g2);
    intg[8] += d.y * (p0.z * sy.g0 + p1.z * sy.g1 + p2.z * sy.g2);
    intg[9] += d.z * (p0.x * sz.g0 + p1.x * sz.g1 + p2.x * sz.g2);
  }
  constexpr double kMult[10] = {1.0 / 6,  1.0 / 24, 1.0 / 24,  1.0 / 24,  1.0 / 60,
                                1.0 / 60, 1.0 / 60, 1.0 / 120, 1.0 / 120, 1.0 / 120};
  for (int i = 0; i < 10; ++i) intg[i] *= kMult[i];

  mp.volume = intg[0];
  mp.mass = density * mp.volume;
  if (!(mp.volume != 0.0) || !std::isfinite(mp.volume)) {
    // No volume: no centre of mass to speak of; report the reference point and zero inertia.
    mp.center_of_mass = r;
    return mp;
  }
  const Vec3 c{intg[1] / intg[0], intg[2] / intg[0], intg[3] / intg[0]};  // relative to r
  mp.center_of_mass = r + c;

  // Inertia about the centre of mass, I = int (|s|^2 1 - s s^T) dV with s = x - c: the second
  // moments about r shifted by the parallel-axis theorem (Steiner), then scaled by the density.
  const double v = intg[0];
  const double ixx = intg[5] + intg[6] - v * (c.y * c.y + c.z * c.z);
  const double iyy = intg[4] + intg[6] - v * (c.z * c.z + c.x * c.x);
  const double izz = intg[4] + intg[5] - v * (c.x * c.x + c.y * c.y);
  const double ixy = -(intg[7] - v * c.x * c.y);
  const double iyz = -(intg[8] - v * c.y * c.z);
  const double izx = -(intg[9] - v * c.z * c.x);
  mp.inertia = density * Mat3{{ixx, ixy, izx, ixy, iyy, iyz, izx, iyz, izz}};

  // Principal axes: the symmetric eigenproblem (Eigen's QL on the tridiagonal form, accurate to
  // round-off relative to the largest moment; eigenvalues come ascending).
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = mp.inertia(i, j);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(m);
  if (eig.info() != Eigen::Success) return mp;  // only for non-finite input
  const Eigen::Vector3d lambda = eig.eigenvalues();
  const Eigen::Matrix3d q = eig.eigenvectors();
  mp.principal_moments = {lambda(0), lambda(1), lambda(2)};
  // A fixed sign per axis (its largest component positive) makes the frame a function of the
  // tensor alone, not of the solver's choice; the third axis is the cross product of the first
  // two, so the frame is right-handed (det = +1) and orthonormal to round-off.
  Vec3 axis[2];
  for (int k = 0; k < 2; ++k) {
    Vec3 a{q(0, k), q(1, k), q(2, k)};
    int big = 0;
    for (int i = 1; i < 3; ++i)
      if (std::abs(a[i]) > std::abs(a[big])) big = i;
    if (a[big] < 0.0) a = -a;
    axis[k] = normalized(a);
  }
  const Vec3 third = normalized(cross(axis[0], axis[1]));
  mp.principal_axes = Mat3::from_columns(axis[0], axis[1], third);
  return mp;
}

}  // namespace tridem
