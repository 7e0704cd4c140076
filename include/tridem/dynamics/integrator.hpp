// Time integration of rigid bodies and the time-step pieces of SPEC §4.
//
// Scheme of integrate_free, one step of length h = dt with force F and torque τ (world frame,
// evaluated by the caller at the state at the start of the step) and gravity g:
//
//  Translation: symplectic (semi-implicit) Euler, a kick then a drift,
//      v ← v + h (F/m + g),   x ← x + h v.
//  It is first order and symplectic (no energy drift under conservative forces); under a
//  constant acceleration g it gives exactly x_n = x0 + v0 t + g t²/2 + g h t/2 (t = n h).
//
//  Rotation: angular-momentum splitting (Dullweber, Leimkuhler & McLachlan, "Symplectic splitting
//  methods for rigid body molecular dynamics", J. Chem. Phys. 107, 5840 (1997) — the NO_SQUISH /
//  DLM scheme; see also Leimkuhler & Reich, "Simulating Hamiltonian Dynamics", CUP 2004, ch. 8).
//  With the body-frame angular momentum L_b = I ∘ (Rᵀω):
//   1. torque kick          L_b ← L_b + h Rᵀτ;
//   2. free rigid-body flow of the kinetic energy T = Σ_k L_b,k² / (2 I_k), split into the three
//      exactly solvable flows of T_k = L_b,k² / (2 I_k) and composed symmetrically (Strang):
//          1(h/2) 2(h/2) 3(h) 2(h/2) 1(h/2).
//      The flow of T_k for a time s is a rotation about principal axis e_k by θ = s L_b,k / I_k:
//          L_b ← R_k(−θ) L_b   (Euler's equation dL_b/dt = L_b × ω_b with ω_b = θ̇ e_k),
//          q   ← q ⊗ q_k(θ)    (dR/dt = R [ω_b]×, a body-frame rotation, so it multiplies on the
//                               right; q_k(θ) = cos(θ/2) + sin(θ/2) e_k).
//      The world angular momentum R L_b is invariant under every sub-flow (R R_k R_kᵀ = R), so the
//      torque-free |L| and L are conserved exactly (to round-off); each sub-flow is a symplectic
//      map, so the energy error stays bounded, O((|ω| h)²), with no drift; the composition is
//      second order, time reversible, and R stays orthonormal because only unit quaternions are
//      multiplied. q is renormalised each step, without bias: the ω ↔ L_b conversions of every
//      step scale |L| by |q|², and a plain q/|q| leaves |q|² − 1 at +0.45 eps on average, which
//      accumulates into a drift of |L| (see renormalized in integrator.cpp).
//   3. ω ← R (L_b / I).
//  The gyroscopic term −ω_b × (I ω_b) of Euler's equations I ω̇_b = τ_b − ω_b × (I ω_b) is not
//  written anywhere: it is what the exact sub-flows do to L_b (the rotations R_k(−θ)), so it is
//  included to the order of the splitting. Dropping them (a plain ω_b += h I⁻¹τ_b) would lose it;
//  the tennis-racket test catches that.
//  Fast path: when I_1 = I_2 = I_3 exactly (spheres) the free flow is the exact rotation about the
//  constant ω: ω ← ω + h τ/I, q ← q_ω(|ω| h) ⊗ q.
//
// Everything here is deterministic (no allocation, no virtual call; the only branches are the
// isotropic fast path, ω = 0, angles beyond the polynomials of math/sincos.hpp and the
// renormalisation of a far-from-unit input) and runs per body per step: each of the five
// sub-rotations costs one sine and cosine of θ/2 (θ itself by the double-angle formulas), the
// sphere path one.
#pragma once

#include <cstdint>
#include <span>

#include "tridem/dynamics/rigid_body.hpp"
#include "tridem/math/vec3.hpp"

namespace tridem {

// One step of length dt (s) for a free body under world-frame force (N) and torque (N m) about
// its centre of mass, and gravity (m/s²). Scheme above. Obstacles (inv_mass == 0) must not come
// here (asserted): gravity would move them; use integrate_kinematic.
void integrate_free(BodyState& s, const BodyInertia& m, const Vec3& force, const Vec3& torque,
                    const Vec3& gravity, double dt);

// A free body for integrate_free_batch: its state (updated), inertia, force and torque.
struct FreeBody {
  BodyState* state;
  const BodyInertia* inertia;
  const Vec3* force;
  const Vec3* torque;
};
inline constexpr int kFreeBodyLanes = 8;

// integrate_free on each of `bodies`, with the same bits, for a loop over many bodies: the
// rotations are made kFreeBodyLanes bodies at a time, those of isotropic bodies (spheres) and
// of the others apart, each operation on all lanes at once (packed instructions), and the last
// few of each kind one by one. With `kinetic` (one per body) it also gets each body's
// kinetic_energy after the step, the same bits, from the lanes.
void integrate_free_batch(std::span<const FreeBody> bodies, const Vec3& gravity, double dt,
                          std::span<double> kinetic = {});

// The instruction set of integrate_free_batch's packed rotations: the build's baseline (SSE2
// for a portable x86-64 build), or AVX2, the default where the CPU has it. The same operations
// on every lane either way, so the same bits (tested); set_rotation_code is for the tests and
// benchmarks that compare them, and returns false (changing nothing) for a code the CPU lacks.
enum class RotationCode : std::uint8_t { baseline, avx2 };
bool rotation_code_available(RotationCode code);
RotationCode active_rotation_code();
bool set_rotation_code(RotationCode code);

// Prescribed motion of a kinematic obstacle with constant velocity and angular velocity:
// x ← x + v dt, q ← q_ω(|ω| dt) ⊗ q, the exact rotation by the angle |ω| dt about the world axis
// ω/|ω| through the body's reference point `position` (a world-frame ω multiplies on the left).
// v and ω are left unchanged; forces play no part.
void integrate_kinematic(BodyState& s, double dt);

// SPEC §4, pieces of the automatic time step.
//
// Undamped half period of a linear contact spring k (N/m) between bodies of effective mass
// m_eff (kg): the contact lasts t_c = π sqrt(m_eff / k) (half the period 2π/ω₀ of the oscillator
// m_eff ẍ = −k x, ω₀ = sqrt(k/m_eff)). It is the usual reference; the real duration differs by
// O(ζ) for damping ratio ζ: with the no-tension clamp of SPEC §3 the contact ends when the force
// vanishes, at t = (π − 2 atan(ζ/sqrt(1 − ζ²))) / (ω₀ sqrt(1 − ζ²)) (Schwager & Pöschel, Phys.
// Rev. E 78, 051304, 2008), i.e. 0.94 t_c at ζ = 0.1. The step is a small documented fraction of
// the shortest t_c, which absorbs that.
double contact_period(double effective_mass, double stiffness);

// Effective mass seen by a contact force applied at lever arm l (m) from the centre of mass, in the
// worst direction (perpendicular to the arm, about the axis of least inertia I_min):
//   m_lever = 1 / (1/m + l²/I_min).
// A unit impulse J there changes the contact point's velocity by J/m + l² J / I_min, so the
// contact spring sees this mass. For a solid sphere (I = 2/5 m R²) touched at l = R it is 2/7 m;
// for an elongated granulate touched at its tip it can be much smaller than m, hence the shorter
// contact period SPEC §4 asks to take into account.
double lever_effective_mass(double mass, double min_principal_inertia, double lever_arm);

// The same bound, exact for a body that can only be touched at the given points (body frame,
// principal axes, relative to the centre of mass; for a convex mesh its vertices suffice, since
// the worst case over the hull is convex in the point): the smallest mass a contact spring can see,
//   1 / (1/m + max over points p and unit normals n of (p × n)ᵀ I⁻¹ (p × n)),
// where for each p the inner maximum is |p|² times the largest eigenvalue of I⁻¹ restricted to the
// plane normal to p. An elongated granulate touched at its tip turns about one of its two large
// moments, not about its long axis, so this is much larger than lever_effective_mass with
// l = the bounding radius and I_min.
double contact_effective_mass(double mass, const Vec3& principal_inertia,
                              std::span<const Vec3> points);

}  // namespace tridem
