// Sine and cosine of the small angles of a time step, inline.
//
// The integrator turns every body by the angles ω dt/2 of its step: five of them for a body
// that is not isotropic (integrator.cpp, the DLM splitting), one for a sphere. They are small
// (1e-4 to 1e-2 in a hopper), and libm's sincos, called for each, was a third of the
// integration's time: its range reduction and its branches serve every argument. For
// |x| <= 2^-5 a short Taylor polynomial is as accurate: both results are within 0.51 ulp of the
// exact value (tested against long double over random and special arguments), like libm's.
// Other arguments (large, infinite, NaN) go to libm. The result does not depend on the CPU:
// plain IEEE products and sums, which the project compiles without contraction into FMA.
#pragma once

#include <cmath>

namespace tridem {

// The largest |x| the polynomials serve.
inline constexpr double kSmallAngle = 0x1.0p-5;

// The polynomials below, for a double or for lanes of doubles (integrator.cpp's batch of bodies,
// whose operators are the same IEEE operations lane by lane): one source, so the same bits.
//
// For |x| <= 2^-5 the first terms left out, x^11/11! and x^10/10!, are 2.2e-23 of sin x and
// 2.4e-22 of cos x, under 1e-5 ulp (an ulp is 1.1e-16 to 2.2e-16 of the value; x^9/9!, 2.5e-18
// of sin x near 2^-5, would have been 0.02 ulp, which the test saw). Each is evaluated as its
// leading term plus a correction: x + x^3 p(x^2) and 1 + x^2 q(x^2), where the correction is at
// most x^2/6 and x^2/2 of the result (1.6e-4, 4.9e-4) and its own rounding is that much smaller
// than an ulp of the result; the final sum rounds once, so the error stays within 0.5 ulp plus
// ~1e-3 ulp. The reciprocal factorials are rounded to double (~1e-16 of a correction that is
// itself below 4.9e-4 of the result).
template <class T>
inline T small_angle_sin(const T& x, const T& x2) {
  constexpr double s3 = -1.0 / 6.0, s5 = 1.0 / 120.0, s7 = -1.0 / 5040.0, s9 = 1.0 / 362880.0;
  return x + (x * x2) * (s3 + x2 * (s5 + x2 * (s7 + x2 * s9)));
}
template <class T>
inline T small_angle_cos(const T& x2) {
  constexpr double c2 = -0.5, c4 = 1.0 / 24.0, c6 = -1.0 / 720.0, c8 = 1.0 / 40320.0;
  return 1.0 + x2 * (c2 + x2 * (c4 + x2 * (c6 + x2 * c8)));
}
// Below this x² (|x| < 2^-27, a body that does not turn) x and 1 are the rounded sin x and cos x;
// the polynomials give them too, except that sin −0 would come out +0.
inline constexpr double kTinyAngleSquared = 0x1.0p-54;

// s = sin x, c = cos x: within 0.51 ulp of the exact values for |x| <= 2^-5 (tested), libm's
// values beyond. A zero keeps its sign (sin −0 = −0) and a subnormal x gives sin x = x exactly.
inline void small_angle_sincos(double x, double& s, double& c) {
  if (!(std::fabs(x) <= kSmallAngle)) [[unlikely]] {
    s = std::sin(x);
    c = std::cos(x);
    return;
  }
  const double x2 = x * x;
  if (x2 < kTinyAngleSquared) {
    s = x;
    c = 1.0;
    return;
  }
  s = small_angle_sin(x, x2);
  c = small_angle_cos(x2);
}

}  // namespace tridem
