// The exact triangle-triangle distance over a batch of pairs: structure of arrays, branch-free,
// vectorised (AVX2 or AVX-512 where the CPU has them, chosen once at run time; a portable build
// otherwise). The narrow phase uses it to drop the candidate pairs that are out of range before
// the full scalar query (closest_points.hpp).
//
// Guarantee (tests/geometry/triangle_batch_test.cpp): for every pair, at every level, the
// intersecting decision is closest_points()'s and the distance is closest_points().distance bit
// for bit. The kernel repeats the reference's floating-point operations in the same order; lanes
// whose decision would need the reference's exact arithmetic (an orientation sign within its
// forward error bound, a degenerate triangle, a gap below 1e-144, non-finite values) are flagged
// by the vector code and resolved by the reference itself (src/geometry/triangle_batch_kernel.inc
// states the bounds). No allocation; thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "tridem/geometry/triangle.hpp"

namespace tridem {

// Triangles as 9 arrays of doubles: c[3 * corner + axis] for corners a, b, c and axes x, y, z.
// clear() keeps the capacity, so a batch reused every step allocates only while it grows.
struct TriangleBatch {
  std::vector<double> c[9];

  std::size_t size() const { return c[0].size(); }
  void clear() {
    for (std::vector<double>& v : c) v.clear();
  }
  void reserve(std::size_t n) {
    for (std::vector<double>& v : c) v.reserve(n);
  }
  void push_back(const Triangle& t) {
    const Vec3* corners[3] = {&t.a, &t.b, &t.c};
    for (int k = 0; k < 3; ++k) {
      c[3 * k + 0].push_back(corners[k]->x);
      c[3 * k + 1].push_back(corners[k]->y);
      c[3 * k + 2].push_back(corners[k]->z);
    }
  }
  void resize(std::size_t n) {
    for (std::vector<double>& v : c) v.resize(n);
  }
  // Overwrites pair slot i (< size()).
  void set(std::size_t i, const Triangle& t) {
    const Vec3* corners[3] = {&t.a, &t.b, &t.c};
    for (int k = 0; k < 3; ++k) {
      c[3 * k + 0][i] = corners[k]->x;
      c[3 * k + 1][i] = corners[k]->y;
      c[3 * k + 2][i] = corners[k]->z;
    }
  }
  Triangle triangle(std::size_t i) const {
    return {{c[0][i], c[1][i], c[2][i]}, {c[3][i], c[4][i], c[5][i]}, {c[6][i], c[7][i], c[8][i]}};
  }
};

// Per-pair output flags.
inline constexpr std::uint8_t kPairIntersecting = 1;     // the triangles share a point (distance 0)
inline constexpr std::uint8_t kPairResolvedExactly = 2;  // decided by the scalar reference

// Instruction-set level of the kernel. `scalar` is the portable build of the same vector code
// (no flags beyond the target's baseline); the others need the CPU features of their name.
enum class KernelLevel : std::uint8_t { scalar = 0, avx2 = 1, avx512 = 2 };

const char* kernel_level_name(KernelLevel level);
std::optional<KernelLevel> parse_kernel_level(std::string_view name);  // "scalar", "avx2", ...
bool kernel_level_available(KernelLevel level);  // compiled in and supported by this CPU
KernelLevel best_kernel_level();                 // the highest available level
// The level triangle_distances() uses: TRIDEM_KERNEL=scalar|avx2|avx512 from the environment
// at first use when that level is available, else the best one.
KernelLevel active_kernel_level();
// Forces the level of every later call (all threads). Returns false, changing nothing, when the
// level is not available.
bool set_kernel_level(KernelLevel level);

// Distances between a.triangle(i) and b.triangle(i) for i < n (both batches hold at least n),
// with flags (kPairIntersecting, kPairResolvedExactly). Uses active_kernel_level(). Returns the
// number of lanes of the code that ran (2, 4 or 8 on x86-64), so a test can tell which build did.
// With `points` (6 n doubles), pair i's closest points are written to points[6i .. 6i + 5]
// (on a, then on b): closest_points()'s on_a and on_b bit for bit for pairs that do not
// intersect (for intersecting ones, whatever the reference's common point is or a point of each).
int triangle_distances(const TriangleBatch& a, const TriangleBatch& b, std::size_t n,
                       double* distance, std::uint8_t* flags, double* points = nullptr);
// The same at a given available level.
int triangle_distances(KernelLevel level, const TriangleBatch& a, const TriangleBatch& b,
                       std::size_t n, double* distance, std::uint8_t* flags,
                       double* points = nullptr);

}  // namespace tridem
