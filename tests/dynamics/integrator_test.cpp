// Tests of the rigid-body integrator against closed forms (STYLE §11). Every tolerance is derived
// in the comment beside it; where a property could hold by accident, a deliberately broken
// integrator written below is put through the same check and must fail it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <vector>

#include "tridem/dynamics/integrator.hpp"
#include "tridem/dynamics/rigid_body.hpp"
#include "tridem/math/mat3.hpp"
#include "tridem/math/quat.hpp"
#include "tridem/math/random.hpp"
#include "tridem/math/vec3.hpp"

namespace tridem {
namespace {

constexpr double eps = DBL_EPSILON;  // 2.2e-16
constexpr double pi = std::numbers::pi;
constexpr Vec3 zero{0, 0, 0};

// A 0.5 g wood sphere (SPEC §6): R = 5.55 mm, I = 2/5 m R².
constexpr double sphere_mass = 0.5e-3;
constexpr double sphere_radius = 5.55e-3;
constexpr double sphere_moment = 0.4 * sphere_mass * sphere_radius * sphere_radius;

Vec3 body_omega(const BodyState& s) { return rotate(conjugate(s.orientation), s.angular_velocity); }
Vec3 cwise_mul(const Vec3& a, const Vec3& b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
Vec3 cwise_div(const Vec3& a, const Vec3& b) { return {a.x / b.x, a.y / b.y, a.z / b.z}; }

// max |RᵀR − 1|: zero for an orthonormal matrix.
double orthonormality_defect(const Mat3& r) {
  const Mat3 d = transpose(r) * r - Mat3::identity();
  double worst = 0.0;
  for (double v : d.m) worst = std::max(worst, std::fabs(v));
  return worst;
}
double max_abs_diff(const Mat3& a, const Mat3& b) {
  double worst = 0.0;
  for (int i = 0; i < 9; ++i) worst = std::max(worst, std::fabs(a.m[i] - b.m[i]));
  return worst;
}
Quat random_orientation(Random& rng) {
  return Quat::from_axis_angle(rng.unit_vector(), rng.uniform(0.0, 2.0 * pi));
}

// --- Deliberately broken rotation steppers: each must fail a check the real one passes. -------
// Explicit (forward) Euler on Euler's equations I ω̇_b = −ω_b × Iω_b, the orientation advanced
// exactly with the old ω_b. It has the gyroscopic term but its energy grows every step by
// h²/2 |ω̇|²_I (E(ω + hf) = E + h ∇E·f + O(h²) with ∇E·f = 0), a drift.
void explicit_euler_rotation(BodyState& s, const BodyInertia& m, double dt) {
  const Vec3 w = body_omega(s);
  const Vec3 dw = cwise_div(-cross(w, cwise_mul(m.inertia, w)), m.inertia);
  const double n = norm(w);
  const Quat step = n > 0 ? Quat::from_axis_angle(w, n * dt) : Quat{};
  s.orientation = normalized(s.orientation * step);
  s.angular_velocity = rotate(s.orientation, w + dt * dw);
}
// The gyroscopic term forgotten: ω_b += h I⁻¹τ_b only, i.e. a torque-free ω_b stays constant.
void no_gyroscopic_rotation(BodyState& s, double dt) {
  const Vec3 w = body_omega(s);
  const double n = norm(w);
  const Quat step = n > 0 ? Quat::from_axis_angle(w, n * dt) : Quat{};
  s.orientation = normalized(s.orientation * step);
  s.angular_velocity = rotate(s.orientation, w);
}

// ---------------------------------------------------------------------------------------------
TEST(FreeFall, MatchesTheDiscreteClosedFormToRoundOff) {
  // Symplectic Euler under constant g (no force): v_k = v_{k-1} + h g, x_k = x_{k-1} + h v_k, so
  //   v_n = v0 + n h g,   x_n = x0 + n h v0 + g h² n(n+1)/2   (Σ_{k=1..n} k = n(n+1)/2).
  const BodyInertia m = BodyInertia::of(sphere_mass, {sphere_moment, sphere_moment, sphere_moment});
  const Vec3 g{0.0, 0.0, -9.81}, x0{0.1, -0.2, 1.5}, v0{0.3, 0.05, 2.0};
  const double h = 1e-4;
  const int n = 10000;
  BodyState s{x0, {}, v0, zero};
  for (int k = 0; k < n; ++k) integrate_free(s, m, zero, zero, g, h);

  const double dn = n;
  const Vec3 v_exact = v0 + (dn * h) * g;
  const Vec3 x_exact = x0 + (dn * h) * v0 + (h * h * dn * (dn + 1) / 2) * g;
  // Round-off: each of the n additions v += fl(h g) errs by ≤ eps/2 |v|, and fl(h g) itself by
  // ≤ eps/2 |h g| (n times), so |δv_n| ≤ n eps (v_max + h|g|). x_k = x_{k−1} + h v_k inherits
  // h |δv_k| ≤ h k eps v_max per step (Σ ≤ h n²/2 eps v_max = t n/2 eps v_max) plus its own
  // eps/2 (|x| + h v_max) per step. v_max = |v0| + |g| t < 12 m/s, |x| < 3 m, t = 1 s.
  const double v_max = 12.0, x_max = 3.0, t = dn * h;
  const double tol_v = dn * eps * (v_max + h * 9.81);
  const double tol_x = (t * dn / 2 * v_max + dn * (x_max + h * v_max)) * eps;
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(s.velocity[i], v_exact[i], tol_v) << i;
    EXPECT_NEAR(s.position[i], x_exact[i], tol_x) << i;
  }
  // Drift-then-kick (x += h v; v += h g) or velocity Verlet would be off by g h t = 1e-3 m here,
  // 10^7 times tol_x: the check pins the scheme, not just its order.
  EXPECT_LT(tol_x, 1e-3 * 9.81 * h * t);
  // A free fall does not rotate anything.
  EXPECT_EQ(s.orientation, Quat{});
  EXPECT_EQ(s.angular_velocity, zero);
}

TEST(FreeFall, ConvergesAtFirstOrderWithErrorGhT2) {
  // From the discrete closed form, x_n − (x0 + v0 t + g t²/2) = g h² n/2 = g h t / 2 exactly:
  // first order, and the error halves with h.
  const BodyInertia m = BodyInertia::of(sphere_mass, {sphere_moment, sphere_moment, sphere_moment});
  const Vec3 g{0.0, -9.81, 0.0}, x0{0.0, 2.0, 0.0}, v0{1.0, 3.0, 0.0};
  const double t = 1.0;
  double previous = 0.0;
  for (int n : {1000, 2000, 4000, 8000}) {
    const double h = t / n;
    BodyState s{x0, {}, v0, zero};
    for (int k = 0; k < n; ++k) integrate_free(s, m, zero, zero, g, h);
    const Vec3 continuous = x0 + t * v0 + (t * t / 2) * g;
    const double error = s.position.y - continuous.y;
    // Compared to the predicted g h t/2 (≥ 6e-4 m) up to the round-off bound of the test above
    // (~1e-12 m at n = 8000): the relative slack 1e-8 is far above it.
    EXPECT_NEAR(error, -9.81 * h * t / 2, 1e-8 * 9.81 * h * t) << n;
    EXPECT_NEAR(s.position.x, continuous.x, 1e-12) << n;  // no acceleration along x: exact
    if (previous != 0.0) {
      EXPECT_NEAR(previous / error, 2.0, 1e-6) << n;
    }
    previous = error;
  }
}

TEST(FreeFall, ForceAddsFOverM) {
  // F = m a (a constant) is the same motion as gravity a: v_n = v0 + n h a. The product
  // F·(1/m) rounds twice, so the increment differs from h a by a few eps relative.
  const BodyInertia m = BodyInertia::of(sphere_mass, {sphere_moment, sphere_moment, sphere_moment});
  const Vec3 a{1.0, -2.0, 0.5};
  BodyState s{};
  const int n = 1000;
  const double h = 1e-3;
  for (int k = 0; k < n; ++k) integrate_free(s, m, sphere_mass * a, zero, zero, h);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(s.velocity[i], n * h * a[i], 4 * n * eps * 2.0) << i;
}

// ---------------------------------------------------------------------------------------------
TEST(Sphere, ConstantTorqueGivesLinearOmegaAndQuadraticAngle) {
  // A sphere (isotropic I) has no gyroscopic term: I ω̇ = τ, so ω(t) = ω0 + τ t / I exactly, and
  // with ω0 ∥ τ it turns about the fixed axis â by θ(t) = ω0 t + α t²/2, α = |τ|/I.
  // The scheme kicks then rotates: ω_k = ω0 + k h α, θ_n = Σ_{k=1..n} |ω_k| h
  //   = ω0 t + α h² n(n+1)/2 = θ(t) + α h t / 2   — an O(h) offset known in closed form.
  const BodyInertia m = BodyInertia::of(sphere_mass, {sphere_moment, sphere_moment, sphere_moment});
  const Vec3 axis{1.0 / 3, 2.0 / 3, 2.0 / 3};
  const double w0 = 1.0, alpha = 2.0, h = 1e-4;
  const int n = 10000;
  const double t = n * h;
  // From a random start R0: R(t) = Rot(â, θ) R0, a world-frame rotation (multiplying on the
  // wrong side would turn about R0ᵀâ instead, caught by the axis check below).
  Random rng(3);
  const Quat q0 = random_orientation(rng);
  BodyState s{{}, q0, {}, w0 * axis};
  for (int k = 0; k < n; ++k) integrate_free(s, m, zero, alpha * sphere_moment * axis, zero, h);

  // ω: n additions of the same increment, each rounding by ≤ eps/2 |ω| (|ω| ≤ 3 rad/s), plus
  // the increment's own rounding (a few eps relative, n times): 2 n eps |ω|max.
  const double tol_w = 2 * n * eps * 3.0;
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(s.angular_velocity[i], (w0 + alpha * t) * axis[i], tol_w) << i;

  // θ = 2 atan2(|u|, w) for q R0⁻¹ = (cos θ/2, sin θ/2 â), θ < π here. Round-off: n quaternion
  // products of ~eps each, ≤ 1e-11 rad; the offset α h t/2 = 1e-4 rad is checked to 1e-9 rad.
  const Quat q = s.orientation * conjugate(q0);
  const Vec3 u{q.x, q.y, q.z};
  const double theta = 2.0 * std::atan2(norm(u), q.w);
  const double theta_exact = w0 * t + alpha * t * t / 2;
  EXPECT_NEAR(theta - theta_exact, alpha * h * t / 2, 1e-9);
  EXPECT_LT(std::fabs(theta - theta_exact), alpha * h * t);  // O(h) against the continuous answer
  EXPECT_NEAR(distance(normalized(u), axis), 0.0, 1e-12);    // the axis never moved
}

TEST(Sphere, AnyTorqueDirectionKeepsOmegaLinear) {
  // ω0 and τ not parallel: still I ω̇ = τ (ω × Iω = 0 for I ∝ 1), so ω_n = ω0 + n h τ/I.
  const BodyInertia m = BodyInertia::of(sphere_mass, {sphere_moment, sphere_moment, sphere_moment});
  Random rng(11);
  const Vec3 w0 = 5.0 * rng.unit_vector(), alpha = 3.0 * rng.unit_vector();
  BodyState s{{}, random_orientation(rng), {}, w0};
  const int n = 5000;
  const double h = 2e-4;
  for (int k = 0; k < n; ++k) integrate_free(s, m, zero, sphere_moment * alpha, zero, h);
  const Vec3 expected = w0 + (n * h) * alpha;
  // As above: 2 n eps |ω|max with |ω| ≤ 8 rad/s.
  EXPECT_NEAR(distance(s.angular_velocity, expected), 0.0, 2 * n * eps * 8.0);
  EXPECT_NEAR(norm(s.orientation), 1.0, 4 * eps);
}

// ---------------------------------------------------------------------------------------------
TEST(Sphere, MirrorImageStaysMirroredToTheBit) {
  // SPEC §5: a scene symmetric about x = 0 stays symmetric to round-off; for spheres the step is
  // exactly equivariant under the mirror x → −x: positions, velocities and forces flip x, the
  // pseudo-vectors ω and τ flip y and z, the orientation R → M R M is q → (w, x, −y, −z). Every
  // operation then sees the same magnitudes in the same order with signs flipped consistently,
  // and round-to-nearest is symmetric, so the two runs agree bit for bit. (Not so for
  // anisotropic bodies, whose mirror image is a different body: about 1e-14 relative there.)
  const BodyInertia m = BodyInertia::of(sphere_mass, {sphere_moment, sphere_moment, sphere_moment});
  const auto mirror_vector = [](const Vec3& v) { return Vec3{-v.x, v.y, v.z}; };
  const auto mirror_pseudo = [](const Vec3& w) { return Vec3{w.x, -w.y, -w.z}; };
  Random rng(4);
  BodyState a{rng.unit_vector(), random_orientation(rng), rng.unit_vector(),
              5.0 * rng.unit_vector()};
  const Quat& qa = a.orientation;
  BodyState b{mirror_vector(a.position),
              {qa.w, qa.x, -qa.y, -qa.z},
              mirror_vector(a.velocity),
              mirror_pseudo(a.angular_velocity)};
  const Vec3 g{0.0, 0.0, -9.81};  // in the mirror plane
  for (int k = 0; k < 2000; ++k) {
    const Vec3 f = 1e-3 * rng.unit_vector(), tau = 1e-8 * rng.unit_vector();
    integrate_free(a, m, f, tau, g, 1e-4);
    integrate_free(b, m, mirror_vector(f), mirror_pseudo(tau), g, 1e-4);
  }
  EXPECT_EQ(b.position, mirror_vector(a.position));
  EXPECT_EQ(b.velocity, mirror_vector(a.velocity));
  EXPECT_EQ(b.angular_velocity, mirror_pseudo(a.angular_velocity));
  EXPECT_EQ(b.orientation,
            (Quat{a.orientation.w, a.orientation.x, -a.orientation.y, -a.orientation.z}));
}

// ---------------------------------------------------------------------------------------------
TEST(Torque, AngularMomentumBalanceIsExactForAnyBody) {
  // dL/dt = τ (world frame, about the centre of mass) for any body and any motion: with a constant
  // τ, L(t) = L0 + τ t. The scheme kicks L_b by h Rᵀτ, i.e. the world L by exactly h τ, and the
  // free flow keeps the world L, so L_n = L0 + n h τ holds per step, gyroscopic coupling and all.
  // Round-off: per step a few eps of |L| (the kick, the ω ↔ L_b conversions), over n = 5000 steps
  // a random walk well below n eps |L|max; |L| ≤ |L0| + |τ| t = 3.4e-7 kg m²/s.
  const BodyInertia m = BodyInertia::of(1e-3, Vec3{2.0, 3.1, 4.5} * 1e-8);
  Random rng(17);
  BodyState s{{}, random_orientation(rng), {}, 6.0 * rng.unit_vector()};
  const Vec3 l0 = angular_momentum(s, m), tau = 1e-7 * rng.unit_vector();
  const int n = 5000;
  const double h = 2e-4;
  for (int k = 0; k < n; ++k) integrate_free(s, m, zero, tau, zero, h);
  EXPECT_LT(distance(angular_momentum(s, m), l0 + (n * h) * tau), n * eps * 3.4e-7);
  // Not trivially true: the body-frame ω changed by O(1) relative (the torque is not along a
  // principal axis, and the body tumbles).
  EXPECT_GT(distance(angular_momentum(s, m), l0), 0.3 * norm(l0));
}

TEST(Torque, AlongAPrincipalAxisSpinsUpLinearly) {
  // From rest, a torque τ R0 e_k along a principal axis: L_b stays along e_k, the sub-rotations
  // about the other axes have θ = 0, so ω(t) = (τ t / I_k) R0 e_k exactly and the body turns
  // about that fixed axis; after the kick-first scheme's n steps ω_n = n h τ/I_k (round-off n eps).
  const BodyInertia m = BodyInertia::of(1e-3, Vec3{2.0, 3.1, 4.5} * 1e-8);
  Random rng(23);
  const Quat q0 = random_orientation(rng);
  for (int k = 0; k < 3; ++k) {
    Vec3 e{0, 0, 0};
    e[k] = 1.0;
    const Vec3 axis = rotate(q0, e);
    const double tau = 2e-8;
    BodyState s{{}, q0, {}, zero};
    const int n = 2000;
    const double h = 1e-4;
    for (int i = 0; i < n; ++i) integrate_free(s, m, zero, tau * axis, zero, h);
    const double w = n * h * tau / m.inertia[k];  // 0.09–0.2 rad/s
    EXPECT_LT(distance(s.angular_velocity, w * axis), n * eps * 4.0 * w) << k;
    EXPECT_LT(distance(rotate(s.orientation, e), axis), 1e-12) << k;  // the axis stays put
  }
}

TEST(KineticEnergy, IsTranslationalPlusRotationalInTheBodyFrameForAnyOrientation) {
  // Closed form: T = ½ m |v|² + ½ Σ I_k (ω_b)_k², ω_b = Rᵀω. For a sphere (I = I·1) that is
  // ½ m |v|² + ½ I |ω|² whatever the orientation, and kinetic_energy evaluates exactly that
  // expression (no rotation to round: the same bits); for a body with three moments only the
  // body frame gives it, to a handful of roundings of terms of one sign: 8 eps of the total.
  BodyState s;
  s.velocity = {0.3, -1.2, 0.5};
  s.angular_velocity = {40.0, -7.0, 110.0};
  s.orientation = normalized(Quat{0.3, -0.5, 0.7, 0.2});
  const BodyInertia sphere =
      BodyInertia::of(sphere_mass, {sphere_moment, sphere_moment, sphere_moment});
  const double t_sphere =
      0.5 * sphere_mass * norm2(s.velocity) + 0.5 * sphere_moment * norm2(s.angular_velocity);
  EXPECT_EQ(kinetic_energy(s, sphere), t_sphere);
  const Vec3 moments{1e-8, 2e-8, 2.5e-8};
  const BodyInertia lamina = BodyInertia::of(sphere_mass, moments);
  const Vec3 wb = body_omega(s);
  const double t_lamina =
      0.5 * sphere_mass * norm2(s.velocity) + 0.5 * dot(wb, cwise_mul(moments, wb));
  EXPECT_NEAR(kinetic_energy(s, lamina), t_lamina, 8 * eps * t_lamina);
  // The world-frame form is wrong for it (by 8 % here): the test tells the two apart.
  const double world_form = 0.5 * sphere_mass * norm2(s.velocity) +
                            0.5 * dot(s.angular_velocity, cwise_mul(moments, s.angular_velocity));
  EXPECT_GT(std::fabs(world_form - t_lamina), 1e3 * 8 * eps * t_lamina);
}

// Max relative energy error of the real integrator over `periods` rotation periods.
struct AsymmetricRun {
  double l_error = 0;     // max |L − L0| / |L0|
  double e_error = 0;     // max |T − T0| / T0
  double e_drift = 0;     // mean of (T − T0)/T0 over the last third minus that over the first
  double q_error = 0;     // max | |q| − 1 |
  double orth_error = 0;  // max |RᵀR − 1| (sampled)
};
template <class Stepper>
AsymmetricRun run_asymmetric(const BodyInertia& m, BodyState s, double h, int n, Stepper step) {
  AsymmetricRun r;
  const Vec3 l0 = angular_momentum(s, m);
  const double e0 = kinetic_energy(s, m);
  const int third = n / 3;
  for (int k = 0; k < n; ++k) {
    step(s, m, h);
    r.l_error = std::max(r.l_error, distance(angular_momentum(s, m), l0) / norm(l0));
    const double de = (kinetic_energy(s, m) - e0) / e0;
    r.e_error = std::max(r.e_error, std::fabs(de));
    if (k < third) r.e_drift -= de / third;
    if (k >= n - third) r.e_drift += de / third;
    r.q_error = std::max(r.q_error, std::fabs(norm(s.orientation) - 1.0));
    if (k % 97 == 0)
      r.orth_error = std::max(r.orth_error, orthonormality_defect(to_matrix(s.orientation)));
  }
  return r;
}

TEST(TorqueFree, AsymmetricBodyConservesMomentumAndEnergyOverHundredsOfPeriods) {
  // I = (1, 2, 3)·s (a lamina: the extreme of the triangle inequality), random ω and orientation.
  // Continuous solution: L (world) and T constant (Euler's equations, no torque).
  const double scale = 3.7e-9;  // kg m², a millimetre particle; deliberately not a power of 2
  const BodyInertia m = BodyInertia::of(7.3e-4, Vec3{1, 2, 3} * scale);
  Random rng(2024);
  const double w = 10.0;  // rad/s
  const BodyState start{{}, random_orientation(rng), {}, w * rng.unit_vector()};
  const double period = 2 * pi / w;
  const int steps_per_period = 1000;
  const double h = period / steps_per_period;  // |ω| h = 6.3e-3, (|ω| h)² = 3.9e-5
  const double wh2 = (w * h) * (w * h);
  const auto dlm = [](BodyState& s, const BodyInertia& mi, double dt) {
    integrate_free(s, mi, zero, zero, zero, dt);
  };
  const AsymmetricRun r = run_asymmetric(m, start, h, 120 * steps_per_period, dlm);  // 1.2e5

  // |L| and L: every sub-flow conserves R L_b exactly; what is left is round-off, a random walk
  // of ~eps per step, sqrt(1.2e5) eps = 8e-14. Measured 0.6–2.6e-13 over 12 seeds. A biased
  // round-off drifts linearly instead: a renormalisation that leaves |q|² at 1 + 0.45 eps on
  // average, or ω = R (L_b ∘ I⁻¹) instead of R (L_b / I), each gave ~1e-11 here.
  EXPECT_LT(r.l_error, 1e-12);
  // Energy: the error of a second-order symplectic splitting is bounded by C (|ω| h)² (the
  // modified energy is conserved); C = 1e-3–8e-3 measured over 12 seeds, so 0.05 bounds it.
  EXPECT_LT(r.e_error, 0.05 * wh2);
  // No drift: the mean energy error of the last third equals that of the first third up to the
  // sampling of the oscillation, measured ≤ 1 % of its amplitude; 5 % is the tolerance.
  EXPECT_LT(std::fabs(r.e_drift), 0.05 * r.e_error);
  // q is renormalised each step: | |q| − 1 | ≤ eps, R orthonormal to a few eps.
  EXPECT_LT(r.q_error, 1e-14);
  EXPECT_LT(r.orth_error, 1e-14);

  // O((|ω| h)²): halving h quarters the maximum energy error over the same 20 periods (the
  // modified energy differs from T by h² T₂ + O(h⁴); measured ratio 4.000).
  const AsymmetricRun coarse = run_asymmetric(m, start, h, 20 * steps_per_period, dlm);
  const AsymmetricRun fine = run_asymmetric(m, start, h / 2, 40 * steps_per_period, dlm);
  EXPECT_NEAR(coarse.e_error / fine.e_error, 4.0, 0.2);

  // The drift check fails for explicit Euler, whose energy grows every step: it can fail.
  const AsymmetricRun euler = run_asymmetric(
      m, start, h, 120 * steps_per_period,
      [](BodyState& s, const BodyInertia& mi, double dt) { explicit_euler_rotation(s, mi, dt); });
  EXPECT_GT(std::fabs(euler.e_drift), 0.3 * euler.e_error);
}

TEST(TorqueFree, RotationIsTimeReversible) {
  // The splitting 1(h/2) 2(h/2) 3(h) 2(h/2) 1(h/2) is symmetric, so Φ_{−h} ∘ Φ_h = id exactly in
  // exact arithmetic: n steps forward then n back return to the start up to round-off
  // (2n steps of a few eps: 1e-12 relative). A non-symmetric order (1, 2, 3) would leave an O(h²)
  // per step residue, 1e-6 here.
  const BodyInertia m = BodyInertia::of(1.0, {2.0, 3.0, 4.5});
  Random rng(5);
  const BodyState start{{}, random_orientation(rng), {}, 4.0 * rng.unit_vector()};
  BodyState s = start;
  const int n = 2000;
  const double h = 1e-3;
  for (int k = 0; k < n; ++k) integrate_free(s, m, zero, zero, zero, h);
  EXPECT_GT(max_abs_diff(to_matrix(s.orientation), to_matrix(start.orientation)), 0.1);
  for (int k = 0; k < n; ++k) integrate_free(s, m, zero, zero, zero, -h);
  EXPECT_LT(max_abs_diff(to_matrix(s.orientation), to_matrix(start.orientation)), 1e-12);
  EXPECT_LT(distance(s.angular_velocity, start.angular_velocity), 1e-12 * 4.0);
}

// ---------------------------------------------------------------------------------------------
// Torque-free symmetric top, I1 = I2 ≠ I3 (Landau & Lifshitz, Mechanics §33): in the body frame
// ω3 is constant and ω1 + i ω2 = (ω1(0) + i ω2(0)) e^{iΩt}, Ω = (I3 − I1)/I1 ω3; in the world
// frame the symmetry axis e3 precesses about the constant L at the rate |L|/I1
// (ω = L/I1 + (1/I3 − 1/I1) L3 e3, so ė3 = ω × e3 = (L/I1) × e3).
struct TopErrors {
  double body_omega;  // max over the run of |ω_b − ω_b,exact|
  double axis;        // max over the run of |e3 − e3,exact|
};
TopErrors run_top(double h, double t_end) {
  const double i1 = 1.3e-8, i3 = 1.7 * i1;
  const BodyInertia m = BodyInertia::of(1e-3, {i1, i1, i3});
  const Vec3 wb0{3.0, 1.0, 8.0};
  const Quat q0 = Quat::from_axis_angle({0.2, -0.5, 1.0}, 0.7);
  BodyState s{{}, q0, {}, rotate(q0, wb0)};
  const Vec3 l = angular_momentum(s, m);
  const Vec3 e3_0 = rotate(q0, {0, 0, 1});
  const double omega = (i3 - i1) / i1 * wb0.z;
  const double precession = norm(l) / i1;
  const int n = static_cast<int>(std::lround(t_end / h));
  TopErrors e{0, 0};
  for (int k = 1; k <= n; ++k) {
    integrate_free(s, m, zero, zero, zero, h);
    const double t = k * h;
    const double c = std::cos(omega * t), sn = std::sin(omega * t);
    const Vec3 wb_exact{c * wb0.x - sn * wb0.y, sn * wb0.x + c * wb0.y, wb0.z};
    const Vec3 e3_exact = rotate(Quat::from_axis_angle(l, precession * t), e3_0);
    e.body_omega = std::max(e.body_omega, distance(body_omega(s), wb_exact));
    e.axis = std::max(e.axis, distance(rotate(s.orientation, {0, 0, 1}), e3_exact));
  }
  return e;
}

TEST(TorqueFree, SymmetricTopPrecessesAtTheAnalyticRateToSecondOrder) {
  // Ω = 0.7 · 8 = 5.6 rad/s, |ω| = 8.6 rad/s; 10 s is 9 body-frame precession periods.
  const double t_end = 10.0;
  const TopErrors coarse = run_top(1e-3, t_end), fine = run_top(5e-4, t_end),
                  finer = run_top(2.5e-4, t_end);
  // Second order: the phase error of a precession at rate Ω grows like c (|ω| h)² Ω t; for the
  // body-frame ω (amplitude |ω_⊥| = 3.2 rad/s) that is |ω_⊥| c (|ω| h)² Ω T = 1.3e-2 c rad/s at
  // h = 1e-3, and c = 0.23 measured (3.0e-3 rad/s); the tolerance is twice that. The axis error
  // (measured 2.4e-4) likewise gets 1e-3.
  EXPECT_LT(coarse.body_omega, 6e-3);
  EXPECT_LT(coarse.axis, 1e-3);
  // Halving h quarters the error (4 ± 10 %): second order, not first (2) or exact (round-off).
  EXPECT_NEAR(coarse.body_omega / fine.body_omega, 4.0, 0.4);
  EXPECT_NEAR(fine.body_omega / finer.body_omega, 4.0, 0.4);
  EXPECT_NEAR(coarse.axis / fine.axis, 4.0, 0.4);
  EXPECT_NEAR(fine.axis / finer.axis, 4.0, 0.4);
}

// ---------------------------------------------------------------------------------------------
// Tennis-racket (Dzhanibekov) instability: rotation about the intermediate axis is unstable, a
// small perturbation ε grows like e^{λt}, λ = ω sqrt((I2 − I1)(I3 − I2)/(I1 I3)), and the spin
// flips (ω_b,2 changes sign) after about ln(1/ε)/λ; about the smallest and largest axes it is
// stable (the perturbation oscillates at that rate instead). This is the gyroscopic term at work:
// without it a torque-free ω_b never changes.
struct SpinRun {
  double min_along;       // min over the run of ω_b·e_axis / ω
  double max_transverse;  // max over the run of the other components / ω
};
template <class Stepper>
SpinRun run_spin(int axis, Stepper step) {
  const double w = 10.0, perturbation = 1e-3;
  Vec3 wb{perturbation * w, perturbation * w, perturbation * w};
  wb[axis] = w;
  const Quat q0 = Quat::from_axis_angle({1, 2, 3}, 1.1);
  BodyState s{{}, q0, {}, rotate(q0, wb)};
  // I = (2, 3, 4)·1e-8: λ = 10 sqrt(1·1/8) = 3.5 /s, flip after ln(1000)/3.5 ≈ 2 s; 10 s run.
  const BodyInertia m = BodyInertia::of(1e-3, Vec3{2, 3, 4} * 1e-8);
  const double h = 1e-4;
  SpinRun r{1.0, 0.0};
  for (int k = 0; k < 100000; ++k) {
    step(s, m, h);
    const Vec3 b = body_omega(s);
    r.min_along = std::min(r.min_along, b[axis] / w);
    r.max_transverse = std::max(
        {r.max_transverse, std::fabs(b[(axis + 1) % 3]) / w, std::fabs(b[(axis + 2) % 3]) / w});
  }
  return r;
}

TEST(TorqueFree, IntermediateAxisFlipsOthersAreStable) {
  const auto dlm = [](BodyState& s, const BodyInertia& m, double h) {
    integrate_free(s, m, zero, zero, zero, h);
  };
  // Intermediate axis: ω_b,2 reverses, to −ω up to the perturbation's share O(ε) (the orbit
  // through the near-saddle passes close to the opposite one): measured −1.0000.
  const SpinRun middle = run_spin(1, dlm);
  EXPECT_LT(middle.min_along, -0.99);
  // Smallest and largest axes (a): L² − 2 T I_a = Σ_k I_k (I_k − I_a) ω_k² is conserved exactly
  // (both terms are), and every term has the sign of I_k − I_a, the same for both k ≠ a when a is
  // extreme, so each transverse |ω_k| stays below b_k = sqrt(C / (I_k |I_k − I_a|)) with C the
  // initial value: for I = (2, 3, 4) and ε = 1e-3, max_k b_k = 1.915e-3 ω about axis 1 and
  // 1.528e-3 ω about axis 3, both reached as the perturbation oscillates. The integrator keeps L²
  // exactly and T to O(h²) (relative 1e-9 here, i.e. 1e-3 of C, whose ratio to L² is ε²): a 1 %
  // margin. And ω_a² = (2T − Σ_{k≠a} I_k ω_k²)/I_a cannot fall below ω²(1 − Σ_{k≠a} I_k b_k²/I_a).
  for (int axis : {0, 2}) {
    const SpinRun r = run_spin(axis, dlm);
    const double ia = 2.0 + axis, ij = 2.0 + (axis + 1) % 3, il = 2.0 + (axis + 2) % 3;
    const double c = ij * std::fabs(ij - ia) + il * std::fabs(il - ia);  // in units of (ε ω)²
    const double bj2 = c / (ij * std::fabs(ij - ia)), bl2 = c / (il * std::fabs(il - ia));
    const double eps2 = 1e-3 * 1e-3;
    const double bound = std::sqrt(std::max(bj2, bl2) * eps2);
    EXPECT_LT(r.max_transverse, 1.01 * bound) << axis;
    EXPECT_GT(r.max_transverse, 0.99 * bound) << axis;  // the oscillation is really there
    EXPECT_GT(r.min_along, std::sqrt(1.0 - (ij * bj2 + il * bl2) / ia * eps2)) << axis;
  }
  // Without the gyroscopic term nothing flips: the flip check is able to fail.
  const SpinRun no_gyro =
      run_spin(1, [](BodyState& s, const BodyInertia&, double h) { no_gyroscopic_rotation(s, h); });
  EXPECT_GT(no_gyro.min_along, 0.99);
}

// ---------------------------------------------------------------------------------------------
// integrate_free_batch is integrate_free on each body, bit for bit, with kinetic_energy after
// it, with its rotations compiled for each instruction set the CPU has (RotationCode): for
// batches of every length up to 2 kFreeBodyLanes + 5 (whole groups of lanes and tails), bodies of
// three inertias mixed with spheres (each kind has its own lanes), and each lane's special cases —
// no spin (a tiny angle, sin −0 = −0, a sphere's identity turn), a sub-rotation beyond the
// polynomials' range (libm), an orientation far enough from unit for renormalized's first
// branch, a NaN torque. A lane that
// took another lane's input, the rotations' order changed, or any of those cases handled on the
// lanes differently from integrate_free fails it.
void expect_integrate_frees_bits(RotationCode code) {
  SCOPED_TRACE(code == RotationCode::avx2 ? "AVX2 rotations" : "baseline rotations");
  ASSERT_TRUE(set_rotation_code(code));
  ASSERT_EQ(active_rotation_code(), code);
  Random rng(11);
  const double dt = 1e-5;
  const Vec3 g{0.0, 0.0, -9.81};
  const BodyInertia inertias[4] = {
      BodyInertia::of(1e-3, {1e-8, 1.3e-8, 1.7e-8}), BodyInertia::of(2e-3, {3e-8, 3e-8, 5e-8}),
      BodyInertia::of(5e-4, {2e-9, 7e-9, 8e-9}),
      BodyInertia::of(sphere_mass, {sphere_moment, sphere_moment, sphere_moment})};
  // The same bits in every double, or NaN in both (a NaN's payload is not a result).
  auto same = [](const BodyState& a, const BodyState& b) {
    static_assert(sizeof(BodyState) == 13 * sizeof(double));
    double x[13], y[13];
    std::memcpy(x, &a, sizeof x);
    std::memcpy(y, &b, sizeof y);
    for (int i = 0; i < 13; ++i)
      if (std::memcmp(&x[i], &y[i], sizeof(double)) != 0 && !(std::isnan(x[i]) && std::isnan(y[i])))
        return false;
    return true;
  };
  for (std::size_t n = 0; n <= 2 * kFreeBodyLanes + 5; ++n) {
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<BodyState> one(n), many(n);
      std::vector<const BodyInertia*> m(n);
      std::vector<Vec3> force(n), torque(n);
      for (std::size_t k = 0; k < n; ++k) {
        BodyState& s = one[k];
        s.position = 0.1 * rng.unit_vector();
        s.velocity = rng.uniform(0.0, 2.0) * rng.unit_vector();
        s.orientation = random_orientation(rng);
        s.angular_velocity = rng.uniform(0.0, 300.0) * rng.unit_vector();
        force[k] = 1e-2 * rng.unit_vector();
        torque[k] = 1e-6 * rng.uniform(0.0, 1.0) * rng.unit_vector();
        // Every fourth trial all spheres, else a third of them.
        const bool sphere = trial % 4 == 0 || rng.uniform(0.0, 1.0) < 0.3;
        m[k] = &inertias[sphere ? 3 : (trial + k) % 3];
        switch ((trial * 7 + k) % 11) {
          case 0:  // at rest: every angle is zero, some of them −0
            s.angular_velocity = {0.0, -0.0, 0.0};
            torque[k] = {0.0, 0.0, 0.0};
            break;
          case 1:  // 2e4 rad/s: sub-angles of 0.1 rad and more, beyond 2^-5
            s.angular_velocity = 2e4 * rng.unit_vector();
            break;
          case 2:  // |q|² − 1 of 1e-8: renormalized's normalisation first
            s.orientation.w *= 1.0 + 5e-9;
            break;
          case 3:
            if (trial == 5) torque[k].y = std::numeric_limits<double>::quiet_NaN();
            break;
          default:
            break;
        }
        many[k] = s;
      }
      std::vector<FreeBody> bodies(n);
      for (std::size_t k = 0; k < n; ++k) bodies[k] = {&many[k], m[k], &force[k], &torque[k]};
      std::vector<double> kinetic(n, -1.0);
      integrate_free_batch(bodies, g, dt, kinetic);
      for (std::size_t k = 0; k < n; ++k) {
        integrate_free(one[k], *m[k], force[k], torque[k], g, dt);
        EXPECT_TRUE(same(one[k], many[k]))
            << "batch of " << n << ", trial " << trial << ", body " << k;
        const double e = kinetic_energy(one[k], *m[k]);
        EXPECT_TRUE(std::memcmp(&e, &kinetic[k], sizeof e) == 0 ||
                    (std::isnan(e) && std::isnan(kinetic[k])))
            << n << " " << trial << " " << k;
      }
    }
  }
  // Without `kinetic` the states are the same.
  BodyState a, b;
  a.angular_velocity = b.angular_velocity = {10.0, -20.0, 30.0};
  const Vec3 f{0.0, 0.0, 0.0}, t{1e-7, 0.0, 0.0};
  // A full group of lanes and one body after it.
  std::vector<BodyState> group(kFreeBodyLanes + 1, a);
  std::vector<FreeBody> bodies;
  for (BodyState& s : group) bodies.push_back({&s, &inertias[0], &f, &t});
  integrate_free_batch(bodies, g, dt);
  integrate_free(b, inertias[0], f, t, g, dt);
  for (const BodyState& s : group) EXPECT_TRUE(same(s, b));
}

TEST(FreeBatch, GivesIntegrateFreesBitsForEveryBodyAndItsKineticEnergy) {
  const RotationCode start = active_rotation_code();
  // The default is the best the CPU has.
  EXPECT_EQ(start, rotation_code_available(RotationCode::avx2) ? RotationCode::avx2
                                                               : RotationCode::baseline);
  expect_integrate_frees_bits(RotationCode::baseline);
  if (rotation_code_available(RotationCode::avx2))
    expect_integrate_frees_bits(RotationCode::avx2);
  else
    EXPECT_FALSE(set_rotation_code(RotationCode::avx2));
  EXPECT_TRUE(set_rotation_code(start));
}

TEST(Kinematic, ReturnsAfterAFullTurnAndMovesLinearly) {
  // Prescribed v and ω: x(t) = x0 + v t; R(t) = Rot(ω̂, |ω| t) R0, so after |ω| t = π it is the
  // half turn 2 ω̂ω̂ᵀ − 1 applied to R0 (a world-frame rotation: multiplying on the wrong side
  // would give R0 Rot(ω̂, π), which differs for R0 ≠ 1), and after 2π it is R0 again.
  Random rng(99);
  const Vec3 x0{0.3, -0.1, 0.2}, v{0.1, -0.2, 0.05}, w = 3.0 * rng.unit_vector();
  const Quat q0 = random_orientation(rng);
  BodyState s{x0, q0, v, w};
  const int n = 1000;
  const double h = 2 * pi / (norm(w) * n);
  for (int k = 0; k < n / 2; ++k) integrate_kinematic(s, h);
  const Vec3 a = normalized(w);
  const Mat3 half_turn = 2.0 * outer(a, a) - Mat3::identity();
  // n/2 products of a quaternion step exact to ~eps each: ≤ n eps ≈ 2e-13.
  EXPECT_LT(max_abs_diff(to_matrix(s.orientation), half_turn * to_matrix(q0)), n * eps);
  EXPECT_GT(max_abs_diff(to_matrix(s.orientation), to_matrix(q0) * half_turn), 0.1);
  for (int k = n / 2; k < n; ++k) integrate_kinematic(s, h);
  EXPECT_LT(max_abs_diff(to_matrix(s.orientation), to_matrix(q0)), 2 * n * eps);
  // n additions of h v, each rounding by eps/2 |x| (|x| < 1 m): n eps.
  const double t = n * h;
  EXPECT_NEAR(distance(s.position, x0 + t * v), 0.0, n * eps);
  EXPECT_EQ(s.velocity, v);  // prescribed, untouched
  EXPECT_EQ(s.angular_velocity, w);
}

TEST(Kinematic, ANonUnitOrientationIsNormalised) {
  // A step returns a unit quaternion whatever it was given (a scenario's unnormalised input):
  // |q| − 1 within 2 eps, and the rotation is that of q/|q|.
  const Quat raw{0.9, 0.3, -0.2, 0.1};  // |q|² = 0.95
  BodyState s{{}, raw, {}, zero};
  integrate_kinematic(s, 1e-3);
  EXPECT_NEAR(norm(s.orientation), 1.0, 2 * eps);
  EXPECT_LT(max_abs_diff(to_matrix(s.orientation), to_matrix(normalized(raw))), 4 * eps);
  // Nearly unit (the accurate correction alone): the same.
  const Quat near{1.0 + 1e-12, 0.0, 0.0, 0.0};
  BodyState t{{}, near, {}, zero};
  integrate_kinematic(t, 1e-3);
  EXPECT_NEAR(norm(t.orientation), 1.0, eps);
}

// ---------------------------------------------------------------------------------------------
TEST(BodyInertia, OfAndChecked) {
  const BodyInertia b = BodyInertia::of(2.0, {0.5, 0.5, 0.5});
  EXPECT_EQ(b.inv_mass, 0.5);
  EXPECT_EQ(b.inv_inertia, (Vec3{2.0, 2.0, 2.0}));
  EXPECT_TRUE(b.is_isotropic());
  EXPECT_FALSE(b.is_obstacle());

  // A lamina (I3 = I1 + I2) with round-off is a real body and passes.
  ASSERT_TRUE(BodyInertia::checked(1.0, Vec3{1, 2, 3} * 3.7e-9));
  const Result<BodyInertia> ok = BodyInertia::checked(1.5, {1e-9, 2e-9, 2.5e-9});
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->mass, 1.5);
  EXPECT_FALSE(ok->is_isotropic());

  const double nan = std::nan(""), inf = HUGE_VAL;
  for (double bad : {0.0, -1.0, nan, inf}) {
    const auto r = BodyInertia::checked(bad, {1, 1, 1});
    ASSERT_FALSE(r) << bad;
    EXPECT_NE(r.error().message.find("mass"), std::string::npos) << r.error().message;
    const auto q = BodyInertia::checked(1.0, {1, bad, 1});
    ASSERT_FALSE(q) << bad;
    EXPECT_NE(q.error().message.find("principal moment 2"), std::string::npos) << q.error().message;
    EXPECT_FALSE(BodyInertia::valid(bad, {1, 1, 1}));
  }
  // (1, 1, 3): I1 + I2 < I3, no mass distribution has it (I1 + I2 − I3 = 2∫z² dm ≥ 0).
  const auto wrong = BodyInertia::checked(1.0, {1, 1, 3});
  ASSERT_FALSE(wrong);
  EXPECT_NE(wrong.error().message.find("triangle inequality"), std::string::npos);
  EXPECT_FALSE(BodyInertia::valid(1.0, {1, 3, 1}));
  // Small inertias are printed readably, not as 0.000000.
  EXPECT_NE(BodyInertia::checked(1.0, {-2e-9, 1, 1}).error().message.find("-2e-09"),
            std::string::npos);
}

TEST(BodyInertia, ObstaclesAreKinematicOnly) {
  const BodyInertia o = BodyInertia::infinite();
  EXPECT_TRUE(o.is_obstacle());
  EXPECT_EQ(o.inv_mass, 0.0);
  EXPECT_EQ(o.inv_inertia, zero);
  EXPECT_TRUE(std::isinf(o.mass));
  // Decision: obstacles never go through integrate_free (gravity would still move them, since the
  // kick is h(F/m + g)); it asserts, so this dies in a debug build. Release skips the check.
  BodyState s{};
  EXPECT_DEBUG_DEATH(integrate_free(s, o, {1, 2, 3}, {1, 2, 3}, {0, 0, -9.81}, 1e-3), "obstacle");
  // Their motion is prescribed: integrate_kinematic knows no force at all.
  BodyState wall{{1, 2, 3}, {}, zero, zero};
  integrate_kinematic(wall, 1e-3);
  EXPECT_EQ(wall.position, (Vec3{1, 2, 3}));
  EXPECT_EQ(wall.orientation, Quat{});
}

// ---------------------------------------------------------------------------------------------
TEST(TimeStep, ContactPeriodAndLeverMassAgainstHandValues) {
  // 0.5 g on k = 1e4 N/m: π sqrt(5e-8) = π · 2.2360679775e-4 = 7.0248147310e-4 s.
  EXPECT_NEAR(contact_period(0.5e-3, 1e4), 7.0248147310e-4, 1e-13);
  // Period scales as sqrt(m/k): four times the mass, twice the period.
  EXPECT_DOUBLE_EQ(contact_period(2e-3, 1e4), 2.0 * contact_period(0.5e-3, 1e4));
  // Solid sphere touched at its surface: I = 2/5 m R², l = R: 1/(1/m + 5/(2m)) = 2/7 m.
  EXPECT_DOUBLE_EQ(lever_effective_mass(sphere_mass, sphere_moment, sphere_radius),
                   2.0 / 7.0 * sphere_mass);
  // m = 2 kg, I = 0.5 kg m², l = 1 m: 1/(0.5 + 2) = 0.4 kg. No lever: the mass itself.
  EXPECT_DOUBLE_EQ(lever_effective_mass(2.0, 0.5, 1.0), 0.4);
  EXPECT_EQ(lever_effective_mass(2.0, 0.5, 0.0), 2.0);
}

// contact_effective_mass against a brute-force oracle: the mobility (p × n)ᵀ I⁻¹ (p × n) over
// 20000 random unit normals never exceeds the closed form's worst case (1e-12 relative: round-off
// of a few operations) and comes within 1e-3 of it (the sampled normals' angular gap near the
// maximum, where the mobility is quadratic in the angle). Plus the cube, whose isotropic inertia
// makes it equal to lever_effective_mass with l = the half-diagonal.
TEST(TimeStep, ContactEffectiveMassAgainstSampledNormals) {
  Random rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    const Vec3 inertia{rng.uniform(0.1, 2.0), rng.uniform(0.1, 2.0), rng.uniform(0.1, 2.0)};
    std::vector<Vec3> points;
    for (int k = 0; k < 5; ++k)
      points.push_back({rng.uniform(-1, 1), rng.uniform(-2, 2), rng.uniform(-0.5, 0.5)});
    const double mass = rng.uniform(0.5, 3.0);
    const double exact = 1.0 / contact_effective_mass(mass, inertia, points) - 1.0 / mass;
    double sampled = 0.0;
    for (int k = 0; k < 20000; ++k) {
      const Vec3 n = normalized(Vec3{rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)});
      for (const Vec3& p : points) {
        const Vec3 t = cross(p, n);
        sampled = std::max(sampled,
                           t.x * t.x / inertia.x + t.y * t.y / inertia.y + t.z * t.z / inertia.z);
      }
    }
    EXPECT_LE(sampled, exact * (1 + 1e-12)) << trial;
    EXPECT_GE(sampled, exact * (1 - 1e-3)) << trial;
  }
  const double a = 0.01, m = 0.7;
  std::vector<Vec3> corners;
  for (int i = 0; i < 8; ++i)
    corners.push_back(Vec3{i & 1 ? a : -a, i & 2 ? a : -a, i & 4 ? a : -a} * 0.5);
  const double ic = m * a * a / 6;
  EXPECT_NEAR(contact_effective_mass(m, {ic, ic, ic}, corners),
              lever_effective_mass(m, ic, std::sqrt(3.0) * 0.5 * a), 1e-15);
  // A rod along x (I_x small): touched at its tip it turns about y or z, not about x.
  const std::vector<Vec3> tip{{1.0, 0.0, 0.0}};
  EXPECT_NEAR(contact_effective_mass(1.0, {1e-3, 0.5, 0.25}, tip), 1.0 / (1.0 + 1.0 / 0.25), 1e-15);
}

}  // namespace
}  // namespace tridem
