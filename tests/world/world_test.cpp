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
  auto tris = [&](BodyId b) {
    std::vector<Triangle> out;
    const std::vector<Vec3> v = w.world_vertices(b);
    for (const auto& t : w.shape_mesh(w.shape(b)).triangles)
      out.push_back({v[t[0]], v[t[1]], v[t[2]]});
    return out;
  };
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

}  // namespace
}  // namespace tridem
