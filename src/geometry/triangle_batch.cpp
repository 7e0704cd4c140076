// Run-time dispatch of the batched triangle kernel and the exact resolution of flagged lanes.
// The per-level code is triangle_batch_kernel.inc, compiled by triangle_batch_{scalar,avx2,
// avx512}.cpp with their instruction-set flags; this file is compiled for the baseline only.
#include "tridem/geometry/triangle_batch.hpp"

#include <atomic>
#include <cassert>
#include <cstdlib>

#include "tridem/geometry/closest_points.hpp"

namespace tridem {
namespace detail {
using KernelFn = int (*)(const double* const*, const double* const*, std::size_t, double*,
                         std::uint8_t*, double*);
int triangle_batch_kernel_scalar(const double* const*, const double* const*, std::size_t, double*,
                                 std::uint8_t*, double*);
#ifdef TRIDEM_KERNEL_X86
int triangle_batch_kernel_avx2(const double* const*, const double* const*, std::size_t, double*,
                               std::uint8_t*, double*);
int triangle_batch_kernel_avx512(const double* const*, const double* const*, std::size_t, double*,
                                 std::uint8_t*, double*);
#endif
}  // namespace detail

namespace {

detail::KernelFn kernel_of(KernelLevel level) {
  switch (level) {
#ifdef TRIDEM_KERNEL_X86
    case KernelLevel::avx2:
      return detail::triangle_batch_kernel_avx2;
    case KernelLevel::avx512:
      return detail::triangle_batch_kernel_avx512;
#endif
    default:
      return detail::triangle_batch_kernel_scalar;
  }
}

KernelLevel initial_level() {
  if (const char* env = std::getenv("TRIDEM_KERNEL")) {
    const std::optional<KernelLevel> l = parse_kernel_level(env);
    if (l && kernel_level_available(*l)) return *l;
  }
  return best_kernel_level();
}

std::atomic<KernelLevel>& active() {
  static std::atomic<KernelLevel> level{initial_level()};
  return level;
}

}  // namespace

const char* kernel_level_name(KernelLevel level) {
  switch (level) {
    case KernelLevel::avx2:
      return "avx2";
    case KernelLevel::avx512:
      return "avx512";
    default:
      return "scalar";
  }
}

std::optional<KernelLevel> parse_kernel_level(std::string_view name) {
  for (const KernelLevel l : {KernelLevel::scalar, KernelLevel::avx2, KernelLevel::avx512})
    if (name == kernel_level_name(l)) return l;
  return std::nullopt;
}

bool kernel_level_available(KernelLevel level) {
  switch (level) {
    case KernelLevel::scalar:
      return true;
#ifdef TRIDEM_KERNEL_X86
    case KernelLevel::avx2:
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case KernelLevel::avx512:
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
             __builtin_cpu_supports("avx512vl");
#endif
    default:
      return false;
  }
}

KernelLevel best_kernel_level() {
  if (kernel_level_available(KernelLevel::avx512)) return KernelLevel::avx512;
  if (kernel_level_available(KernelLevel::avx2)) return KernelLevel::avx2;
  return KernelLevel::scalar;
}

KernelLevel active_kernel_level() { return active().load(std::memory_order_relaxed); }

bool set_kernel_level(KernelLevel level) {
  if (!kernel_level_available(level)) return false;
  active().store(level, std::memory_order_relaxed);
  return true;
}

int triangle_distances(KernelLevel level, const TriangleBatch& a, const TriangleBatch& b,
                       std::size_t n, double* distance, std::uint8_t* flags, double* points) {
  assert(kernel_level_available(level));
  assert(a.size() >= n && b.size() >= n);
  if (n == 0) return 0;
  const double* ca[9];
  const double* cb[9];
  for (int k = 0; k < 9; ++k) {
    ca[k] = a.c[k].data();
    cb[k] = b.c[k].data();
  }
  const int lanes = kernel_of(level)(ca, cb, n, distance, flags, points);
  for (std::size_t i = 0; i < n; ++i) {
    if (!(flags[i] & kPairResolvedExactly)) continue;
    const ClosestPoints c = closest_points(a.triangle(i), b.triangle(i));
    distance[i] = c.distance;
    flags[i] =
        static_cast<std::uint8_t>(kPairResolvedExactly | (c.intersecting ? kPairIntersecting : 0));
    if (points) {
      double* q = points + 6 * i;
      q[0] = c.on_a.x, q[1] = c.on_a.y, q[2] = c.on_a.z;
      q[3] = c.on_b.x, q[4] = c.on_b.y, q[5] = c.on_b.z;
    }
  }
  return lanes;
}

int triangle_distances(const TriangleBatch& a, const TriangleBatch& b, std::size_t n,
                       double* distance, std::uint8_t* flags, double* points) {
  return triangle_distances(active_kernel_level(), a, b, n, distance, flags, points);
}

}  // namespace tridem
