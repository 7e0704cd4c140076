// BroadPhase against a brute-force O(N^2) oracle (STYLE §11), the Verlet guarantee, the
// rebuild trigger, the order and determinism (SPEC §5), and allocation after warm-up.
#include "tridem/collision/broad_phase.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <numbers>
#include <numeric>
#include <vector>

#include "tridem/math/random.hpp"

// Counting global allocator: lets the tests check "no allocation after warm-up" and that a huge
// sparse domain costs O(N) memory, not a dense grid over its extent.
namespace {
std::atomic<std::size_t> g_allocations{0};
std::atomic<std::size_t> g_allocated_bytes{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  g_allocated_bytes.fetch_add(size, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace tridem {
namespace {

using Pair = BroadPhase::Pair;

constexpr double kSkin = 0.002;
constexpr double kRange = 0.001;

struct Scene {
  std::vector<Vec3> centres;
  std::vector<double> radii;
};

// Every pair i < j with |c_i - c_j| < r_i + r_j + extra, in the same arithmetic as the
// broad phase (d^2 < reach^2), so that the comparison is exact.
std::vector<Pair> brute_force(const Scene& s, double extra) {
  std::vector<Pair> out;
  const std::size_t n = s.centres.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double ri = s.radii[i];
    if (!is_finite(s.centres[i]) || !std::isfinite(ri) || ri < 0) continue;
    for (std::size_t j = i + 1; j < n; ++j) {
      const double rj = s.radii[j];
      if (!is_finite(s.centres[j]) || !std::isfinite(rj) || rj < 0) continue;
      const double reach = ri + rj + extra;
      if (norm2(s.centres[i] - s.centres[j]) < reach * reach) {
        out.emplace_back(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j));
      }
    }
  }
  return out;
}

Vec3 uniform_in_cube(Random& rng, double lo, double hi) {
  return {rng.uniform(lo, hi), rng.uniform(lo, hi), rng.uniform(lo, hi)};
}

// N particles with radii from `radius(rng)` in a cube sized for a solid fraction near `phi`.
template <class RadiusFn>
Scene random_scene(std::uint64_t seed, int n, double phi, RadiusFn radius) {
  Random rng(seed);
  Scene s;
  double volume = 0;
  for (int i = 0; i < n; ++i) {
    s.radii.push_back(radius(rng));
    volume += 4.0 / 3.0 * std::numbers::pi * std::pow(s.radii.back(), 3);
  }
  const double side = std::cbrt(volume / phi);
  for (int i = 0; i < n; ++i) s.centres.push_back(uniform_in_cube(rng, -0.3 * side, 0.7 * side));
  return s;
}

Scene uniform_scene(std::uint64_t seed, int n = 2000) {
  return random_scene(seed, n, 0.3, [](Random&) { return 0.005; });
}
// Radii log-uniform over a factor `spread`.
Scene spread_scene(std::uint64_t seed, double spread, int n = 2000) {
  return random_scene(seed, n, 0.3,
                      [spread](Random& rng) { return 0.001 * std::pow(spread, rng.uniform()); });
}
// Mostly small particles and a few large ones: the large ones overlap many small ones.
Scene bimodal_scene(std::uint64_t seed, double spread, int n = 2000) {
  return random_scene(seed, n, 0.3, [spread](Random& rng) {
    return rng.uniform() < 0.03 ? 0.001 * spread * rng.uniform(0.8, 1.0)
                                : 0.001 * rng.uniform(0.8, 1.0);
  });
}

void expect_strictly_sorted(const std::vector<Pair>& pairs) {
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    ASSERT_LT(pairs[k].first, pairs[k].second) << k;
    if (k > 0) {
      ASSERT_LT(pairs[k - 1], pairs[k]) << k;
    }
  }
}

// Rebuild and compare with the oracle at the same positions (reach r_i + r_j + range + skin).
void expect_matches_brute_force(const Scene& s, double range = kRange, double skin = kSkin) {
  BroadPhase bp(skin, range);
  EXPECT_TRUE(bp.update(s.centres, s.radii));
  const std::vector<Pair> want = brute_force(s, range + skin);
  ASSERT_EQ(bp.pairs().size(), want.size());
  EXPECT_EQ(bp.pairs(), want);
  EXPECT_EQ(bp.pair_count(), want.size());
  expect_strictly_sorted(bp.pairs());
  // Linear work: the distance tests are a small multiple of particles plus pairs, never N^2.
  EXPECT_LE(bp.distance_test_count(), 40 * (s.centres.size() + want.size()));
}

TEST(BroadPhase, EmptyAndSingle) {
  BroadPhase bp(kSkin, kRange);
  EXPECT_TRUE(bp.update({}, {}));
  EXPECT_TRUE(bp.pairs().empty());
  EXPECT_FALSE(bp.update({}, {}));
  const std::vector<Vec3> c{{1, 2, 3}};
  const std::vector<double> r{0.1};
  EXPECT_TRUE(bp.update(c, r));  // the count changed
  EXPECT_TRUE(bp.pairs().empty());
  EXPECT_EQ(bp.level_count(), 1);
}

TEST(BroadPhase, TwoParticlesAtTheThreshold) {
  // Reach 0.5 + 0.25 + 0.125 + 0.125 = 1 exactly (binary fractions): strict inequality.
  BroadPhase bp(0.125, 0.125);
  const std::vector<double> r{0.5, 0.25};
  EXPECT_TRUE(bp.update(std::vector<Vec3>{{0, 0, 0}, {1, 0, 0}}, r));
  EXPECT_TRUE(bp.pairs().empty());
  bp.rebuild(std::vector<Vec3>{{0, 0, 0}, {0.9999999, 0, 0}}, r);
  EXPECT_EQ(bp.pairs(), (std::vector<Pair>{{0, 1}}));
  bp.rebuild(std::vector<Vec3>{{-3, -3, -3}, {-3, -3, -2}}, r);  // negative cells
  EXPECT_TRUE(bp.pairs().empty());
}

TEST(BroadPhase, UniformRadiusMatchesBruteForce) {
  for (std::uint64_t seed : {1, 2, 3}) expect_matches_brute_force(uniform_scene(seed));
}

TEST(BroadPhase, SizeSpreadOneToTenMatchesBruteForce) {
  expect_matches_brute_force(spread_scene(4, 10));
  expect_matches_brute_force(bimodal_scene(5, 10));
}

TEST(BroadPhase, SizeSpreadOneToHundredMatchesBruteForce) {
  expect_matches_brute_force(spread_scene(6, 100));
  expect_matches_brute_force(bimodal_scene(7, 100));
  BroadPhase bp(kSkin, kRange);
  bp.update(spread_scene(6, 100).centres, spread_scene(6, 100).radii);
  EXPECT_GE(bp.level_count(), 4);  // the spread really uses several levels
}

TEST(BroadPhase, ExtremeSpreadMatchesBruteForce) {
  // 1 : 1000 (a few boulders among grains), plus zero radii (points), with and without a
  // contact range.
  Scene s = random_scene(8, 1500, 0.2, [](Random& rng) {
    const double u = rng.uniform();
    return u < 0.05 ? 0.0 : (u < 0.99 ? 0.001 : rng.uniform(0.5, 1.0));
  });
  expect_matches_brute_force(s);
  expect_matches_brute_force(s, 0.0, 1e-4);
}

TEST(BroadPhase, ClusteredMatchesBruteForce) {
  Random rng(9);
  Scene s;
  for (int c = 0; c < 10; ++c) {
    const Vec3 centre = uniform_in_cube(rng, -1.0, 1.0);
    for (int k = 0; k < 200; ++k) {
      // Sum of uniforms: a rough Gaussian blob, dense at its core.
      Vec3 d{};
      for (int m = 0; m < 3; ++m) d += uniform_in_cube(rng, -0.01, 0.01);
      s.centres.push_back(centre + d);
      s.radii.push_back(rng.uniform(0.001, 0.004));
    }
  }
  expect_matches_brute_force(s);
}

TEST(BroadPhase, AllParticlesInOneCell) {
  Random rng(10);
  Scene s;
  for (int i = 0; i < 400; ++i) {
    s.centres.push_back(uniform_in_cube(rng, 0.5, 0.501));
    s.radii.push_back(0.01);
  }
  BroadPhase bp(kSkin, kRange);
  bp.update(s.centres, s.radii);
  EXPECT_EQ(bp.pairs(), brute_force(s, kRange + kSkin));
  EXPECT_EQ(bp.pair_count(), 400u * 399u / 2u);
}

TEST(BroadPhase, HugeSparseDomainWithNegativeCoordinates) {
  // Particles spread over [-1e6, 1e6]^3 m, half of them with a close partner: a dense grid of
  // 1e-2 m cells would need 1e24 cells. The hashed grid's memory is O(N).
  Random rng(11);
  Scene s;
  for (int i = 0; i < 1000; ++i) {
    const Vec3 c = uniform_in_cube(rng, -1e6, 1e6);
    s.centres.push_back(c);
    s.radii.push_back(0.004);
    s.centres.push_back(c + 0.009 * rng.unit_vector());
    s.radii.push_back(0.004);
  }
  BroadPhase bp(kSkin, kRange);
  const std::size_t bytes_before = g_allocated_bytes.load();
  bp.update(s.centres, s.radii);
  const std::size_t bytes = g_allocated_bytes.load() - bytes_before;
  const std::vector<Pair> want = brute_force(s, kRange + kSkin);
  EXPECT_EQ(bp.pairs(), want);
  EXPECT_GT(want.size(), 900u);
  EXPECT_LT(bytes, 1000 * s.centres.size());  // a few hundred bytes per particle at most
}

TEST(BroadPhase, FarOutAndNonFiniteParticles) {
  Scene s = uniform_scene(12, 300);
  // Beyond the clamped cell range (|x / cell| > 2^52), and NaN / infinite / negative input.
  s.centres.push_back({1e300, -1e300, 1e300});
  s.radii.push_back(0.005);
  s.centres.push_back({1e300, -1e300, 1e300});
  s.radii.push_back(0.005);
  s.centres.push_back({std::numeric_limits<double>::quiet_NaN(), 0, 0});
  s.radii.push_back(0.005);
  s.centres.push_back(s.centres[0]);
  s.radii.push_back(std::numeric_limits<double>::infinity());
  s.centres.push_back(s.centres[0]);
  s.radii.push_back(-1.0);
  BroadPhase bp(kSkin, kRange);
  bp.update(s.centres, s.radii);
  EXPECT_EQ(bp.pairs(), brute_force(s, kRange + kSkin));
  EXPECT_EQ(bp.skipped_count(), 3u);
  EXPECT_TRUE(std::binary_search(bp.pairs().begin(), bp.pairs().end(), Pair{300, 301}));
  // A NaN particle that stays NaN does not force a rebuild on every step.
  EXPECT_FALSE(bp.update(s.centres, s.radii));
}

TEST(BroadPhase, VerletGuaranteeBetweenRebuilds) {
  // Displacements below skin/2 do not rebuild, and the stored list still holds every pair
  // within r_i + r_j + range at the moved positions.
  for (std::uint64_t seed : {13, 14}) {
    const Scene ref = seed == 13 ? uniform_scene(seed) : bimodal_scene(seed, 20);
    BroadPhase bp(kSkin, kRange);
    ASSERT_TRUE(bp.update(ref.centres, ref.radii));
    const std::vector<Pair> list = bp.pairs();
    Random rng(seed);
    Vec3 mean{0, 0, 0};
    for (const Vec3& c : ref.centres) mean += c / static_cast<double>(ref.centres.size());
    for (int round = 0; round < 20; ++round) {
      Scene moved = ref;
      for (Vec3& c : moved.centres) {
        c += (0.4999 * kSkin * std::cbrt(rng.uniform())) * rng.unit_vector();
      }
      // Odd rounds squeeze the whole scene towards its middle by the full allowance, so that
      // pairs along the flow close in by nearly the whole skin.
      if (round % 2 == 1) {
        for (std::size_t i = 0; i < moved.centres.size(); ++i) {
          moved.centres[i] = ref.centres[i] + 0.4999 * kSkin * normalized(mean - ref.centres[i]);
        }
      }
      ASSERT_FALSE(bp.update(moved.centres, moved.radii)) << round;
      ASSERT_EQ(bp.pairs(), list);
      const std::vector<Pair> close = brute_force(moved, kRange);
      for (const Pair& p : close) {
        ASSERT_TRUE(std::binary_search(list.begin(), list.end(), p))
            << "missing " << p.first << "," << p.second << " round " << round;
      }
    }
  }
}

TEST(BroadPhase, VerletGuaranteeOverARandomWalk) {
  // Many small steps: update() rebuilds when needed, and after every step the list covers the
  // pairs within range.
  Scene s = spread_scene(15, 10, 1000);
  BroadPhase bp(kSkin, kRange);
  Random rng(15);
  std::vector<Vec3> velocity(s.centres.size());
  for (Vec3& v : velocity) v = (0.2 * kSkin) * rng.unit_vector();
  for (int step = 0; step < 60; ++step) {
    bp.update(s.centres, s.radii);
    for (const Pair& p : brute_force(s, kRange)) {
      ASSERT_TRUE(std::binary_search(bp.pairs().begin(), bp.pairs().end(), p)) << step;
    }
    for (std::size_t i = 0; i < s.centres.size(); ++i) s.centres[i] += velocity[i];
  }
  EXPECT_EQ(bp.update_count(), 60u);
  EXPECT_GT(bp.rebuild_count(), 5u);
  EXPECT_LT(bp.rebuild_count(), 40u);  // at most one rebuild per 2.5 steps at 0.2 skin a step
}

TEST(BroadPhase, RebuildTriggers) {
  Scene s = uniform_scene(16, 500);
  BroadPhase bp(kSkin, kRange);
  EXPECT_TRUE(bp.update(s.centres, s.radii));  // first call
  EXPECT_FALSE(bp.update(s.centres, s.radii));
  EXPECT_EQ(bp.rebuild_count(), 1u);
  Scene moved = s;
  moved.centres[123].x += 0.49 * kSkin;
  EXPECT_FALSE(bp.update(moved.centres, moved.radii));
  moved.centres[123].x = s.centres[123].x + 0.51 * kSkin;  // one particle past skin/2
  EXPECT_TRUE(bp.update(moved.centres, moved.radii));
  EXPECT_EQ(bp.reference_centres()[123].x, moved.centres[123].x);
  EXPECT_EQ(bp.pairs(), brute_force(moved, kRange + kSkin));
  // Displacements are measured from the last rebuild, not from the previous step.
  Scene drift = moved;
  drift.centres[7].y += 0.3 * kSkin;
  EXPECT_FALSE(bp.update(drift.centres, drift.radii));
  drift.centres[7].y += 0.3 * kSkin;
  EXPECT_TRUE(bp.update(drift.centres, drift.radii));
  // A changed radius, a changed count, a changed range, invalidate().
  drift.radii[3] *= 1.0000001;
  EXPECT_TRUE(bp.update(drift.centres, drift.radii));
  drift.centres.push_back({0, 0, 0});
  drift.radii.push_back(0.005);
  EXPECT_TRUE(bp.update(drift.centres, drift.radii));
  EXPECT_FALSE(bp.update(drift.centres, drift.radii));
  bp.set_range(kRange);  // unchanged: no rebuild
  EXPECT_FALSE(bp.update(drift.centres, drift.radii));
  bp.set_range(2 * kRange);
  EXPECT_TRUE(bp.update(drift.centres, drift.radii));
  EXPECT_EQ(bp.pairs(), brute_force(drift, 2 * kRange + kSkin));
  bp.invalidate();
  EXPECT_TRUE(bp.update(drift.centres, drift.radii));
  EXPECT_EQ(bp.rebuild_count(), 7u);
  EXPECT_EQ(bp.update_count(), 12u);
}

// holds() one particle at a time, as the world checks them while it gathers the centres, and
// update(..., all_held) then give update()'s answers and lists: through every trigger of
// RebuildTriggers, with a NaN and a far-out particle left out of the list.
TEST(BroadPhase, HoldsOneAtATimeAgreesWithUpdate) {
  Scene s = uniform_scene(16, 500);
  s.centres.push_back({std::numeric_limits<double>::quiet_NaN(), 0, 0});
  s.radii.push_back(0.005);
  s.centres.push_back({1e300, -1e300, 1e300});
  s.radii.push_back(0.005);
  BroadPhase whole(kSkin, kRange), each(kSkin, kRange);
  int rebuilds = 0;
  auto both = [&](const Scene& x) {
    bool all_held = each.holds_count(x.centres.size());
    for (std::size_t i = 0; all_held && i < x.centres.size(); ++i)
      all_held = each.holds(i, x.centres[i], x.radii[i]);
    const bool a = whole.update(x.centres, x.radii);
    const bool b = each.update(x.centres, x.radii, all_held);
    EXPECT_EQ(a, b);
    EXPECT_EQ(whole.pairs(), each.pairs());
    EXPECT_EQ(whole.update_count(), each.update_count());
    rebuilds += a;
    return a;
  };
  EXPECT_TRUE(both(s));   // first call
  EXPECT_FALSE(both(s));  // the NaN particle stays left out
  Scene moved = s;
  moved.centres[123].x += 0.49 * kSkin;
  EXPECT_FALSE(both(moved));
  moved.centres[123].x = s.centres[123].x + 0.51 * kSkin;
  EXPECT_TRUE(both(moved));
  moved.centres[7].z -= 0.3 * kSkin;
  EXPECT_FALSE(both(moved));
  moved.centres[7].z -= 0.3 * kSkin;  // 0.6 skin from its reference, 0.3 from last step
  EXPECT_TRUE(both(moved));
  moved.radii[3] *= 1.0000001;
  EXPECT_TRUE(both(moved));
  moved.centres[500].x = 0.0;  // the NaN one comes back
  EXPECT_TRUE(both(moved));
  moved.centres.push_back({0, 0, 0});
  moved.radii.push_back(0.005);
  EXPECT_TRUE(both(moved));
  whole.set_range(2 * kRange);
  each.set_range(2 * kRange);
  EXPECT_TRUE(both(moved));
  whole.invalidate();
  each.invalidate();
  EXPECT_TRUE(both(moved));
  EXPECT_FALSE(both(moved));
  EXPECT_EQ(rebuilds, 8);
}

TEST(BroadPhase, DeterministicAndIndependentOfInsertionOrder) {
  const Scene s = bimodal_scene(17, 30);
  BroadPhase a(kSkin, kRange), b(kSkin, kRange);
  a.update(s.centres, s.radii);
  b.update(s.centres, s.radii);
  EXPECT_EQ(a.pairs(), b.pairs());
  a.rebuild(s.centres, s.radii);
  EXPECT_EQ(a.pairs(), b.pairs());

  // Permuted input: the same pairs after mapping the ids back.
  Random rng(17);
  const std::size_t n = s.centres.size();
  std::vector<std::uint32_t> perm(n);  // perm[k]: original id of the particle in slot k
  std::iota(perm.begin(), perm.end(), 0u);
  for (std::size_t k = n - 1; k > 0; --k) std::swap(perm[k], perm[rng.next_u64() % (k + 1)]);
  Scene p;
  for (std::uint32_t id : perm) {
    p.centres.push_back(s.centres[id]);
    p.radii.push_back(s.radii[id]);
  }
  BroadPhase c(kSkin, kRange);
  c.update(p.centres, p.radii);
  expect_strictly_sorted(c.pairs());
  std::vector<Pair> mapped;
  for (const Pair& q : c.pairs()) {
    mapped.emplace_back(std::min(perm[q.first], perm[q.second]),
                        std::max(perm[q.first], perm[q.second]));
  }
  std::sort(mapped.begin(), mapped.end());
  EXPECT_EQ(mapped, a.pairs());
}

TEST(BroadPhase, ResumeFromReferencePositions) {
  // A checkpoint stores the reference positions; rebuilding from them gives the same list and
  // the same rebuild decisions afterwards (SPEC §5).
  Scene s = uniform_scene(18, 800);
  BroadPhase live(kSkin, kRange);
  live.update(s.centres, s.radii);
  for (Vec3& c : s.centres) c.x += 0.3 * kSkin;
  EXPECT_FALSE(live.update(s.centres, s.radii));
  const std::vector<Vec3> saved_c(live.reference_centres().begin(), live.reference_centres().end());
  const std::vector<double> saved_r(live.reference_radii().begin(), live.reference_radii().end());

  BroadPhase resumed(kSkin, kRange);
  resumed.rebuild(saved_c, saved_r);
  EXPECT_EQ(resumed.pairs(), live.pairs());
  EXPECT_FALSE(resumed.update(s.centres, s.radii));
  for (Vec3& c : s.centres) c.x += 0.3 * kSkin;
  EXPECT_TRUE(live.update(s.centres, s.radii));
  EXPECT_TRUE(resumed.update(s.centres, s.radii));
  EXPECT_EQ(resumed.pairs(), live.pairs());
  // Rebuilding from its own references is allowed and changes nothing.
  const std::vector<Pair> before = live.pairs();
  live.rebuild(live.reference_centres(), live.reference_radii());
  EXPECT_EQ(live.pairs(), before);
}

TEST(BroadPhase, NoAllocationAfterWarmUp) {
  Scene s = spread_scene(19, 10, 3000);
  BroadPhase bp(kSkin, kRange);
  bp.update(s.centres, s.radii);
  // Same pairs, other cells: a uniform shift by 7.3 cells' worth.
  Scene shifted = s;
  for (Vec3& c : shifted.centres) c += Vec3{0.0731, -0.0417, 0.0213};
  const std::size_t before = g_allocations.load();
  EXPECT_TRUE(bp.update(shifted.centres, shifted.radii));
  EXPECT_FALSE(bp.update(shifted.centres, shifted.radii));
  bp.rebuild(s.centres, s.radii);
  EXPECT_EQ(g_allocations.load() - before, 0u);
  EXPECT_EQ(bp.pairs(), brute_force(s, kRange + kSkin));
}

// From 512 particles the check and the search run in threads: the list, its distance tests and
// its skipped particles are those of one thread, and the oracle's, for 2-4 threads (3 and 4 on
// this 2-core machine: more threads than cores, unequal shares).
TEST(BroadPhase, ThreadsGiveTheListOfOneThread) {
  Scene far = uniform_scene(21, 1200);
  far.centres[1000] = {std::numeric_limits<double>::quiet_NaN(), 0, 0};
  far.radii[1100] = -1.0;
  const Scene scenes[] = {uniform_scene(20), bimodal_scene(22, 30), spread_scene(23, 100, 3000),
                          far};
  for (const Scene& s : scenes) {
    BroadPhase one(kSkin, kRange);
    one.update(s.centres, s.radii);
    ASSERT_EQ(one.pairs(), brute_force(s, kRange + kSkin));
    for (const int threads : {2, 3, 4}) {
      BroadPhase bp(kSkin, kRange);
      bp.set_threads(threads);
      EXPECT_EQ(bp.threads(), threads);
      EXPECT_TRUE(bp.update(s.centres, s.radii));
      EXPECT_EQ(bp.pairs(), one.pairs()) << threads;
      EXPECT_EQ(bp.distance_test_count(), one.distance_test_count()) << threads;
      EXPECT_EQ(bp.skipped_count(), one.skipped_count()) << threads;
      // Fewer threads than the last rebuild's: the unused lists add nothing.
      bp.set_threads(threads - 1);
      bp.rebuild(s.centres, s.radii);
      EXPECT_EQ(bp.pairs(), one.pairs()) << threads;
    }
  }
}

// The threaded check sees a move past skin/2 in every thread's share: the first particle, the
// last, and one in the middle; a NaN too. Below skin/2 it does not rebuild.
TEST(BroadPhase, ThreadedCheckSeesAMoveInAnyShare) {
  const Scene s = uniform_scene(24, 2000);
  for (const std::size_t i : {std::size_t{0}, std::size_t{999}, std::size_t{1999}}) {
    BroadPhase bp(kSkin, kRange);
    bp.set_threads(2);
    ASSERT_TRUE(bp.update(s.centres, s.radii));
    Scene moved = s;
    moved.centres[i].z += 0.49 * kSkin;
    EXPECT_FALSE(bp.update(moved.centres, moved.radii)) << i;
    moved.centres[i].z = s.centres[i].z + 0.51 * kSkin;
    EXPECT_TRUE(bp.update(moved.centres, moved.radii)) << i;
    EXPECT_EQ(bp.pairs(), brute_force(moved, kRange + kSkin)) << i;
    moved.radii[i] *= 1.0000001;
    EXPECT_TRUE(bp.update(moved.centres, moved.radii)) << i;
    EXPECT_FALSE(bp.update(moved.centres, moved.radii)) << i;
    moved.centres[i].x = std::numeric_limits<double>::quiet_NaN();
    EXPECT_TRUE(bp.update(moved.centres, moved.radii)) << i;
    EXPECT_EQ(bp.skipped_count(), 1u) << i;
    EXPECT_FALSE(bp.update(moved.centres, moved.radii)) << i;  // still NaN: left out, no rebuild
  }
}

TEST(BroadPhase, NoAllocationAfterWarmUpInThreads) {
  Scene s = spread_scene(25, 10, 3000);
  BroadPhase bp(kSkin, kRange);
  bp.set_threads(2);
  bp.update(s.centres, s.radii);
  Scene shifted = s;
  for (Vec3& c : shifted.centres) c += Vec3{0.0731, -0.0417, 0.0213};
  bp.update(shifted.centres, shifted.radii);  // warms the threads' lists in both positions
  bp.rebuild(s.centres, s.radii);
  const std::size_t before = g_allocations.load();
  EXPECT_TRUE(bp.update(shifted.centres, shifted.radii));
  bp.rebuild(s.centres, s.radii);
  EXPECT_EQ(g_allocations.load() - before, 0u);
  EXPECT_EQ(bp.pairs(), brute_force(s, kRange + kSkin));
}

TEST(BroadPhase, CreateChecksParameters) {
  EXPECT_TRUE(BroadPhase::create(0.001, 0.0).has_value());
  EXPECT_FALSE(BroadPhase::create(0.0, 0.001).has_value());
  EXPECT_FALSE(BroadPhase::create(-1.0).has_value());
  EXPECT_FALSE(BroadPhase::create(std::numeric_limits<double>::quiet_NaN()).has_value());
  EXPECT_FALSE(BroadPhase::create(0.001, -0.1).has_value());
  EXPECT_FALSE(BroadPhase::create(0.001, std::numeric_limits<double>::infinity()).has_value());
  const auto r = BroadPhase::create(0.0, 0.001);
  EXPECT_NE(r.error().message.find("skin"), std::string::npos);
}

}  // namespace
}  // namespace tridem
