// Materials and the table of material-pair contact constants (SPEC §3).
//
// A Material is what a user writes in a scenario file: one set of constants per substance. The
// contact law, however, needs the constants of a *pair* of materials. MaterialTable turns the
// former into the latter with one documented mixing rule, lets a user override any pair
// explicitly, and answers pair(a, b) in O(1) and symmetrically (the same object, so the same bits,
// for (a, b) and (b, a)).
//
// Mixing rule (the only one; used for every pair without an explicit override):
//   k_n = H(k_s,1, k_s,2)      k_t = H(k_t,1, k_t,2)    with H(a, b) = 2ab / (a + b),
//       two springs in series, normalised so that equal materials keep their own stiffness
//       (H(k, k) = k; an exact special case in code, so it holds bit for bit);
//   ζ_n = (ζ_1 + ζ_2) / 2      ζ_t = (ζ_t,1 + ζ_t,2) / 2    arithmetic means of the damping
//       ratios (each is relative to the pair's own critical damping 2 sqrt(m_eff k), so a mean of
//       ratios is dimensionally consistent);
//   μ = min(μ_1, μ_2)          μ_r = min(μ_r,1, μ_r,2)     the smoother surface limits.
// Every rule is commutative in floating point, so mixing (1, 2) and (2, 1) gives the same bits.
// A material's k_t defaults to 2/7 k_s, computed as k_s * (2.0 / 7.0), before mixing.
//
// Units are SI throughout: density kg/m^3, stiffness N/m, damping ratios and friction
// coefficients dimensionless, angular speeds rad/s.
#pragma once

#include <algorithm>
#include <cassert>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tridem/core/result.hpp"

namespace tridem {

struct Material {
  std::string name;
  double density = 700.0;                        // ρ [kg/m^3] (the study's wood)
  double stiffness = 1e4;                        // k_s [N/m], normal spring (SPEC §3 default)
  std::optional<double> tangential_stiffness{};  // k_t [N/m]; unset = 2/7 k_s
  double damping = 0.1;                          // ζ_n, normal damping ratio (the study's k_d)
  double tangential_damping = 0.0;               // ζ_t, tangential damping ratio
  double friction = 0.5;                         // μ, Coulomb coefficient
  double rolling_friction = 0.0;                 // μ_r, rolling resistance (dimensionless)
};

// The effective tangential stiffness of a material: its k_t, or 2/7 k_s when unset.
inline double tangential_stiffness_of(const Material& m) {
  return m.tangential_stiffness ? *m.tangential_stiffness : m.stiffness * (2.0 / 7.0);
}

// Checks a material. The message names the material, the field and the value, e.g.
// "material 'wood': stiffness must be > 0, got -3". Refuses an empty name, NaN or infinite
// values, density <= 0, stiffness <= 0, tangential_stiffness <= 0 (when given), and negative
// damping, tangential_damping, friction or rolling_friction.
Result<void> validate(const Material& material);

// Default regularisation of the rolling torque, ω_0 [rad/s] (see contact_law.hpp,
// ConstantTorqueRolling): below |ω_roll| = ω_0 the constant torque fades linearly to zero.
inline constexpr double default_rolling_omega0 = 0.1;

// The constants of one material pair, as the contact law reads them.
struct ContactParams {
  double k_n = 1e4;                       // normal stiffness [N/m]
  double k_t = 1e4 * (2.0 / 7.0);         // tangential stiffness [N/m]
  double damping_ratio = 0.1;             // ζ_n: γ_n = ζ_n 2 sqrt(m_eff k_n)
  double tangential_damping_ratio = 0.0;  // ζ_t: γ_t = ζ_t 2 sqrt(m_eff k_t)
  double mu = 0.5;                        // Coulomb friction coefficient
  double mu_roll = 0.0;                   // rolling resistance coefficient
  // Numerical, not a material constant: the rolling torque's regularisation speed ω_0 [rad/s];
  // 0 = the unregularised constant directional torque (chatters at rest).
  double rolling_omega0 = default_rolling_omega0;

  friend bool operator==(const ContactParams&, const ContactParams&) = default;
};

// Checks explicit pair constants: k_n, k_t > 0; ratios, μ, μ_r, ω_0 >= 0; all finite.
// `what` names the pair in the message ("pair 'wood'/'steel': k_n must be > 0, got 0").
Result<void> validate(const ContactParams& params, std::string_view what);

// The mixing rule above, for two (valid) materials. mix(a, b) == mix(b, a) bit for bit, and
// mix(m, m) gives m's own constants exactly.
ContactParams mix(const Material& a, const Material& b);

class MaterialTable {
 public:
  // Adds a validated material; refuses an invalid one or a duplicate name. Returns its id
  // (0, 1, 2, ... in the order of addition). Pairs with the existing materials are mixed; explicit
  // overrides already set are kept.
  Result<std::uint32_t> add(Material material);

  // Sets the constants of the pair (a, b) explicitly; symmetric (also sets (b, a)); a == b
  // overrides a material's self-contact. Refuses unknown ids and invalid constants. An override
  // wins over the mixing rule for good, also when materials are added later.
  Result<void> set_pair(std::uint32_t a, std::uint32_t b, const ContactParams& params);

  // True when (a, b) was set by set_pair rather than mixed.
  bool is_override(std::uint32_t a, std::uint32_t b) const;

  // The constants of the pair (a, b), O(1). pair(a, b) and pair(b, a) are the same object.
  // Precondition (asserted): both ids are < size().
  const ContactParams& pair(std::uint32_t a, std::uint32_t b) const {
    assert(a < size() && b < size());
    return pairs_[slot(a, b)];
  }

  // The id of the material with this name, if any.
  std::optional<std::uint32_t> find(std::string_view name) const;

  const Material& material(std::uint32_t id) const;
  std::uint32_t size() const { return static_cast<std::uint32_t>(materials_.size()); }

 private:
  // Both (a, b) and (b, a) index the same entry of the packed lower triangle.
  static std::size_t slot(std::uint32_t a, std::uint32_t b) {
    const std::size_t lo = std::min(a, b), hi = std::max(a, b);
    return hi * (hi + 1) / 2 + lo;
  }

  std::vector<Material> materials_;
  std::vector<ContactParams> pairs_;  // packed lower triangle, slot(a, b)
  std::vector<bool> overridden_;      // same layout
};

}  // namespace tridem
