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
// Resolution 2^-80 (8.3e-25 in the unit of the term, N or N m); terms up to ±2^46 (7e13) and
// sums up to ±2^47, far beyond any physical contact force. A term beyond its range is saturated
// to ±2^46; a sum beyond its range (two saturated terms of one sign, or three of 5e13) is NaN,
// like a non-finite term, which the step reports as a non-finite body. Relative rounding for a
// 1e-9 N force: 1e-15.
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
  static constexpr double limit = 0x1.0p46;  // |term| bound: a term is below 2^126 in fixed point

  void add(double x) {
    if (!(std::fabs(x) < limit)) [[unlikely]] {  // also catches NaN, which adds nothing
      non_finite_ = non_finite_ || !std::isfinite(x);
      if (!std::isnan(x)) accumulate(std::signbit(x) ? -limit_fixed : limit_fixed);
      return;
    }
    accumulate(to_fixed(x));
  }
  static constexpr int128 limit_fixed = int128{1} << 126;  // to_fixed(limit)

  // x · 2^80 truncated toward zero, for |x| < 2^46: the same integer as
  // static_cast<int128>(x * scale), without libgcc's slow generic conversion (__fixdfti, 10 %
  // of a sphere hopper's step), and without a branch. y = |x| 2^80 is exact (a power of two;
  // below 2^126, and normal even for a subnormal x). Its truncation is h 2^63 + l with
  // h = trunc(y 2^-63) < 2^63 and l = trunc(y − h 2^63): y 2^-63 is exact when it is 1 or more
  // (and h = 0 below), h has at most the 53 bits of y and converts back exactly, and y − h 2^63
  // is the part of y below 2^63, which a double holds exactly, in [0, 2^63): two hardware
  // truncations to int64. The sign is applied as (v ^ σ) − σ, σ = 0 or −1. It replaced a shift
  // of the significand by the exponent, whose int128 shift by a variable count and branch on its
  // direction took twice the instructions.
  static int128 to_fixed(double x) {
    __extension__ using uint128 = unsigned __int128;
    const double y = std::fabs(x) * scale;
    const auto h = static_cast<std::int64_t>(y * 0x1.0p-63);
    const auto l = static_cast<std::int64_t>(y - static_cast<double>(h) * 0x1.0p63);
    // h 2^63 + l in two words: l < 2^63 fills the low word below h's lowest bit (no carry).
    const auto uh = static_cast<std::uint64_t>(h);
    const uint128 v =
        (static_cast<uint128>(uh >> 1) << 64) | ((uh << 63) | static_cast<std::uint64_t>(l));
    const uint128 sign = uint128{0} - (std::bit_cast<std::uint64_t>(x) >> 63);
    return static_cast<int128>((v ^ sign) - sign);
  }
  // The value of a sum of the one term x ({FixedSum s; s.add(x); s.value()}), without the round
  // trip through the integer where it changes nothing: for x on the grid (on_grid below) the
  // integer is x 2^80 without truncation, converted back exactly: the value is x. Others (zeros,
  // whose sign the integer drops, tiny, huge and non-finite terms) take the round trip.
  static double single(double x) {
    if (on_grid(x)) return x;
    FixedSum s;
    s.add(x);
    return s.value();
  }
  // The value of a sum of the two terms a and b, likewise: when both are on the grid (x 2^80 an
  // integer, below the limit) the integer sum is exact, and its rounding to nearest even is that
  // of the real a + b, which is what IEEE addition gives (scaling by 2^80 commutes with the
  // rounding: the sum is 0 or at least 2^-80, far from underflow; an exact 0 is +0 both ways).
  static double pair(double a, double b) {
    if (on_grid(a) && on_grid(b)) return a + b;
    FixedSum s;
    s.add(a);
    s.add(b);
    return s.value();
  }
  // 2^-28 <= |x| < 2^46: the last bit of x is worth at least 2^-80, so x 2^80 is an integer of
  // at most 53 bits, and nothing saturates.
  static constexpr double grid_min = 0x1.0p-28;
  static bool on_grid(double x) {
    const double a = std::fabs(x);
    return a >= grid_min && a < limit;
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
  // sum_ += v, or NaN from now on when the sum leaves (−2^127, 2^127) (signed overflow is
  // undefined; wrapped, it gave a finite sum of the wrong sign). −2^127 itself counts as out, as
  // its mirror image 2^127 does: a mirrored sum stays the mirror image.
  void accumulate(int128 v) {
    __extension__ using uint128 = unsigned __int128;
    constexpr auto lowest = static_cast<int128>(uint128{1} << 127);  // −2^127 (modular, C++20)
    non_finite_ |= __builtin_add_overflow(sum_, v, &sum_) || sum_ == lowest;
  }

  int128 sum_ = 0;
  bool non_finite_ = false;  // a non-finite term, or a sum beyond the range: value() is NaN
};

// The value of a sum of at most max_terms terms, each 0 or on the fixed-point grid and below
// max_term in magnitude (2^-28 <= |x| < 2^14 N or N m: any contact's force or torque in a granular
// flow), in doubles without the integers: the same bits as FixedSum. Each term is added by
// Knuth's TwoSum, hi + x = s + e exactly, and e is kept in lo. The terms are multiples of 2^-80,
// so are every partial sum s (the exact hi + x is one, below 2^20 in magnitude: rounded to 53
// bits it keeps a last place of at least 2^-80, or needs no rounding below 2^-27) and every e.
// |hi| < 32 · 2^14 (1 + 2^-47) < 2^20, so |e| <= ulp(hi)/2 <= 2^-34 and every partial sum of the
// e's is a multiple of 2^-80 below 32 · 2^-34 = 2^-29 in magnitude: 51 bits, exact. So hi + lo
// is the exact sum S, and fl(hi + lo) is S rounded to nearest even, which is what FixedSum's
// to_double gives for the same integer (an exact 0 is +0 both ways). A term outside that set
// (tiny, large, non-finite) or a 33rd term clears exact(): the caller sums in fixed point.
class ShortSum {
 public:
  static constexpr int max_terms = 32;
  static constexpr double max_term = 0x1.0p14;

  void add(double x) {
    const double a = std::fabs(x);
    exact_ &= (a < max_term) & ((a >= FixedSum::grid_min) | (a == 0.0));
    ++terms_;
    const double s = hi_ + x;  // TwoSum (Knuth): s + e = hi + x exactly
    const double b = s - hi_;
    const double e = (hi_ - (s - b)) + (x - b);
    hi_ = s;
    lo_ += e;
  }
  bool exact() const { return exact_ && terms_ <= max_terms; }
  double value() const { return hi_ + lo_; }  // the sum when exact()

 private:
  double hi_ = 0.0, lo_ = 0.0;
  int terms_ = 0;
  bool exact_ = true;
};

// A sum of vectors, a Sum per component.
template <class Sum>
struct SumOfVec3 {
  Sum x, y, z;
  void add(const Vec3& v) {
    x.add(v.x);
    y.add(v.y);
    z.add(v.z);
  }
  Vec3 value() const { return {x.value(), y.value(), z.value()}; }
};

struct ShortVec3 : SumOfVec3<ShortSum> {
  bool exact() const { return x.exact() && y.exact() && z.exact(); }
};

struct FixedVec3 : SumOfVec3<FixedSum> {
  static Vec3 single(const Vec3& v) {
    return {FixedSum::single(v.x), FixedSum::single(v.y), FixedSum::single(v.z)};
  }
  static Vec3 pair(const Vec3& a, const Vec3& b) {
    return {FixedSum::pair(a.x, b.x), FixedSum::pair(a.y, b.y), FixedSum::pair(a.z, b.z)};
  }
};

}  // namespace tridem
