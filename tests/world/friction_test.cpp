// Friction, rolling and rolling resistance against their closed forms. An incline of angle θ is
// modelled by tilting gravity, g = 9.81 (sin θ, 0, −cos θ), over a horizontal floor: the same
// physics in the incline's frame.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "scenes.hpp"

namespace tridem {
namespace {

using test::add_cube;
using test::add_floor;
using test::add_sphere;

constexpr double g = 9.81;
constexpr double deg = std::numbers::pi / 180.0;

WorldSettings incline(double theta) {
  WorldSettings s;
  s.gravity = {g * std::sin(theta), 0.0, -g * std::cos(theta)};
  return s;
}

// The block tests use the study's damping: ζ_n = 0.1 and no tangential damping. A block on a slope
// carries the friction couple by moving its centre of pressure beyond the kern of its face, so
// part of the face leaves the contact range; the flat patch's Winkler foundation keeps a fixed
// stiffness per area (k over the patch's reference area), which keeps the law conservative there
// and the block at rest (with κ = k over the current in-range area it chattered and crept).
Material block_material(double k, double mu) {
  Material m = test::material(k, 0.1, mu);
  m.tangential_damping = 0.0;
  return m;
}

// Tilt of a body from its start: the rotation angle of its orientation quaternion.
double tilt(const BodyState& s) {
  return 2.0 * std::acos(std::min(1.0, std::abs(s.orientation.w)));
}

// A cube resting on the floor at its equilibrium gap: δ = m g cos θ / k.
BodyId cube_at_rest(World& w, double edge, double k, double rho, double theta, int divisions = 1) {
  const double m = edge * edge * edge * rho;
  const double delta = m * g * std::cos(theta) / k;
  return add_cube(w, edge, {0, 0, edge / 2 + w.settings().contact_range - delta}, divisions);
}

TEST(Incline, CubeStaysBelowTheFrictionAngle) {
  // tan 20° = 0.364 < μ = 0.5: stiction holds. The Cundall–Strack spring stretches to
  // ξ = m g sin θ / k_t = 8e-7 m, with an overshoot while it loads from zero (measured 3e-6 m in
  // all); allow 5e-6 m, far below the 0.15 m a frictionless cube would slide in the same 0.3 s.
  const double theta = 20 * deg, k = 1e4, rho = 700, edge = 0.01;
  World w = test::make_world(incline(theta), block_material(k, 0.5));
  add_floor(w);
  const BodyId cube = cube_at_rest(w, edge, k, rho, theta);
  const Vec3 x0 = w.state(cube).position;
  ASSERT_TRUE(w.run_until(0.3).ok());
  EXPECT_LT(std::abs(w.state(cube).position.x - x0.x), 5e-6);
  EXPECT_LT(norm(w.state(cube).velocity), 1e-4);
  EXPECT_LT(norm(w.state(cube).angular_velocity), 1e-2);
  EXPECT_LT(tilt(w.state(cube)), 1e-3);
}

// Sliding acceleration measured from the velocity between t1 and t2.
double sliding_acceleration(World& w, BodyId body, double t1, double t2) {
  EXPECT_TRUE(w.run_until(t1).ok());
  const double v1 = w.state(body).velocity.x;
  EXPECT_TRUE(w.run_until(t2).ok());
  return (w.state(body).velocity.x - v1) / (t2 - t1);
}

TEST(Incline, CubeSlidesAboveTheFrictionAngle) {
  // tan 35° = 0.70 > μ = 0.5: a = g (sin θ − μ cos θ) = 1.609 m/s². Once sliding, the friction
  // force is exactly μ F_n and F_n = m g cos θ up to the normal spring's small oscillation, so 1 %.
  const double theta = 35 * deg, mu = 0.5, k = 1e4, rho = 700, edge = 0.01;
  World w = test::make_world(incline(theta), block_material(k, mu));
  add_floor(w);
  const BodyId cube = cube_at_rest(w, edge, k, rho, theta);
  const double a = sliding_acceleration(w, cube, 0.05, 0.25);
  const double expected = g * (std::sin(theta) - mu * std::cos(theta));
  EXPECT_NEAR(a, expected, 1e-2 * expected);
  // It slides flat and does not tumble: the friction torque μ F_n h is carried by the centre of
  // pressure moving 2.75 mm ahead of the centre, at a tilt of 3e-4 rad (measured); 1e-3 rad.
  EXPECT_LT(tilt(w.state(cube)), 1e-3);
}

TEST(Incline, SphereRollsWithoutSlip) {
  // Rolling without slip on a lever arm l = R + d/2 (the contact point sits in the gap d,
  // SPEC §2): a = g sin θ / (1 + I/(m l²)), I = 2/5 m R²; for l = R it is 5/7 g sin θ. No slip
  // needs tan θ <= (1 + m l²/I) μ ≈ 7/2 μ: tan 10° = 0.18 < 1.75. The tangential spring's
  // oscillation averages out over the 0.2 s window: 1 %.
  const double theta = 10 * deg, k = 1e4, r = 0.005, rho = 700, eps = 0.001;
  World w = test::make_world(incline(theta), test::material(k, 0.1, 0.5));
  add_floor(w);
  const double m = 4.0 / 3.0 * M_PI * r * r * r * rho;
  const double delta = m * g * std::cos(theta) / k;
  const BodyId ball = add_sphere(w, r, {0, 0, r + eps - delta});
  const double a = sliding_acceleration(w, ball, 0.05, 0.25);
  const double d = eps - delta;
  const double l = r + d / 2;
  const double expected = g * std::sin(theta) / (1.0 + 0.4 * r * r / (l * l));
  EXPECT_NEAR(a, expected, 1e-2 * expected);
  // And it rolls: ω l = v.
  EXPECT_NEAR(w.state(ball).angular_velocity.y * l, w.state(ball).velocity.x,
              1e-2 * w.state(ball).velocity.x);
}

TEST(RollingResistance, SphereStopsAfterTheClosedFormDistance) {
  // Ai et al. (2011) model A on a flat floor: deceleration a = μ_r g (R/l)/(1 + I/(m l²)) and
  // distance (v0² + v*²)/(2a), v* = ω0 l the regularisation speed (rolling_stop_distance()).
  // The tangential spring and the time step add O(1e-3); 2 %.
  const double k = 1e4, r = 0.005, rho = 700, eps = 0.001, mu_r = 0.1, v0 = 0.3;
  WorldSettings s;
  World w = test::make_world(s, test::material(k, 0.1, 0.5, mu_r));
  add_floor(w, 2.0);
  const double m = 4.0 / 3.0 * M_PI * r * r * r * rho;
  const double delta = m * g / k;
  const double l = r + (eps - delta) / 2;
  const BodyId ball = add_sphere(w, r, {0, 0, r + eps - delta}, {v0, 0, 0}, {0, v0 / l, 0});
  ASSERT_TRUE(w.run_until(1.0).ok());
  EXPECT_LT(std::abs(w.state(ball).velocity.x), 1e-3);  // stopped (creeping at most)
  RollingStop p;
  p.initial_speed = v0;
  p.gravity = g;
  p.mu_roll = mu_r;
  p.rolling_omega0 = default_rolling_omega0;
  p.radius = r;
  p.lever_arm = l;
  p.rolling_radius = r;
  const double expected = rolling_stop_distance(p);
  EXPECT_NEAR(w.state(ball).position.x, expected, 2e-2 * expected);
}

TEST(ObliqueImpact, FullySlidingReboundMatchesImpulseFormulas) {
  // Sliding throughout the contact (checked below): the tangential impulse is μ times the normal
  // one, J_n = m v_n (1 + e). So v_t' = v_t − μ (1 + e) v_n and ω' = μ (1 + e) v_n m l / I with
  // the lever l = R + d/2 (SPEC §2). d varies over the contact from ε to its minimum d_min, so l
  // spans 1.7 % here; the mean of the two ends is within 0.5 % of the force-weighted mean.
  // e from the clamped closed form. Tolerance 1 %.
  const double zeta = 0.1, k = 1e4, r = 0.005, rho = 700, eps = 0.001, mu = 0.1;
  const double vt = 3.0, vn = 1.0;
  WorldSettings s;
  s.gravity = {0, 0, 0};
  const double m = 4.0 / 3.0 * M_PI * r * r * r * rho;
  s.dt = contact_time_clamped(zeta, m, k) / 1000;
  World w = test::make_world(s, test::material(k, zeta, mu));
  add_floor(w, 2.0);
  const BodyId ball = add_sphere(w, r, {0, 0, r + eps + 1e-5}, {vt, 0, -vn});
  bool touched = false;
  double d_min = eps;
  int loaded = 0, sticking = 0;
  while (w.time() < 0.01) {
    ASSERT_TRUE(w.step().ok());
    if (!w.contacts().empty()) {
      touched = true;
      if (w.contacts()[0].normal_force > 0.0) ++loaded, sticking += !w.contacts()[0].sliding;
      d_min = std::min(d_min, eps - w.contacts()[0].penetration);
    } else if (touched) {
      break;
    }
  }
  ASSERT_TRUE(touched);
  // The Cundall–Strack spring needs μ F_n / (k_t v_t dt) ≈ 8 steps after touch-down (where the
  // dashpot alone gives F_n = 2ζ sqrt(m k) v_n) to reach the Coulomb limit; after that it slides
  // to the end. The impulse lost in those steps is ~½ · 8/1000 of the total: 0.4 %, within 1 %.
  EXPECT_LE(sticking, 12);
  EXPECT_GT(loaded, 900);
  const double e = restitution_clamped(zeta);
  const double l = r + (eps + d_min) / 4;  // mean lever over the contact, between the extremes
  const double inertia = 0.4 * m * r * r;
  EXPECT_NEAR(w.state(ball).velocity.z, e * vn, 1e-2 * e * vn);
  EXPECT_NEAR(w.state(ball).velocity.x, vt - mu * (1 + e) * vn, 1e-2 * vt);
  const double omega = mu * (1 + e) * vn * m * l / inertia;
  EXPECT_NEAR(w.state(ball).angular_velocity.y, omega, 1e-2 * omega);
}

}  // namespace
}  // namespace tridem
