// The world's bookkeeping: bad input refused with a message, the domain, step statuses, the
// accelerated contact search against a brute-force oracle, free fall, the profile.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "scenes.hpp"

namespace tridem {
namespace {

using test::add_cube;
using test::add_floor;
using test::add_sphere;
using test::value;

TEST(World, RefusesBadBodiesWithAMessage) {
  World w = test::make_world(WorldSettings{});
  BodyDesc d;
  d.name = "ball";
  auto neg = w.add_sphere(-1.0, d);
  ASSERT_FALSE(neg.has_value());
  EXPECT_NE(neg.error().message.find("radius"), std::string::npos) << neg.error().message;
  EXPECT_NE(neg.error().message.find("ball"), std::string::npos);
  EXPECT_FALSE(w.add_sphere(std::nan(""), d).has_value());
  d.material = 7;
  auto mat = w.add_sphere(0.01, d);
  ASSERT_FALSE(mat.has_value());
  EXPECT_NE(mat.error().message.find("material"), std::string::npos);
  d.material = 0;
  d.orientation = {2, 0, 0, 0};
  auto q = w.add_sphere(0.01, d);
  ASSERT_FALSE(q.has_value());
  EXPECT_NE(q.error().message.find("orientation"), std::string::npos);
  d.orientation = {};
  d.velocity = {0, std::nan(""), 0};
  EXPECT_FALSE(w.add_sphere(0.01, d).has_value());
  d.velocity = {};

  // An open mesh: only an obstacle; an inverted one: refused, naming the source.
  TriangleMesh box = value(make_box({1, 1, 1}));
  TriangleMesh open = box;
  open.triangles.pop_back();
  auto open_shape = w.add_mesh_shape(open, "open.stl");
  ASSERT_TRUE(open_shape.has_value());
  auto free_open = w.add_mesh(*open_shape, d);
  ASSERT_FALSE(free_open.has_value());
  EXPECT_NE(free_open.error().message.find("open.stl"), std::string::npos);
  d.motion = Motion::fixed;
  EXPECT_TRUE(w.add_mesh(*open_shape, d).has_value());
  TriangleMesh inverted = box;
  for (auto& t : inverted.triangles) std::swap(t[1], t[2]);
  auto inv = w.add_mesh_shape(inverted, "inverted.stl");
  ASSERT_FALSE(inv.has_value());
  EXPECT_NE(inv.error().message.find("inverted.stl"), std::string::npos);
  EXPECT_FALSE(w.add_mesh(99, d).has_value());
}

TEST(World, AKinematicPlateHitsASphereAsTheSphereHitsTheSamePlateFixed) {
  // Galilean invariance, the oracle for a moving obstacle: a plate (kinematic, velocity u, not
  // at the origin) striking a sphere at rest must give the sphere, relative to the plate, the
  // motion it gets striking the fixed plate with velocity −u. Without gravity, u oblique (the
  // friction acts too); 0.08 s covers the approach (0.04 s) and the whole impact (1.7 ms). The
  // two runs differ only in the round-off of their absolute coordinates (~1e-17 m at 0.1 m),
  // which the impact's steps amplify to 1e-14 m and 1.4e-13 m/s (measured); the tolerance of
  // 1e-11 m and m/s leaves a hundredfold margin. The sphere queries the moving plate's tree in the
  // plate's frame: with a frame kept from an earlier step it misses the plate altogether.
  const Vec3 u{0.3, 0.1, 1.0};
  const Vec3 centre{0.0, 0.01, 0.05};
  struct Run {
    Vec3 position, velocity;
  };
  auto run = [&](bool kinematic) {
    WorldSettings s;
    s.gravity = {0, 0, 0};
    s.dt = 2e-5;
    s.energy_blowup_factor = 0;  // the plate does work: the sphere's energy comes from nothing
    World w = test::make_world(s);
    auto shape = w.add_mesh_shape(value(make_box({0.2, 0.2, 0.02}, 2)), "plate");
    EXPECT_TRUE(shape.has_value());
    BodyDesc d;
    d.name = "plate";
    d.motion = kinematic ? Motion::kinematic : Motion::fixed;
    d.position = {-0.05, 0.02, -0.01};  // its top face in z = 0
    if (kinematic) d.velocity = u;
    auto plate = w.add_mesh(*shape, d);
    EXPECT_TRUE(plate.has_value());
    const BodyId ball = add_sphere(w, 0.01, centre, kinematic ? Vec3{} : -u);
    std::string trouble;
    while (w.time() < 0.08 && trouble.empty()) trouble = w.step().message;
    EXPECT_EQ(trouble, "");
    const Vec3 moved = kinematic ? w.time() * u : Vec3{};
    return Run{w.state(ball).position - moved, w.state(ball).velocity - (kinematic ? u : Vec3{})};
  };
  const Run moving = run(true), fixed = run(false);
  EXPECT_GT(fixed.velocity.z, 0.5);  // it bounced (0.75 m/s: restitution ~0.73 at ζ = 0.1)
  EXPECT_LT(distance(moving.position, fixed.position), 1e-11);
  EXPECT_LT(distance(moving.velocity, fixed.velocity), 1e-11);
}

TEST(World, FreeFallMatchesTheIntegratorsClosedForm) {
  // Semi-implicit Euler under constant g: v_n = v0 + n dt g exactly and
  // x_n = x0 + n dt v0 + g dt² n(n+1)/2, to the round-off of n additions (n eps |x|).
  WorldSettings s;
  s.dt = 1e-4;
  World w = test::make_world(s);
  const Vec3 x0{0.1, -0.2, 3.0}, v0{0.5, 0.0, 2.0};
  const BodyId b = add_sphere(w, 0.01, x0, v0);
  const int n = 5000;
  for (int i = 0; i < n; ++i) ASSERT_TRUE(w.step().ok());
  const Vec3 gv = s.gravity;
  const Vec3 x = x0 + (n * s.dt) * v0 + (s.dt * s.dt * n * (n + 1) / 2.0) * gv;
  const Vec3 v = v0 + (n * s.dt) * gv;
  EXPECT_LT(distance(w.state(b).position, x), 1e-11);
  EXPECT_LT(distance(w.state(b).velocity, v), 1e-11);
  // ... which converges to the exact parabola with the first-order offset g dt t / 2.
  const double t = n * s.dt;
  EXPECT_NEAR(w.state(b).position.z, x0.z + v0.z * t - 9.81 * t * t / 2 - 9.81 * s.dt * t / 2,
              1e-11);
  EXPECT_NEAR(w.time(), t, 1e-12);
}

TEST(World, BodiesLeavingTheDomainAreRemovedAndReported) {
  WorldSettings s;
  s.gravity = {0, 0, 0};
  s.dt = 1e-3;
  s.domain = {{-1, -1, -1}, {1, 1, 1}};
  World w = test::make_world(s);
  const BodyId stay = add_sphere(w, 0.01, {0, 0, 0});
  const BodyId leave = add_sphere(w, 0.01, {0.95, 0, 0}, {10, 0, 0});
  bool reported = false;
  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE(w.step().ok());
    for (BodyId r : w.stats().removed) reported = reported || r == leave;
  }
  EXPECT_TRUE(reported);
  EXPECT_FALSE(w.active(leave));
  EXPECT_TRUE(w.active(stay));
}

TEST(World, ARemovalNeitherRebuildsTheNeighbourListNorKeepsTheRemovedBodysPairs) {
  // Two spheres 0.5 mm apart, one drifting out through the domain's wall at 0.1 m/s: it leaves
  // after ~20 steps of 1e-4 s, having moved 0.2 mm, under half the skin (ε = 1 mm): the Verlet
  // list is not rebuilt for the removal (it was, when removed bodies left it), and neither the
  // candidates nor the contacts hold the removed body from then on.
  WorldSettings s;
  s.gravity = {0, 0, 0};
  s.dt = 1e-4;
  s.domain = {{-1, -1, -1}, {1, 1, 1}};
  World w = test::make_world(s, test::material(1e-6));  // a stiffness too soft to push apart
  const BodyId stay = add_sphere(w, 0.002, {0.9953, 0, 0});
  const BodyId leave = add_sphere(w, 0.002, {0.9998, 0, 0}, {0.1, 0, 0});
  int removed_at = -1;
  BodyState at_removal;
  for (int i = 0; i < 40; ++i) {
    ASSERT_TRUE(w.step().ok());
    const StepStats& st = w.stats();
    if (i > 0) EXPECT_FALSE(st.neighbour_list_rebuilt) << "step " << i;
    for (BodyId r : st.removed)
      if (r == leave) removed_at = i, at_removal = w.state(leave);
    if (removed_at < 0) {
      EXPECT_EQ(st.candidate_pairs, 1u) << "step " << i;
      EXPECT_EQ(w.contacts().size(), 1u) << "step " << i;
    } else if (i > removed_at) {
      EXPECT_EQ(st.candidate_pairs, 0u) << "step " << i;
      EXPECT_TRUE(w.contacts().empty()) << "step " << i;
    }
  }
  EXPECT_GT(removed_at, 10);
  EXPECT_FALSE(w.active(leave));
  EXPECT_TRUE(w.active(stay));
  // A removed body is no longer moved: its state is the one it left with.
  EXPECT_EQ(w.state(leave).position, at_removal.position);
  EXPECT_EQ(w.state(leave).orientation, at_removal.orientation);
}

TEST(World, ARestoreBringsARemovedBodyBackIntoTheStep) {
  // The step keeps its lists of moving bodies, particles and obstacles until the active flags
  // change (a removal, a restore; bodies are added only before the first step). A state saved
  // before a body left, restored after it left, must put it back into every list: the steps
  // after the restore give the same state as the first run's.
  WorldSettings s;
  s.gravity = {0, 0, -1};
  s.dt = 1e-4;
  s.domain = {{-1, -1, -1}, {1, 1, 1}};
  World w = test::make_world(s, test::material(1e-6));
  add_sphere(w, 0.002, {0.9953, 0, 0});
  const BodyId leave = add_sphere(w, 0.002, {0.9998, 0, 0}, {0.1, 0, 0});
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(w.step().ok());
  std::vector<unsigned char> saved;
  w.save_state(saved);
  for (int i = 0; i < 40; ++i) ASSERT_TRUE(w.step().ok());
  const std::uint64_t first_run = w.state_hash();
  const BodyState first_leave = w.state(leave);
  ASSERT_FALSE(w.active(leave));  // it left during the 40 steps
  ASSERT_TRUE(w.restore_state(saved.data(), saved.size()).has_value());
  ASSERT_TRUE(w.active(leave));
  for (int i = 0; i < 40; ++i) ASSERT_TRUE(w.step().ok());
  EXPECT_FALSE(w.active(leave));
  EXPECT_EQ(w.state(leave).position, first_leave.position);
  EXPECT_EQ(w.state_hash(), first_run);
}

TEST(World, StepReportsNonFiniteStatesNamingTheBody) {
  WorldSettings s;
  World w = test::make_world(s);
  add_sphere(w, 0.01, {0, 0, 0});
  const BodyId bad = add_sphere(w, 0.01, {1, 0, 0});
  ASSERT_TRUE(w.step().ok());
  BodyState st = w.state(bad);
  st.velocity.x = std::nan("");
  w.set_state(bad, st);
  const StepStatus status = w.step();
  EXPECT_EQ(status.code, StepCode::non_finite);
  EXPECT_EQ(status.body, bad);
  EXPECT_EQ(status.step, 2u);
  EXPECT_NE(status.message.find("step 2"), std::string::npos) << status.message;
  EXPECT_NE(status.message.find("body 1"), std::string::npos) << status.message;
}

TEST(World, StepReportsDeepPenetrationAndEnergyBlowUp) {
  {  // two spheres started deep inside each other
    WorldSettings s;
    s.gravity = {0, 0, 0};
    World w = test::make_world(s);
    add_sphere(w, 0.01, {0, 0, 0});
    add_sphere(w, 0.01, {0.012, 0, 0});
    const StepStatus status = w.step();
    EXPECT_EQ(status.code, StepCode::deep_penetration);
    EXPECT_NE(status.message.find("overlap"), std::string::npos) << status.message;
  }
  {  // a time step far too large for the contact stiffness: the energy explodes
    WorldSettings s;
    s.gravity = {0, 0, -9.81};
    s.dt = 1e-3;  // 50 times the contact period of 1e6 N/m on 3.7 g
    s.penetration_limit = 1.0;
    World w = test::make_world(s, test::material(1e6, 0.0));
    add_floor(w);
    add_sphere(w, 0.01, {0, 0, 0.0105});
    StepStatus status;
    for (int i = 0; i < 200 && status.ok(); ++i) status = w.step();
    EXPECT_TRUE(status.code == StepCode::energy_blow_up || status.code == StepCode::non_finite)
        << status.message;
    EXPECT_FALSE(status.message.empty());
  }
}

TEST(World, AutomaticTimeStepFollowsTheContactPeriodAndTheLever) {
  // SPEC §4: 0.05 of π sqrt(m_eff / k), m_eff = m/2 for particle pairs, and no particle moving
  // more than ε/10 per step at its free-fall speed over the scene's height.
  WorldSettings s;
  s.gravity = {0, 0, 0};
  World w = test::make_world(s, test::material(1e4));
  add_sphere(w, 0.005, {0, 0, 0});
  add_sphere(w, 0.005, {0.1, 0, 0});
  const double m = 4.0 / 3.0 * M_PI * 0.005 * 0.005 * 0.005 * 700;
  EXPECT_NEAR(w.auto_time_step(), 0.05 * M_PI * std::sqrt(m / 2 / 1e4), 1e-15);
  // A mesh particle's lever term shortens it.
  World wm = test::make_world(s, test::material(1e4));
  add_cube(wm, 0.01, {0, 0, 0});
  const double mc = 1e-6 * 700, ic = mc * 2e-4 / 12;  // I = m a²/6 = m (2a²)/12
  const double lever = std::sqrt(3.0) * 0.005;
  const double m_lever = 1.0 / (1.0 / mc + lever * lever / ic);
  EXPECT_NEAR(wm.auto_time_step(), 0.05 * M_PI * std::sqrt(m_lever / 1e4),
              1e-9 * wm.auto_time_step());
}

TEST(World, ContactSearchMatchesABruteForceOracle) {
  // Random granulates and spheres near each other: every body pair whose exact distance (over all
  // triangle pairs, or sphere–triangle, or centre distance) is below ε has a contact after the
  // first step, and no other pair has one. Poses are drawn so many pairs are near the range.
  WorldSettings s;
  s.gravity = {0, 0, 0};
  s.dt = 1e-9;  // the step barely moves anything: the contacts are those of the start
  s.penetration_limit = 1.0;
  World w = test::make_world(s);
  add_floor(w, 0.2, 4);
  Random rng(5);
  for (int i = 0; i < 60; ++i) {
    BodyDesc d;
    d.position = {rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03), rng.uniform(0.0, 0.03)};
    d.orientation = Quat::from_axis_angle(rng.unit_vector(), rng.uniform(0, 6.3));
    if (i % 2) {
      auto mesh = make_granulate({.radius = 0.005, .triangles = 20, .seed = rng.next_u64()});
      ASSERT_TRUE(w.add_mesh(*w.add_mesh_shape(value(std::move(mesh)), "g"), d).has_value());
    } else {
      ASSERT_TRUE(w.add_sphere(rng.uniform(0.002, 0.006), d).has_value());
    }
  }
  (void)w.step();  // random starts may overlap deeply: the status is not the point here
  const double eps = s.contact_range;
  std::set<std::pair<BodyId, BodyId>> found, expected;
  for (const Contact& c : w.contacts()) found.insert(std::minmax(c.a, c.b));
  auto tris = [&](BodyId b) { return test::world_triangles(w, b); };
  // The floor is fixed (its frame is the mesh's own), the others free (principal frames):
  // world_vertices handles both.
  for (BodyId a = 0; a < w.body_count(); ++a)
    for (BodyId b = a + 1; b < w.body_count(); ++b) {
      if (w.motion(a) != Motion::free && w.motion(b) != Motion::free) continue;
      double d = 1e9;
      const bool sa = w.kind(a) == BodyKind::sphere, sb = w.kind(b) == BodyKind::sphere;
      if (sa && sb) {
        d = distance(w.state(a).position, w.state(b).position) - w.radius(a) - w.radius(b);
      } else if (sa || sb) {
        const BodyId sp = sa ? a : b, me = sa ? b : a;
        for (const Triangle& t : tris(me))
          d = std::min(d, distance(closest_point_on_triangle(w.state(sp).position, t),
                                   w.state(sp).position) -
                              w.radius(sp));
      } else {
        const auto ta = tris(a), tb = tris(b);
        for (const Triangle& x : ta)
          for (const Triangle& y : tb) d = std::min(d, closest_points(x, y).distance);
      }
      // Pairs within 1e-12 m of the range are ambiguous in floating point; none is drawn here.
      if (d < eps) expected.insert({a, b});
    }
  EXPECT_GT(expected.size(), 10u);
  EXPECT_EQ(found, expected);
  EXPECT_GT(w.stats().triangle_pairs_culled, w.stats().triangle_pairs_tested);
  const StepProfile& p = w.profile();
  EXPECT_GE(p.narrow_phase, 0.0);
  EXPECT_GT(p.total(), 0.0);
}

// Spheres against obstacles of three shapes, placed off the axes (so that a bound of one axis
// used for another changes the answer): every sphere within ε of an obstacle's triangles has a
// contact with it after the first step, and no other has one. 701 spheres, above the size from
// which the obstacles' box tests run in threads, and odd (a last one without a partner in the
// packed test); on one and two threads.
TEST(World, SpheresAgainstObstaclesMatchABruteForceOracle) {
  for (const int threads : {1, 2}) {
    SCOPED_TRACE(threads);
    WorldSettings s;
    s.threads = threads;
    s.gravity = {0, 0, 0};
    s.dt = 1e-9;  // the step barely moves anything: the contacts are those of the start
    s.penetration_limit = 1.0;
    World w = test::make_world(s);
    const struct {
      Vec3 size, centre;
    } boxes[3] = {{{0.02, 0.05, 0.03}, {0.031, -0.012, 0.018}},
                  {{0.06, 0.012, 0.02}, {-0.024, 0.043, -0.011}},
                  {{0.015, 0.015, 0.07}, {-0.05, -0.047, 0.004}}};
    std::vector<BodyId> obstacles;
    for (const auto& b : boxes) {
      TriangleMesh m = value(make_box(b.size, 2));
      scale_and_translate(m, 1.0, b.centre);
      obstacles.push_back(test::add_obstacle(w, m, "box"));
    }
    const double eps = s.contact_range;
    Random rng(17);
    std::set<std::pair<BodyId, BodyId>> expected;
    while (w.body_count() < obstacles.size() + 700) {
      // Around one of the boxes, within 8 mm of its faces.
      const auto& around = boxes[w.body_count() % 3];
      const Vec3 reach = 0.5 * around.size + Vec3{0.008, 0.008, 0.008};
      const Vec3 c =
          around.centre + Vec3{rng.uniform(-reach.x, reach.x), rng.uniform(-reach.y, reach.y),
                               rng.uniform(-reach.z, reach.z)};
      const double r = rng.uniform(0.002, 0.005);
      // The gap to each obstacle: to its nearest triangle, from outside it (a centre inside a
      // box is not drawn), away from ε by more than the rounding of the search's bounds.
      bool ok = true;
      std::vector<BodyId> near;
      for (std::size_t o = 0; o < obstacles.size(); ++o) {
        const Vec3 h = 0.5 * boxes[o].size, q = c - boxes[o].centre;
        if (std::abs(q.x) < h.x && std::abs(q.y) < h.y && std::abs(q.z) < h.z) ok = false;
        double d = 1e9;
        for (const Triangle& t : test::world_triangles(w, obstacles[o]))
          d = std::min(d, distance(closest_point_on_triangle(c, t), c) - r);
        if (std::abs(d - eps) < 1e-9) ok = false;
        if (d < eps) near.push_back(obstacles[o]);
      }
      if (!ok) continue;
      BodyDesc d;
      d.position = c;
      const BodyId id = *w.add_sphere(r, d);
      for (const BodyId o : near) expected.insert(std::minmax(o, id));
    }
    // The last one (the packed test's odd one out on one thread) half sunk into the first
    // box's +x face.
    BodyDesc last;
    last.position = boxes[0].centre + Vec3{0.5 * boxes[0].size.x + 0.001, 0.0, 0.0};
    expected.insert({obstacles[0], *w.add_sphere(0.002, last)});
    (void)w.step();  // spheres may overlap each other deeply: the status is not the point
    std::set<std::pair<BodyId, BodyId>> found;
    for (const Contact& c : w.contacts())
      if (w.motion(c.a) == Motion::fixed || w.motion(c.b) == Motion::fixed)
        found.insert(std::minmax(c.a, c.b));
    EXPECT_GT(expected.size(), 200u) << expected.size();
    EXPECT_EQ(found, expected);
  }
}

// In one step a sphere's box enters a floor's box while another's leaves it: the
// particle–obstacle candidates are as many as before but not the same, and the entering sphere
// has its contact at once (the broad phase keeps its merged list only while neither list of
// pairs changed).
TEST(World, ASphereEnteringAnObstaclesBoxAsAnotherLeavesGetsItsContact) {
  WorldSettings s;
  s.gravity = {0, 0, 0};
  s.dt = 1e-4;
  World w = test::make_world(s);
  const BodyId floor = add_floor(w, 0.1);  // top face z = 0; its box grown by ε = 1 mm
  // Boxes 0.05 mm outside (a) and inside (b) the floor's grown box, moving 0.1 mm per step.
  const double r = 0.005, edge = r + s.contact_range;
  const BodyId a = add_sphere(w, r, {0.02, 0, edge + 5e-5}, {0, 0, -1});
  const BodyId b = add_sphere(w, r, {-0.02, 0, edge - 5e-5}, {0, 0, 1});
  auto with_floor = [&](BodyId i) {
    for (const Contact& c : w.contacts())
      if (std::minmax(c.a, c.b) == std::minmax(i, floor)) return true;
    return false;
  };
  ASSERT_TRUE(w.step().ok());
  EXPECT_EQ(w.stats().candidate_pairs, 1u);  // b and the floor
  EXPECT_TRUE(with_floor(b));
  EXPECT_FALSE(with_floor(a));
  ASSERT_TRUE(w.step().ok());
  EXPECT_EQ(w.stats().candidate_pairs, 1u);  // a and the floor
  EXPECT_FALSE(w.stats().neighbour_list_rebuilt);
  EXPECT_TRUE(with_floor(a));  // its gap is 0.95 mm < ε
  EXPECT_FALSE(with_floor(b));
}

TEST(World, LargeMeshesAgainstAFineObstacleMatchABruteForceOracle) {
  // Icospheres of 320 triangles at random gaps from the inner walls of the SPEC §6 funnel cut
  // into 16 384 triangles, and from each other: pairs of large meshes, whose candidate pairs come
  // from a tree query per scanned triangle. Without the separating-plane culls the triangle
  // pairs tested are exactly the candidates of the box tests (counted by brute force); every
  // icosphere within ε of the funnel (exact distance over all triangle pairs) has a contact and
  // no other has, and the deepest contact's penetration is ε − d with d that distance. With the
  // culls (the funnel's face planes, GJK between the icospheres, the pair cache's raised
  // thresholds) the contacts are the same bits.
  const HopperParams hp;
  constexpr double kRadius = 0.015;
  auto scene = [&](bool planes) {
    WorldSettings s;
    s.gravity = {0, 0, 0};
    // One step of 1e-12 s moves a ball by ~(kε/m) dt² ~ 1e-21 m, below the last bit of its
    // coordinates: the contacts are those of the poses read back after the step.
    s.dt = 1e-12;
    s.penetration_limit = 1.0;
    s.separating_planes = planes;
    s.pair_cache = planes;
    World w = test::make_world(s);
    const BodyId hopper =
        test::add_obstacle(w, test::subdivided(value(make_hopper(hp)), 4), "hopper");
    EXPECT_EQ(hopper, 0u);
    EXPECT_EQ(w.shape_mesh(w.shape(hopper)).triangle_count(), 64u * 256u);
    auto ball = w.add_mesh_shape(value(make_icosphere(kRadius, 2)), "ball");
    EXPECT_TRUE(ball.has_value());
    const double eps = s.contact_range;
    const double slope = 0.5 * (hp.top_width - hp.outlet_width) / hp.height;  // inner faces
    Random rng(11);
    for (int i = 0; i < 12; ++i) {
      // Against the inner face x = a(z) of the +x wall, turned to one of the four walls, at a
      // gap of −0.3 ε .. 1.5 ε along its inward normal (the icosphere lies within its sphere).
      const double z = rng.uniform(0.04, 0.1);
      const double a = 0.5 * hp.outlet_width + slope * z;
      const Vec3 n = normalized(Vec3{-1.0, 0.0, slope});
      const Vec3 p = Vec3{a, rng.uniform(-0.4 * a, 0.4 * a), z} +
                     n * (kRadius + rng.uniform(-0.3 * eps, 1.5 * eps));
      BodyDesc d;
      d.position = rotate(Quat::from_axis_angle({0, 0, 1}, 0.5 * M_PI * (i % 4)), p);
      d.orientation = Quat::from_axis_angle(rng.unit_vector(), rng.uniform(0, 6.3));
      EXPECT_TRUE(w.add_mesh(*ball, d).has_value());
    }
    (void)w.step();
    return w;
  };
  World w = scene(false), culled = scene(true);
  const double eps = w.settings().contact_range;  // also the candidate boxes' margin
  auto tris = [&](BodyId b) { return test::world_triangles(w, b); };
  std::vector<std::vector<Triangle>> world(w.body_count());
  std::vector<std::vector<Aabb>> boxes(w.body_count()), local(w.body_count());
  for (BodyId b = 0; b < w.body_count(); ++b) {
    world[b] = tris(b);
    for (const Triangle& t : world[b]) boxes[b].push_back(bounds(t));
    // The body frame's boxes: a free body's principal frame (shape_mesh); the funnel's own
    // frame, which is the world's (fixed at the origin, unrotated: its world vertices are its
    // mesh's to the bit).
    if (b == 0) {
      local[b] = boxes[b];
    } else {
      const TriangleMesh& m = w.shape_mesh(w.shape(b));
      for (std::size_t t = 0; t < m.triangle_count(); ++t)
        local[b].push_back(bounds(m.triangle(t)));
    }
  }
  // The candidates: s of the body with fewer triangles, t of the other; s's box grown by the
  // margin meets the other's grown box and t's world box, and t's body-frame box meets it
  // carried into that frame.
  std::size_t candidates = 0;
  for (BodyId a = 0; a < w.body_count(); ++a)
    for (BodyId b = a + 1; b < w.body_count(); ++b) {
      const BodyId scan = boxes[a].size() <= boxes[b].size() ? a : b, tree = scan == a ? b : a;
      Aabb tree_box = empty_aabb();
      for (const Aabb& x : boxes[tree]) tree_box = merged(tree_box, x);
      tree_box = grown(tree_box, eps);
      const Mat3 rt = transpose(to_matrix(w.state(tree).orientation));
      const Vec3 tt = -(rt * w.state(tree).position);
      for (const Aabb& x : boxes[scan]) {
        const Aabb sbox = grown(x, eps);
        if (!overlaps(sbox, tree_box)) continue;
        const Aabb carried = transformed(sbox, rt, tt);
        for (std::size_t t = 0; t < boxes[tree].size(); ++t)
          candidates += overlaps(local[tree][t], carried) && overlaps(boxes[tree][t], sbox);
      }
    }
  EXPECT_EQ(w.stats().triangle_pairs_tested, candidates);
  // The culls drop the pairs of the balls beyond the range (7235 of the 9346 are left here:
  // most balls are in range).
  EXPECT_LT(culled.stats().triangle_pairs_tested, 0.9 * static_cast<double>(candidates));
  std::size_t touching = 0;
  for (BodyId b = 1; b < w.body_count(); ++b) {
    // The exact distance to the funnel over all triangle pairs (pairs whose boxes are ε apart
    // cannot be nearer than ε, so they are skipped).
    double d = 1e9;
    for (const Triangle& x : world[b])
      for (std::size_t t = 0; t < world[0].size(); ++t)
        if (overlaps(grown(bounds(x), eps), boxes[0][t]))
          d = std::min(d, closest_points(x, world[0][t]).distance);
    double deepest = -1e9;
    bool found = false;
    for (const Contact& c : w.contacts())
      if (c.a == 0 && c.b == b) found = true, deepest = std::max(deepest, c.penetration);
    SCOPED_TRACE("ball " + std::to_string(b) + ", distance " + std::to_string(d));
    EXPECT_EQ(found, d < eps);
    touching += d < eps;
    // Apart but in range: the deepest patch's gap is the pairs' least distance (the kernel's
    // distance is the reference's bit for bit); ε − d rounds by ulp(ε) ~ 2e-19.
    if (d > 0 && d < eps) EXPECT_NEAR(deepest, eps - d, 1e-18);
  }
  EXPECT_GE(touching, 4u);
  EXPECT_LE(touching, 10u);
  ASSERT_EQ(culled.contacts().size(), w.contacts().size());
  for (std::size_t k = 0; k < w.contacts().size(); ++k) {
    const Contact &x = w.contacts()[k], &y = culled.contacts()[k];
    EXPECT_EQ(x.a, y.a);
    EXPECT_EQ(x.b, y.b);
    EXPECT_EQ(x.point, y.point);
    EXPECT_EQ(x.normal, y.normal);
    EXPECT_EQ(x.penetration, y.penetration);
    EXPECT_EQ(x.area, y.area);
  }
}

}  // namespace
}  // namespace tridem
