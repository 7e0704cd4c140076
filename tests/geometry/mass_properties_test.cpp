// Mass properties against closed forms (STYLE §11: oracles, not demos).
#include "tridem/geometry/mass_properties.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "tridem/geometry/generators.hpp"
#include "tridem/geometry/mesh_validation.hpp"
#include "tridem/math/quat.hpp"

namespace tridem {
namespace {

// Closed forms are exact and the integration is exact up to round-off: a few hundred operations
// per triangle, each rounding by eps = 2.2e-16, leave ~1e-14 relative. 1e-12 is that with a
// margin of 100, and still catches any wrong coefficient (the smallest, 1/120 against 1/60,
// is a factor 2) or a sign error.
constexpr double kExact = 1e-12;

// The axis-aligned box [lo, hi] as 8 vertices and 12 outward triangles, written by hand (not by
// make_box) so that these tests do not depend on the generators.
TriangleMesh box_mesh(const Vec3& lo, const Vec3& hi) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.push_back({(i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z});
  // Vertex i has bits (x, y, z); each face as two counter-clockwise triangles seen from outside.
  m.triangles = {{0, 2, 1}, {1, 2, 3},   // z = lo
                 {4, 5, 6}, {5, 7, 6},   // z = hi
                 {0, 1, 4}, {1, 5, 4},   // y = lo
                 {2, 6, 3}, {3, 6, 7},   // y = hi
                 {0, 4, 2}, {2, 4, 6},   // x = lo
                 {1, 3, 5}, {3, 7, 5}};  // x = hi
  return m;
}

void transform(TriangleMesh& m, const Mat3& r, const Vec3& t) {
  for (Vec3& v : m.vertices) v = r * v + t;
}

// |a - b| <= tol * scale, entry by entry.
void expect_near_mat(const Mat3& a, const Mat3& b, double tol, double scale) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR(a(i, j), b(i, j), tol * scale) << "entry (" << i << ", " << j << ")";
}
void expect_near_vec(const Vec3& a, const Vec3& b, double tol) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

// The inertia of a box of edges (a, b, c) about its centre: m/12 (b^2 + c^2, ...).
Mat3 box_inertia(double m, const Vec3& e) {
  return Mat3::diagonal({m * (e.y * e.y + e.z * e.z) / 12, m * (e.z * e.z + e.x * e.x) / 12,
                         m * (e.x * e.x + e.y * e.y) / 12});
}

// Steiner: the inertia of a body of mass m about a point at offset d from its centre of mass.
Mat3 parallel_axis(const Mat3& i_com, double m, const Vec3& d) {
  return i_com + m * (norm2(d) * Mat3::identity() - outer(d, d));
}

TEST(MassProperties, UnitCube) {
  const TriangleMesh cube = box_mesh({0, 0, 0}, {1, 1, 1});
  ASSERT_TRUE(validate_solid(cube, "cube"));
  const MassProperties mp = mass_properties(cube);
  EXPECT_NEAR(mp.volume, 1.0, kExact);
  EXPECT_NEAR(mp.mass, 1.0, kExact);
  expect_near_vec(mp.center_of_mass, {0.5, 0.5, 0.5}, kExact);
  expect_near_mat(mp.inertia, Mat3::diagonal({1.0 / 6, 1.0 / 6, 1.0 / 6}), kExact, 1.0 / 6);
  expect_near_vec(mp.principal_moments, {1.0 / 6, 1.0 / 6, 1.0 / 6}, kExact / 6);
}

TEST(MassProperties, UnitCubeFarFromTheOrigin) {
  // 1000.5 and the like are exact doubles, so this is exactly a unit cube; integrating about the
  // origin would cancel ~(2e3)^2 / 1 = 4e6 in the second moments (6-7 digits lost), so this
  // holding to 1e-12 shows the reference point is near the mesh.
  const Vec3 far{1e3, -2e3, 5e2};
  TriangleMesh cube = box_mesh({-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5});
  transform(cube, Mat3::identity(), far);
  const MassProperties mp = mass_properties(cube);
  EXPECT_NEAR(mp.volume, 1.0, kExact);
  expect_near_vec(mp.center_of_mass, far, kExact);
  expect_near_mat(mp.inertia, Mat3::diagonal({1.0 / 6, 1.0 / 6, 1.0 / 6}), kExact, 1.0 / 6);
}

// A box a x b x c rotated by R about its centre and moved to D: volume abc, centre D, inertia
// R diag(m (b^2 + c^2) / 12, ...) R^T.
void check_rotated_box(const Vec3& far, double tol) {
  const Vec3 e{1.0, 0.7, 0.4};
  const Mat3 r = to_matrix(Quat::from_axis_angle({1, 2, 3}, 0.9));
  TriangleMesh box = box_mesh(-0.5 * e, 0.5 * e);
  transform(box, r, far);
  const MassProperties mp = mass_properties(box);
  const double v = e.x * e.y * e.z;
  EXPECT_NEAR(mp.volume, v, tol * v);
  expect_near_vec(mp.center_of_mass, far, tol * (1.0 + norm(far)));
  const Mat3 expected = r * box_inertia(v, e) * transpose(r);
  expect_near_mat(mp.inertia, expected, tol, expected(0, 0));
}

TEST(MassProperties, RotatedBox) { check_rotated_box({0, 0, 0}, kExact); }

TEST(MassProperties, RotatedBoxFarFromTheOrigin) {
  // Rotated corners stored near D = 2e3 are rounded to half an ulp there, 1.1e-13, so this mesh
  // is the box only to ~1e-13 of its unit size: the volume (measured off by 1.5e-13) and the
  // inertia (5.8e-13 of the largest moment: it is quadratic in the lengths and sums eight
  // perturbed corners) differ from the closed form by that, not by the integration. The
  // tolerance is 5e-12 (~40 times the coordinate rounding); kExact holds where the
  // coordinates are exact (UnitCubeFarFromTheOrigin, RotatedBox).
  check_rotated_box({1e3, -2e3, 5e2}, 5e-12);
}

TEST(MassProperties, CornerTetrahedron) {
  // The tetrahedron (0,0,0), (1,0,0), (0,1,0), (0,0,1): V = 1/6, COM (1/4, 1/4, 1/4); about the
  // origin int x^2 dV = 1/60 and int xy dV = 1/120, so about the COM (Steiner)
  // I_xx = 2/60 - V (1/16 + 1/16) = 1/80 and I_xy = -(1/120 - V/16) = 1/480; i.e.
  // I = m/80 [[6, 1, 1], [1, 6, 1], [1, 1, 6]].
  TriangleMesh t;
  t.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  t.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  ASSERT_TRUE(validate_solid(t, "tetrahedron"));
  const double density = 3.0;
  const MassProperties mp = mass_properties(t, density);
  const double m = density / 6.0;
  EXPECT_NEAR(mp.volume, 1.0 / 6.0, kExact / 6.0);
  EXPECT_NEAR(mp.mass, m, kExact * m);
  expect_near_vec(mp.center_of_mass, {0.25, 0.25, 0.25}, kExact);
  const Mat3 expected = (m / 80.0) * Mat3{{6, 1, 1, 1, 6, 1, 1, 1, 6}};
  expect_near_mat(mp.inertia, expected, kExact, expected(0, 0));
  // Eigenvalues of [[6,1,1],[1,6,1],[1,1,6]]: 5, 5 (any axis normal to (1,1,1)) and 8.
  expect_near_vec(mp.principal_moments, (m / 80.0) * Vec3{5, 5, 8}, kExact * m / 10);
  const Vec3 diag = normalized(Vec3{1, 1, 1});
  EXPECT_NEAR(std::abs(dot(mp.principal_axes.column(2), diag)), 1.0, kExact);
}

TEST(MassProperties, BoxOfDensity) {
  // m = rho a b c and I = diag(m (b^2 + c^2) / 12, ...), about the centre of a box off-origin.
  const Vec3 e{0.3, 0.5, 1.1};
  const Vec3 lo{0.2, -0.4, 1.0};
  const double rho = 700.0;
  const MassProperties mp = mass_properties(box_mesh(lo, lo + e), rho);
  const double m = rho * e.x * e.y * e.z;
  EXPECT_NEAR(mp.mass, m, kExact * m);
  expect_near_vec(mp.center_of_mass, lo + 0.5 * e, kExact);
  const Mat3 expected = box_inertia(m, e);
  expect_near_mat(mp.inertia, expected, kExact, expected(2, 2));
  // Ascending: about z (the two short edges), y, then x (the longest two).
  expect_near_vec(mp.principal_moments, {expected(2, 2), expected(1, 1), expected(0, 0)},
                  kExact * expected(0, 0));
}

TEST(MassProperties, ConcaveLShapedPrism) {
  // The L = box A [0,3]x[0,1]x[0,h] united with box B [0,1]x[1,2.5]x[0,h]: built as one mesh of
  // the L polygon extruded along z (the reflex corner (1,1) fans both caps), checked against
  // the two boxes combined by the parallel-axis theorem.
  const double h = 0.7;
  const std::vector<Vec3> poly = {{0, 0, 0}, {3, 0, 0},   {3, 1, 0},
                                  {1, 1, 0}, {1, 2.5, 0}, {0, 2.5, 0}};  // counter-clockwise
  std::vector<Triangle> soup;
  const Vec3 up{0, 0, h};
  for (int i : {4, 5, 0, 1}) {  // fan from the reflex vertex 3
    const Vec3 a = poly[3], b = poly[i], c = poly[(i + 1) % 6];
    soup.push_back({a + up, b + up, c + up});  // top, normal +z
    soup.push_back({a, c, b});                 // bottom, normal -z
  }
  for (int i = 0; i < 6; ++i) {  // sides: the edge direction times z points outward
    const Vec3 a = poly[i], b = poly[(i + 1) % 6];
    soup.push_back({a, b, b + up});
    soup.push_back({a, b + up, a + up});
  }
  const TriangleMesh l = weld(soup);
  ASSERT_TRUE(validate_solid(l, "L prism"));

  const double rho = 2.0;
  const Vec3 ea{3, 1, h}, eb{1, 1.5, h};
  const Vec3 ca{1.5, 0.5, h / 2}, cb{0.5, 1.75, h / 2};
  const double ma = rho * ea.x * ea.y * ea.z, mb = rho * eb.x * eb.y * eb.z, m = ma + mb;
  const Vec3 c = (ma * ca + mb * cb) / m;
  const Mat3 expected = parallel_axis(box_inertia(ma, ea), ma, ca - c) +
                        parallel_axis(box_inertia(mb, eb), mb, cb - c);

  const MassProperties mp = mass_properties(l, rho);
  EXPECT_NEAR(mp.mass, m, kExact * m);
  expect_near_vec(mp.center_of_mass, c, kExact);
  expect_near_mat(mp.inertia, expected, kExact, expected(2, 2));
  EXPECT_GT(std::abs(expected(0, 1)), 0.1 * expected(2, 2));  // the product is not trivially 0
}

TEST(MassProperties, PrincipalAxesRecoverTheRotation) {
  // Box edges x 1.2 > y 0.8 > z 0.5 give ascending moments about x (m (0.8^2 + 0.5^2) / 12), y,
  // z: the principal axes must be R e_x, R e_y, R e_z up to sign, right-handed, and reassemble
  // the tensor.
  const Vec3 e{1.2, 0.8, 0.5};
  const Mat3 r = to_matrix(Quat::from_axis_angle({-0.3, 0.5, 0.8}, 2.1));
  TriangleMesh box = box_mesh(-0.5 * e, 0.5 * e);
  transform(box, r, {0.1, 0.2, -0.3});
  const MassProperties mp = mass_properties(box);
  const Mat3& q = mp.principal_axes;
  EXPECT_NEAR(determinant(q), 1.0, kExact);
  // Distinct moments (gaps ~0.1 of the largest) pin each axis to round-off over the gap.
  const int body_axis[3] = {0, 1, 2};
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(std::abs(dot(q.column(k), r.column(body_axis[k]))), 1.0, kExact) << "axis " << k;
  EXPECT_LT(mp.principal_moments.x, mp.principal_moments.y);
  EXPECT_LT(mp.principal_moments.y, mp.principal_moments.z);
  const Mat3 rebuilt = q * Mat3::diagonal(mp.principal_moments) * transpose(q);
  expect_near_mat(rebuilt, mp.inertia, kExact, mp.principal_moments.z);
  expect_near_mat(q * transpose(q), Mat3::identity(), kExact, 1.0);
}

TEST(MassProperties, PrincipalAxisSignsAreFixed) {
  // The largest component of axes 0 and 1 is positive, whatever signs the eigensolver picked
  // (so the body frame is a function of the tensor); checked over 24 orientations, enough to
  // meet both signs from the solver.
  const Vec3 e{1.2, 0.8, 0.5};
  for (int i = 0; i < 24; ++i) {
    const Mat3 r =
        to_matrix(Quat::from_axis_angle({std::sin(i * 1.3), std::cos(i * 0.7), 0.4}, 0.37 * i));
    TriangleMesh box = box_mesh(-0.5 * e, 0.5 * e);
    transform(box, r, {0, 0, 0});
    const Mat3 q = mass_properties(box).principal_axes;
    EXPECT_NEAR(determinant(q), 1.0, kExact);
    for (int k = 0; k < 2; ++k) {
      const Vec3 a = q.column(k);
      int big = 0;
      for (int j = 1; j < 3; ++j)
        if (std::abs(a[j]) > std::abs(a[big])) big = j;
      EXPECT_GT(a[big], 0.0) << "orientation " << i << " axis " << k;
    }
  }
}

TEST(MassProperties, IcosphereConvergesToTheBall) {
  // An inscribed polyhedron: its volume rises toward 4/3 pi r^3 with each subdivision, and the
  // error, O(h^2) in the edge length h which halves per level, falls about 4-fold (3.5 to 4.5
  // once past the coarse icosahedron). Its inertia tends to 2/5 m r^2 at the same rate.
  const double r = 0.3;
  const double ball = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  double previous_error = 0.0;
  for (int s = 0; s <= 6; ++s) {
    Result<TriangleMesh> sphere = make_icosphere(r, s);
    ASSERT_TRUE(sphere);
    const MassProperties mp = mass_properties(*sphere);
    const double error = ball - mp.volume;
    EXPECT_GT(error, 0.0) << "level " << s;
    if (s > 0) {
      EXPECT_LT(error, previous_error) << "level " << s;
      if (s >= 2) {
        EXPECT_GT(previous_error / error, 3.5) << "level " << s;
        EXPECT_LT(previous_error / error, 4.5) << "level " << s;
      }
    }
    previous_error = error;
    if (s == 6) {
      // At level 6 the volume error is 1.35e-4 relative and I / (2/5 m r^2) - 1 = -9.0e-5
      // (measured): both O(h^2), the moment error about 2/3 of the volume error. The bounds,
      // 2e-4 for both, fail a method off by more than 1.5x. The icosahedral symmetry makes the
      // tensor isotropic to round-off.
      EXPECT_LT(error / ball, 2e-4);
      const double sphere_moment = 0.4 * mp.mass * r * r;
      for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(mp.principal_moments[k], sphere_moment, 2e-4 * sphere_moment);
      EXPECT_NEAR(mp.principal_moments.x, mp.principal_moments.z, kExact * sphere_moment);
      expect_near_vec(mp.center_of_mass, {0, 0, 0}, kExact * r);
    }
  }
}

TEST(MassProperties, EmptyMeshGivesZero) {
  const MassProperties mp = mass_properties(TriangleMesh{});
  EXPECT_EQ(mp.volume, 0.0);
  EXPECT_EQ(mp.mass, 0.0);
  EXPECT_EQ(mp.inertia, Mat3::zero());
}

}  // namespace
}  // namespace tridem
