// Bytes per body: the heap a World holds (glibc's mallinfo2, bytes in use) after one step, for
// N spheres, N copies of one 20-triangle granulate (one shared shape) and N granulates of 20
// triangles that are each their own shape, on a lattice in free fall (no contacts, so what is
// measured is the per-body state: shapes, world geometry, broad phase, step scratch).
//
//   build/bench/memory_bench [N=10000] [triangles=20]
#include <malloc.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "tridem/tridem.hpp"

using namespace tridem;

namespace {

// In use: small chunks (uordblks) plus the large ones glibc maps on their own (hblkhd).
double heap_bytes() {
  const struct mallinfo2 m = mallinfo2();
  return static_cast<double>(m.uordblks) + static_cast<double>(m.hblkhd);
}

[[noreturn]] void fail(const std::string& msg) {
  std::fprintf(stderr, "memory_bench: %s\n", msg.c_str());
  std::exit(1);
}
template <class T>
void check(const Result<T>& r) {
  if (!r) fail(r.error().message);
}

enum class Kind { sphere, shared_granulate, own_granulate };

double bytes_per_body(Kind kind, int n, int triangles) {
  const double before = heap_bytes();
  double per_body = 0;
  {
    const double r = 0.005;
    const int side = static_cast<int>(std::ceil(std::cbrt(n)));
    const double pitch = 3.0 * r;
    WorldSettings s;
    s.threads = 1;
    s.domain = {{-1e3, -1e3, -1e3}, {1e3, 1e3, 1e3}};
    World w(s);
    Material wood;
    wood.name = "wood";
    check(w.add_material(wood));
    ShapeId shared = 0;
    if (kind == Kind::shared_granulate)
      shared = w.add_mesh_shape(make_granulate({.radius = r, .triangles = triangles}).value(),
                                "granulate")
                   .value();
    for (int i = 0; i < n; ++i) {
      BodyDesc d;
      d.position = {(i % side) * pitch, (i / side % side) * pitch, (i / (side * side)) * pitch};
      if (kind == Kind::sphere) {
        check(w.add_sphere(r, d));
      } else {
        ShapeId shape = shared;
        if (kind == Kind::own_granulate)
          shape = w.add_mesh_shape(make_granulate({.radius = r,
                                                   .triangles = triangles,
                                                   .seed = static_cast<std::uint64_t>(i + 1)})
                                       .value(),
                                   "granulate")
                      .value();
        check(w.add_mesh(shape, d));
      }
    }
    const StepStatus st = w.step();
    if (!st.ok()) fail(st.message);
    per_body = (heap_bytes() - before) / n;
  }
  return per_body;
}

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 10000;
  const int triangles = argc > 2 ? std::atoi(argv[2]) : 20;
  if (n < 1 || triangles < 4) {
    std::fprintf(stderr, "memory_bench: N >= 1 and triangles >= 4 expected\n");
    return 1;
  }
  // A sanitizer's allocator replaces glibc's, whose counters then stay put: say so rather than
  // print zeros.
  {
    const double before = heap_bytes();
    void* volatile block = std::malloc(std::size_t{1} << 20);
    const double grown = heap_bytes() - before;
    std::free(block);
    if (!(grown >= 1 << 20)) {
      std::fprintf(stderr,
                   "memory_bench: glibc's heap counters (mallinfo2) do not see this build's "
                   "allocations (a sanitizer's allocator?); measure with a build without "
                   "TRIDEM_SANITIZE\n");
      return 2;
    }
  }
  std::printf("heap per body after one step, %d bodies:\n", n);
  std::printf("  sphere                          %8.0f bytes\n",
              bytes_per_body(Kind::sphere, n, 0));
  std::printf("  granulate, one shared shape     %8.0f bytes  (%d triangles)\n",
              bytes_per_body(Kind::shared_granulate, n, triangles), triangles);
  std::printf("  granulate, each its own shape   %8.0f bytes  (%d triangles)\n",
              bytes_per_body(Kind::own_granulate, n, triangles), triangles);
  return 0;
}
