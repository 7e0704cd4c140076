// Whole-step benchmark: N granulates of T triangles (default 1000 x 20) dropped from a lattice
// into a box of fixed plates, stepped for a while; prints time per step, particle-steps per second,
// the stage profile, the fraction of triangle pairs pruned before the exact kernel and the final
// state hash (World::state_hash: equal hashes, the same simulation bit for bit).
//
//   build/bench/settle_bench [particles=1000] [triangles=20] [steps=2000] [threads=0]
//                            [spheres=0 (1: spheres of the same volume instead)]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "tridem/tridem.hpp"

using namespace tridem;

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 1000;
  const int triangles = argc > 2 ? std::atoi(argv[2]) : 20;
  const int steps = argc > 3 ? std::atoi(argv[3]) : 2000;
  const int threads = argc > 4 ? std::atoi(argv[4]) : 0;
  const bool spheres = argc > 5 && std::atoi(argv[5]) != 0;

  const double volume = 0.5 / 1000 / 700;  // SPEC §6: 1000 particles of 0.5 g of wood
  const double r = std::cbrt(3 * volume / (4 * M_PI));
  const int side = static_cast<int>(std::ceil(std::cbrt(n)));
  const double pitch = 2.6 * r + 0.001;  // the granulates' longest extent is below 2.6 r here
  const double width = side * pitch + 0.02;

  WorldSettings s;
  s.threads = threads;
  s.domain = {{-width, -width, -0.1}, {width, width, 1.0}};
  World w(s);
  Material wood;
  wood.name = "wood";
  wood.damping = 0.3;
  (void)w.add_material(wood);

  auto add_fixed = [&](const Vec3& size, const Vec3& centre) {
    TriangleMesh m = make_box(size).value();
    scale_and_translate(m, 1.0, centre);
    BodyDesc d;
    d.motion = Motion::fixed;
    (void)w.add_mesh(w.add_mesh_shape(m, "wall").value(), d);
  };
  const double h = side * pitch + 0.05;
  add_fixed({width + 0.02, width + 0.02, 0.01}, {0, 0, -0.005});
  add_fixed({0.01, width, h}, {width / 2 + 0.005, 0, h / 2});
  add_fixed({0.01, width, h}, {-width / 2 - 0.005, 0, h / 2});
  add_fixed({width, 0.01, h}, {0, width / 2 + 0.005, h / 2});
  add_fixed({width, 0.01, h}, {0, -width / 2 - 0.005, h / 2});

  for (int i = 0; i < n; ++i) {
    BodyDesc d;
    d.position = {(i % side - (side - 1) / 2.0) * pitch,
                  (i / side % side - (side - 1) / 2.0) * pitch, 0.01 + (i / (side * side)) * pitch};
    if (spheres) {
      (void)w.add_sphere(r, d);
    } else {
      auto mesh = make_granulate({.radius = r,
                                  .triangles = triangles,
                                  .volume = volume,
                                  .seed = static_cast<std::uint64_t>(i + 1)});
      (void)w.add_mesh(w.add_mesh_shape(mesh.value(), "granulate").value(), d);
    }
  }

  // Warm up for a fifth of the run (particles start to fall and touch), then time.
  const int warm = steps / 5;
  for (int i = 0; i < warm; ++i) (void)w.step();
  std::size_t tested = 0, culled = 0, patches = 0;
  const StepProfile before = w.total_profile();
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < steps; ++i) {
    const StepStatus st = w.step();
    if (!st.ok()) {
      std::printf("stopped: %s\n", st.message.c_str());
      return 1;
    }
    tested += w.stats().triangle_pairs_tested;
    culled += w.stats().triangle_pairs_culled;
    patches += w.stats().patches;
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const StepProfile prof = w.total_profile() - before;
  std::printf("%d %s%s, %d steps (dt %.3g s, t = %.3f s), threads %d\n", n,
              spheres ? "spheres" : "granulates of ",
              spheres ? "" : std::to_string(triangles).c_str(), steps, w.time_step(), w.time(),
              threads);
  std::printf("time per step        %.3f ms\n", 1e3 * wall / steps);
  std::printf("time per particle-step %.3f us  (%.3g particle-steps/s)\n", 1e6 * wall / steps / n,
              static_cast<double>(n) * steps / wall);
  std::printf("patches per step     %.1f\n", static_cast<double>(patches) / steps);
  if (tested + culled > 0)
    std::printf("triangle pairs: %.3g tested per step, %.4f %% of candidate pairs pruned\n",
                static_cast<double>(tested) / steps,
                100.0 * static_cast<double>(culled) / static_cast<double>(tested + culled));
  std::printf(
      "profile: broad %.1f%%  narrow %.1f%%  update %.1f%%  forces %.1f%%  integrate %.1f%%\n",
      100 * prof.broad_phase / prof.total(), 100 * prof.narrow_phase / prof.total(),
      100 * prof.contact_update / prof.total(), 100 * prof.forces / prof.total(),
      100 * prof.integration / prof.total());
  std::printf("state hash           %016llx\n", static_cast<unsigned long long>(w.state_hash()));
  return 0;
}
