// SPEC §5: the same input gives the same bits whatever the thread count, and a mirror-symmetric
// scene stays mirror-symmetric.
#include <gtest/gtest.h>

#include <limits>

#include <omp.h>

#include <cmath>

#include "scenes.hpp"

namespace tridem {
namespace {

using test::add_floor;
using test::value;

// A busy scene: 320 spheres of radii 4–4.9 mm and 40 granulates packed at a pitch of 10.2 mm
// above a floor, with random velocities, so that hundreds of contacts form and break at once.
World busy_scene(int threads) {
  WorldSettings s;
  s.threads = threads;
  s.dt = 2e-6;
  s.domain = {{-0.1, -0.1, -0.05}, {0.1, 0.1, 0.3}};
  World w = test::make_world(s, test::material(1e4, 0.2, 0.4, 0.05));
  add_floor(w, 0.2);
  Random rng(2024);
  int n = 0;
  for (int iz = 0; iz < 10; ++iz)
    for (int iy = 0; iy < 6; ++iy)
      for (int ix = 0; ix < 6; ++ix, ++n) {
        const Vec3 centre{(ix - 2.5) * 0.0102, (iy - 2.5) * 0.0102, 0.0055 + iz * 0.0102};
        BodyDesc d;
        d.position = centre + rng.unit_vector() * 0.0003;
        d.velocity = rng.unit_vector() * 1.0;
        d.angular_velocity = rng.unit_vector() * 20.0;
        if (n % 9 == 0) {
          test::add_granulate(w, d, 0.0048, 20, rng.next_u64());
        } else {
          EXPECT_TRUE(w.add_sphere(rng.uniform(0.004, 0.0049), d).has_value());
        }
      }
  return w;
}

TEST(Determinism, SameBitsForOneAndTwoThreads) {
  ASSERT_GE(omp_get_num_procs(), 1);
  World one = busy_scene(1);
  World two = busy_scene(2);
  std::size_t max_contacts = 0;
  for (int i = 0; i < 1000; ++i) {
    ASSERT_TRUE(one.step().ok());
    ASSERT_TRUE(two.step().ok());
    max_contacts = std::max(max_contacts, one.contacts().size());
    if (i % 100 == 99) ASSERT_EQ(one.state_hash(), two.state_hash()) << "after step " << i + 1;
  }
  EXPECT_GT(max_contacts, 200u);  // the scene is busy enough to exercise the gather
  EXPECT_EQ(one.state_hash(), two.state_hash());
  // And a different start gives a different hash (the hash sees the state).
  World other = busy_scene(1);
  BodyState s = other.state(5);
  s.velocity.x += 1e-9;
  other.set_state(5, s);
  for (int i = 0; i < 1000; ++i) ASSERT_TRUE(other.step().ok());
  EXPECT_NE(other.state_hash(), one.state_hash());
}

// A scene well above the size at which the per-body loops (integration, world geometry, energy)
// and the patch gather run in threads (512 bodies or patches): 2560 bodies, every 16th a
// granulate, packed 0.1 mm apart with random velocities of 2 m/s, so thousands of contacts form
// at once, and a domain wall through the outer layer, so bodies leave. Two fixed plates 0.15 mm
// under and over the crowd make particle–obstacle candidates in both threads' shares of the
// particles (the lower layers have the lower ids), which the broad phase joins obstacle by
// obstacle. One and two threads must agree on the state, on the energy budget and on who left,
// bit for bit.
World crowded_scene(int threads) {
  WorldSettings s;
  s.threads = threads;
  s.dt = 1e-6;
  s.domain = {{-0.07, -0.07, -0.07}, {0.061, 0.07, 0.07}};  // 0.25 mm beyond the last layer
  World w = test::make_world(s, test::material(1e4, 0.2, 0.4, 0.05));
  Random rng(77);
  auto granulate = w.add_mesh_shape(
      value(make_granulate({.radius = 0.0039, .triangles = 10, .seed = rng.next_u64()})), "g");
  EXPECT_TRUE(granulate.has_value());
  for (const double z : {-0.0456, 0.0456}) {  // faces at z = ∓0.0406, the layers' ends ∓0.04045
    TriangleMesh plate = value(make_box({0.14, 0.14, 0.01}, 1));
    scale_and_translate(plate, 1.0, {0, 0, z});
    test::add_obstacle(w, plate, "plate");
  }
  int n = 0;
  for (int iz = 0; iz < 10; ++iz)
    for (int iy = 0; iy < 16; ++iy)
      for (int ix = 0; ix < 16; ++ix, ++n) {
        BodyDesc d;
        d.position = {(ix - 7.5) * 0.0081, (iy - 7.5) * 0.0081, (iz - 4.5) * 0.0081};
        d.velocity = rng.unit_vector() * 2.0;
        d.angular_velocity = rng.unit_vector() * 20.0;
        if (n % 16 == 0)
          EXPECT_TRUE(w.add_mesh(*granulate, d).has_value());
        else
          EXPECT_TRUE(w.add_sphere(0.004, d).has_value());
      }
  return w;
}

TEST(Determinism, CrowdedSceneSameBitsEnergyAndRemovals) {
  World one = crowded_scene(1);
  World two = crowded_scene(2);
  ASSERT_GE(one.body_count(), 2048u);
  std::size_t max_contacts = 0, removed = 0;
  for (int i = 0; i < 300; ++i) {
    ASSERT_TRUE(one.step().ok()) << "step " << i;
    ASSERT_TRUE(two.step().ok()) << "step " << i;
    max_contacts = std::max(max_contacts, one.contacts().size());
    ASSERT_EQ(one.stats().removed, two.stats().removed) << "step " << i;
    removed += one.stats().removed.size();
    // Bit for bit: the sums run in the same order on every thread count.
    ASSERT_EQ(one.kinetic_energy(), two.kinetic_energy()) << "step " << i;
    ASSERT_EQ(one.dissipated_energy(), two.dissipated_energy()) << "step " << i;
    if (i % 50 == 49) ASSERT_EQ(one.state_hash(), two.state_hash()) << "after step " << i + 1;
  }
  EXPECT_GT(max_contacts, 2048u);     // the gather ran in threads
  EXPECT_GT(removed, 0u);             // and bodies left the domain
  std::size_t on_plates[2] = {0, 0};  // the plates touched bodies of both halves of the ids
  for (const Contact& c : one.contacts())
    for (const BodyId plate : {BodyId{0}, BodyId{1}})
      if (c.a == plate || c.b == plate) ++on_plates[plate];
  EXPECT_GT(on_plates[0], 0u);
  EXPECT_GT(on_plates[1], 0u);
  EXPECT_EQ(one.state_hash(), two.state_hash());
}

// Two bodies of the crowd go non-finite, one in each thread's share of the integration: on one
// and two threads the step names the lowest id, and a body outside the domain with a non-finite
// state is reported, not removed. A body of the second share alone that leaves is removed.
TEST(Determinism, CrowdedSceneFindsTroubleInEitherShare) {
  for (const int threads : {1, 2}) {
    SCOPED_TRACE(threads);
    World w = crowded_scene(threads);
    ASSERT_TRUE(w.step().ok());
    const BodyId early = 40, late = 2400, outside = 20;
    for (const BodyId i : {late, early}) {
      BodyState st = w.state(i);
      st.angular_velocity.y = std::nan("");
      w.set_state(i, st);
    }
    BodyState st = w.state(outside);
    st.position.x = 1.0;  // beyond the domain's x = 0.061
    st.velocity.z = std::numeric_limits<double>::infinity();
    w.set_state(outside, st);
    const StepStatus status = w.step();
    EXPECT_EQ(status.code, StepCode::non_finite);
    EXPECT_EQ(status.body, outside);
    EXPECT_TRUE(w.active(outside));
    EXPECT_TRUE(std::isnan(w.dissipated_energy()));
    // Only a body of the second thread's share leaves: it is found and removed.
    World v = crowded_scene(threads);
    ASSERT_TRUE(v.step().ok());
    BodyState sv = v.state(late);
    sv.position.x = 1.0;
    v.set_state(late, sv);
    EXPECT_TRUE(v.step().ok());
    EXPECT_EQ(v.stats().removed, std::vector<BodyId>{late});
    EXPECT_FALSE(v.active(late));
  }
}

// The separating-plane cull (GJK between convex meshes) only drops triangle pairs out of range:
// with and without it, a crowd of granulates (10 and 20 triangles, random shapes, spins and
// velocities, falling onto a floor box and into each other) evolves bit for bit the same, while
// far fewer triangle pairs reach the exact kernel. The count is taken with the pair cache off:
// with it, every list is cut to the pairs near range by the kernel when it is made
// (keep_pairs_within), with or without the cull, and the steps that reuse it test only those.
// The hashes are compared with the default settings (both culls on) too.
TEST(Determinism, SeparatingPlanesChangeNoContact) {
  auto scene = [](bool planes, bool cache) {
    WorldSettings s;
    s.threads = 1;
    s.dt = 2e-6;
    s.separating_planes = planes;
    s.pair_cache = cache;
    s.domain = {{-0.1, -0.1, -0.05}, {0.1, 0.1, 0.3}};
    World w = test::make_world(s, test::material(1e4, 0.2, 0.4, 0.05));
    add_floor(w, 0.2);
    Random rng(77);
    for (int iz = 0; iz < 6; ++iz)
      for (int iy = 0; iy < 5; ++iy)
        for (int ix = 0; ix < 5; ++ix) {
          BodyDesc d;
          d.position = Vec3{(ix - 2) * 0.0106, (iy - 2) * 0.0106, 0.0055 + iz * 0.0106} +
                       rng.unit_vector() * 0.0001;
          d.orientation = Quat::from_axis_angle(rng.unit_vector(), rng.uniform(0.0, 6.28));
          d.velocity = rng.unit_vector() * 2.0;
          d.angular_velocity = rng.unit_vector() * 20.0;
          const int triangles = (ix + iy + iz) % 2 == 0 ? 10 : 20;
          test::add_granulate(w, d, 0.0052, triangles, rng.next_u64());
        }
    return w;
  };
  World defaults = scene(true, true), with = scene(true, false), without = scene(false, false);
  double tested_with = 0, tested_without = 0;
  std::size_t max_contacts = 0;
  for (int i = 0; i < 4000; ++i) {
    ASSERT_TRUE(defaults.step().ok());
    ASSERT_TRUE(with.step().ok());
    ASSERT_TRUE(without.step().ok());
    tested_with += static_cast<double>(with.stats().triangle_pairs_tested);
    tested_without += static_cast<double>(without.stats().triangle_pairs_tested);
    max_contacts = std::max(max_contacts, with.contacts().size());
    if (i % 100 == 99) {
      ASSERT_EQ(with.state_hash(), without.state_hash()) << "after step " << i + 1;
      ASSERT_EQ(defaults.state_hash(), without.state_hash()) << "after step " << i + 1;
    }
  }
  EXPECT_GT(max_contacts, 20u);  // contacts form and break throughout (27 at most here)
  // The cull is at work: most box-passing pairs of the crowd are out of range.
  EXPECT_LT(tested_with, 0.7 * tested_without);
}

// The face-plane cull (an obstacle triangle with the whole particle beyond its plane) only drops
// triangle pairs out of range: granulates thrown about in the SPEC §6 funnel, closed by a floor,
// evolve bit for bit the same with and without the separating-plane culls, against the funnel of
// 64 triangles (tested box by box) and against the same funnel cut into 256 (queried through its
// tree). The funnel is not convex, so only the face planes cull its pairs. As above, the count
// is taken with the pair cache off and the hashes are also compared with the default settings.
TEST(Determinism, FacePlanesOfObstaclesChangeNoContact) {
  auto funnel = [](bool fine) {
    return test::subdivided(value(make_hopper(HopperParams{})), fine ? 1 : 0);
  };
  auto scene = [&](bool planes, bool cache, bool fine) {
    WorldSettings s;
    s.threads = 1;
    s.dt = 2e-6;
    s.separating_planes = planes;
    s.pair_cache = cache;
    World w = test::funnel_world(s, funnel(fine));
    EXPECT_EQ(w.shape_mesh(w.shape(0)).triangle_count(), fine ? 256u : 64u);
    Random rng(31);
    // 3 x 3 columns of 3 granulates, thrown at 2 m/s: the outer columns reach the walls within
    // a few milliseconds.
    test::add_funnel_lattice(w, rng, 3, 2.0, 20.0,
                             [](int ix, int iy, int iz) { return (ix + iy + iz) % 2 ? 10 : 20; });
    return w;
  };
  for (const bool fine : {false, true}) {
    SCOPED_TRACE(fine ? "256-triangle funnel" : "64-triangle funnel");
    World defaults = scene(true, true, fine), with = scene(true, false, fine),
          without = scene(false, false, fine);
    double tested_with = 0, tested_without = 0;
    std::size_t wall_contacts = 0;
    for (int i = 0; i < 6000; ++i) {
      ASSERT_TRUE(defaults.step().ok());
      ASSERT_TRUE(with.step().ok());
      ASSERT_TRUE(without.step().ok());
      tested_with += static_cast<double>(with.stats().triangle_pairs_tested);
      tested_without += static_cast<double>(without.stats().triangle_pairs_tested);
      for (const Contact& c : with.contacts()) wall_contacts += c.a == 0 || c.b == 0;
      if (i % 100 == 99) {
        ASSERT_EQ(with.state_hash(), without.state_hash()) << "after step " << i + 1;
        ASSERT_EQ(defaults.state_hash(), without.state_hash()) << "after step " << i + 1;
      }
    }
    EXPECT_GT(wall_contacts, 1000u);  // granulates strike and slide on the walls (4620)
    // The cull is at work: most of the funnel's box-passing pairs are out of range (3–4 % of
    // the triangle pairs are left).
    EXPECT_LT(tested_with, 0.2 * tested_without);
  }
}

// The pair cache (two meshes' candidate triangle pairs kept between steps while their points have
// moved less than the slack) gives the same contacts: spinning granulates of 10 and 20
// triangles thrown into the SPEC §6 funnel cut into 256 triangles (a tree mesh), closed by a
// floor, with a few spheres among them, evolve bit for bit the same with and without it; then
// the funnel is moved and turned by hand (a fixed body the cache must see move), and the pile
// is left to settle, when most pairs are answered from the cache.
TEST(Determinism, PairCacheChangesNoContact) {
  auto scene = [&](bool cache, double range) {
    WorldSettings s;
    s.threads = 1;
    s.dt = 1e-5;
    s.pair_cache = cache;
    s.contact_range = range;
    World w = test::funnel_world(s, test::subdivided(value(make_hopper(HopperParams{})), 1));
    Random rng(47);
    test::add_funnel_lattice(w, rng, 4, 1.0, 40.0, [](int ix, int iy, int iz) {
      return (ix + 2 * iy + iz) % 7 == 0 ? 0 : ((ix + iy + iz) % 2 ? 10 : 20);
    });
    return w;
  };
  // The default range and ε = 0 (contact on overlap only), 25 000 steps each (0.25 s: the pile
  // falls, forms and settles; the obstacles are moved by hand at step 15 000). At ε = 0 the kept
  // pairs that intersect have distance 0, which is not below that range, and must still be
  // handed on (a cut of the lists that dropped them changed the peers' polyhedra hopper); and
  // from step 17 384 a granulate slides off the funnel's lower rim, whose pairs with it were
  // once measured along the wall's remembered normal 12 µm deeper every step until the
  // penetration check stopped the run at step 17 441 (may_continue in narrow_phase.cpp).
  constexpr int kSteps = 25000;
  struct Case {
    double range;
    std::size_t mesh_contacts, cached;  // at least, in all and over the last 5000 steps
  };
  for (const Case& k :
       {Case{WorldSettings{}.contact_range, 60000, 150000}, Case{0.0, 40000, 100000}}) {
    SCOPED_TRACE(k.range);
    World with = scene(true, k.range), without = scene(false, k.range);
    std::size_t cached = 0, mesh_contacts = 0;
    for (int i = 0; i < kSteps; ++i) {
      ASSERT_TRUE(with.step().ok());
      ASSERT_TRUE(without.step().ok());
      if (i >= kSteps - 5000) cached += with.stats().cached_pairs;
      EXPECT_EQ(without.stats().cached_pairs, 0u);
      for (const Contact& c : with.contacts()) mesh_contacts += c.a != 0 && c.b != 0;
      if (i % 100 == 99)
        ASSERT_EQ(with.state_hash(), without.state_hash()) << "after step " << i + 1;
      if (i == 15000)  // the obstacles moved by hand: the cache must see fixed bodies move
        for (World* w : {&with, &without}) {
          BodyState floor = w->state(1);  // raised into the pile by 0.3 mm
          floor.position.z += 3e-4;
          w->set_state(1, floor);
          BodyState funnel = w->state(0);  // slid by 0.2 mm and turned by 1e-4 rad
          funnel.position.x += 2e-4;
          funnel.orientation =
              normalized(Quat::from_axis_angle({0, 0, 1}, 1e-4) * funnel.orientation);
          w->set_state(0, funnel);
        }
    }
    // The granulates touch each other and the floor (85 000 such contacts in all with the
    // default range, 52 000 at ε = 0), and in the last 5000 steps ~30–50 mesh pairs per step come
    // from the cache (243 000 and 168 000).
    EXPECT_GT(mesh_contacts, k.mesh_contacts);
    EXPECT_GT(cached, k.cached);
  }
}

// Lazy world geometry (a free mesh's world vertices and box, and its triangle boxes, made only in
// a step whose narrow phase reads them) changes nothing: spheres and granulates thrown about in
// the SPEC §6 funnel, closed by a floor, evolve bit for bit the same with both lazy, with only the
// vertices lazy and with neither, with the floor moved by hand under the pile, a kinematic plate
// sweeping through it, and one granulate whose shape has a vertex that no triangle uses (its box
// must still be its triangles' union: its triangle boxes are made with its vertices).
TEST(Determinism, LazyWorldGeometryChangesNoContact) {
  auto scene = [](bool lazy_vertices, bool lazy_boxes) {
    WorldSettings s;
    s.threads = 1;
    s.dt = 1e-5;
    s.lazy_world_vertices = lazy_vertices;
    s.lazy_triangle_boxes = lazy_boxes;
    s.energy_blowup_factor = 0;  // the plate does work
    World w = test::funnel_world(s, test::subdivided(value(make_hopper(HopperParams{})), 1), 4);
    Random rng(91);
    test::add_funnel_lattice(w, rng, 5, 1.0, 40.0, [](int ix, int iy, int iz) {
      return (ix + 2 * iy + iz) % 5 == 0 ? 0 : ((ix + iy + iz) % 2 ? 10 : 20);
    });
    TriangleMesh odd = value(make_granulate({.radius = 0.0052, .triangles = 20, .seed = 5}));
    odd.vertices.push_back({0.0, 0.0, 0.004});  // inside the granulate, on no triangle
    BodyDesc d;
    d.position = {0.0, 0.0, 0.16};
    d.velocity = {0.0, 0.0, -1.0};
    const auto odd_shape = w.add_mesh_shape(odd, "odd granulate");
    EXPECT_TRUE(odd_shape.has_value());
    EXPECT_TRUE(w.add_mesh(*odd_shape, d).has_value());
    BodyDesc plate;
    plate.name = "sweeper";
    plate.motion = Motion::kinematic;
    plate.position = {-0.06, 0.0, 0.03};
    plate.velocity = {0.3, 0.0, 0.0};
    const auto box = w.add_mesh_shape(value(make_box({0.004, 0.03, 0.01}, 1)), "sweeper");
    EXPECT_TRUE(box.has_value());
    EXPECT_TRUE(w.add_mesh(*box, plate).has_value());
    return w;
  };
  World lazy = scene(true, true), boxes = scene(true, false), eager = scene(false, false);
  constexpr int kSteps = 20000;  // 0.2 s: the bodies fall, bounce and pile up on the floor
  std::size_t boxed_lazy = 0, placed_lazy = 0, boxed_boxes = 0, placed_boxes = 0;
  std::size_t boxed_eager = 0, placed_eager = 0, contacts = 0;
  for (int i = 0; i < kSteps; ++i) {
    ASSERT_TRUE(lazy.step().ok());
    ASSERT_TRUE(boxes.step().ok());
    ASSERT_TRUE(eager.step().ok());
    boxed_lazy += lazy.stats().boxed_meshes;
    placed_lazy += lazy.stats().placed_meshes;
    boxed_boxes += boxes.stats().boxed_meshes;
    placed_boxes += boxes.stats().placed_meshes;
    boxed_eager += eager.stats().boxed_meshes;
    placed_eager += eager.stats().placed_meshes;
    for (const Contact& c : lazy.contacts()) contacts += c.a > 2 && c.b > 2;
    if (i % 100 == 99) {
      ASSERT_EQ(lazy.state_hash(), eager.state_hash()) << "after step " << i + 1;
      ASSERT_EQ(boxes.state_hash(), eager.state_hash()) << "after step " << i + 1;
    }
    if (i == 12000)  // the floor slid under the pile by hand
      for (World* w : {&lazy, &boxes, &eager}) {
        BodyState st = w->state(1);
        st.position.x += 0.01;
        w->set_state(1, st);
      }
  }
  // Eagerly every moving mesh (the granulates, the odd one and the plate) every step; lazily
  // fewer, as much of the time many granulates are clear of everything (46 % of the triangle
  // boxes here). Their vertices are made nearly as often (98 %): a granulate anywhere in the
  // funnel's box is in a pair with it, whose search reads them (LazyWorldVerticesHoldTheirBoxes
  // has bodies apart from everything). A mesh's triangle boxes are made after its vertices, and
  // when only the vertices are lazy, with them.
  EXPECT_EQ(placed_eager, kSteps * (36u + 1u + 1u));
  EXPECT_EQ(boxed_eager, placed_eager);
  EXPECT_LT(placed_lazy, placed_eager);
  EXPECT_EQ(placed_boxes, placed_lazy);
  EXPECT_EQ(boxed_boxes, placed_boxes);
  EXPECT_LT(boxed_lazy, boxed_eager * 3 / 5);
  EXPECT_LE(boxed_lazy, placed_lazy);
  EXPECT_GT(boxed_lazy, static_cast<std::size_t>(kSteps) * 2);  // the odd one and the plate
  // Particle–particle contacts form and break throughout (8762 contact-steps here).
  EXPECT_GT(contacts, 5000u);
}

// A free mesh's world vertices wait for the narrow phase, and the box that stands in for its box
// until then (the box it had when its vertices were last made, carried along by the motion since,
// within its bounding sphere's box) holds it: 27 granulates spinning at 300 rad/s fall apart from
// everything, with none of them placed, until their columns close in on each other and they land
// on a floor, bit for bit as with the vertices made every step.
TEST(Determinism, LazyWorldVerticesHoldTheirBoxes) {
  auto scene = [](bool lazy) {
    WorldSettings s;
    s.threads = 1;
    s.dt = 1e-5;
    s.lazy_world_vertices = lazy;
    s.domain = {{-0.2, -0.2, -0.1}, {0.2, 0.2, 0.2}};
    World w = test::make_world(s, test::material(1e4, 0.2, 0.4, 0.05));
    add_floor(w, 0.2);
    Random rng(17);
    for (int iz = 0; iz < 3; ++iz)
      for (int iy = 0; iy < 3; ++iy)
        for (int ix = 0; ix < 3; ++ix) {
          // 14 mm apart, 4 mm between bounding spheres: the outer columns close in at 0.05 m/s.
          BodyDesc d;
          d.position = {(ix - 1) * 0.014, (iy - 1) * 0.014, 0.03 + iz * 0.014};
          d.velocity = {-(ix - 1) * 0.05, -(iy - 1) * 0.05, 0.0};
          d.angular_velocity = rng.unit_vector() * 300.0;
          test::add_granulate(w, d, 0.005, 20, rng.next_u64());
        }
    return w;
  };
  World lazy = scene(true), eager = scene(false);
  constexpr int kSteps = 10000;  // 0.1 s: they meet from ~0.02 s on and land at ~0.06 s
  std::size_t placed_early = 0, placed = 0, contacts = 0;
  for (int i = 0; i < kSteps; ++i) {
    ASSERT_TRUE(lazy.step().ok());
    ASSERT_TRUE(eager.step().ok());
    ASSERT_EQ(eager.stats().placed_meshes, 27u);
    if (i < 1000) placed_early += lazy.stats().placed_meshes;  // the gaps are still > 3 mm
    placed += lazy.stats().placed_meshes;
    contacts += lazy.contacts().size();
    if (i % 50 == 49) ASSERT_EQ(lazy.state_hash(), eager.state_hash()) << "after step " << i + 1;
  }
  EXPECT_EQ(placed_early, 0u);
  EXPECT_GT(placed, 0u);
  EXPECT_LT(placed, 27u * kSteps / 2);
  EXPECT_GT(contacts, 1000u);  // the granulates touch each other and the floor
}

// The lazy world vertices on two threads: 512 granulates (the narrow phase's pairs go to the
// threads from 512 bodies) thrown at each other over a floor, where both threads ask for the
// same bodies' vertices in the same step, give the bits of one thread and place the same bodies.
TEST(Determinism, LazyWorldVerticesOnTwoThreads) {
  auto scene = [](int threads) {
    WorldSettings s;
    s.threads = threads;
    s.dt = 1e-5;
    s.domain = {{-0.2, -0.2, -0.1}, {0.2, 0.2, 0.3}};
    World w = test::make_world(s, test::material(1e4, 0.2, 0.4, 0.05));
    add_floor(w, 0.3);
    Random rng(29);
    for (int iz = 0; iz < 8; ++iz)
      for (int iy = 0; iy < 8; ++iy)
        for (int ix = 0; ix < 8; ++ix) {
          BodyDesc d;
          d.position = {(ix - 3.5) * 0.012, (iy - 3.5) * 0.012, 0.01 + iz * 0.012};
          d.velocity = rng.unit_vector() * 1.0;
          d.angular_velocity = rng.unit_vector() * 50.0;
          test::add_granulate(w, d, 0.005, 10, rng.next_u64());
        }
    return w;
  };
  World one = scene(1), two = scene(2);
  std::size_t placed = 0, contacts = 0;
  for (int i = 0; i < 1500; ++i) {
    ASSERT_TRUE(one.step().ok());
    ASSERT_TRUE(two.step().ok());
    ASSERT_EQ(one.stats().placed_meshes, two.stats().placed_meshes) << "step " << i + 1;
    ASSERT_GE(two.stats().candidate_pairs, 64u);  // the pairs go to the threads
    placed += two.stats().placed_meshes;
    contacts += two.contacts().size();
    if (i % 100 == 99) ASSERT_EQ(one.state_hash(), two.state_hash()) << "after step " << i + 1;
  }
  // Some are apart from everything at times (446 000 of the 768 000 placed here), and they
  // collide throughout (13 592 contact-steps).
  EXPECT_GT(placed, 0u);
  EXPECT_LT(placed, 512u * 1500u);
  EXPECT_GT(contacts, 10000u);
}

// The triangle cache (a sphere's candidate triangles of a fixed mesh kept between steps) gives
// the tree's own answer: spheres thrown about in the SPEC §6 funnel, closed by a floor, evolve
// bit for bit the same with and without it, and most queries are answered from it.
TEST(Determinism, TriangleCacheChangesNoContact) {
  auto scene = [](bool cache) {
    WorldSettings s;
    s.threads = 1;
    s.dt = 2e-5;
    s.triangle_cache = cache;
    // The floor in 1 cm squares: the spheres pile up on it.
    World w = test::funnel_world(s, value(make_hopper(HopperParams{})), 30);
    Random rng(5);
    // 3 x 3 columns of 6, inside the funnel (half-width 25 mm at the outlet, 53 mm at 50 mm).
    for (int iz = 0; iz < 6; ++iz)
      for (int iy = 0; iy < 3; ++iy)
        for (int ix = 0; ix < 3; ++ix) {
          BodyDesc d;
          d.position = Vec3{(ix - 1) * 0.024, (iy - 1) * 0.024, 0.05 + iz * 0.024};
          d.velocity = rng.unit_vector() * 0.5;
          EXPECT_TRUE(w.add_sphere(rng.uniform(0.008, 0.011), d).has_value());
        }
    return w;
  };
  World with = scene(true), without = scene(false);
  constexpr std::size_t kSteps = 15000;  // 0.3 s: the spheres fall, bounce and pile up
  std::size_t cached = 0, contacts = 0;
  for (int i = 0; i < kSteps; ++i) {
    ASSERT_TRUE(with.step().ok());
    ASSERT_TRUE(without.step().ok());
    cached += with.stats().cached_queries;
    EXPECT_EQ(without.stats().cached_queries, 0u);
    contacts += with.contacts().size();
    if (i % 500 == 499)
      ASSERT_EQ(with.state_hash(), without.state_hash()) << "after step " << i + 1;
    if (i == 9000)  // a fixed body moved by hand: the cache must not keep its old triangles
      for (World* w : {&with, &without}) {
        BodyState st = w->state(1);  // the floor, slid by 2.5 of its squares under the pile
        st.position.x += 0.025;
        w->set_state(1, st);
      }
  }
  EXPECT_GT(contacts, kSteps * 20u);  // on average more than 20 contacts per step (30 here)
  EXPECT_GT(cached, kSteps * 30u);    // the cache answers most sphere–obstacle queries (52)
}

TEST(Determinism, MirrorSymmetricSceneStaysSymmetric) {
  // Spheres placed and launched symmetrically about x = 0 collide with each other, with their
  // mirror images and with the floor. Sphere–sphere contacts are computed with exactly
  // antisymmetric formulas and per-body sums are exact (fixed point), so only the sphere–floor
  // closest points carry round-off asymmetry (1e-18 m); after 20000 steps of collisions the
  // mirror images agree to 1e-12 m and 1e-9 m/s.
  WorldSettings s;
  s.dt = 5e-6;
  World w = test::make_world(s, test::material(1e4, 0.2, 0.5, 0.02));
  add_floor(w, 0.3);
  Random rng(99);
  std::vector<std::pair<BodyId, BodyId>> mirror;
  std::vector<std::pair<Vec3, double>> placed;  // no overlap at the start
  while (mirror.size() < 60) {
    const double r = rng.uniform(0.003, 0.006);
    const Vec3 p{rng.uniform(r + 0.0005, 0.06), rng.uniform(-0.03, 0.03), rng.uniform(0.01, 0.1)};
    bool free_spot = true;
    for (const auto& [q, rq] : placed)
      free_spot = free_spot && distance(p, q) > r + rq + 0.0011 &&
                  distance(Vec3{-p.x, p.y, p.z}, q) > r + rq + 0.0011;
    if (!free_spot) continue;
    placed.emplace_back(p, r);
    placed.emplace_back(Vec3{-p.x, p.y, p.z}, r);
    const Vec3 v{rng.uniform(-1, 0.2), rng.uniform(-0.3, 0.3), rng.uniform(-1, 0)};
    const Vec3 om{rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5)};
    BodyDesc d;
    d.position = p;
    d.velocity = v;
    d.angular_velocity = om;
    const BodyId a = *w.add_sphere(r, d);
    // Mirror x -> -x: positions and velocities flip x; angular velocity is a pseudovector:
    // its y and z flip.
    d.position = {-p.x, p.y, p.z};
    d.velocity = {-v.x, v.y, v.z};
    d.angular_velocity = {om.x, -om.y, -om.z};
    const BodyId b = *w.add_sphere(r, d);
    mirror.emplace_back(a, b);
  }
  std::size_t contacts = 0;
  for (int i = 0; i < 20000; ++i) {
    const StepStatus st = w.step();
    ASSERT_TRUE(st.ok()) << st.message;
    contacts += w.contacts().size();
  }
  EXPECT_GT(contacts, 10000u);
  for (auto [a, b] : mirror) {
    const BodyState& sa = w.state(a);
    const BodyState& sb = w.state(b);
    EXPECT_NEAR(sa.position.x, -sb.position.x, 1e-12);
    EXPECT_NEAR(sa.position.y, sb.position.y, 1e-12);
    EXPECT_NEAR(sa.position.z, sb.position.z, 1e-12);
    EXPECT_NEAR(sa.velocity.x, -sb.velocity.x, 1e-9);
    EXPECT_NEAR(sa.velocity.z, sb.velocity.z, 1e-9);
    EXPECT_NEAR(sa.angular_velocity.x, sb.angular_velocity.x, 1e-6);
    EXPECT_NEAR(sa.angular_velocity.y, -sb.angular_velocity.y, 1e-6);
  }
}

}  // namespace
}  // namespace tridem
