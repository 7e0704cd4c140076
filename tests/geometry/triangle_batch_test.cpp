// The batched triangle kernel against the scalar reference closest_points(), at every level the
// CPU runs: the same intersecting decision for every pair and the same distance bit for bit
// (the kernel repeats the reference's operations in order; see triangle_batch_kernel.inc). The
// random pairs span 1e-6 .. 1e3 m; the adversarial ones are exactly touching, coplanar,
// parallel, degenerate and 1e-300-gap configurations.
#include "tridem/geometry/triangle_batch.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include "tridem/geometry/closest_points.hpp"
#include "tridem/math/random.hpp"

namespace tridem {
namespace {

constexpr KernelLevel kLevels[] = {KernelLevel::scalar, KernelLevel::avx2, KernelLevel::avx512};

struct Pairs {
  TriangleBatch a, b;
  void add(const Triangle& x, const Triangle& y) {
    a.push_back(x);
    b.push_back(y);
  }
  std::size_t size() const { return a.size(); }
};

std::string show(const Triangle& t) {
  char buf[512];
  std::snprintf(buf, sizeof buf, "{{%.17g,%.17g,%.17g},{%.17g,%.17g,%.17g},{%.17g,%.17g,%.17g}}",
                t.a.x, t.a.y, t.a.z, t.b.x, t.b.y, t.b.z, t.c.x, t.c.y, t.c.z);
  return buf;
}

struct Outcome {
  std::size_t resolved = 0, intersecting = 0;
};

// Every available level against closest_points on every pair: the decision equal, the distance
// equal bit for bit. Returns per-level counts of the last level run (for coverage checks).
Outcome expect_same_as_reference(const Pairs& p) {
  const std::size_t n = p.size();
  std::vector<ClosestPoints> ref(n);
  for (std::size_t i = 0; i < n; ++i) ref[i] = closest_points(p.a.triangle(i), p.b.triangle(i));
  Outcome out;
  for (const KernelLevel level : kLevels) {
    if (!kernel_level_available(level)) continue;
    std::vector<double> d(n, -1.0);
    std::vector<std::uint8_t> f(n, 0xff);
    triangle_distances(level, p.a, p.b, n, d.data(), f.data());
    int wrong = 0;
    out = {};
    for (std::size_t i = 0; i < n; ++i) {
      const bool hit = (f[i] & kPairIntersecting) != 0;
      out.resolved += (f[i] & kPairResolvedExactly) != 0;
      out.intersecting += hit;
      // Bitwise: both are correctly rounded results of the same operations. (A looser
      // 1e-12-relative check would hide a reordered expression.)
      const bool same =
          hit == ref[i].intersecting &&
          std::bit_cast<std::uint64_t>(d[i]) == std::bit_cast<std::uint64_t>(ref[i].distance) &&
          (f[i] & ~(kPairIntersecting | kPairResolvedExactly)) == 0;
      if (!same && wrong++ < 5)
        ADD_FAILURE() << kernel_level_name(level) << " pair " << i << ": kernel " << d[i]
                      << (hit ? " (intersecting)" : "") << " flags " << int{f[i]} << ", reference "
                      << ref[i].distance << (ref[i].intersecting ? " (intersecting)" : "")
                      << "\n  a " << show(p.a.triangle(i)) << "\n  b " << show(p.b.triangle(i));
    }
    EXPECT_EQ(wrong, 0) << kernel_level_name(level) << ": " << wrong << " of " << n << " differ";
    // With the closest points asked for: the same distances and flags, and for pairs that do not
    // intersect the reference's on_a and on_b bit for bit.
    std::vector<double> d2(n, -1.0), q(6 * n, -1.0);
    std::vector<std::uint8_t> f2(n, 0xff);
    triangle_distances(level, p.a, p.b, n, d2.data(), f2.data(), q.data());
    int wrong_points = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const auto bits = [](double x) { return std::bit_cast<std::uint64_t>(x); };
      bool same = bits(d2[i]) == bits(d[i]) && f2[i] == f[i];
      if (!ref[i].intersecting) {
        const double r[6] = {ref[i].on_a.x, ref[i].on_a.y, ref[i].on_a.z,
                             ref[i].on_b.x, ref[i].on_b.y, ref[i].on_b.z};
        for (int k = 0; k < 6; ++k) same &= bits(q[6 * i + k]) == bits(r[k]);
      }
      if (!same && wrong_points++ < 5)
        ADD_FAILURE() << kernel_level_name(level) << " pair " << i << ": points differ from the "
                      << "reference's\n  a " << show(p.a.triangle(i)) << "\n  b "
                      << show(p.b.triangle(i));
    }
    EXPECT_EQ(wrong_points, 0) << kernel_level_name(level) << ": " << wrong_points << " of " << n
                               << " differ with points";
  }
  return out;
}

Triangle random_triangle(Random& rng, const Vec3& centre, double size) {
  const auto corner = [&] { return centre + rng.unit_vector() * (size * rng.uniform(0.3, 1.0)); };
  const Vec3 p = corner(), q = corner(), r = corner();
  return {p, q, r};
}

TEST(TriangleBatch, LevelsAreWhatTheyClaim) {
  EXPECT_TRUE(kernel_level_available(KernelLevel::scalar));
  EXPECT_TRUE(kernel_level_available(best_kernel_level()));
  for (const KernelLevel l : kLevels) EXPECT_EQ(parse_kernel_level(kernel_level_name(l)), l);
  EXPECT_FALSE(parse_kernel_level("sse9").has_value());
#if defined(__x86_64__)
  // This machine's CPU decides what must be there: a level silently missing is a failure.
  EXPECT_EQ(kernel_level_available(KernelLevel::avx2),
            __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"));
  EXPECT_EQ(kernel_level_available(KernelLevel::avx512), __builtin_cpu_supports("avx512f") &&
                                                             __builtin_cpu_supports("avx512dq") &&
                                                             __builtin_cpu_supports("avx512vl"));
  const int expected_lanes[] = {2, 4, 8};
#endif
  Random rng(1);
  Pairs p;
  for (int i = 0; i < 37; ++i)
    p.add(random_triangle(rng, {0, 0, 0}, 1.0), random_triangle(rng, rng.unit_vector(), 1.0));
  std::vector<double> d(p.size());
  std::vector<std::uint8_t> f(p.size());
  const KernelLevel initial = active_kernel_level();
  // TRIDEM_KERNEL, when set to an available level, is the level in use from the start.
  if (const char* env = std::getenv("TRIDEM_KERNEL"))
    if (const auto l = parse_kernel_level(env); l && kernel_level_available(*l))
      EXPECT_EQ(initial, *l);
  for (const KernelLevel l : kLevels) {
    if (!kernel_level_available(l)) {
      EXPECT_FALSE(set_kernel_level(l));
      continue;
    }
    ASSERT_TRUE(set_kernel_level(l));
    EXPECT_EQ(active_kernel_level(), l);
    // The lane count comes from the code that ran (its vector width), not from the dispatcher.
    const int lanes = triangle_distances(p.a, p.b, p.size(), d.data(), f.data());
#if defined(__x86_64__)
    EXPECT_EQ(lanes, expected_lanes[static_cast<int>(l)]) << kernel_level_name(l);
#endif
    EXPECT_EQ(lanes, triangle_distances(l, p.a, p.b, p.size(), d.data(), f.data()));
  }
  ASSERT_TRUE(set_kernel_level(initial));
}

// Random pairs, near and far, at every scale and far from the origin.
TEST(TriangleBatch, RandomPairsMatchTheReferenceAtEveryScale) {
  Random rng(2);
  for (const double size : {1e-6, 1e-3, 1.0, 1e3}) {
    Pairs p;
    for (int i = 0; i < 100000; ++i) {
      const double offset = i % 4 == 0 ? 1e4 : 10.0;  // positions up to 1e4 sizes out
      const Vec3 c =
          Vec3{rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)} * (offset * size);
      const Triangle a = random_triangle(rng, c, size);
      const double sep = i % 2 ? rng.uniform(0.0, 2.0) : rng.uniform(0.0, 4.0);
      p.add(a, random_triangle(rng, c + rng.unit_vector() * (sep * size), size));
    }
    const Outcome o = expect_same_as_reference(p);
    std::printf("size %g: %zu pairs, intersecting %zu, resolved exactly %zu\n", size, p.size(),
                o.intersecting, o.resolved);
    SCOPED_TRACE(size);
    EXPECT_GT(o.intersecting, 2000u);        // both outcomes in quantity
    EXPECT_LT(o.resolved, p.size() / 1000);  // the vector path decides almost all
  }
}

// Random pairs moved to within round-off of touching: a translated along its closest direction
// to a relative gap of +-1e-17 .. 1e-9 of the distance, where the orientation signs fall inside
// the filters' error bounds and the reference's exact fallback decides.
TEST(TriangleBatch, NearlyTouchingPairsMatchTheReference) {
  Random rng(5);
  Pairs p;
  int moved = 0;
  for (int i = 0; i < 40000; ++i) {
    const double size = i % 3 == 0 ? 1e-6 : (i % 3 == 1 ? 1.0 : 1e3);
    const Vec3 c = Vec3{rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)} * (5 * size);
    Triangle a = random_triangle(rng, c, size);
    const Triangle b = random_triangle(rng, c + rng.unit_vector() * (2.5 * size), size);
    const ClosestPoints r = closest_points(a, b);
    if (r.intersecting) continue;
    const double g = (i % 2 ? 1.0 : -1.0) * std::pow(10.0, rng.uniform(-17.0, -9.0));
    const Vec3 shift = (r.on_b - r.on_a) * (1.0 + g);
    for (Vec3* v : {&a.a, &a.b, &a.c}) *v = *v + shift;
    p.add(a, b);
    ++moved;
  }
  const Outcome o = expect_same_as_reference(p);
  std::printf("nearly touching pairs: %zu, intersecting %zu, resolved exactly %zu\n", p.size(),
              o.intersecting, o.resolved);
  EXPECT_GT(o.resolved, static_cast<std::size_t>(moved) / 20);  // many within the bounds
  EXPECT_GT(o.intersecting, static_cast<std::size_t>(moved) / 10);
}

// Integer lattices (exact arithmetic in doubles): corners of one triangle exactly on the other,
// edges through its points, coplanar pairs, and pairs nudged one unit off.
TEST(TriangleBatch, ExactlyTouchingLatticePairs) {
  Random rng(3);
  const auto rand_int = [&](std::int64_t m) {
    return static_cast<double>(static_cast<std::int64_t>(rng.next_u64() % (2 * m + 1)) - m);
  };
  const auto rand_ivec = [&](std::int64_t m) {
    return Vec3{rand_int(m), rand_int(m), rand_int(m)};
  };
  Pairs p;
  for (int k = 0; k < 40000; ++k) {
    const std::int64_t m = std::int64_t{1} << (4 + k % 15);
    const Vec3 o = rand_ivec(m);
    const Vec3 u = rand_ivec(m / 4) * 4.0, v = rand_ivec(m / 4) * 4.0;
    Triangle b{o, o + u, o + v};
    Vec3 x = o + (u * rand_int(5) + v * rand_int(5)) / 4.0;  // in b's plane
    Triangle a;
    switch (k % 6) {
      case 0:  // a corner of a at x
        a = {x, x + rand_ivec(m), x + rand_ivec(m)};
        break;
      case 1: {  // an edge of a through x
        const Vec3 w = rand_ivec(m);
        a = {x + w, x - w, x + rand_ivec(m)};
        break;
      }
      case 2: {  // coplanar
        b.a.z = b.b.z = b.c.z = o.z;
        x.z = o.z;
        const Vec3 w = rand_ivec(m), y = rand_ivec(m);
        a = {x, {x.x + w.x, x.y + w.y, o.z}, {x.x + y.x, x.y + y.y, o.z}};
        break;
      }
      case 3:  // nudged by one unit
        a = {x + rand_ivec(1), x + rand_ivec(m), x + rand_ivec(m)};
        break;
      case 4:  // shared edge (b's edge from o to o + u), the third corner anywhere
        a = {o + u, o, o + rand_ivec(m)};
        break;
      default:  // shared vertex
        a = {o, o + rand_ivec(m), o + rand_ivec(m)};
    }
    p.add(a, b);
    p.add(b, a);
  }
  const Outcome o = expect_same_as_reference(p);
  std::printf("lattice pairs: %zu, intersecting %zu, resolved exactly %zu\n", p.size(),
              o.intersecting, o.resolved);
  EXPECT_GT(o.intersecting, 20000u);
  EXPECT_GT(o.resolved, 10000u);  // touching pairs must have gone to the exact path
}

// Hand-made adversarial pairs, each also swapped and with its corners rotated.
TEST(TriangleBatch, AdversarialPairs) {
  const double tiny = 1e-300;
  const Triangle floor{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  std::vector<std::pair<Triangle, Triangle>> cases = {
      // Parallel planes at gaps 1e-300 .. 1e-8, above and below, and exactly touching.
      {floor, {{0.1, 0.1, tiny}, {0.6, 0.1, tiny}, {0.1, 0.6, tiny}}},
      {floor, {{0.1, 0.1, -tiny}, {0.6, 0.1, -tiny}, {0.1, 0.6, -tiny}}},
      {floor, {{0.1, 0.1, 1e-200}, {0.6, 0.1, 1e-200}, {0.1, 0.6, 1e-200}}},
      {floor, {{0.1, 0.1, 1e-150}, {0.6, 0.1, 1e-150}, {0.1, 0.6, 1e-150}}},
      {floor, {{0.1, 0.1, 1e-16}, {0.6, 0.1, 1e-16}, {0.1, 0.6, 1e-16}}},
      {floor, {{0.1, 0.1, 1e-8}, {0.6, 0.1, 1e-8}, {0.1, 0.6, 1e-8}}},
      {floor, {{0.1, 0.1, 0}, {0.6, 0.1, 0}, {0.1, 0.6, 0}}},           // coplanar overlapping
      {floor, {{2, 2, 0}, {3, 2, 0}, {2, 3, 0}}},                       // coplanar apart
      {floor, {{1, 0, 0}, {2, 0, 0}, {1, 1, 0}}},                       // coplanar, shared corner
      {floor, {{1, 0, 0}, {0, 1, 0}, {1, 1, 0}}},                       // coplanar, shared edge
      {floor, {{0.5, 0.5, 0}, {1, 1, 0}, {2, 0.5, 0}}},                 // coplanar, corner on edge
      {floor, {{0.25, 0.25, 0}, {0.25, 0.25, 1}, {0.5, 0.25, 1}}},      // vertex on face
      {floor, {{0.25, 0.25, tiny}, {0.25, 0.25, 1}, {0.5, 0.25, 1}}},   // 1e-300 above the face
      {floor, {{0.25, 0.25, -tiny}, {0.25, 0.25, 1}, {0.5, 0.25, 1}}},  // 1e-300 through it
      {floor, {{0.5, -1, 0}, {0.5, 1, 0}, {0.5, 0, 1}}},  // edge on the face, crossing
      {floor, {{0.5, -1, 0}, {0.5, 1, 0}, {0.5, 0, -1}}},
      {floor, {{0.5, 0.5, 0}, {0.5, 0.5, 1}, {1, 1, 1}}},  // corner on the hypotenuse
      {floor, {{0.5, 0.5, tiny}, {0.5, 0.5, 1}, {1, 1, 1}}},
      {floor, {{1, 1, 0}, {0, 0, 1}, {1, 1, 1}}},                         // edge on edge (crossing)
      {floor, {{0.25, 0.25, -0.5}, {0.25, 0.25, 0.5}, {0.3, 0.3, 0.5}}},  // piercing
      {floor, {{-1, 0.5, 0.5}, {2, 0.5, 0.5}, {0.5, 0.5, -1}}},  // piercing through an edge
      {floor, {{0, 0, 0}, {-1, 0, 0}, {0, -1, 0}}},              // shared vertex, coplanar
      {floor, {{0, 0, 0}, {-1, 0, 1}, {0, -1, 1}}},              // shared vertex, above
      {floor, {{1, 0, 0}, {0, 1, 0}, {1, 1, 1}}},                // shared edge, hinged
      // Degenerate: needles, points, and both.
      {floor, {{0.2, 0.2, 0}, {0.2, 0.2, 0}, {0.2, 0.2, 0}}},           // point on the face
      {floor, {{0.2, 0.2, tiny}, {0.2, 0.2, tiny}, {0.2, 0.2, tiny}}},  // point 1e-300 above
      {floor, {{0.2, 0.2, 1}, {0.2, 0.2, 1}, {0.2, 0.2, 1}}},           // point above
      {floor, {{0.2, 0.2, -1}, {0.2, 0.2, 1}, {0.2, 0.2, 0.5}}},        // needle through the face
      {floor, {{0.2, 0.2, 1e-9}, {0.2, 0.2, 1}, {0.2, 0.2, 0.5}}},      // needle above
      {floor, {{-1, 0, 1}, {1, 0, 1}, {0, 0, 1}}},                      // needle parallel
      {floor, {{-1, -1, 0}, {1, 1, 0}, {0, 0, 0}}},                     // coplanar needle through
      {{{0, 0, 0}, {1, 1, 1}, {0.5, 0.5, 0.5}}, {{1, 0, 0}, {0, 1, 1}, {0.5, 0.5, 0.5}}},
      {{{0, 0, 0}, {1, 1, 1}, {0.5, 0.5, 0.5}}, {{1, 0, 0}, {0, 1, 0}, {0.5, 0.5, 0}}},
      {{{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}, {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}},
      {{{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}, {{tiny, 0, 0}, {tiny, 0, 0}, {tiny, 0, 0}}},
      {{{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}, {{1, 2, 3}, {1, 2, 3}, {1, 2, 3}}},
      // Slivers and large offsets.
      {floor, {{0.3, 0.3, 1e-12}, {0.7, 0.3, 1e-12}, {0.5, 0.3 + 1e-13, 1e-12}}},
      {{{1e3, 1e3, 1e3}, {1e3 + 1e-6, 1e3, 1e3}, {1e3, 1e3 + 1e-6, 1e3}},
       {{1e3, 1e3, 1e3 + 1e-12}, {1e3 + 1e-6, 1e3, 1e3 + 1e-12}, {1e3, 1e3 + 1e-6, 1e3 + 2e-12}}},
      {{{1e-6, 0, 0}, {2e-6, 0, 0}, {1e-6, 1e-6, 0}},
       {{1.5e-6, 0.25e-6, -1e-6}, {1.5e-6, 0.25e-6, 1e-6}, {1.6e-6, 0.3e-6, 0}}},
  };
  // Scaled copies: 1e-6 .. 1e3 m (powers of two keep exactly touching pairs touching).
  const std::size_t base = cases.size();
  for (const double s : {0x1p-20, 0x1p-10, 0x1p10}) {
    for (std::size_t i = 0; i < base; ++i) {
      auto [a, b] = cases[i];
      for (Triangle* t : {&a, &b}) t->a = t->a * s, t->b = t->b * s, t->c = t->c * s;
      cases.emplace_back(a, b);
    }
  }
  Pairs p;
  for (const auto& [a, b] : cases) {
    const Triangle ra[3] = {a, {a.b, a.c, a.a}, {a.c, a.a, a.b}};
    for (const Triangle& x : ra) {
      p.add(x, b);
      p.add(b, x);
    }
  }
  const Outcome o = expect_same_as_reference(p);
  EXPECT_GT(o.resolved, 0u);
  EXPECT_GT(o.intersecting, 0u);
}

// Lengths that are not multiples of a vector's width, and n = 0.
TEST(TriangleBatch, EveryLengthAndTail) {
  Random rng(4);
  Pairs p;
  for (int i = 0; i < 19; ++i)
    p.add(random_triangle(rng, {0, 0, 0}, 1.0), random_triangle(rng, rng.unit_vector(), 1.0));
  for (const KernelLevel l : kLevels) {
    if (!kernel_level_available(l)) continue;
    for (std::size_t n = 0; n <= p.size(); ++n) {
      std::vector<double> d(n + 1, -7.0);
      std::vector<std::uint8_t> f(n + 1, 0x55);
      triangle_distances(l, p.a, p.b, n, d.data(), f.data());
      EXPECT_EQ(d[n], -7.0) << "wrote past n";
      EXPECT_EQ(f[n], 0x55) << "wrote past n";
      for (std::size_t i = 0; i < n; ++i)
        EXPECT_EQ(d[i], closest_points(p.a.triangle(i), p.b.triangle(i)).distance);
    }
  }
}

}  // namespace
}  // namespace tridem
