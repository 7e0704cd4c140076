// Rigid-body state and mass data (SPEC §1, §4). SI units throughout: m, kg, s, rad.
//
// Frames. The body frame of every body is its principal-axis frame with the origin at the centre
// of mass (SPEC §1: mass_properties gives the principal axes, so the inertia tensor is diagonal in
// it). The orientation q is the unit quaternion of the active rotation R(q) from the body frame to
// the world frame: a body-fixed vector b is R b in the world. Velocities are world-frame vectors.
#pragma once

#include <cassert>
#include <cmath>
#include <limits>

#include "tridem/core/result.hpp"
#include "tridem/math/quat.hpp"
#include "tridem/math/vec3.hpp"

namespace tridem {

// World-frame state of a rigid body. angular_velocity is ω in the world frame (rad/s); the
// body-frame one is Rᵀω.
struct BodyState {
  Vec3 position{};          // m, centre of mass
  Quat orientation{};       // body -> world, unit
  Vec3 velocity{};          // m/s, of the centre of mass
  Vec3 angular_velocity{};  // rad/s, world frame
};

// Mass and principal moments of inertia (body frame, about the centre of mass), with their
// inverses precomputed for the step. An inverse of zero means an infinite value: an obstacle.
//
// Construction. `of` is for values already known to be valid (mass_properties of a validated mesh,
// a sphere of positive radius and density): it asserts in debug and trusts the caller in release.
// `checked` is for anything a user typed: it returns an Error naming the bad field. Both require
//   - mass finite and > 0,
//   - every principal moment finite and > 0,
//   - the triangle inequality I_i + I_j >= I_k for every permutation (true of every real mass
//     distribution, since I_i + I_j - I_k = 2 ∫ x_k² dm >= 0; equality is a lamina), with a
//     relative slack of 1e-10·(I_1 + I_2 + I_3) for the round-off of a computed inertia.
// A violated inequality is the signature of a wrong inertia (a typo, a swapped moment, a mass
// scaled without its inertia), and SPEC §1 says nothing is simulated on a wrong inertia.
struct BodyInertia {
  double mass = 0.0;      // kg (+inf for an obstacle)
  double inv_mass = 0.0;  // 1/kg (0 for an obstacle)
  Vec3 inertia{};         // kg m², principal moments, body frame (+inf for an obstacle)
  Vec3 inv_inertia{};     // 1/(kg m²), componentwise inverses (0 for an obstacle)

  // True when the values satisfy the requirements above.
  static bool valid(double mass, const Vec3& principal_moments);
  // Assert-only construction (see above).
  static BodyInertia of(double mass, const Vec3& principal_moments) {
    assert(valid(mass, principal_moments));
    return {mass,
            1.0 / mass,
            principal_moments,
            {1.0 / principal_moments.x, 1.0 / principal_moments.y, 1.0 / principal_moments.z}};
  }
  // Validating construction (see above); the message names the field and the value.
  static Result<BodyInertia> checked(double mass, const Vec3& principal_moments);
  // An obstacle: infinite mass and inertia. It never goes through integrate_free (which asserts
  // it); its motion is prescribed by integrate_kinematic.
  static BodyInertia infinite() {
    constexpr double inf = std::numeric_limits<double>::infinity();
    return {inf, 0.0, {inf, inf, inf}, {0.0, 0.0, 0.0}};
  }
  bool is_obstacle() const { return inv_mass == 0.0; }
  // All three moments equal (a sphere, a cube, any body with cubic symmetry): the inertia
  // tensor is I·1 in every frame, so the rotation needs no body frame.
  bool is_isotropic() const { return inertia.x == inertia.y && inertia.y == inertia.z; }
};

// Velocity of the body-fixed material point at world position p: v + ω × (p − x).
inline Vec3 point_velocity(const BodyState& s, const Vec3& p) {
  return s.velocity + cross(s.angular_velocity, p - s.position);
}

// Kinetic energy (J): ½ m |v|² + ½ ω_bᵀ I ω_b with ω_b = Rᵀω. Free bodies only (asserted): an
// obstacle's energy is infinite or undefined, so sums over particles must skip obstacles.
double kinetic_energy(const BodyState& s, const BodyInertia& m);
// Angular momentum about the centre of mass, world frame (kg m²/s): L = R (I ∘ Rᵀω). Free bodies
// only (asserted).
Vec3 angular_momentum(const BodyState& s, const BodyInertia& m);

}  // namespace tridem
