// Normal impacts against the closed forms of the linear spring–dashpot with the force clamped at
// zero (never attractive; contact_law.hpp derives them): restitution
//   e = exp(−2ζ acos(ζ)/sqrt(1 − ζ²))  and contact time  t_e = 2 acos(ζ)/(ω0 sqrt(1 − ζ²)),
// ω0 = sqrt(k/m_eff). Convention: the contact starts when the gap reaches ε (δ = 0) and ends when
// the normal force returns to zero (before δ does); e = |v_n after| / |v_n before|.
#include <gtest/gtest.h>

#include <cmath>

#include "scenes.hpp"

namespace tridem {
namespace {

using test::add_cube;
using test::add_floor;
using test::add_sphere;

struct ImpactResult {
  double restitution;
  double contact_time;
  std::size_t max_patches;
};

// Steps until the bodies separate; measures the force-carrying time and the velocities.
ImpactResult run_impact(World& w, BodyId a, BodyId b, double v_before, double t_max) {
  double loaded = 0.0;
  std::size_t max_patches = 0;
  bool touched = false;
  while (w.time() < t_max) {
    EXPECT_TRUE(w.step().ok());
    double fn = 0.0;
    for (const Contact& c : w.contacts()) fn += c.normal_force;
    max_patches = std::max(max_patches, w.contacts().size());
    if (fn > 0.0) {
      loaded += w.time_step();
      touched = true;
    } else if (touched && w.contacts().empty()) {
      break;
    }
  }
  const double va = w.state(a).velocity.z;
  const double vb = b == a ? 0.0 : (w.motion(b) == Motion::free ? w.state(b).velocity.z : 0.0);
  return {std::abs(va - vb) / v_before, loaded, max_patches};
}

// Semi-implicit Euler resolves the contact with ω0·dt = t_e ω0 / 1000 ≈ 3e-3 rad per step; its
// error in e and t_e is O(ω0 dt) ≈ 3e-3 relative. Tolerance 1e-2 relative, plus one step for the
// duration (it is measured in whole steps).
constexpr double kSteps = 1000.0;

TEST(Impact, SphereOnFloor) {
  const double zeta = 0.1, k = 1e4, r = 0.005, rho = 700.0;
  const double m = 4.0 / 3.0 * M_PI * r * r * r * rho;
  WorldSettings s;
  s.gravity = {0, 0, 0};
  s.dt = contact_time_clamped(zeta, m, k) / kSteps;
  World w = test::make_world(s, test::material(k, zeta));
  add_floor(w);
  const BodyId ball = add_sphere(w, r, {0, 0, r + s.contact_range + 1e-5}, {0, 0, -1.0});
  const ImpactResult res = run_impact(w, ball, ball, 1.0, 0.01);
  EXPECT_NEAR(res.restitution, restitution_clamped(zeta), 1e-2 * restitution_clamped(zeta));
  EXPECT_NEAR(res.contact_time, contact_time_clamped(zeta, m, k),
              1e-2 * contact_time_clamped(zeta, m, k) + s.dt);
  EXPECT_EQ(res.max_patches, 1u);  // a sphere on a 2-triangle face: one patch, not two
  EXPECT_GT(w.state(ball).velocity.z, 0.0);
}

TEST(Impact, TwoSpheres) {
  const double zeta = 0.2553, k = 5e4, r = 0.005, rho = 700.0;  // the peers' constants: e = 0.5
  const double m = 4.0 / 3.0 * M_PI * r * r * r * rho;
  const double m_eff = m / 2;
  WorldSettings s;
  s.gravity = {0, 0, 0};
  s.dt = contact_time_clamped(zeta, m_eff, k) / kSteps;
  World w = test::make_world(s, test::material(k, zeta));
  const double gap = s.contact_range + 1e-5;
  const BodyId a = add_sphere(w, r, {0, 0, r + gap / 2}, {0, 0, -1.0});
  const BodyId b = add_sphere(w, r, {0, 0, -r - gap / 2}, {0, 0, 1.0});
  const ImpactResult res = run_impact(w, a, b, 2.0, 0.01);
  EXPECT_NEAR(res.restitution, 0.5, 1e-2 * 0.5);
  EXPECT_NEAR(res.restitution, restitution_clamped(zeta), 1e-2 * 0.5);
  EXPECT_NEAR(res.contact_time, contact_time_clamped(zeta, m_eff, k),
              1e-2 * contact_time_clamped(zeta, m_eff, k) + s.dt);
  // Momentum is conserved exactly by equal and opposite forces (to round-off of the sums).
  EXPECT_NEAR(w.state(a).velocity.z + w.state(b).velocity.z, 0.0, 1e-12);
}

TEST(Impact, MeshCubeLandsFlatWithOnePatch) {
  const double zeta = 0.1, k = 1e4, edge = 0.01, rho = 700.0;
  const double m = edge * edge * edge * rho;
  WorldSettings s;
  s.gravity = {0, 0, 0};
  s.dt = contact_time_clamped(zeta, m, k) / kSteps;
  World w = test::make_world(s, test::material(k, zeta));
  add_floor(w);
  const BodyId cube = add_cube(w, edge, {0, 0, edge / 2 + s.contact_range + 1e-5}, 1, {0, 0, -1.0});
  const ImpactResult res = run_impact(w, cube, cube, 1.0, 0.01);
  EXPECT_EQ(res.max_patches, 1u);  // a flat face on a flat floor is one contact
  EXPECT_NEAR(res.restitution, restitution_clamped(zeta), 1e-2 * restitution_clamped(zeta));
  EXPECT_NEAR(res.contact_time, contact_time_clamped(zeta, m, k),
              1e-2 * contact_time_clamped(zeta, m, k) + s.dt);
  // Landing flat, it must not start to spin (the patch point is the face centre).
  EXPECT_LT(norm(w.state(cube).angular_velocity), 1e-9);
}

}  // namespace
}  // namespace tridem
