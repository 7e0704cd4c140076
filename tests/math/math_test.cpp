#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <type_traits>

#include "tridem/math/mat3.hpp"
#include "tridem/math/quat.hpp"
#include "tridem/math/random.hpp"
#include "tridem/math/sincos.hpp"
#include "tridem/math/vec3.hpp"

namespace tridem {
namespace {

// The public Vec3 is an aggregate of three doubles x, y, z (issue 2).
static_assert(std::is_aggregate_v<Vec3>);
static_assert(sizeof(Vec3) == 3 * sizeof(double));
static_assert(std::is_trivially_copyable_v<Vec3>);

TEST(Vec3, Operators) {
  constexpr Vec3 a{1, 2, 3}, b{-4, 5, 0.5};
  static_assert(a + b == Vec3{-3, 7, 3.5});
  static_assert(a - b == Vec3{5, -3, 2.5});
  static_assert(2.0 * a == Vec3{2, 4, 6} && a * 2.0 == Vec3{2, 4, 6});
  static_assert(dot(a, b) == -4 + 10 + 1.5);
  static_assert(cross(Vec3{1, 0, 0}, Vec3{0, 1, 0}) == Vec3{0, 0, 1});
  Vec3 c = a;
  c += b;
  c -= b;
  EXPECT_EQ(c, a);
  EXPECT_DOUBLE_EQ(norm(Vec3{3, 4, 12}), 13.0);
  EXPECT_EQ(normalized(Vec3{0, 0, 0}), (Vec3{0, 0, 0}));
  EXPECT_FALSE(is_finite(Vec3{0, NAN, 0}));
  EXPECT_EQ(a[0] + a[1] + a[2], 6.0);
}

TEST(Mat3, ProductsTransposeDeterminant) {
  const Mat3 a{{1, 2, 3, 4, 5, 6, 7, 8, 10}};
  EXPECT_EQ(a * Mat3::identity(), a);
  EXPECT_EQ(transpose(transpose(a)), a);
  EXPECT_DOUBLE_EQ(determinant(a), -3.0);  // 1(50-48) - 2(40-42) + 3(32-35)
  EXPECT_EQ((a * Vec3{1, 0, 0}), a.column(0));
  EXPECT_EQ((Mat3::from_columns(Vec3{1, 4, 7}, Vec3{2, 5, 8}, Vec3{3, 6, 10})), a);
  EXPECT_EQ(outer(Vec3{1, 2, 0}, Vec3{0, 1, 3}), (Mat3{{0, 1, 3, 0, 2, 6, 0, 0, 0}}));
}

TEST(Quat, RotationMatchesMatrixAndRoundTrips) {
  // A 90 degree turn about z maps x to y; the matrix and the sandwich product agree.
  const Quat q = Quat::from_axis_angle({0, 0, 1}, std::numbers::pi / 2);
  const Vec3 r = rotate(q, {1, 0, 0});
  // Round-off of sin/cos of pi/4 is a few ulp of 1.
  EXPECT_NEAR(r.x, 0.0, 1e-15);
  EXPECT_NEAR(r.y, 1.0, 1e-15);
  Random rng(42);
  for (int i = 0; i < 1000; ++i) {
    const Quat p = Quat::from_axis_angle(rng.unit_vector(), rng.uniform(-4.0, 4.0));
    const Vec3 v = rng.unit_vector() * 3.0;
    const Vec3 a = rotate(p, v), b = to_matrix(p) * v;
    EXPECT_NEAR(distance(a, b), 0.0, 1e-14);  // two formulas, each a few ulp of |v| = 3
    const Mat3 m = to_matrix(p);
    EXPECT_NEAR(determinant(m), 1.0, 1e-14);
    // from_matrix gives p or -p (the same rotation).
    const Quat back = from_matrix(m);
    const double s = (back.w * p.w + back.x * p.x + back.y * p.y + back.z * p.z) > 0 ? 1.0 : -1.0;
    EXPECT_NEAR(back.w, s * p.w, 1e-14);
    EXPECT_NEAR(back.x, s * p.x, 1e-14);
    EXPECT_NEAR(back.y, s * p.y, 1e-14);
    EXPECT_NEAR(back.z, s * p.z, 1e-14);
    // Composition: rotating by p*q equals rotating by q then p.
    const Vec3 c = rotate(p * q, v), d = rotate(p, rotate(q, v));
    EXPECT_NEAR(distance(c, d), 0.0, 1e-14);
  }
}

TEST(Random, ReproducibleUniformAndIsotropic) {
  // Same seed, same stream; the first value is pinned so that a change of generator, which would
  // change every granulate in every scenario, cannot go unnoticed.
  Random a(7), b(7), c(8);
  const std::uint64_t first = a.next_u64();
  EXPECT_EQ(first, b.next_u64());
  EXPECT_NE(first, c.next_u64());
  EXPECT_EQ(Random(0).next_u64(), 0x99ec5f36cb75f2b4ULL);
  Random r(1);
  double sum = 0, sum2 = 0;
  Vec3 mean{0, 0, 0};
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sum2 += u * u;
    const Vec3 d = r.unit_vector();
    ASSERT_NEAR(norm(d), 1.0, 1e-15);
    mean += d;
  }
  // Mean 1/2 and variance 1/12 of U(0,1); the standard error of the mean is sqrt(1/12/n) = 6.5e-4,
  // so 5 sigma is 3.2e-3. A mean direction of n unit vectors has standard error 1/sqrt(3n) = 1.3e-3
  // per component.
  EXPECT_NEAR(sum / n, 0.5, 3.2e-3);
  EXPECT_NEAR(sum2 / n - (sum / n) * (sum / n), 1.0 / 12.0, 2e-3);
  mean /= n;
  EXPECT_LT(norm(mean), 6.5e-3);
}

// The error of d against the exact value v (an oracle 2^11 times finer than double), in units of
// the spacing of doubles between d and v (at a power of two the spacing below is half the one
// above: a cosine just below 1 is measured in the spacing below 1).
double ulps(double d, long double v) {
  const double toward = static_cast<long double>(d) < v ? std::numeric_limits<double>::infinity()
                                                        : -std::numeric_limits<double>::infinity();
  const double spacing = std::fabs(std::nextafter(d, toward) - d);
  return static_cast<double>(std::fabs(static_cast<long double>(d) - v) /
                             static_cast<long double>(spacing));
}

// small_angle_sincos against long double sinl/cosl (64-bit significands: their own error, ~1 ulp
// of long double, is 2^-11 of a double ulp). Its claim: within 0.5 ulp plus ~1e-3 ulp of the
// exact value (sincos.hpp); the bound 0.51 leaves room for that and the oracle's error. It fails
// (0.52 to 0.83 ulp) when the x^7 coefficient is off by 2e-4 or the x^9 or x^8 term is dropped,
// and by thousands of ulp when the tiny branch starts at 2^-20 instead of 2^-27.
TEST(SmallAngleSincos, WithinHalfAnUlpOverTheRangeItServes) {
  Random rng(7);
  double worst_s = 0.0, worst_c = 0.0;
  for (int i = 0; i < 400000; ++i) {
    // Uniform over the range and, for every other sample, log-uniform down to 2^-40 (an angle of
    // 1e-12 rad per step), with either sign.
    const double u = rng.uniform(-1.0, 1.0);
    const double x = i % 2 == 0 ? u * kSmallAngle
                                : std::copysign(kSmallAngle * std::exp2(-35.0 * std::fabs(u)), u);
    double s, c;
    small_angle_sincos(x, s, c);
    const long double lx = x;
    worst_s = std::max(worst_s, ulps(s, std::sin(lx)));
    worst_c = std::max(worst_c, ulps(c, std::cos(lx)));
  }
  EXPECT_LE(worst_s, 0.51);
  EXPECT_LE(worst_c, 0.51);
  // The ends of the range, and the ends of the tiny branch (|x| < 2^-27: sin x = x, cos x = 1).
  for (const double x : {kSmallAngle, -kSmallAngle, 0x1.0p-27, 0x1.fffffffffffffp-28, 1e-3}) {
    double s, c;
    small_angle_sincos(x, s, c);
    EXPECT_LE(ulps(s, std::sin(static_cast<long double>(x))), 0.51) << x;
    EXPECT_LE(ulps(c, std::cos(static_cast<long double>(x))), 0.51) << x;
  }
}

TEST(SmallAngleSincos, ZerosSubnormalsAndLargeOrNonFiniteArguments) {
  double s, c;
  small_angle_sincos(0.0, s, c);
  EXPECT_EQ(s, 0.0);
  EXPECT_FALSE(std::signbit(s));
  EXPECT_EQ(c, 1.0);
  small_angle_sincos(-0.0, s, c);
  EXPECT_EQ(s, 0.0);
  EXPECT_TRUE(std::signbit(s));  // sin −0 = −0
  EXPECT_EQ(c, 1.0);
  const double sub = std::numeric_limits<double>::denorm_min() * 5;
  small_angle_sincos(sub, s, c);
  EXPECT_EQ(s, sub);
  EXPECT_EQ(c, 1.0);
  // Beyond the range: libm's values exactly.
  for (const double x : {std::nextafter(kSmallAngle, 1.0), -0.5, 3.0, 1e6}) {
    small_angle_sincos(x, s, c);
    EXPECT_EQ(s, std::sin(x)) << x;
    EXPECT_EQ(c, std::cos(x)) << x;
  }
  small_angle_sincos(std::numeric_limits<double>::quiet_NaN(), s, c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
  small_angle_sincos(std::numeric_limits<double>::infinity(), s, c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
}

}  // namespace
}  // namespace tridem
