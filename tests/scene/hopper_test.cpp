// The hopper experiment (SPEC §6): its metrics against closed forms, and the whole pipeline's
// mirror symmetry (SPEC §5) — a uniform sphere lattice in the symmetric hopper stays symmetric
// to the bit, about x = 0 and y = 0, on any number of threads.
#include "tridem/scene/hopper_metrics.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "tridem/geometry/mass_properties.hpp"
#include "tridem/scene/build_world.hpp"
#include "tridem/scene/scenario.hpp"

namespace tridem {
namespace {

Scenario scenario(const std::string& text, const std::vector<std::string>& overrides = {}) {
  auto s = parse_scenario(text, "test.toml", overrides);
  EXPECT_TRUE(s.has_value()) << (s ? "" : s.error().message);
  return s ? std::move(s).value() : Scenario{};
}

TEST(HopperMetrics, SymmetryMetricsAsWrittenInTheSpec) {
  // x = (-1, 1, 3), m = (1, 1, 2): IE_x = 1, IE_m = 6/4 = 1.5, M_x = 2, M_m = 2.5,
  // Var_x = (4 + 0 + 4)/3, Var_m = (6.25 + 0.25 + 2.25)/3. Exact in binary but for the thirds.
  const std::vector<double> x{-1, 1, 3}, m{1, 1, 2};
  const SymmetryMetrics s = symmetry_metrics(x, m);
  EXPECT_EQ(s.ie_x, 1.0);
  EXPECT_EQ(s.ie_m, 1.5);
  EXPECT_EQ(s.m_x, 2.0);
  EXPECT_EQ(s.m_m, 2.5);
  EXPECT_DOUBLE_EQ(s.var_x, 8.0 / 3.0);
  EXPECT_DOUBLE_EQ(s.var_m, 8.75 / 3.0);
  const SymmetryMetrics none = symmetry_metrics({}, {});
  EXPECT_EQ(none.ie_x, 0.0);
  EXPECT_EQ(none.var_m, 0.0);
}

constexpr const char* kHopper = R"([simulation]
end_time = 1.0
gravity = [0, 0, -9.81]
domain = { min = [-0.3, -0.3, -0.2], max = [0.3, 0.3, 0.5] }
[[material]]
name = "wood"
density = 700.0
stiffness = 1e4
damping = 0.1
friction = 0.5
rolling_friction = 0.05
[[body]]
name = "hopper"
shape = "hopper"
[[body]]
name = "floor"
shape = "plate"
width = 0.32
depth = 0.32
thickness = 0.01
position = [0, 0, -0.06]
)";

TEST(HopperMetrics, DischargedPileEnergyAndOutletRatio) {
  // Three spheres of r = 5 mm: one in the funnel, two below the outlet plane (z = 0): b under
  // the outlet (|x| < a0 = 0.025 m), c beside the funnel (|x| = 0.05 m > b0 = 0.0308 m): one
  // discharged, one spilled. The pile is the two below: width 0.06 m, height 0.01 m.
  const Scenario s = scenario(std::string(kHopper) + R"(
[[body]]
name = "a"
shape = "sphere"
radius = 0.005
position = [0.02, 0, 0.1]
velocity = [0, 0, -2]
[[body]]
name = "b"
shape = "sphere"
radius = 0.005
position = [-0.01, 0, -0.03]
[[body]]
name = "c"
shape = "sphere"
radius = 0.005
position = [0.05, 0.01, -0.04]
)");
  auto w = build_world(s);
  ASSERT_TRUE(w) << w.error().message;
  const HopperMetrics h = hopper_metrics(s, *w);
  EXPECT_EQ(h.particles, 3u);
  EXPECT_EQ(h.discharged, 1u);
  EXPECT_EQ(h.spilled, 1u);
  EXPECT_DOUBLE_EQ(h.discharged_fraction, 1.0 / 3.0);
  EXPECT_EQ(h.in_domain, 3u);
  EXPECT_EQ(h.removed, 0u);
  EXPECT_EQ(h.pile_particles, 2u);
  EXPECT_DOUBLE_EQ(h.pile_width, 0.06);
  EXPECT_DOUBLE_EQ(h.pile_height, 0.01);
  const double m = 4.0 / 3.0 * M_PI * 0.005 * 0.005 * 0.005 * 700.0;
  EXPECT_NEAR(h.kinetic_energy, 0.5 * m * 4.0, 1e-15);
  EXPECT_NEAR(h.translational_kinetic_energy, 0.5 * m * 4.0, 1e-15);
  EXPECT_NEAR(h.potential_energy, m * 9.81 * (0.1 - 0.03 - 0.04), 1e-15);
  EXPECT_NEAR(h.symmetry.ie_x, (0.02 - 0.01 + 0.05) / 3.0, 1e-17);
  const OutletRatios o = outlet_ratios(s);
  EXPECT_DOUBLE_EQ(o.max_extent, 0.01);
  EXPECT_DOUBLE_EQ(o.over_max_extent, 5.0);
  EXPECT_DOUBLE_EQ(o.over_mean_extent, 5.0);
  // The series row is in the header's order.
  std::vector<double> row;
  hopper_row(h, row);
  ASSERT_EQ(row.size(), kHopperSeriesColumns);
  EXPECT_EQ(row[1], 1.0);
  EXPECT_EQ(row[3], 1.0);  // spilled
  EXPECT_EQ(row[8], h.potential_energy);
  EXPECT_EQ(std::string(kHopperSeriesHeader).find("time,discharged,"), 0u);
}

TEST(HopperMetrics, GranulateExtentIsTheFarthestVertexPair) {
  const Scenario s = scenario(std::string(kHopper) + R"(
[[lattice]]
count = [2, 2, 1]
bottom_center = [0, 0, 0.2]
shape = "granulate"
triangles = 10
mass_per_particle = 0.0005
seed = 4
)");
  double max_extent = 0, sum = 0;
  for (const ScenarioBody& b : s.bodies) {
    if (b.motion != Motion::free) continue;
    const std::vector<Vec3>& v = s.shapes[b.shape].mesh.vertices;
    double e = 0;
    for (const Vec3& p : v)
      for (const Vec3& q : v) e = std::max(e, distance(p, q));
    max_extent = std::max(max_extent, e);
    sum += e;
  }
  const OutletRatios o = outlet_ratios(s);
  EXPECT_DOUBLE_EQ(o.max_extent, max_extent);
  EXPECT_DOUBLE_EQ(o.mean_extent, sum / 4.0);
  EXPECT_DOUBLE_EQ(o.over_max_extent, 0.05 / max_extent);
}

// SPEC §5 and §6: the whole pipeline is mirror-symmetric. 4 x 4 x 3 equal spheres fall through
// the funnel onto the floor for 0.8 s (they bounce off the walls, collide with each other, pass
// the outlet and land): every sphere's mirror image about x = 0 and about y = 0 is another
// sphere's exact position, so IE_x and IE_m are zero to the round-off of summing (48 terms of
// 0.1 m: below 1e-15 m). The same on 1 and 2 threads, bit for bit (state hash).
TEST(HopperSymmetry, UniformSphereLatticeStaysMirrorSymmetricToTheBit) {
  const std::string text = std::string(kHopper) + R"(
[[lattice]]
count = [4, 4, 3]
bottom_center = [0, 0, 0.15]
mass_per_particle = 0.0005
)";
  std::uint64_t hash[2] = {0, 0};
  for (int threads = 1; threads <= 2; ++threads) {
    Scenario s = scenario(text, {"simulation.threads=" + std::to_string(threads)});
    auto w = build_world(s);
    ASSERT_TRUE(w) << w.error().message;
    const StepStatus st = w->run_until(0.8);
    ASSERT_TRUE(st.ok()) << st.message;
    using Key = std::tuple<double, double, double>;
    std::set<Key> at;
    std::size_t below = 0;
    for (BodyId id = 0; id < w->body_count(); ++id) {
      if (!w->active(id) || w->motion(id) != Motion::free) continue;
      const Vec3 p = w->state(id).position;
      at.insert({p.x, p.y, p.z});
      below += p.z < 0 ? 1 : 0;
    }
    ASSERT_GT(below, 8u) << "the test must reach the discharge";
    for (const auto& [x, y, z] : at) {
      EXPECT_TRUE(at.count({-x, y, z})) << x << " " << y << " " << z;
      EXPECT_TRUE(at.count({x, -y, z})) << x << " " << y << " " << z;
    }
    const HopperMetrics h = hopper_metrics(s, *w);
    EXPECT_LT(std::abs(h.symmetry.ie_x), 1e-15);
    EXPECT_LT(std::abs(h.symmetry.ie_m), 1e-15);
    hash[threads - 1] = w->state_hash();
  }
  EXPECT_EQ(hash[0], hash[1]);
}

// The scenario files of SPEC §6 as shipped: 0.5 kg of wood in every variant, granulates with
// exactly the volumes of their sphere counterparts (the study's code got this wrong), the
// lattice clear of the funnel (loading checks overlaps with the real geometry) and, for the
// upright granulates, inside the funnel's top opening.
Scenario shipped(const char* name) {
  auto s = load_scenario(std::filesystem::path(TRIDEM_SOURCE_DIR) / "scenarios" / name);
  EXPECT_TRUE(s.has_value()) << name << ": " << (s ? "" : s.error().message);
  return s ? std::move(s).value() : Scenario{};
}

TEST(HopperScenarios, EqualMassAndGranulatesWithTheirSpheresVolumes) {
  const Scenario spheres = shipped("hopper_spheres.toml");
  const Scenario granulates = shipped("hopper_granulates.toml");
  const Scenario spheres_n = shipped("hopper_spheres_nonuniform.toml");
  const Scenario granulates_n = shipped("hopper_granulates_nonuniform.toml");
  for (const Scenario* s : {&spheres, &granulates, &spheres_n, &granulates_n}) {
    EXPECT_EQ(s->particle_count(), 1000u) << s->name;
    // Σ ρ V over 1000 particles: round-off of the rescaling, 1e-12 relative.
    EXPECT_NEAR(s->particle_mass(), 0.5, 0.5e-12) << s->name;
    ASSERT_TRUE(s->hopper) << s->name;
    EXPECT_EQ(s->hopper->top_width, 0.20);
    EXPECT_EQ(s->hopper->outlet_width, 0.05);
  }
  const std::pair<const Scenario*, const Scenario*> pairs[] = {{&spheres, &granulates},
                                                               {&spheres_n, &granulates_n}};
  for (const auto& [sp, gr] : pairs) {
    ASSERT_EQ(sp->bodies.size(), gr->bodies.size());
    std::size_t distinct = 0;
    for (std::size_t i = 0; i < sp->bodies.size(); ++i) {
      if (sp->bodies[i].motion != Motion::free) continue;
      const double r = sp->bodies[i].radius;
      const double v = 4.0 / 3.0 * M_PI * r * r * r;
      // The granulate's exact mesh volume (rescaled to v; 1e-12: round-off of the rescaling).
      const double vg = mass_properties(gr->shapes[gr->bodies[i].shape].mesh, 1.0).volume;
      EXPECT_NEAR(vg / v, 1.0, 1e-12) << gr->name << " particle " << i;
      distinct += i > 2 && gr->bodies[i].shape != gr->bodies[i - 1].shape ? 1 : 0;
    }
    EXPECT_GT(distinct, 990u) << "every granulate its own shape";
  }
  // Non-uniform radii span [r, 2r] (the draw is uniform, so the extremes come close).
  double lo = INFINITY, hi = 0;
  for (const ScenarioBody& b : spheres_n.bodies)
    if (b.motion == Motion::free) lo = std::min(lo, b.radius), hi = std::max(hi, b.radius);
  EXPECT_GT(hi / lo, 1.95);
  EXPECT_LE(hi / lo, 2.0 * (1 + 1e-12));
  // Every lattice starts above the funnel's rim (z > 0.1333 m); the spheres' and the uniform
  // upright granulates' fit inside the top opening (|x|, |y| < 0.1 m for every vertex). The
  // largest non-uniform granulates need a 24 mm pitch: their outer columns spill past the funnel
  // (the run counts them as spilled), as the scenario file says.
  for (const Scenario* s : {&spheres, &granulates, &spheres_n, &granulates_n})
    for (const ScenarioBody& b : s->bodies) {
      if (b.motion != Motion::free) continue;
      double half = 0, low = INFINITY;
      if (b.shape_kind == ShapeKind::sphere) {
        half = std::max(std::abs(b.position.x), std::abs(b.position.y)) + b.radius;
        low = b.position.z - b.radius;
      } else {
        for (const Vec3& v : s->shapes[b.shape].mesh.vertices) {
          const Vec3 w = rotate(b.orientation, v) + b.position;
          half = std::max({half, std::abs(w.x), std::abs(w.y)});
          low = std::min(low, w.z);
        }
      }
      EXPECT_GT(low, 0.1333) << s->name << " " << b.name;
      if (s != &granulates_n) EXPECT_LT(half, 0.1) << s->name << " " << b.name;
    }
}

}  // namespace
}  // namespace tridem
