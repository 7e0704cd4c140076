// Throughput of the batched exact triangle kernel (triangle_batch.hpp) against the scalar
// reference closest_points(), one core, triangle pairs per second. The pairs are those of
// closest_points_bench (random unit-size triangles, centre separations uniform in [0, 4] "mixed",
// [0, 2] "near", [2, 4] "far"), 1024 of them, cache-resident like a narrow-phase batch. Every
// level the CPU runs is measured; the figures go to the console and, with --csv=PATH, to a CSV
// (bench/results/kernel.csv is the one measured on the project's machine).
//
//   build/bench/kernel_bench [--csv=bench/results/kernel.csv] [Google Benchmark flags]
//   (the committed CSV: --benchmark_min_time=1 --benchmark_repetitions=3
//    --benchmark_report_aggregates_only=true, medians)
#include <benchmark/benchmark.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "tridem/geometry/closest_points.hpp"
#include "tridem/geometry/triangle_batch.hpp"
#include "tridem/math/random.hpp"

namespace tridem {
namespace {

constexpr std::size_t kPairs = 1024;
constexpr const char* kMixNames[] = {"mixed", "near", "far"};

Triangle unit_triangle(Random& rng, const Vec3& centre) {
  const auto corner = [&] { return centre + rng.unit_vector() * rng.uniform(0.3, 1.0); };
  const Vec3 p = corner(), q = corner(), r = corner();
  return {p, q, r};
}

struct Pairs {
  TriangleBatch a, b;
  double intersecting = 0.0, resolved = 0.0;
};

// The same generator and seed as closest_points_bench.
Pairs make_pairs(int mix) {
  const double lo = mix == 2 ? 2.0 : 0.0, hi = mix == 1 ? 2.0 : 4.0;
  Random rng(12345);
  Pairs p;
  for (std::size_t i = 0; i < kPairs; ++i) {
    const Vec3 c{rng.uniform(-10.0, 10.0), rng.uniform(-10.0, 10.0), rng.uniform(-10.0, 10.0)};
    p.a.push_back(unit_triangle(rng, c));
    p.b.push_back(unit_triangle(rng, c + rng.unit_vector() * rng.uniform(lo, hi)));
  }
  std::vector<double> d(kPairs);
  std::vector<std::uint8_t> f(kPairs);
  triangle_distances(KernelLevel::scalar, p.a, p.b, kPairs, d.data(), f.data());
  for (const std::uint8_t x : f) {
    p.intersecting += (x & kPairIntersecting) != 0;
    p.resolved += (x & kPairResolvedExactly) != 0;
  }
  p.intersecting /= kPairs;
  p.resolved /= kPairs;
  return p;
}

void finish(benchmark::State& state, const Pairs& p) {
  state.SetLabel(kMixNames[state.range(0)]);
  state.counters["intersecting"] = p.intersecting;
  state.counters["resolved_exactly"] = p.resolved;
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kPairs));
}

void BM_reference(benchmark::State& state) {
  const Pairs p = make_pairs(static_cast<int>(state.range(0)));
  std::vector<Triangle> ta(kPairs), tb(kPairs);
  for (std::size_t i = 0; i < kPairs; ++i) ta[i] = p.a.triangle(i), tb[i] = p.b.triangle(i);
  for (auto _ : state)
    for (std::size_t i = 0; i < kPairs; ++i) {
      const ClosestPoints c = closest_points(ta[i], tb[i]);
      benchmark::DoNotOptimize(c);
    }
  finish(state, p);
}

void BM_kernel(benchmark::State& state, KernelLevel level) {
  if (!kernel_level_available(level)) {
    state.SkipWithError("level not available on this CPU");
    return;
  }
  const Pairs p = make_pairs(static_cast<int>(state.range(0)));
  std::vector<double> d(kPairs);
  std::vector<std::uint8_t> f(kPairs);
  for (auto _ : state) {
    triangle_distances(level, p.a, p.b, kPairs, d.data(), f.data());
    benchmark::DoNotOptimize(d.data());
    benchmark::ClobberMemory();
  }
  finish(state, p);
}

BENCHMARK(BM_reference)->Arg(0)->Arg(1)->Arg(2);
BENCHMARK_CAPTURE(BM_kernel, scalar, KernelLevel::scalar)->Arg(0)->Arg(1)->Arg(2);
BENCHMARK_CAPTURE(BM_kernel, avx2, KernelLevel::avx2)->Arg(0)->Arg(1)->Arg(2);
BENCHMARK_CAPTURE(BM_kernel, avx512, KernelLevel::avx512)->Arg(0)->Arg(1)->Arg(2);

// Console output as usual, and one CSV row per benchmark.
class CsvTee : public benchmark::ConsoleReporter {
 public:
  struct Row {
    std::string name, label;
    double pairs_per_second, ns_per_pair, intersecting, resolved;
  };
  std::vector<Row> rows;

  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      // With --benchmark_repetitions, the median stands for the repetitions.
      if (r.error_occurred) continue;
      if (r.run_type == Run::RT_Aggregate && r.aggregate_name != "median") continue;
      const auto get = [&](const char* k) {
        const auto it = r.counters.find(k);
        return it == r.counters.end() ? 0.0 : it->second.value;
      };
      const double rate = get("items_per_second");
      rows.push_back({r.benchmark_name(), r.report_label, rate, rate > 0 ? 1e9 / rate : 0.0,
                      get("intersecting"), get("resolved_exactly")});
    }
  }
};

}  // namespace
}  // namespace tridem

int main(int argc, char** argv) {
  std::string csv;
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a.starts_with("--csv="))
      csv = a.substr(6);
    else
      args.push_back(argv[i]);
  }
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 1;
  std::printf("active kernel level: %s (best on this CPU: %s)\n",
              tridem::kernel_level_name(tridem::active_kernel_level()),
              tridem::kernel_level_name(tridem::best_kernel_level()));
  tridem::CsvTee reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  if (!csv.empty()) {
    std::FILE* f = std::fopen(csv.c_str(), "w");
    if (!f) {
      std::fprintf(stderr, "cannot write %s\n", csv.c_str());
      return 1;
    }
    std::fprintf(f, "benchmark,pairs,pairs_per_second,ns_per_pair,intersecting,resolved_exactly\n");
    for (const auto& r : reporter.rows)
      std::fprintf(f, "%s,%s,%.4g,%.3f,%.4f,%.4f\n", r.name.c_str(), r.label.c_str(),
                   r.pairs_per_second, r.ns_per_pair, r.intersecting, r.resolved);
    std::fclose(f);
    std::printf("wrote %s\n", csv.c_str());
  }
  return 0;
}
