// Uses the installed tridem: exact closest points, a generator (Qhull underneath), mass
// properties. Exits non-zero if anything is off.
#include <cmath>
#include <cstdio>

#include <tridem/tridem.hpp>

int main() {
  const tridem::Triangle a{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const tridem::Triangle b{{0, 0, 2}, {1, 0, 2}, {0, 1, 2}};
  const tridem::ClosestPoints cp = tridem::closest_points(a, b);
  const auto box = tridem::make_box({1, 2, 3});
  const auto granulate = tridem::make_granulate({.radius = 1.0, .triangles = 20, .volume = 1.0});
  if (!box || !granulate) return 1;
  const double volume = tridem::mass_properties(*box).volume;
  std::printf("tridem %s: distance %g, box volume %g, granulate triangles %zu\n", tridem::version,
              cp.distance, volume, granulate->triangle_count());
  return (std::abs(cp.distance - 2.0) < 1e-15 && std::abs(volume - 6.0) < 1e-12 &&
          granulate->triangle_count() == 20)
             ? 0
             : 1;
}
