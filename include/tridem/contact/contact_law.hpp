// The contact force law of one contact patch (SPEC §3): a linear spring–dashpot normal force that
// never pulls, Cundall–Strack tangential friction with stiction, and a constant directional
// rolling torque for spheres.
//
// The law is a composition of small value types fixed at compile time,
// ContactLaw<Normal, Tangential, Rolling>, whose parts are stateless static functions: no virtual
// call, no allocation, nothing but arithmetic on the arguments. A world that offers a run-time
// choice among laws resolves it once per batch of contacts (a std::variant visited outside the
// loop), never per contact.
//
// Conventions (world frame, SI units):
//  * n is the unit patch normal pointing from B towards A; "force" is the force on A, B gets its
//    negative (Newton's third law, exactly: the caller negates).
//  * v_rel = v_A − v_B at the contact point, each body's velocity including ω × r; the approach
//    speed is v_n = −(v_rel · n) (> 0 when the bodies approach).
//  * The torque of the contact force about a body's centre, (x_c − c_A) × F, is the world's job;
//    the law returns the force and the rolling couple only. B gets −rolling_torque.
//  * Exact antisymmetry: evaluating the swapped pair (−n, −v_rel, −ω_rel, −ξ) gives exactly the
//    negated force, torque and spring, bit for bit up to the sign of zeros. Every formula below is
//    written with dot products (even in the sign of n) and odd functions of the vectors so that
//    this holds under -ffp-contract=off. Mirror symmetry and determinism rely on it.
#pragma once

#include <algorithm>
#include <cassert>
#include <cmath>
#include <concepts>
#include <limits>

#include "tridem/contact/material.hpp"
#include "tridem/math/vec3.hpp"

namespace tridem {

// One contact patch, as the narrow phase and the world see it at this step.
struct ContactKinematics {
  Vec3 normal;                     // n, unit, from B towards A
  double penetration;              // δ >= 0 (= ε − d, grows past ε when the surfaces overlap)
  Vec3 relative_velocity;          // v_A − v_B at the contact point, including ω × r [m/s]
  Vec3 relative_angular_velocity;  // ω_A − ω_B [rad/s] (rolling resistance)
  // m_eff = 1/(1/m_A + 1/m_B) [kg]. The caller passes it; against an obstacle (infinite mass)
  // it is the particle's own mass — see effective_mass(), which returns exactly that.
  double effective_mass;
  // R_eff [m] for the rolling torque: R_A R_B/(R_A + R_B) for two spheres, the sphere's R against
  // a wall (effective_rolling_radius()); 0 for meshes = no rolling resistance.
  double rolling_radius;
};

// The Cundall–Strack elastic tangential displacement ξ [m] of one patch (Cundall & Strack 1979).
// It belongs to the patch: the world keeps it from step to step while the patch persists and
// drops it (back to zero) when the patch separates.
struct TangentialHistory {
  Vec3 spring{0.0, 0.0, 0.0};
};

struct ContactResult {
  Vec3 force;           // on A: F_n n + F_t [N]; B gets −force
  Vec3 rolling_torque;  // on A [N m]; B gets −rolling_torque
  double normal_force;  // F_n >= 0 [N]
  bool sliding;         // the tangential force was capped at μ F_n this step
};

struct TangentialForce {
  Vec3 force;
  bool sliding;
};

// m_eff = 1/(1/m_a + 1/m_b), symmetric bit for bit; an infinite mass (obstacle) gives exactly the
// other mass (1/(1/m) is not always m in floating point, so that case is not left to arithmetic).
inline double effective_mass(double m_a, double m_b) {
  if (std::isinf(m_b)) return m_a;
  if (std::isinf(m_a)) return m_b;
  return 1.0 / (1.0 / m_a + 1.0 / m_b);
}

// R_eff = R_a R_b/(R_a + R_b) for two spheres, symmetric bit for bit; an infinite radius (a flat
// wall) gives exactly the other radius; 0 when either is 0 (a mesh: no rolling resistance).
inline double effective_rolling_radius(double r_a, double r_b) {
  if (r_a == 0.0 || r_b == 0.0) return 0.0;
  if (std::isinf(r_b)) return r_a;
  if (std::isinf(r_a)) return r_b;
  return (r_a * r_b) / (r_a + r_b);
}

// Critical damping coefficient of a mass–spring pair, 2 sqrt(m k) [kg/s].
inline double critical_damping(double effective_mass, double stiffness) {
  return 2.0 * std::sqrt(effective_mass * stiffness);
}

// ---- Normal sub-model -------------------------------------------------------------------------

// Linear spring–dashpot (Cundall & Strack 1979; the study's model, SPEC §3):
//   F_n = max(0, k_n δ + ζ_n 2 sqrt(m_eff k_n) v_n),   v_n = −(v_rel · n).
// Clamped at zero so the contact never pulls (the study's code did not clamp, SPEC §9). The clamp
// lets NaN through (NaN < 0 is false) so the world's NaN check sees it.
struct LinearDashpotNormal {
  static double force(const ContactParams& p, const ContactKinematics& k) noexcept {
    const double v_n = -dot(k.relative_velocity, k.normal);
    const double elastic = p.k_n * k.penetration;
    const double viscous = p.damping_ratio * critical_damping(k.effective_mass, p.k_n) * v_n;
    const double f = elastic + viscous;
    return f < 0.0 ? 0.0 : f;
  }
};

// ---- Tangential sub-models --------------------------------------------------------------------

// Cundall–Strack friction with stiction: an elastic tangential spring ξ capped by Coulomb's law
// (Cundall & Strack 1979, Géotechnique 29(1), 47–65; in the form of LAMMPS pair_style granular
// "tangential linear_history", src/GRANULAR/gran_sub_mod_tangential.cpp,
// GranSubModTangentialLinearHistory::calculate_forces). Per step:
//  1. rotate ξ into the current tangent plane and rescale it to its old length, so a turning normal
//     neither loses nor creates elastic energy (Luding 2008, Granular Matter 10, eq. 17):
//       ξ ← (ξ − (ξ·n) n) |ξ| / |ξ − (ξ·n) n|;
//  2. ξ ← ξ + v_t dt with v_t = v_rel − (v_rel·n) n, the relative tangential velocity;
//  3. trial force F_t = −k_t ξ − γ_t v_t with γ_t = ζ_t 2 sqrt(m_eff k_t);
//  4. if |F_t| > μ F_n the contact slides: F_t ← μ F_n F_t/|F_t| and the spring is reset to the
//     elastic part of the capped force, ξ = −(F_t + γ_t v_t)/k_t, so that −k_t ξ − γ_t v_t equals
//     the capped force (the LAMMPS history rescale).
// When F_n = 0 (no load, including a clamped, separating contact) the spring is zeroed and F_t = 0.
// Step 1 is skipped when ξ·n is exactly 0 (nothing to rotate), which keeps a fixed normal exact.
// If the normal turned so far that ξ is parallel to it, ξ has no tangent direction left and is
// zeroed.
struct CundallStrackTangential {
  static TangentialForce force(const ContactParams& p, const ContactKinematics& k, double f_n,
                               TangentialHistory& h, double dt) noexcept {
    if (!(f_n > 0.0)) {
      h.spring = {0.0, 0.0, 0.0};
      return {{0.0, 0.0, 0.0}, false};
    }
    const Vec3& n = k.normal;
    const Vec3 v_t = k.relative_velocity - n * dot(k.relative_velocity, n);

    Vec3 xi = h.spring;
    const double xi_n = dot(xi, n);
    if (xi_n != 0.0) {
      const double length = norm(xi);
      const Vec3 projected = xi - n * xi_n;
      const double projected_length = norm(projected);
      xi = projected_length > 0.0 ? projected * (length / projected_length) : Vec3{0.0, 0.0, 0.0};
    }
    xi += v_t * dt;

    const Vec3 damping =
        v_t * (p.tangential_damping_ratio * critical_damping(k.effective_mass, p.k_t));
    Vec3 f = -(xi * p.k_t) - damping;
    const double cap = p.mu * f_n;
    const double magnitude = norm(f);
    bool sliding = false;
    if (magnitude > cap) {
      sliding = true;
      // Direction first, then length: along an axis f/|f| is exactly ±1, so the capped force is
      // exactly ±μF_n there.
      f = (f / magnitude) * cap;
      xi = -(f + damping) / p.k_t;
    }
    h.spring = xi;
    return {f, sliding};
  }
};

// No friction at all (the study's own hopper runs, SPEC §9; equivalent to μ = 0 and ζ_t = 0, but
// without the spring's arithmetic).
struct FrictionlessTangential {
  static TangentialForce force(const ContactParams&, const ContactKinematics&, double,
                               TangentialHistory& h, double) noexcept {
    h.spring = {0.0, 0.0, 0.0};
    return {{0.0, 0.0, 0.0}, false};
  }
};

// ---- Rolling sub-models -----------------------------------------------------------------------

// Constant directional torque, model type A of Ai, Chen, Rotter & Ooi (2011), "Assessment of
// rolling resistance models in discrete element simulations", Powder Technology 206, 269–282:
//   M_r = −μ_r R_eff F_n ω̂_roll,   ω_roll = ω_rel − (ω_rel·n) n
// (the rolling part of the relative angular velocity; twisting about n is not resisted).
// Regularisation: model A's torque flips sign every step around ω_roll = 0 (the chatter Ai et al.
// report for it). We fade it linearly below a small speed ω_0 = rolling_omega0:
//   M_r = −μ_r R_eff F_n ω_roll / max(|ω_roll|, ω_0),
// i.e. |M_r| = μ_r R_eff F_n min(1, |ω_roll|/ω_0) <= μ_r R_eff F_n. Below ω_0 the torque is a
// viscous rotational damper of coefficient c_r = μ_r R_eff F_n/ω_0; an explicit step stays free
// of sign flips when dt c_r/I < 1 (I the moment of inertia of the lighter body), i.e. choose
// ω_0 > dt μ_r R_eff F_n/I. Consequences: a sphere rolling on a floor ends with an exponential
// creep instead of a sharp stop, which lengthens the stopping distance by (ω_0 R_c)²/(2a) — see
// rolling_stop_distance() — and a sphere on a slope steeper than the rolling resistance can hold
// creeps at a speed below ω_0 R instead of resting (model A cannot hold a static slope at all;
// that needs the elastic-plastic model C). ω_0 = 0 gives the unregularised model A.
struct ConstantTorqueRolling {
  static Vec3 torque(const ContactParams& p, const ContactKinematics& k, double f_n) noexcept {
    if (!(f_n > 0.0) || p.mu_roll == 0.0 || k.rolling_radius == 0.0) return {0.0, 0.0, 0.0};
    const Vec3& n = k.normal;
    const Vec3& w = k.relative_angular_velocity;
    const Vec3 w_roll = w - n * dot(w, n);
    const double magnitude = norm(w_roll);
    if (magnitude == 0.0) return {0.0, 0.0, 0.0};
    const double limit = p.mu_roll * k.rolling_radius * f_n;
    return w_roll * -(limit / std::max(magnitude, p.rolling_omega0));
  }
};

// No rolling resistance (meshes; or to switch it off for spheres).
struct NoRolling {
  static Vec3 torque(const ContactParams&, const ContactKinematics&, double) noexcept {
    return {0.0, 0.0, 0.0};
  }
};

// ---- Composition ------------------------------------------------------------------------------

template <class M>
concept NormalModel = requires(const ContactParams& p, const ContactKinematics& k) {
  { M::force(p, k) } -> std::same_as<double>;
};
template <class M>
concept TangentialModel = requires(const ContactParams& p, const ContactKinematics& k,
                                   TangentialHistory& h, double x) {
  { M::force(p, k, x, h, x) } -> std::same_as<TangentialForce>;
};
template <class M>
concept RollingModel = requires(const ContactParams& p, const ContactKinematics& k, double f) {
  { M::torque(p, k, f) } -> std::same_as<Vec3>;
};

template <NormalModel Normal, TangentialModel Tangential, RollingModel Rolling>
struct ContactLaw {
  using normal_model = Normal;
  using tangential_model = Tangential;
  using rolling_model = Rolling;

  // One step of one patch: updates the patch's spring `history`, returns the force and the rolling
  // torque on A. dt [s] is the time step (the spring integrates v_t over it).
  // Preconditions (asserted): |n| = 1, δ >= 0, 0 < m_eff < inf, dt > 0.
  static ContactResult evaluate(const ContactParams& p, const ContactKinematics& k,
                                TangentialHistory& history, double dt) noexcept {
    assert(std::fabs(norm2(k.normal) - 1.0) < 1e-9);
    assert(k.penetration >= 0.0);
    assert(k.effective_mass > 0.0 && std::isfinite(k.effective_mass));
    assert(dt > 0.0);
    const double f_n = Normal::force(p, k);
    const TangentialForce t = Tangential::force(p, k, f_n, history, dt);
    return {k.normal * f_n + t.force, Rolling::torque(p, k, f_n), f_n, t.sliding};
  }
};

// The default law of SPEC §3. For meshes pass rolling_radius = 0 (no rolling torque).
using LinearSpringDashpotLaw =
    ContactLaw<LinearDashpotNormal, CundallStrackTangential, ConstantTorqueRolling>;

// ---- Closed forms of the linear spring–dashpot (for time steps, scenario input and tests) -----
//
// A 1-DOF normal impact, m δ'' = −F_n, δ(0) = 0, δ'(0) = v_0, with ω_0 = sqrt(k/m) and damping
// ratio ζ. While F_n > 0 the clamped and the unclamped laws agree; for ζ < 1
//   δ(t) = (v_0/ω_d) e^{−ζω_0 t} sin(ω_d t),  ω_d = ω_0 sqrt(1 − ζ²),
//   F_n(t) = m v_0 (ω_0²/ω_d) e^{−ζω_0 t} sin(ω_d t + 2θ),  θ = asin ζ,
// because (1 − 2ζ²) = cos 2θ and 2ζ sqrt(1 − ζ²) = sin 2θ. So the unclamped force (which pulls
// before δ returns to 0 at ω_d t = π) first vanishes at ω_d t_e = π − 2θ = 2 acos ζ, i.e. at
// tan(ω_d t_e) = −2ζ sqrt(1 − ζ²)/(1 − 2ζ²); there δ > 0 still, and the clamped force stays 0
// afterwards (δ' < 0 and constant, so k δ + c δ' only decreases). At t_e, with cos(2 acos ζ) =
// 2ζ² − 1 and sin(2 acos ζ) = 2ζ sqrt(1 − ζ²), δ'(t_e) = −v_0 e^{−ζω_0 t_e}, so
//   t_e = 2 acos(ζ)/(ω_0 sqrt(1 − ζ²)),   e = exp(−2ζ acos(ζ)/sqrt(1 − ζ²)).
// For ζ > 1 the same formulas hold by analytic continuation (acos ζ/sqrt(1 − ζ²) becomes
// acosh ζ/sqrt(ζ² − 1)), and at ζ = 1 the limit is t_e = 2/ω_0, e = e^{−2}. Unclamped, for ζ < 1:
// t_c = π/ω_d and e = exp(−ζπ/sqrt(1 − ζ²)). Example: ζ = 0.2553 gives e = 0.500 clamped
// (the peers' benchmark, shared/peers/README.md) and 0.436 unclamped; ζ = 0.1 (the study) gives
// 0.744 clamped and 0.729 unclamped, with ω_0 t_e = 2.956 (unclamped π/sqrt(1 − ζ²) = 3.157).

// Restitution coefficient of the clamped (never attractive) linear spring–dashpot, ζ >= 0.
double restitution_clamped(double zeta);
// Contact duration t_e [s] of the clamped law: from touch-down to F_n = 0 (before δ = 0), ζ >= 0.
double contact_time_clamped(double zeta, double effective_mass, double stiffness);
// The same for the unclamped law (for comparison): e = 0 and t_c = inf when ζ >= 1.
double restitution_unclamped(double zeta);
double contact_time_unclamped(double zeta, double effective_mass, double stiffness);
// The damping ratio ζ that gives restitution e in (0, 1] with the clamped law (inverse of
// restitution_clamped, which decreases monotonically from 1 at ζ = 0 towards 0); NaN outside.
double damping_ratio_for_restitution(double restitution);

// A sphere rolling without slip on a flat, fixed floor under gravity g, with rolling resistance
// μ_r through ConstantTorqueRolling, F_n = m g, starting at speed v_0 (ω = v_0/R_c).
struct RollingStop {
  double initial_speed = 0.0;   // v_0 [m/s]
  double gravity = 9.81;        // g [m/s^2]
  double mu_roll = 0.0;         // μ_r
  double rolling_omega0 = 0.0;  // ω_0 [rad/s] the law's regularisation (ContactParams)
  double radius = 0.0;          // R [m], the sphere's radius (sets I = κ m R²)
  double lever_arm = 0.0;       // R_c [m], centre to contact point (R + d/2 with the gap d); 0 = R
  double rolling_radius = 0.0;  // R_eff [m] passed to the law; 0 = R
  double inertia_factor = 0.4;  // κ, I = κ m R² (2/5 for a solid sphere)
};
// Distance [m] until the sphere stops. Rolling without slip (v = ω R_c) and F_t the only horizontal
// force: m v' = F_t, I ω' = −F_t R_c − M_r, so
//   a = μ_r g (R_eff/R_c) / (1 + κ R²/R_c²)   (= 5/7 μ_r g for R_eff = R_c = R, κ = 2/5).
// Above v* = ω_0 R_c the torque is constant (deceleration a); below it the torque is viscous, so
// v' = −a v/v* and the sphere creeps a further v*²/a (reached exponentially, time constant v*/a):
//   s = (v_0² + v*²)/(2a)  for v_0 >= v*,   s = v_0 v*/a  for v_0 < v*,
// which is v_0²/(2·(5/7)·μ_r·g) for ω_0 = 0 and a relative excess (v*/v_0)² otherwise. Requires
// μ >= a/g (friction holds the no-slip condition). Discrete time steps, the tangential spring's
// small oscillation and the settling of F_n add O(dt) and O(F_t/k_t) corrections.
double rolling_stop_distance(const RollingStop& problem);

}  // namespace tridem
