// The world's fixed-point force sums (src/world/fixed_point.hpp, white box): the fast conversion
// gives exactly the integer of the plain one, sums are exact and order-independent, and the
// shortcuts (one term, two, a short sum in doubles) give their bits.
#include "../../src/world/fixed_point.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "tridem/math/random.hpp"

namespace tridem {
namespace {

using int128 = FixedSum::int128;
constexpr double kInf = std::numeric_limits<double>::infinity();

int128 plain(double x) { return static_cast<int128>(x * FixedSum::scale); }

// Appends 200 000 doubles with random significands in [1, 2) and exponents drawn uniformly from
// [lo, hi) (truncated), then the negation of every value of xs.
void with_random_binades_and_negations(std::vector<double>& xs, std::uint64_t seed, double lo,
                                       double hi) {
  Random rng(seed);
  for (int k = 0; k < 200000; ++k) {
    const double mantissa = rng.uniform(1.0, 2.0);
    xs.push_back(std::ldexp(mantissa, static_cast<int>(rng.uniform(lo, hi))));
  }
  for (const double x : std::vector<double>(xs)) xs.push_back(-x);
}

TEST(FixedPoint, FastConversionIsTheExactTruncation) {
  // Every magnitude the sums see (1e-30 .. 2^46), both signs, and the edges where the integer
  // crosses 2^64 (in units of 2^-80: x = 2^-16) and the truncation of a fraction matter.
  std::vector<double> xs = {0.0, -0.0, 1e-300, 0x1.0p-80, 0x1.8p-81, 0x1.0p-16,
                            // Where the shift of the significand changes direction (2^-28) and
                            // where it drops the last bits (2^-81 .. 2^-80), the smallest
                            // normal and a subnormal.
                            0x1.0p-28, 0x1.fffffffffffffp-29, 0x1.0000000000001p-28,
                            0x1.fffffffffffffp-81, 0x1.0p-1022, 4.9e-324, 0x1.fffffffffffffp-17,
                            0x1.0000000000001p-16, 1.0, 0x1.fffffffffffffp45, 1e13};
  with_random_binades_and_negations(xs, 3, -100.0, 45.99);
  int wrong = 0;
  for (const double x : xs) wrong += FixedSum::to_fixed(x) != plain(x) ? 1 : 0;
  EXPECT_EQ(wrong, 0);
}

TEST(FixedPoint, FastValueIsTheHardwareRoundingOfTheSum) {
  // to_double against the compiler's own int128 -> double conversion (libgcc's, round to nearest
  // even): every bit length from 0 to 127, both signs, with random low bits, and the cases where
  // the rounding turns on the bits below the kept 63: exact ties with an even and an odd last
  // kept bit, a tie plus one bit far below it (sticky), a run of ones that carries into a new
  // power of two, and the edges of the int64 fast path.
  std::vector<int128> vs = {0,
                            1,
                            -1,
                            (int128{1} << 63) - 1,
                            -(int128{1} << 63),
                            int128{1} << 63,
                            -(int128{1} << 63) - 1,
                            ~(int128{1} << 127)};
  Random rng(5);
  auto random_bits = [&] {
    const auto hi = static_cast<std::uint64_t>(rng.uniform(0.0, 0x1.0p64));
    const auto lo = static_cast<std::uint64_t>(rng.uniform(0.0, 0x1.0p64));
    return (static_cast<unsigned __int128>(hi) << 64) | lo;
  };
  for (int length = 1; length < 127; ++length) {
    const auto top = static_cast<unsigned __int128>(1) << length;
    for (int k = 0; k < 400; ++k) vs.push_back(static_cast<int128>(top | (random_bits() % top)));
    if (length >= 54) {
      // 53 significant bits, then the guard bit: ties, ties + sticky, all ones.
      const int below = length - 53;  // bits below the 53 kept ones
      const auto half = static_cast<unsigned __int128>(1) << (below - 1);
      for (const unsigned __int128 last : {0, 1}) {
        const auto base = top | (last << below);
        vs.push_back(static_cast<int128>(base | half));
        vs.push_back(static_cast<int128>(base | half | 1));
        vs.push_back(static_cast<int128>(base | (half - 1)));
      }
      vs.push_back(static_cast<int128>((top << 1) - 1));
    }
  }
  for (const int128 v : std::vector<int128>(vs)) vs.push_back(-v);
  int wrong = 0;
  for (const int128 v : vs) {
    const double fast = FixedSum::to_double(v), reference = static_cast<double>(v);
    wrong += std::bit_cast<std::uint64_t>(fast) != std::bit_cast<std::uint64_t>(reference);
  }
  EXPECT_EQ(wrong, 0) << "of " << vs.size();
}

TEST(FixedPoint, SingleTermIsTheSumOfThatTerm) {
  // FixedSum::single(x), the gather's shortcut for a body with one contact, against the sum of
  // the one term: the same bits for every magnitude from subnormals to beyond the limit, both
  // signs, with random significands (in the binade below 2^-28 most have bits that the 2^-80
  // grid truncates, so a shortcut taken one binade too low fails), the edges of the shortcut and
  // of the range, zeros (the sum drops their sign), infinities and NaN.
  std::vector<double> xs = {0.0,
                            0x1.0p-28,
                            0x1.fffffffffffffp-29,
                            0x1.0000000000001p-28,
                            0x1.fffffffffffffp-81,
                            4.9e-324,
                            0x1.fffffffffffffp45,
                            0x1.0p46,
                            0x1.0p60,
                            std::numeric_limits<double>::infinity()};
  with_random_binades_and_negations(xs, 13, -1080.0, 60.99);
  int wrong = 0, shortcut = 0;
  for (const double x : xs) {
    FixedSum s;
    s.add(x);
    wrong += std::bit_cast<std::uint64_t>(FixedSum::single(x)) !=
             std::bit_cast<std::uint64_t>(s.value());
    shortcut += FixedSum::single(x) == x;
  }
  EXPECT_EQ(wrong, 0) << "of " << xs.size();
  EXPECT_GT(shortcut, 20000);  // the binades 2^-28 .. 2^46 (74 of 1141)
  EXPECT_TRUE(std::isnan(FixedSum::single(std::numeric_limits<double>::quiet_NaN())));
}

TEST(FixedPoint, PairOfTermsIsTheSumOfThoseTerms) {
  // FixedSum::pair(a, b), the gather's shortcut for a body with two contacts, against the sum of
  // the two terms: the same bits for pairs of every magnitude (one random binade each, from below
  // the 2^-80 grid to beyond the limit, both signs), pairs that cancel to a few bits or exactly,
  // pairs whose sum is a tie between two doubles (b a half unit of a's last place, so the
  // rounding to even decides), and zeros, infinities and NaN with a term on the grid.
  Random rng(17);
  auto term = [&] {
    const double x = std::ldexp(rng.uniform(1.0, 2.0), static_cast<int>(rng.uniform(-90.0, 50.99)));
    return rng.uniform() < 0.5 ? -x : x;
  };
  std::vector<std::pair<double, double>> pairs;
  for (int k = 0; k < 200000; ++k) {
    const double a = term();
    pairs.push_back({a, term()});
    pairs.push_back({a, -a * (1.0 + 0x1.0p-40 * rng.uniform(-1.0, 1.0))});  // near cancellation
    pairs.push_back({a, -a});
    const double ulp = std::nextafter(std::fabs(a), kInf) - std::fabs(a);
    pairs.push_back({a, 0.5 * ulp});  // a tie when both are on the grid
    pairs.push_back({a, 1.5 * ulp});
  }
  for (const double a : {0x1.0p-20, -3.0, 0x1.fffffffffffffp45})
    for (const double b : {0.0, -0.0, kInf, -kInf, std::nan(""), 0x1.0p-29, 0x1.0p46})
      pairs.push_back({a, b}), pairs.push_back({b, a});
  pairs.push_back({-0.0, -0.0});
  int wrong = 0, shortcut = 0, ties = 0;
  for (const auto& [a, b] : pairs) {
    FixedSum s;
    s.add(a);
    s.add(b);
    const double fast = FixedSum::pair(a, b), sum = s.value();
    wrong += std::isnan(sum)
                 ? !std::isnan(fast)
                 : std::bit_cast<std::uint64_t>(fast) != std::bit_cast<std::uint64_t>(sum);
    const bool grid = FixedSum::on_grid(a) && FixedSum::on_grid(b);
    shortcut += grid;
    ties += grid && a + b != a && (a + b) - a != b;  // rounded: the tie and 1.5-ulp cases
  }
  EXPECT_EQ(wrong, 0) << "of " << pairs.size();
  EXPECT_GT(shortcut, 200000);
  EXPECT_GT(ties, 20000);
}

TEST(FixedPoint, ShortSumsInDoublesAreTheFixedPointSums) {
  // ShortSum, the gather's sum of a body with 3 to 32 contacts, against FixedSum: whenever it
  // says exact() its value has the same bits, over sums of 1 to 40 terms (and some of 1000) of
  // terms drawn from every binade from below the 2^-80 grid to beyond ShortSum's bound, of terms
  // inside its bound only (where it must be exact), of the worst case for its analysis (many
  // terms just below 2^14 with the grid's smallest bits among them, so that the rounding errors
  // kept in lo fill the most bits), of near and exact cancellations, of sums that are ties
  // between two doubles (so the rounding to even decides), and of zeros, infinities and NaN.
  Random rng(29);
  auto binade = [&](double lo, double hi) {
    const double x = std::ldexp(rng.uniform(1.0, 2.0), static_cast<int>(rng.uniform(lo, hi)));
    return rng.uniform() < 0.5 ? -x : x;
  };
  std::vector<std::vector<double>> sums;
  for (int k = 0; k < 40000; ++k) {
    const auto n = static_cast<std::size_t>(rng.uniform(1.0, 40.99));
    std::vector<double> any, inside, worst;
    for (std::size_t i = 0; i < n; ++i) {
      any.push_back(binade(-90.0, 20.99));
      inside.push_back(binade(-28.0, 13.99));
      worst.push_back(
          i % 2 == 0 ? std::copysign(0x1.fffffffffffffp13 - rng.uniform(0.0, 1.0), binade(0.0, 1.0))
                     : binade(-28.0, -27.01));
    }
    sums.push_back(any);
    sums.push_back(inside);
    sums.push_back(worst);
    std::vector<double> cancel = inside;  // its negation appended, one term slightly off
    for (const double x : inside) cancel.push_back(-x);
    cancel.back() *= 1.0 + 0x1.0p-30;
    sums.push_back(cancel);
    // a plus half (or 1.5) a last place of a: a tie. Half a last place is below the terms'
    // 2^-28, so it comes as (c + h) − c with c = 2^-20, both on the grid for |a| >= 2^-18.
    const double a = inside.front();
    const double ulp = std::nextafter(std::fabs(a), kInf) - std::fabs(a);
    if (std::fabs(a) >= 0x1.0p-18) {
      constexpr double c = 0x1.0p-20;
      sums.push_back({a, c + 0.5 * ulp, -c});
      sums.push_back({-c, a, c + 1.5 * ulp});
    }
  }
  for (int k = 0; k < 200; ++k) {
    std::vector<double> many;
    for (int i = 0; i < 1000; ++i) many.push_back(i % 2 ? binade(12.0, 13.99) : 0x1.0p-28);
    sums.push_back(many);
  }
  for (const double odd : {0.0, -0.0, kInf, -kInf, std::nan(""), 0x1.0p-29, 0x1.0p14, 1e20})
    sums.push_back({1.5, odd, -0.75}), sums.push_back({odd, -0.0, 3.0, odd});
  sums.push_back({-0.0, -0.0, -0.0});
  int wrong = 0, exact = 0, inside_inexact = 0;
  for (std::size_t k = 0; k < sums.size(); ++k) {
    ShortSum fast;
    FixedSum fixed;
    for (const double x : sums[k]) fast.add(x), fixed.add(x);
    const double reference = fixed.value();
    if (fast.exact()) {
      ++exact;
      wrong +=
          std::bit_cast<std::uint64_t>(fast.value()) != std::bit_cast<std::uint64_t>(reference);
    }
    // The terms of a granular flow's contacts: every sum of 32 or fewer must take the shortcut.
    const bool inside = std::all_of(sums[k].begin(), sums[k].end(), [](double x) {
      return x == 0.0 || (std::fabs(x) >= 0x1.0p-28 && std::fabs(x) < 0x1.0p14);
    });
    inside_inexact += inside && sums[k].size() <= 32 && !fast.exact();
  }
  EXPECT_EQ(wrong, 0) << "of " << exact << " exact sums";
  EXPECT_EQ(inside_inexact, 0);
  EXPECT_GT(exact, 100000);
  // Its bounds: a 33rd term, a term of 2^14 or of 2^-29, and non-finite terms all fall back.
  ShortSum terms33, large, tiny, infinite, nan;
  for (int i = 0; i < 33; ++i) terms33.add(1.0);
  large.add(0x1.0p14);
  tiny.add(0x1.0p-29);
  infinite.add(kInf);
  nan.add(std::nan(""));
  for (const ShortSum& s : {terms33, large, tiny, infinite, nan}) EXPECT_FALSE(s.exact());
}

TEST(FixedPoint, SumsAreExactAndOrderIndependent) {
  Random rng(4);
  std::vector<double> terms;
  for (int k = 0; k < 1000; ++k)
    terms.push_back(rng.uniform(-1.0, 1.0) * std::pow(10.0, rng.uniform(-9, 3)));
  FixedSum forward, backward, shuffled;
  for (const double t : terms) forward.add(t);
  for (auto it = terms.rbegin(); it != terms.rend(); ++it) backward.add(*it);
  std::vector<double> mixed = terms;
  std::sort(mixed.begin(), mixed.end());
  for (const double t : mixed) shuffled.add(t);
  EXPECT_EQ(forward.value(), backward.value());
  EXPECT_EQ(forward.value(), shuffled.value());
  // A term and its negation cancel exactly; a mirrored set of terms sums to the negated value.
  FixedSum zero, neg;
  for (const double t : terms) zero.add(t), zero.add(-t), neg.add(-t);
  EXPECT_EQ(zero.value(), 0.0);
  EXPECT_EQ(neg.value(), -forward.value());
  FixedSum bad;
  bad.add(std::nan(""));
  EXPECT_TRUE(std::isnan(bad.value()));
  // A finite term beyond the range counts as ±2^46 (saturated), an infinite one makes the sum NaN,
  // and so does a sum beyond ±2^47 (it would overflow the 128 bits): two saturated terms of one
  // sign, or three terms of 5e13; two terms just below the limit still sum exactly.
  FixedSum big, cancel, infinite, two_saturated, three, two_below;
  big.add(1e20);
  big.add(-0x1.0p45);
  EXPECT_EQ(big.value(), 0x1.0p45);
  cancel.add(-1e300);
  cancel.add(0x1.0p46);
  EXPECT_EQ(cancel.value(), 0.0);
  infinite.add(-std::numeric_limits<double>::infinity());
  EXPECT_TRUE(std::isnan(infinite.value()));
  two_saturated.add(-1e20);
  two_saturated.add(-1e20);
  EXPECT_TRUE(std::isnan(two_saturated.value()));
  EXPECT_TRUE(std::isnan(FixedSum::pair(1e20, 1e20)));
  for (int k = 0; k < 3; ++k) three.add(5e13);
  EXPECT_TRUE(std::isnan(three.value()));
  two_below.add(0x1.fffffffffffffp45);
  two_below.add(0x1.fffffffffffffp45);
  EXPECT_EQ(two_below.value(), 0x1.fffffffffffffp46);
}

}  // namespace
}  // namespace tridem
