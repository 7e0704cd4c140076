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

#include <bit>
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
  // of a sphere hopper's step), and without any conversion at all: a finite double is
  // m · 2^(E − 1075) with m its 53-bit significand (the hidden bit set when E > 0) and E its
  // biased exponent, so |x| 2^80 = m · 2^s with s = E − 995, and its truncation is m << s for
  // s >= 0 (s <= 73 below 2^46: the result stays below 2^126) and m >> −s below (0 once
  // −s >= 64, and for every subnormal, whose value is below 2^-1022). Integer operations only:
  // the three conversions of a split at 2^64 and 2^32 that it replaces made the gather of the
  // peers' sphere hopper 25 % slower. The sign is applied as (v ^ σ) − σ, σ = 0 or −1.
  static int128 to_fixed(double x) {
    const auto bits = std::bit_cast<std::uint64_t>(x);
    const auto biased = static_cast<int>((bits >> 52) & 0x7ff);
    const std::uint64_t m = (bits & 0xfffffffffffffULL) | (biased != 0 ? 1ULL << 52 : 0);
    const int s = biased - 1075 + 80;
    int128 v = 0;
    if (s >= 0)
      v = static_cast<int128>(m) << s;
    else if (s > -64)
      v = static_cast<int128>(m >> -s);
    const int128 sign = -static_cast<int128>(bits >> 63);
    return (v ^ sign) - sign;
  }
  // The value of a sum of the one term x ({FixedSum s; s.add(x); s.value()}), without the round
  // trip through the integer where it changes nothing: for |x| >= 2^-28 the last bit of x is worth
  // at least 2^-80, so x 2^80 is an integer (no truncation), of at most 53 bits (converted back
  // exactly), and below the limit nothing saturates: the value is x. Others (zeros, whose sign the
  // integer drops, tiny, huge and non-finite terms) take the round trip.
  static double single(double x) {
    const double a = std::fabs(x);
    if (a >= 0x1.0p-28 && a < limit) return x;
    FixedSum s;
    s.add(x);
    return s.value();
  }
  double value() const {
    if (non_finite_) return std::numeric_limits<double>::quiet_NaN();
    return to_double(sum_) / scale;
  }
  // static_cast<double>(v), rounded to nearest even the same way, without libgcc's generic
  // __floattidf (4 % of the peers' sphere hopper: six per body and step). Below 2^63 in
  // magnitude it is one hardware conversion of the int64. Above, the magnitude u has L > 63
  // bits: u >> (L − 63) keeps its 63 leading bits, ten more than a double's 53, and the bits
  // shifted out are ORed into the lowest kept one. Rounding that 63-bit integer to 53 bits
  // rounds u: the guard bit (the highest dropped one) is the same, and whether anything below
  // it is set is the same, so ties and their evenness are decided alike. Scaling back by
  // 2^(L − 63) is an exact multiplication (L ≤ 128, far from overflow).
  static double to_double(int128 v) {
    if (v >= -(int128{1} << 63) && v < (int128{1} << 63))
      return static_cast<double>(static_cast<std::int64_t>(v));
    __extension__ using uint128 = unsigned __int128;
    const bool negative = v < 0;
    const uint128 u = negative ? uint128{0} - static_cast<uint128>(v) : static_cast<uint128>(v);
    const auto high = static_cast<std::uint64_t>(u >> 64);
    const int shift = 65 - std::countl_zero(high);  // L − 63, with L = 128 − clz(u) > 64
    const bool sticky = (u & ((uint128{1} << shift) - 1)) != 0;
    const auto kept = static_cast<std::int64_t>(static_cast<std::uint64_t>(u >> shift) | sticky);
    const auto power = std::bit_cast<double>(static_cast<std::uint64_t>(1023 + shift) << 52);
    const double magnitude = static_cast<double>(kept) * power;  // 2^shift: exact
    return negative ? -magnitude : magnitude;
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
  static Vec3 single(const Vec3& v) {
    return {FixedSum::single(v.x), FixedSum::single(v.y), FixedSum::single(v.z)};
  }
};

}  // namespace tridem
