// Tests of the contact law against closed forms (SPEC §3). Each tolerance is justified where it
// is set; "exact" comparisons use dyadic values (powers of two) so that every operation is exact.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <type_traits>

#include "tridem/contact/contact_law.hpp"
#include "tridem/math/random.hpp"

namespace tridem {
namespace {

using Law = LinearSpringDashpotLaw;
constexpr Vec3 zero{0.0, 0.0, 0.0};
constexpr Vec3 ez{0.0, 0.0, 1.0};

// The parts are empty value types (no state, nothing virtual) and the law cannot throw.
static_assert(std::is_empty_v<LinearDashpotNormal> && std::is_empty_v<CundallStrackTangential> &&
              std::is_empty_v<ConstantTorqueRolling> && std::is_empty_v<Law>);
static_assert(std::is_trivially_copyable_v<ContactKinematics> &&
              std::is_trivially_copyable_v<TangentialHistory>);
static_assert(noexcept(Law::evaluate(std::declval<const ContactParams&>(),
                                     std::declval<const ContactKinematics&>(),
                                     std::declval<TangentialHistory&>(), 1.0)));
static_assert(NormalModel<LinearDashpotNormal> && TangentialModel<FrictionlessTangential> &&
              RollingModel<NoRolling>);

ContactKinematics kinematics(Vec3 normal, double penetration, Vec3 v_rel, double m_eff = 1e-3,
                             Vec3 w_rel = zero, double rolling_radius = 0.0) {
  return {normal, penetration, v_rel, w_rel, m_eff, rolling_radius};
}

// ---- Normal ----------------------------------------------------------------------------------

TEST(Normal, SpringForceAtRest) {
  const ContactParams p;  // k_n = 1e4, ζ = 0.1
  TangentialHistory h;
  const ContactResult r = Law::evaluate(p, kinematics(ez, 2.5e-4, zero), h, 1e-5);
  EXPECT_EQ(r.normal_force, p.k_n * 2.5e-4);  // v_n = 0: the damping term is exactly 0
  EXPECT_EQ(r.force, (Vec3{0.0, 0.0, p.k_n * 2.5e-4}));
  EXPECT_EQ(r.rolling_torque, zero);
  EXPECT_FALSE(r.sliding);
}

TEST(Normal, DampingTermIsTwoZetaSqrtMkTimesApproachSpeed) {
  const ContactParams p{.k_n = 5e4, .damping_ratio = 0.2553};
  const double m = 3.665e-4, delta = 1e-4;
  const Vec3 n = normalized(Vec3{1.0, -2.0, 0.5});
  for (double v_n : {0.3, 0.01, -0.01}) {  // approaching, approaching slowly, separating slowly
    TangentialHistory h;
    const ContactResult r = Law::evaluate(p, kinematics(n, delta, n * -v_n, m), h, 1e-5);
    const double expected = p.k_n * delta + 0.2553 * 2.0 * std::sqrt(m * p.k_n) * v_n;
    ASSERT_GT(expected, 0.0);
    // Same formula, other association of the products: a few ulp.
    EXPECT_DOUBLE_EQ(r.normal_force, expected) << v_n;
    EXPECT_NEAR(distance(r.force, n * expected), 0.0, 1e-15 * expected);
  }
}

TEST(Normal, ClampedNeverPulls) {
  const ContactParams p;
  const double delta = 1e-4;
  // The unclamped force k δ + c v_n crosses zero at v_n = −k δ / c; every faster separation gives
  // exactly zero force, torque and spring, never a pull.
  const double c = 0.1 * critical_damping(1e-3, p.k_n);
  for (double factor : {1.0001, 2.0, 1e3}) {
    TangentialHistory h{{1e-5, 2e-5, 0.0}};
    const Vec3 v = ez * (factor * p.k_n * delta / c) + Vec3{0.3, 0.0, 0.0};  // + sliding motion
    const ContactResult r =
        Law::evaluate(p, kinematics(ez, delta, v, 1e-3, {0, 5, 0}, 0.005), h, 1e-5);
    EXPECT_EQ(r.normal_force, 0.0);
    EXPECT_EQ(r.force, zero);
    EXPECT_EQ(r.rolling_torque, zero);
    EXPECT_EQ(h.spring, zero);  // "when F_n = 0 the spring is zeroed"
    EXPECT_FALSE(r.sliding);
  }
  // Sweep: never negative.
  for (int i = -100; i <= 100; ++i) {
    TangentialHistory h;
    const Vec3 v = ez * (0.05 * i);
    EXPECT_GE(Law::evaluate(p, kinematics(ez, delta, v), h, 1e-5).normal_force, 0.0);
  }
}

TEST(Normal, ObstacleEffectiveMassIsTheParticlesMass) {
  const double inf = std::numeric_limits<double>::infinity();
  Random rng(11);
  for (int i = 0; i < 1000; ++i) {
    const double m = std::exp(rng.uniform(-15.0, 5.0));
    EXPECT_EQ(effective_mass(m, inf), m);
    EXPECT_EQ(effective_mass(inf, m), m);
    const double m2 = std::exp(rng.uniform(-15.0, 5.0));
    EXPECT_EQ(effective_mass(m, m2), effective_mass(m2, m));
    EXPECT_NEAR(effective_mass(m, m2), m * m2 / (m + m2), 1e-15 * m * m2 / (m + m2));
    EXPECT_EQ(effective_rolling_radius(m, inf), m);
    EXPECT_EQ(effective_rolling_radius(m, m2), effective_rolling_radius(m2, m));
  }
  EXPECT_EQ(effective_rolling_radius(0.0, 0.01), 0.0);
}

// ---- Antisymmetry ----------------------------------------------------------------------------

// Swapping A and B negates n, v_rel, ω_rel and the spring; the law must return exactly the
// negated force, torque and spring and the same F_n and sliding flag (compared with ==, which
// ignores only the sign of zeros). Random states cover sticking, sliding, clamped and turning
// normals.
TEST(Antisymmetry, SwappingBodiesNegatesEverythingExactly) {
  Random rng(2024);
  int sliding = 0, sticking = 0, clamped = 0;
  for (int i = 0; i < 20000; ++i) {
    const ContactParams p{.k_n = std::exp(rng.uniform(5.0, 12.0)),
                          .k_t = std::exp(rng.uniform(5.0, 12.0)),
                          .damping_ratio = rng.uniform(0.0, 1.2),
                          .tangential_damping_ratio = rng.uniform(0.0, 0.5),
                          .mu = rng.uniform(0.0, 1.0),
                          .mu_roll = rng.uniform(0.0, 0.2),
                          .rolling_omega0 = rng.uniform(0.0, 1.0)};
    const Vec3 n = rng.unit_vector();
    const double delta = rng.uniform(0.0, 1e-3);
    const Vec3 v = rng.unit_vector() * std::exp(rng.uniform(-8.0, 1.0));
    const Vec3 w = rng.unit_vector() * std::exp(rng.uniform(-5.0, 3.0));
    const double m = std::exp(rng.uniform(-10.0, 0.0));
    const double radius = i % 4 == 0 ? 0.0 : rng.uniform(1e-3, 1e-2);
    const Vec3 spring = rng.unit_vector() * std::exp(rng.uniform(-12.0, -4.0));
    const double dt = std::exp(rng.uniform(-13.0, -8.0));

    TangentialHistory h_ab{spring}, h_ba{-spring};
    const ContactResult ab = Law::evaluate(p, {n, delta, v, w, m, radius}, h_ab, dt);
    const ContactResult ba = Law::evaluate(p, {-n, delta, -v, -w, m, radius}, h_ba, dt);
    ASSERT_EQ(ba.force, -ab.force) << i;
    ASSERT_EQ(ba.rolling_torque, -ab.rolling_torque) << i;
    ASSERT_EQ(ba.normal_force, ab.normal_force) << i;
    ASSERT_EQ(ba.sliding, ab.sliding) << i;
    ASSERT_EQ(h_ba.spring, -h_ab.spring) << i;
    if (ab.normal_force == 0.0) {
      ++clamped;
    } else {
      ++(ab.sliding ? sliding : sticking);
    }
  }
  // The random states really exercised every branch.
  EXPECT_GT(sliding, 1000);
  EXPECT_GT(sticking, 1000);
  EXPECT_GT(clamped, 1000);
}

// ---- Tangential: stiction, sliding, hysteresis -----------------------------------------------

// Dyadic constants: F_n = k_n δ = 2048 · 2^-10 = 2 N, μ F_n = 1 N, k_t = 1024 N/m,
// v dt = 2^-10 m/s · 2^-10 s = 2^-20 m. Every product and sum below is exact, so the Cundall–Strack
// spring must reproduce the rate-independent hysteresis loop exactly.
struct DyadicSlider {
  ContactParams p{.k_n = 2048.0, .k_t = 1024.0, .mu = 0.5};
  static constexpr double delta = 0x1p-10, v = 0x1p-10, dt = 0x1p-10, step = 0x1p-20;
  TangentialHistory h;
  double u = 0.0;  // cumulative tangential displacement of A relative to B
  double work = 0.0;
  double last_force = 0.0;
  ContactResult move(double direction) {
    const ContactResult r =
        Law::evaluate(p, kinematics(ez, delta, Vec3{direction * v, 0.0, 0.0}), h, dt);
    // Trapezoidal work of the friction force on A: exact for a force that is piecewise linear in
    // u with kinks on the step grid (it is: the cap is reached at a whole number of steps).
    work += 0.5 * (last_force + r.force.x) * (direction * step);
    last_force = r.force.x;
    u += direction * step;
    return r;
  }
};

TEST(Tangential, StictionBuildsExactlyThenSlidesExactlyAtMuFn) {
  DyadicSlider s;
  const double cap = 1.0;  // μ F_n
  // Stick: after j steps F_t = −k_t v dt j, exactly, up to |F_t| = μ F_n at j = 1024.
  for (int j = 1; j <= 1024; ++j) {
    const ContactResult r = s.move(+1.0);
    ASSERT_EQ(r.normal_force, 2.0);
    ASSERT_EQ(r.force.x, -s.p.k_t * (j * s.step)) << j;
    ASSERT_EQ(r.force.y, 0.0);
    ASSERT_FALSE(r.sliding) << j;
    ASSERT_EQ(s.h.spring, (Vec3{j * s.step, 0.0, 0.0}));
  }
  // Slide: exactly μ F_n, and the spring holds the elastic part: −k_t ξ = F_t.
  for (int j = 0; j < 100; ++j) {
    const ContactResult r = s.move(+1.0);
    ASSERT_TRUE(r.sliding);
    ASSERT_EQ(r.force.x, -cap);
    ASSERT_EQ(-s.p.k_t * s.h.spring.x, r.force.x);
  }
  EXPECT_EQ(s.h.spring, (Vec3{cap / s.p.k_t, 0.0, 0.0}));
}

TEST(Tangential, ReversalUnloadsElasticallyFullHysteresisLoop) {
  DyadicSlider s;
  const int elastic_steps = 2048;  // from −μF_n to +μF_n: 2 μF_n / (k_t v dt)
  const int slide_steps = 300;
  for (int j = 0; j < 1024 + slide_steps; ++j) s.move(+1.0);
  ASSERT_EQ(s.last_force, -1.0);
  const double u0 = s.u, work0 = s.work;

  // Reverse: the spring unloads along the elastic line F_t = −1 + k_t v dt j (not at the cap),
  // passes through 0 and reloads to +μF_n, then slides.
  for (int j = 1; j <= elastic_steps + slide_steps; ++j) {
    const ContactResult r = s.move(-1.0);
    const double expected = std::min(1.0, -1.0 + j * 0x1p-10);
    ASSERT_EQ(r.force.x, expected) << j;
    ASSERT_EQ(r.sliding, j > elastic_steps) << j;
  }
  // And forward again to the starting point: a closed loop in (u, F_t).
  for (int j = 1; j <= elastic_steps + slide_steps; ++j) {
    const ContactResult r = s.move(+1.0);
    ASSERT_EQ(r.force.x, std::max(-1.0, 1.0 - j * 0x1p-10)) << j;
  }
  EXPECT_EQ(s.u, u0);
  EXPECT_EQ(s.last_force, -1.0);
  // Energy dissipated in the loop = its area, the parallelogram 2 μF_n × (plastic slip):
  // height 2 μF_n = 2 N, width slide_steps · v dt.
  EXPECT_EQ(-(s.work - work0), 2.0 * 1.0 * (slide_steps * s.step));
}

// Generic (non-dyadic) values with tangential damping: first step F_t = −k_t v dt − γ_t v; when
// sliding, |F_t| = μF_n and −k_t ξ − γ_t v_t = F_t to round-off.
TEST(Tangential, DampedSpringAndConsistentReset) {
  const ContactParams p{.k_n = 1e4,
                        .k_t = 1e4 * 2.0 / 7.0,
                        .damping_ratio = 0.1,
                        .tangential_damping_ratio = 0.3,
                        .mu = 0.4};
  const double m = 3.665e-4, delta = 3e-4, dt = 1e-5;
  const Vec3 n = normalized(Vec3{0.2, 0.3, 1.0});
  const Vec3 t = normalized(cross(n, Vec3{1.0, 0.0, 0.0}));
  const double gamma_t = 0.3 * 2.0 * std::sqrt(m * p.k_t);

  TangentialHistory h;
  const Vec3 slow = t * 1e-3;
  ContactResult r = Law::evaluate(p, kinematics(n, delta, slow, m), h, dt);
  ASSERT_FALSE(r.sliding);
  const Vec3 expected_t = slow * (-p.k_t * dt) - slow * gamma_t;
  // Relative round-off of a handful of operations: 1e-15 of F_t, plus the round-off of
  // extracting F_t from the total force (ulp of F_n).
  EXPECT_NEAR(distance(r.force - n * r.normal_force, expected_t), 0.0,
              1e-15 * norm(expected_t) + 4e-16 * r.normal_force);

  const Vec3 fast = t * 2.0;  // slides at once (γ_t |v| alone exceeds μF_n)
  for (int j = 0; j < 5; ++j) {
    r = Law::evaluate(p, kinematics(n, delta, fast, m), h, dt);
    ASSERT_TRUE(r.sliding);
    const Vec3 f_t = r.force - n * r.normal_force;
    EXPECT_NEAR(norm(f_t), p.mu * r.normal_force, 1e-15 * r.normal_force);
    EXPECT_NEAR(distance(-(h.spring * p.k_t) - fast * gamma_t, f_t), 0.0, 1e-14 * norm(f_t));
    // ξ = −(F_t + γ_t v_t)/k_t is a difference of terms of size γ_t|v_t|/k_t; its normal part is
    // round-off of those, not of |ξ|.
    EXPECT_NEAR(dot(h.spring, n), 0.0, 1e-15 * gamma_t * norm(fast) / p.k_t);
  }
}

// |F_t| <= μ F_n always (to round-off of the rescale), and the spring stays in the tangent plane.
TEST(Tangential, CoulombBoundHoldsForRandomStates) {
  Random rng(5);
  for (int i = 0; i < 20000; ++i) {
    const ContactParams p{.k_n = 1e4,
                          .k_t = std::exp(rng.uniform(5.0, 10.0)),
                          .tangential_damping_ratio = rng.uniform(0.0, 0.5),
                          .mu = rng.uniform(0.0, 1.0)};
    const Vec3 n = rng.unit_vector();
    const Vec3 xi0 = rng.unit_vector() * std::exp(rng.uniform(-12.0, -3.0));
    TangentialHistory h{xi0};
    const Vec3 v = rng.unit_vector() * std::exp(rng.uniform(-6.0, 1.0));
    const double dt = 1e-5;
    // The tangential part alone (the total force would add the round-off of F_n n).
    const ContactKinematics k = kinematics(n, rng.uniform(0.0, 1e-3), v);
    const double f_n = LinearDashpotNormal::force(p, k);
    const Vec3 f_t = CundallStrackTangential::force(p, k, f_n, h, dt).force;
    ASSERT_LE(norm(f_t), p.mu * f_n * (1.0 + 1e-15) + 1e-300) << i;
    // Tangent to round-off of the terms that made ξ: the rotated old spring (whose normal error is
    // amplified by the rescale |ξ|/|ξ − (ξ·n)n| when it was nearly parallel to n), v_t dt and,
    // after a reset, γ_t |v_t|/k_t — each may be larger than the result.
    const double amplification = norm(xi0) / norm(xi0 - n * dot(xi0, n));
    const double gamma_t = p.tangential_damping_ratio * critical_damping(1e-3, p.k_t);
    const double scale = norm(xi0) * amplification + norm(v) * dt + gamma_t * norm(v) / p.k_t;
    ASSERT_LE(std::fabs(dot(h.spring, n)), 1e-15 * scale) << i;
  }
}

// A turning normal rotates the spring into the new tangent plane keeping its length: no elastic
// energy k_t|ξ|²/2 is lost or created (Luding 2008, eq. 17).
TEST(Tangential, SpringRotatesWithTheNormalKeepingItsLength) {
  const ContactParams p{.mu = 10.0};  // never slides here
  const double a = 3e-5;
  for (double theta : {1e-6, 0.01, 0.3, 1.2}) {
    const Vec3 n{std::sin(theta), 0.0, std::cos(theta)};
    TangentialHistory h{{a, 0.0, 0.0}};  // tangent to the previous normal e_z
    const ContactResult r = Law::evaluate(p, kinematics(n, 1e-4, zero), h, 1e-5);
    // The minimal rotation takes e_x to (cos θ, 0, −sin θ).
    EXPECT_NEAR(distance(h.spring, Vec3{std::cos(theta), 0.0, -std::sin(theta)} * a), 0.0,
                4e-16 * a);
    EXPECT_NEAR(norm(h.spring), a, 2e-16 * a);  // a few ulp
    EXPECT_NEAR(dot(h.spring, n), 0.0, 2e-16 * a);
    EXPECT_NEAR(norm(r.force - n * r.normal_force), p.k_t * a, 4e-16 * p.k_t * a);
    EXPECT_FALSE(r.sliding);
  }
  // A normal turning about the spring's own direction leaves it untouched (ξ·n = 0 exactly).
  TangentialHistory h{{0.0, a, 0.0}};
  (void)Law::evaluate(p, kinematics({std::sin(0.4), 0.0, std::cos(0.4)}, 1e-4, zero), h, 1e-5);
  EXPECT_EQ(h.spring, (Vec3{0.0, a, 0.0}));
  // Random turns: length kept to a few ulp, result tangent.
  Random rng(9);
  for (int i = 0; i < 10000; ++i) {
    const Vec3 n = rng.unit_vector();
    const Vec3 xi = rng.unit_vector() * a;
    if (std::fabs(dot(normalized(xi), n)) > 0.999) continue;  // near-parallel: length ill-defined
    TangentialHistory hi{xi};
    (void)Law::evaluate(p, kinematics(n, 1e-4, zero), hi, 1e-5);
    ASSERT_NEAR(norm(hi.spring), a, 1e-14 * a) << i;
    ASSERT_NEAR(dot(hi.spring, n), 0.0, 1e-14 * a) << i;
  }
  // A spring parallel to the new normal has no tangent direction left: zeroed.
  TangentialHistory parallel{{0.0, 0.0, a}};
  (void)Law::evaluate(p, kinematics(ez, 1e-4, zero), parallel, 1e-5);
  EXPECT_EQ(parallel.spring, zero);
}

TEST(Tangential, SpringZeroedWithoutLoad) {
  const ContactParams p;
  TangentialHistory h{{1e-5, 0.0, 0.0}};
  const ContactResult r = Law::evaluate(p, kinematics(ez, 0.0, Vec3{1.0, 0.0, 0.0}), h, 1e-5);
  EXPECT_EQ(r.normal_force, 0.0);
  EXPECT_EQ(r.force, zero);
  EXPECT_EQ(h.spring, zero);
}

TEST(Tangential, FrictionlessLawHasNoTangentialForce) {
  using Frictionless = ContactLaw<LinearDashpotNormal, FrictionlessTangential, NoRolling>;
  TangentialHistory h{{1e-5, 0.0, 0.0}};
  const ContactResult r =
      Frictionless::evaluate(ContactParams{}, kinematics(ez, 1e-4, {1.0, 2.0, 0.0}), h, 1e-5);
  EXPECT_EQ(r.force, (Vec3{0.0, 0.0, 1.0}));  // 1e4 · 1e-4, v_n = 0
  EXPECT_EQ(h.spring, zero);
}

// ---- Rolling ---------------------------------------------------------------------------------

TEST(Rolling, OpposesRollingIgnoresTwistingCappedByMuRRFn) {
  const ContactParams p{.mu_roll = 0.1, .rolling_omega0 = 0.1};
  const double radius = 0.005, delta = 1e-4;
  const double cap = 0.1 * radius * (p.k_n * delta);  // μ_r R F_n
  TangentialHistory h;
  // Rolling about x at 3 rad/s plus twisting about n = z at 50 rad/s: the torque is −cap e_x.
  ContactResult r =
      Law::evaluate(p, kinematics(ez, delta, zero, 1e-3, {3.0, 0.0, 50.0}, radius), h, 1e-5);
  EXPECT_DOUBLE_EQ(r.rolling_torque.x, -cap);
  EXPECT_EQ(r.rolling_torque.y, 0.0);
  EXPECT_EQ(r.rolling_torque.z, 0.0);
  // Pure twisting: no torque.
  r = Law::evaluate(p, kinematics(ez, delta, zero, 1e-3, {0.0, 0.0, 50.0}, radius), h, 1e-5);
  EXPECT_EQ(r.rolling_torque, zero);
  // Random directions: opposite to the rolling part, magnitude cap·min(1, |ω_roll|/ω_0).
  Random rng(17);
  for (int i = 0; i < 5000; ++i) {
    const Vec3 n = rng.unit_vector();
    const Vec3 w = rng.unit_vector() * std::exp(rng.uniform(-6.0, 3.0));
    const Vec3 w_roll = w - n * dot(w, n);
    r = Law::evaluate(p, kinematics(n, delta, zero, 1e-3, w, radius), h, 1e-5);
    const double expected = cap * std::min(1.0, norm(w_roll) / p.rolling_omega0);
    ASSERT_NEAR(norm(r.rolling_torque), expected, 1e-14 * cap) << i;
    ASSERT_LE(norm(r.rolling_torque), cap * (1.0 + 1e-15)) << i;
    // ω_roll's normal part is round-off of |ω| (twisting included), not of |ω_roll|.
    ASSERT_NEAR(dot(r.rolling_torque, n), 0.0,
                1e-15 * cap * norm(w) / std::max(norm(w_roll), p.rolling_omega0))
        << i;
    ASSERT_LT(dot(r.rolling_torque, w_roll), 0.0) << i;
  }
}

TEST(Rolling, ZeroWithoutCoefficientRadiusOrLoad) {
  const double radius = 0.005;
  const Vec3 w{1.0, 2.0, 0.0};
  TangentialHistory h;
  EXPECT_EQ(Law::evaluate(ContactParams{.mu_roll = 0.0},
                          kinematics(ez, 1e-4, zero, 1e-3, w, radius), h, 1e-5)
                .rolling_torque,
            zero);
  EXPECT_EQ(Law::evaluate(ContactParams{.mu_roll = 0.1}, kinematics(ez, 1e-4, zero, 1e-3, w, 0.0),
                          h, 1e-5)
                .rolling_torque,
            zero);  // a mesh
  EXPECT_EQ(Law::evaluate(ContactParams{.mu_roll = 0.1}, kinematics(ez, 0.0, zero, 1e-3, w, radius),
                          h, 1e-5)
                .rolling_torque,
            zero);  // F_n = 0
  EXPECT_EQ(Law::evaluate(ContactParams{.mu_roll = 0.1},
                          kinematics(ez, 1e-4, zero, 1e-3, zero, radius), h, 1e-5)
                .rolling_torque,
            zero);  // ω_rel = 0
}

TEST(Rolling, UnregularisedIsTheConstantTorqueAtAnySpeed) {
  const ContactParams p{.mu_roll = 0.2, .rolling_omega0 = 0.0};
  TangentialHistory h;
  const ContactResult r =
      Law::evaluate(p, kinematics(ez, 1e-4, zero, 1e-3, {0.0, 1e-12, 0.0}, 0.01), h, 1e-5);
  EXPECT_DOUBLE_EQ(r.rolling_torque.y, -0.2 * 0.01 * 1.0);
}

// A solid sphere rolling on a floor (overlap contact, ε = 0, in the x–z plane, z up) under gravity,
// integrated with semi-implicit Euler using the law for the floor contact, stops where
// rolling_stop_distance() says. The world's own test comes later; this one checks the closed form
// the lead will use. Errors expected: O(v_0 dt) = 1e-6 m from the integrator, ~1e-7 m from the
// tangential spring's oscillation (F_t/k_t), i.e. ~2e-4 of s = 7.1 mm: tolerance 1e-3 relative.
TEST(Rolling, SphereOnFloorStopsAtClosedFormDistance) {
  const double radius = 0.005, rho = 700.0, g = 9.81;
  const double m = 4.0 / 3.0 * std::numbers::pi * radius * radius * radius * rho;
  const double inertia = 0.4 * m * radius * radius;
  const ContactParams p{.k_n = 1e4,
                        .k_t = 1e4 * 2.0 / 7.0,
                        .damping_ratio = 0.1,
                        .mu = 0.5,
                        .mu_roll = 0.1,
                        .rolling_omega0 = 0.1};
  const double dt = 1e-5, v0 = 0.1;
  const double delta0 = m * g / p.k_n;  // resting overlap: no normal oscillation at the start
  for (double omega0 : {0.1, 0.0}) {
    ContactParams q = p;
    q.rolling_omega0 = omega0;
    double x = 0.0, z = radius - delta0, vx = v0, vz = 0.0, wy = v0 / (radius - 0.5 * delta0);
    TangentialHistory h;
    for (int step = 0; step < 30000; ++step) {
      const double delta = radius - z;
      const double lever = radius - 0.5 * delta;  // contact point mid-overlap
      const Vec3 r_c{0.0, 0.0, -lever};
      const Vec3 w{0.0, wy, 0.0};
      const Vec3 v_contact = Vec3{vx, 0.0, vz} + cross(w, r_c);
      const ContactResult r = Law::evaluate(q, {ez, delta, v_contact, w, m, radius}, h, dt);
      const Vec3 torque = cross(r_c, r.force) + r.rolling_torque;
      vx += r.force.x / m * dt;
      vz += (r.force.z / m - g) * dt;
      wy += torque.y / inertia * dt;
      x += vx * dt;
      z += vz * dt;
    }
    const double s = rolling_stop_distance({.initial_speed = v0,
                                            .gravity = g,
                                            .mu_roll = 0.1,
                                            .rolling_omega0 = omega0,
                                            .radius = radius,
                                            .lever_arm = radius - 0.5 * delta0,
                                            .rolling_radius = radius});
    EXPECT_NEAR(x, s, 1e-3 * s) << "omega0 " << omega0;
    if (omega0 > 0.0) {
      // At rest: no chatter left (the regularised torque brought ω to 0 smoothly).
      EXPECT_LT(std::fabs(wy), 1e-3 * omega0);
      EXPECT_LT(std::fabs(vx), 1e-3 * omega0 * radius);
    } else {
      // Unregularised model A chatters: ω flips sign around 0 by about one step's torque
      // impulse dt μ_r R F_n / I; it stays bounded by a few of them.
      EXPECT_LT(std::fabs(wy), 5.0 * dt * 0.1 * radius * m * g / inertia);
    }
  }
  // The closed form itself: 5/7 μ_r g for R_eff = R_c = R, plus the creep (v*)²/(2a).
  const double a = 5.0 / 7.0 * 0.1 * g;
  EXPECT_DOUBLE_EQ(rolling_stop_distance({.initial_speed = v0, .mu_roll = 0.1, .radius = radius}),
                   v0 * v0 / (2.0 * a));
  EXPECT_DOUBLE_EQ(
      rolling_stop_distance(
          {.initial_speed = v0, .mu_roll = 0.1, .rolling_omega0 = 2.0, .radius = radius}),
      (v0 * v0 + 1e-4) / (2.0 * a));
  EXPECT_DOUBLE_EQ(
      rolling_stop_distance(
          {.initial_speed = 1e-3, .mu_roll = 0.1, .rolling_omega0 = 2.0, .radius = radius}),
      1e-3 * 1e-2 / a);
}

// ---- Normal impact against the clamped closed forms ------------------------------------------

struct Impact {
  double restitution;
  double contact_time;  // time of the last step with F_n > 0, interpolated to F_n = 0
};

// 1-DOF: a particle of mass m hits a fixed wall (n = e_z) at v0, m z'' = F_n, δ = −z (ε = 0).
// Semi-implicit Euler, the force from the law. The contact ends when F_n returns to 0; from then
// on the velocity is constant, so e = v_out/v0 read when the particle leaves the range.
Impact simulate_impact(const ContactParams& p, double m, double v0, double dt) {
  double z = 0.0, vz = -v0, t = 0.0, end = -1.0, last_force = 0.0;
  TangentialHistory h;
  // Bounded, so that a broken law (say one that pulls) fails instead of hanging; the contact lasts
  // t_e/dt ~ 1.5e4 steps here.
  for (int step = 0; z <= 0.0 && step < 1'000'000; ++step) {
    const ContactResult r = Law::evaluate(p, kinematics(ez, -z, {0.0, 0.0, vz}, m), h, dt);
    if (r.normal_force == 0.0 && end < 0.0 && t > 0.0) {
      // Linear interpolation of the unclamped force between this step and the last.
      const double unclamped = p.k_n * (-z) + p.damping_ratio * critical_damping(m, p.k_n) * -vz;
      end = t - dt * unclamped / (unclamped - last_force);
    }
    last_force = r.normal_force;
    vz += r.force.z / m * dt;
    z += vz * dt;
    t += dt;
  }
  // ζ = 0: the force vanishes only with δ, so the contact ends when z crosses 0 (mid-step).
  if (end < 0.0) end = t - z / vz;
  return {vz / v0, end};
}

TEST(Impact, ClampedClosedFormsByTheirDerivation) {
  // ζ = 0: both laws agree, e = 1, t = π/ω_0.
  EXPECT_EQ(restitution_clamped(0.0), 1.0);
  EXPECT_DOUBLE_EQ(contact_time_clamped(0.0, 2.0, 8.0), std::numbers::pi / 2.0);
  EXPECT_DOUBLE_EQ(contact_time_unclamped(0.0, 2.0, 8.0), std::numbers::pi / 2.0);
  // The phase: tan(ω_d t_e) = −2ζ sqrt(1 − ζ²)/(1 − 2ζ²), with ω_d t_e in (0, π).
  for (double zeta : {0.05, 0.3, 0.6, 0.8, 0.95}) {
    const double w0 = 3.0, wd = w0 * std::sqrt(1.0 - zeta * zeta);
    const double phase = wd * contact_time_clamped(zeta, 1.0, w0 * w0);
    EXPECT_GT(phase, 0.0);
    EXPECT_LT(phase, std::numbers::pi);
    EXPECT_NEAR(std::tan(phase),
                -2.0 * zeta * std::sqrt(1.0 - zeta * zeta) / (1.0 - 2.0 * zeta * zeta),
                1e-12 * (1.0 + std::fabs(std::tan(phase))));
    // ... and the velocity there is −v0 exp(−ζ ω0 t_e): e = exp(−ζ ω_0 t_e).
    EXPECT_NEAR(restitution_clamped(zeta), std::exp(-zeta * phase * w0 / wd), 1e-15);
    // Clamping shortens the contact and raises the restitution.
    EXPECT_LT(phase, std::numbers::pi);
    EXPECT_GT(restitution_clamped(zeta), restitution_unclamped(zeta));
  }
  EXPECT_NEAR(restitution_unclamped(0.1), std::exp(-0.1 * std::numbers::pi / std::sqrt(0.99)),
              1e-16);
  // The peers' benchmark: ζ = 0.2553 gives e = 0.5 (shared/peers/README.md; 4 digits given).
  EXPECT_NEAR(restitution_clamped(0.2553), 0.5, 1e-4);
  // Continuous across ζ = 1 (series branch for |1 − ζ| < 1e-4 against the direct forms).
  for (double zeta : {1.0 - 1e-4, 1.0 + 1e-4}) {
    const double below = restitution_clamped(std::nextafter(zeta, 0.0));
    const double above = restitution_clamped(std::nextafter(zeta, 2.0));
    EXPECT_NEAR(below, above, 1e-12);
  }
  EXPECT_NEAR(restitution_clamped(1.0), std::exp(-2.0), 1e-16);
  EXPECT_NEAR(contact_time_clamped(1.0, 1.0, 4.0), 1.0, 1e-16);  // 2/ω_0
  // The inverse round-trips and is monotone.
  double previous = 0.0;
  for (double e : {0.999, 0.9, 0.744, 0.5, 0.2, 0.1353352832366127, 0.05, 0.001}) {
    const double zeta = damping_ratio_for_restitution(e);
    EXPECT_GT(zeta, previous);
    previous = zeta;
    EXPECT_NEAR(restitution_clamped(zeta), e, 4e-16) << e;
  }
  EXPECT_EQ(damping_ratio_for_restitution(1.0), 0.0);
  EXPECT_TRUE(std::isnan(damping_ratio_for_restitution(0.0)));
  EXPECT_TRUE(std::isnan(damping_ratio_for_restitution(1.5)));
}

// The integrated impact against the clamped closed forms. Semi-implicit Euler is first order, and
// its leading error comes from the dashpot (the force uses the velocity of the previous half
// step; the contact starts with a jump c v0 of the damping force): the relative errors in e and
// t_e are O(ζ ω_0 dt). Measured at ω_0 dt = 2e-4: e −2.3e-5 (ζ = 0.1), −6.6e-5 (0.2553),
// −3.3e-4 (1), −5.3e-4 (1.5); t_e about 0.4 of that; ζ = 0: 1e-9. Tolerance 3 max(ζ, 0.1) ω_0 dt.
// The unclamped values differ from the clamped ones by 2 % (ζ = 0.1) and more, far outside it.
TEST(Impact, IntegratedRestitutionAndDurationMatchClampedClosedForms) {
  const double m = 3.665e-4, k = 1e4, v0 = 2.0;
  const double omega0 = std::sqrt(k / m), dt = 2e-4 / omega0;
  for (double zeta : {0.0, 0.1, 0.2553, 0.5, 0.9, 1.0, 1.5}) {
    const ContactParams p{.k_n = k, .damping_ratio = zeta};
    const Impact sim = simulate_impact(p, m, v0, dt);
    const double e = restitution_clamped(zeta), t_e = contact_time_clamped(zeta, m, k);
    const double tolerance = 3.0 * std::max(zeta, 0.1) * omega0 * dt;
    EXPECT_NEAR(sim.restitution, e, tolerance * e) << zeta;
    EXPECT_NEAR(sim.contact_time, t_e, tolerance * t_e) << zeta;
    if (zeta > 0.0 && zeta < 1.0) {
      EXPECT_GT(std::fabs(sim.restitution - restitution_unclamped(zeta)), 10.0 * tolerance * e);
    }
  }
}

// The agreement is convergence, not coincidence: halving dt halves the error (first order).
TEST(Impact, ErrorIsFirstOrderInTheTimeStep) {
  const double m = 1e-3, k = 1e4, zeta = 0.3;
  const double omega0 = std::sqrt(k / m);
  const ContactParams p{.k_n = k, .damping_ratio = zeta};
  const double e = restitution_clamped(zeta);
  const double coarse = std::fabs(simulate_impact(p, m, 1.0, 0.02 / omega0).restitution - e);
  const double fine = std::fabs(simulate_impact(p, m, 1.0, 0.01 / omega0).restitution - e);
  EXPECT_GT(coarse, 0.0);
  EXPECT_NEAR(fine / coarse, 0.5, 0.1);
}

// Two free particles of unequal mass: the law evaluated with m_eff gives the clamped closed form of
// the reduced problem, and momentum is conserved exactly in the relative sense (±F).
TEST(Impact, TwoBodiesUseTheEffectiveMass) {
  const double m_a = 1e-3, m_b = 3e-3, k = 2e4, zeta = 0.3;
  const double m_eff = effective_mass(m_a, m_b);
  const ContactParams p{.k_n = k, .damping_ratio = zeta};
  const double dt = 1e-4 / std::sqrt(k / m_eff);
  // A above B on the z axis, gap 0 at t = 0, approaching at 1 m/s.
  double z_a = 0.0, z_b = 0.0, v_a = -0.25, v_b = 0.75;
  TangentialHistory h;
  for (int step = 0; z_a - z_b <= 0.0 && step < 1'000'000; ++step) {
    const ContactResult r =
        Law::evaluate(p, kinematics(ez, z_b - z_a, {0.0, 0.0, v_a - v_b}, m_eff), h, dt);
    v_a += r.force.z / m_a * dt;
    v_b -= r.force.z / m_b * dt;
    z_a += v_a * dt;
    z_b += v_b * dt;
  }
  const double e = restitution_clamped(zeta);
  EXPECT_NEAR(v_a - v_b, e * 1.0, 3e-4 * e);  // relative speed out/in; tolerance 3 ω_0 dt
  // Momentum 1e-3·(−0.25) + 3e-3·0.75 = 2e-3 is kept to round-off (each step adds ±F dt to the two
  // bodies; ~3e4 steps of ~1e-19 kg m/s rounding each).
  EXPECT_NEAR(m_a * v_a + m_b * v_b, 2e-3, 1e-14);
}

}  // namespace
}  // namespace tridem
