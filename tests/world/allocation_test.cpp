// Issue 6: no allocation inside a step. Once the per-step buffers have grown to what a scene
// needs, a step allocates nothing: every stage reuses the world's and the threads' scratch.
#include <gtest/gtest.h>

#include "../counting_new.hpp"
#include "scenes.hpp"

namespace tridem {
namespace {

using test::value;

// Over `steps` steps: the contacts summed over the steps, the steps that allocated, and the
// allocations in all.
struct Allocations {
  std::size_t contacts = 0, allocating_steps = 0;
  long allocations = 0;
};
Allocations count_allocations(World& w, int steps) {
  Allocations out;
  const long before = g_allocations.load();
  for (int i = 0; i < steps; ++i) {
    const long at = g_allocations.load();
    EXPECT_TRUE(w.step().ok());
    out.allocating_steps += g_allocations.load() != at;
    out.contacts += w.contacts().size();
  }
  out.allocations = g_allocations.load() - before;
  return out;
}

// Spheres and granulates thrown into the SPEC §6 funnel, closed by a floor: after 0.2 s (the pile
// forming: contacts made and broken every step), almost every step allocates nothing. A scratch
// buffer that grows to a new high-water mark (a pair with more elements than any before, more
// candidates) allocates once: 11 of the next 3000 steps do, 25 allocations in all. Any stage that
// allocated per step would make every step count.
TEST(Allocation, AStepAllocatesNothingOnceItsBuffersHaveGrown) {
  WorldSettings s;
  s.threads = 1;
  s.dt = 1e-5;
  World w = test::funnel_world(s, value(make_hopper(HopperParams{})));
  Random rng(3);
  test::add_funnel_lattice(w, rng, 4, 0.5, 0.0,
                           [](int ix, int iy, int iz) { return (ix + iy + iz) % 2 ? 20 : 0; });
  for (int i = 0; i < 20000; ++i) ASSERT_TRUE(w.step().ok());
  const Allocations a = count_allocations(w, 3000);
  EXPECT_GT(a.contacts, 3000u * 10u);  // the pile is in contact throughout (~18 per step)
  EXPECT_LE(a.allocating_steps, 30u);
  EXPECT_LE(a.allocations, 100);
}

// The same in threads: 640 spheres (every stage, the broad phase's check and search too, runs on
// two threads from 512 bodies) dropped in a heap onto a floor. Once the heap has settled, steps
// allocate nothing: the threads' lists and OpenMP's teams are reused. (It found the triangle
// cache's list per candidate, which allocated in one step of 45 when a list outgrew the vector
// it had inherited; the lists are now in per-thread pools.)
TEST(Allocation, AThreadedStepAllocatesNothingOnceItsBuffersHaveGrown) {
  WorldSettings s;
  s.threads = 2;
  s.dt = 1e-5;
  s.domain = {{-0.5, -0.5, -0.1}, {0.5, 0.5, 0.5}};
  World w = test::make_world(s, test::material(1e4, 0.2, 0.4, 0.05));
  test::add_floor(w, 0.8);
  Random rng(11);
  for (int iz = 0; iz < 10; ++iz)
    for (int iy = 0; iy < 8; ++iy)
      for (int ix = 0; ix < 8; ++ix) {
        const Vec3 centre{(ix - 3.5) * 0.007, (iy - 3.5) * 0.007, 0.004 + iz * 0.007};
        test::add_sphere(w, 0.003, centre + rng.unit_vector() * 0.0002);
      }
  for (int i = 0; i < 40000; ++i) ASSERT_TRUE(w.step().ok());
  const Allocations a = count_allocations(w, 3000);
  EXPECT_GT(a.contacts, 3000u * 500u);  // the heap is in contact throughout (~535 per step)
  // None here; a few are allowed for a thread's list reaching a new high-water mark (which
  // thread takes which pairs varies from step to step).
  EXPECT_LE(a.allocating_steps, 5u);
  EXPECT_LE(a.allocations, 20);
}

}  // namespace
}  // namespace tridem
