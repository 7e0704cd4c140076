// Exact, order-independent sums of doubles in 128-bit fixed point (SPEC §5).
//
// A body's total force is a sum over its contacts. Floating-point addition is not associative,
// so a sum in "whatever order the contacts came" depends on the thread count, and a sum in a
// fixed order still differs between a body and its mirror image (whose contacts come in another
// order), which breaks the mirror symmetry of a symmetric scene. Integer addition is exact, so
// converting every term to fixed point first makes the sum independent of the order: the same
// bits for any thread count, and exactly mirrored for a mirrored scene (the conversion truncates
// toward zero, so a negated term converts to the negated integer).
//
// Resolution 2^-80 (8.3e-25 in the unit of the term, N or N m); range ±2^46 (7e13), far beyond
// any physical contact force. Terms beyond the range are saturated (the step reports the body
// as non-finite or blowing up long before). Relative rounding for a 1e-9 N force: 1e-15.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

#include "tridem/math/vec3.hpp"

namespace tridem {

class FixedSum {
 public:
  __extension__ using int128 = __int128;  // GCC/Clang extension, exact integer sums
  static constexpr double scale = 0x1.0p80;
  static constexpr double limit = 0x1.0p46;  // |term| bound, so 2^81 terms still fit in 2^127

  void add(double x) {
    if (!(std::fabs(x) < limit)) {  // also catches NaN
      non_finite_ = non_finite_ || !std::isfinite(x);
      x = std::isnan(x) ? 0.0 : std::copysign(limit, x);
    }
    sum_ += to_fixed(x);
  }
  // x · 2^80 truncated toward zero, for |x| < 2^46: the same integer as
  // static_cast<int128>(x * scale), without libgcc's slow generic conversion (__fixdfti, 10 %
  // of a sphere hopper's step). With a = |x| 2^80 < 2^126 (exact: a power-of-two scaling),
  // hi = trunc(a / 2^64) < 2^62 and r = a − hi 2^64 are exact (r is a's bits below 2^64, at most
  // 53 of them), so trunc(a) = hi 2^64 + trunc(r).
  // r < 2^64 is cut once more at 2^32 (r1 = r − t1 2^32 is r's bits below 2^32, exact), so that
  // every conversion is a signed one of a value below 2^63: an unsigned conversion of r, which
  // reaches 2^63 half of the time, compiles to a branch on it that mispredicts every other term.
  static int128 to_fixed(double x) {
    const double a = std::fabs(x) * scale;
    const auto hi = static_cast<std::int64_t>(a * 0x1.0p-64);
    const double r = a - static_cast<double>(hi) * 0x1.0p64;
    const auto t1 = static_cast<std::int64_t>(r * 0x1.0p-32);
    const auto t0 = static_cast<std::int64_t>(r - static_cast<double>(t1) * 0x1.0p32);
    const int128 v =
        (static_cast<int128>(hi) << 64) + (static_cast<int128>(t1) << 32) + static_cast<int128>(t0);
    return x < 0 ? -v : v;
  }
  double value() const {
    if (non_finite_) return std::numeric_limits<double>::quiet_NaN();
    return static_cast<double>(sum_) / scale;
  }

 private:
  int128 sum_ = 0;
  bool non_finite_ = false;
};

struct FixedVec3 {
  FixedSum x, y, z;
  void add(const Vec3& v) {
    x.add(v.x);
    y.add(v.y);
    z.add(v.z);
  }
  Vec3 value() const { return {x.value(), y.value(), z.value()}; }
};

}  // namespace tridem
