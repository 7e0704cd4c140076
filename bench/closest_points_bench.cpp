// Throughput of the exact closest-point kernels, one core: triangle pairs (or points) per second.
// Random unit-size triangles (corners 0.3 .. 1 from the centre) with centre separations drawn
// uniformly from a range: "mixed" [0, 4], "near" [0, 2], "far" [2, 4]; the fraction that
// intersects is reported as a counter (about 4 %, 9 % and 0 %). The pairs are built before the
// timed loop, which cycles through 1024 of them (150 kB, cache-resident like a narrow-phase
// batch).
#include <benchmark/benchmark.h>

#include <cstddef>
#include <cstdint>
#include <vector>

#include "tridem/geometry/closest_points.hpp"
#include "tridem/math/random.hpp"

namespace tridem {
namespace {

constexpr std::size_t kPairs = 1024;

struct Pair {
  Triangle a, b;
};

Triangle unit_triangle(Random& rng, const Vec3& centre) {
  const auto corner = [&] { return centre + rng.unit_vector() * rng.uniform(0.3, 1.0); };
  const Vec3 p = corner(), q = corner(), r = corner();
  return {p, q, r};
}

std::vector<Pair> make_pairs(double min_sep, double max_sep) {
  Random rng(12345);
  std::vector<Pair> pairs(kPairs);
  for (Pair& p : pairs) {
    const Vec3 c{rng.uniform(-10.0, 10.0), rng.uniform(-10.0, 10.0), rng.uniform(-10.0, 10.0)};
    p.a = unit_triangle(rng, c);
    p.b = unit_triangle(rng, c + rng.unit_vector() * rng.uniform(min_sep, max_sep));
  }
  return pairs;
}

// Range selected by the benchmark argument: 0 mixed, 1 near, 2 far.
std::vector<Pair> pairs_for(const benchmark::State& state) {
  switch (state.range(0)) {
    case 1:
      return make_pairs(0.0, 2.0);
    case 2:
      return make_pairs(2.0, 4.0);
    default:
      return make_pairs(0.0, 4.0);
  }
}

void label(benchmark::State& state, const std::vector<Pair>& pairs) {
  static const char* const kNames[] = {"mixed", "near", "far"};
  state.SetLabel(kNames[state.range(0)]);
  int hits = 0;
  for (const Pair& p : pairs) hits += closest_points(p.a, p.b).intersecting;
  state.counters["intersecting"] = static_cast<double>(hits) / static_cast<double>(pairs.size());
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(pairs.size()));
}

void BM_closest_points(benchmark::State& state) {
  const std::vector<Pair> pairs = pairs_for(state);
  for (auto _ : state)
    for (const Pair& p : pairs) {
      const ClosestPoints c = closest_points(p.a, p.b);
      benchmark::DoNotOptimize(c);
    }
  label(state, pairs);
}
BENCHMARK(BM_closest_points)->Arg(0)->Arg(1)->Arg(2);

void BM_signed_closest_points(benchmark::State& state) {
  const std::vector<Pair> pairs = pairs_for(state);
  for (auto _ : state)
    for (const Pair& p : pairs) {
      const SignedClosestPoints c = signed_closest_points(p.a, p.b);
      benchmark::DoNotOptimize(c);
    }
  label(state, pairs);
}
BENCHMARK(BM_signed_closest_points)->Arg(0)->Arg(1)->Arg(2);

// Point-triangle: the corners of b against triangle a.
void BM_closest_point_on_triangle(benchmark::State& state) {
  const std::vector<Pair> pairs = make_pairs(0.0, 4.0);
  for (auto _ : state)
    for (const Pair& p : pairs) {
      const Vec3 q = closest_point_on_triangle(p.b.a, p.a);
      benchmark::DoNotOptimize(q);
    }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(pairs.size()));
}
BENCHMARK(BM_closest_point_on_triangle);

}  // namespace
}  // namespace tridem

BENCHMARK_MAIN();
