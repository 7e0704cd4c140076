#include "tridem/contact/contact_law.hpp"

#include <cmath>
#include <limits>
#include <numbers>

namespace tridem {
namespace {

// g(ζ) = acos(ζ)/sqrt(1 − ζ²) for ζ < 1, acosh(ζ)/sqrt(ζ² − 1) for ζ > 1 (the same analytic
// function), so that ω_0 t_e = 2 g(ζ) and e = exp(−2 ζ g(ζ)) (contact_law.hpp). Near ζ = 1 both
// forms cancel catastrophically; there the Taylor series in u = 1 − ζ,
//   g = 1 + u/3 + 2u²/15 + O(u³),
// (from α/sin α = 1 + α²/6 + 7α⁴/360 with α² = acos(1 − u)² = 2u + u²/3 + O(u³)) is accurate to
// ~1e-13 for |u| < 1e-4, where the direct forms lose ~1e-12.
double clamped_phase(double zeta) {
  const double u = 1.0 - zeta;
  if (std::fabs(u) < 1e-4) return 1.0 + u / 3.0 + 2.0 * u * u / 15.0;
  if (zeta < 1.0) return std::acos(zeta) / std::sqrt((1.0 - zeta) * (1.0 + zeta));
  return std::acosh(zeta) / std::sqrt((zeta - 1.0) * (zeta + 1.0));
}

}  // namespace

double restitution_clamped(double zeta) { return std::exp(-2.0 * zeta * clamped_phase(zeta)); }

double contact_time_clamped(double zeta, double effective_mass, double stiffness) {
  return 2.0 * clamped_phase(zeta) / std::sqrt(stiffness / effective_mass);
}

double restitution_unclamped(double zeta) {
  if (zeta >= 1.0) return 0.0;
  return std::exp(-zeta * std::numbers::pi / std::sqrt((1.0 - zeta) * (1.0 + zeta)));
}

double contact_time_unclamped(double zeta, double effective_mass, double stiffness) {
  if (zeta >= 1.0) return std::numeric_limits<double>::infinity();
  const double omega_d =
      std::sqrt(stiffness / effective_mass) * std::sqrt((1.0 - zeta) * (1.0 + zeta));
  return std::numbers::pi / omega_d;
}

double damping_ratio_for_restitution(double restitution) {
  if (!(restitution > 0.0 && restitution <= 1.0)) return std::numeric_limits<double>::quiet_NaN();
  if (restitution == 1.0) return 0.0;
  // −ln e = 2 ζ g(ζ) increases monotonically in ζ (from 0, like ζπ near 0, to ~ln 2ζ at large ζ).
  // Bisection: deterministic, and the bracket [0, hi] is found by doubling.
  const double target = -std::log(restitution);
  auto h = [](double zeta) { return 2.0 * zeta * clamped_phase(zeta); };
  double lo = 0.0, hi = 1.0;
  while (h(hi) < target) {
    lo = hi;
    hi *= 2.0;
    if (hi > 1e300) return std::numeric_limits<double>::infinity();
  }
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;  // the bracket is one ulp wide
    (h(mid) < target ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double rolling_stop_distance(const RollingStop& s) {
  const double r = s.radius;
  const double r_c = s.lever_arm > 0.0 ? s.lever_arm : r;
  const double r_roll = s.rolling_radius > 0.0 ? s.rolling_radius : r;
  // m v' = F_t and κ m R² ω' = −F_t R_c − μ_r R_eff m g with v = ω R_c:
  // v' (1 + κ R²/R_c²) = −μ_r g R_eff/R_c.
  const double a =
      s.mu_roll * s.gravity * (r_roll / r_c) / (1.0 + s.inertia_factor * (r * r) / (r_c * r_c));
  const double v0 = s.initial_speed;
  const double v_star = s.rolling_omega0 * r_c;
  if (v0 >= v_star) return (v0 * v0 + v_star * v_star) / (2.0 * a);
  return v0 * v_star / a;
}

}  // namespace tridem
