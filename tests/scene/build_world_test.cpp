// build_world: a World from a Scenario — counts, materials mixed and overridden as declared,
// bodies where they were asked to be, masses as requested; every example scenario loads, builds
// and runs a few steps.
#include "tridem/scene/build_world.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include "tridem/scene/scenario.hpp"

namespace tridem {
namespace {

constexpr double kPi = std::numbers::pi;

Scenario scenario(const std::string& text) {
  auto s = parse_scenario(text, "test.toml");
  EXPECT_TRUE(s.has_value()) << (s ? "" : s.error().message);
  return s ? std::move(s).value() : Scenario{};
}

World world_of(const Scenario& s) {
  auto w = build_world(s);
  EXPECT_TRUE(w.has_value()) << (w ? "" : w.error().message);
  return w ? std::move(w).value() : World{};
}

TEST(BuildWorld, CountsMaterialsAndOverrides) {
  const Scenario s = scenario(R"([simulation]
end_time = 1
contact_range = 0.0005
gravity = [0, 0, -1]
domain = { min = [-1, -1, -1], max = [1, 1, 1] }
[[material]]
name = "wood"
density = 700
stiffness = 1e4
friction = 0.5
[[material]]
name = "steel"
density = 7800
stiffness = 1e5
friction = 0.3
rolling_friction = 0.01
[[material]]
name = "ice"
density = 917
friction = 0.05
[[material_pair]]
materials = ["steel", "wood"]
stiffness = 2e4
friction = 0.7
[[body]]
shape = "plate"
material = "steel"
[[lattice]]
count = [2, 2, 1]
center = [0, 0, 0.1]
radius = 0.01
material = "wood"
[[lattice]]
count = [2, 1, 1]
center = [0, 0, 0.2]
shape = "granulate"
triangles = 10
radius = 0.01
material = "ice"
)");
  World w = world_of(s);
  EXPECT_EQ(w.body_count(), 1u + 4u + 2u);
  EXPECT_EQ(w.materials().size(), 3u);
  EXPECT_EQ(w.settings().contact_range, 0.0005);
  EXPECT_EQ(w.settings().gravity, (Vec3{0, 0, -1}));
  EXPECT_EQ(w.settings().domain.max, (Vec3{1, 1, 1}));
  const MaterialTable& m = w.materials();
  // The override, symmetric, k_t following 2/7 of the new k_n.
  EXPECT_TRUE(m.is_override(1, 0));
  EXPECT_EQ(m.pair(0, 1).k_n, 2e4);
  EXPECT_EQ(m.pair(0, 1).k_t, 2e4 * (2.0 / 7.0));
  EXPECT_EQ(m.pair(0, 1).mu, 0.7);
  // Unset constants of an override keep the mixed value.
  EXPECT_EQ(m.pair(0, 1).mu_roll, 0.0);
  // The other pairs are mixed by the documented rule.
  EXPECT_FALSE(m.is_override(1, 2));
  EXPECT_EQ(m.pair(1, 2), mix(m.material(1), m.material(2)));
  EXPECT_EQ(m.pair(1, 2).mu, 0.05);
  EXPECT_EQ(m.pair(0, 0).k_n, 1e4);
  // Bodies: kinds, materials and motion as declared, ids in scenario order.
  EXPECT_EQ(w.kind(0), BodyKind::mesh);
  EXPECT_EQ(w.motion(0), Motion::fixed);
  EXPECT_EQ(w.material(0), 1u);
  for (BodyId i = 1; i <= 4; ++i) {
    EXPECT_EQ(w.kind(i), BodyKind::sphere);
    EXPECT_EQ(w.material(i), 0u);
    EXPECT_EQ(w.name(i), s.bodies[i].name);
  }
  EXPECT_EQ(w.kind(5), BodyKind::mesh);
  EXPECT_EQ(w.material(6), 2u);
}

TEST(BuildWorld, BodiesWhereTheyWereAsked) {
  const Scenario s = scenario(R"([simulation]
end_time = 1
[[body]]
shape = "sphere"
radius = 0.02
position = [0.1, 0.2, 0.3]
velocity = [1, 2, 3]
angular_velocity = [0, 0, 5]
[[body]]
shape = "box"
size = [0.1, 0.2, 0.3]
position = [1, 0, 0]
orientation = [1, 0, 0, 1]
[[body]]
shape = "granulate"
radius = 0.01
triangles = 20
position = [0, 1, 0]
[[body]]
shape = "box"
size = [0.1, 0.1, 0.1]
motion = "kinematic"
position = [0, -1, 0]
velocity = [0.5, 0, 0]
[[body]]
shape = "plate"
position = [0, 0, -1]
)");
  World w = world_of(s);
  EXPECT_EQ(w.state(0).position, (Vec3{0.1, 0.2, 0.3}));
  EXPECT_EQ(w.state(0).velocity, (Vec3{1, 2, 3}));
  EXPECT_EQ(w.state(0).angular_velocity, (Vec3{0, 0, 5}));
  EXPECT_EQ(w.radius(0), 0.02);
  EXPECT_NEAR(w.inertia(0).mass, 700.0 * 4.0 / 3.0 * kPi * 0.02 * 0.02 * 0.02, 1e-15);
  // The box turned 90 degrees about z: its x extent is 0.2, its y extent 0.1.
  Aabb box{{1e9, 1e9, 1e9}, {-1e9, -1e9, -1e9}};
  for (const Vec3& v : w.world_vertices(1)) box = {cwise_min(box.min, v), cwise_max(box.max, v)};
  EXPECT_NEAR(box.min.x, 0.9, 1e-12);
  EXPECT_NEAR(box.max.x, 1.1, 1e-12);
  EXPECT_NEAR(box.max.y, 0.05, 1e-12);
  EXPECT_NEAR(box.max.z, 0.15, 1e-12);
  // A granulate is centred on its centre of mass: the body sits at the requested position.
  EXPECT_NEAR(distance(w.state(2).position, Vec3{0, 1, 0}), 0.0, 1e-15);
  EXPECT_NEAR(w.inertia(2).mass / (700.0 * 4.0 / 3.0 * kPi * 1e-6), 1.0, 1e-12);
  EXPECT_EQ(w.motion(3), Motion::kinematic);
  EXPECT_EQ(w.state(3).velocity, (Vec3{0.5, 0, 0}));
  // The plate's top face lies at its position.
  double top = -1e9;
  for (const Vec3& v : w.world_vertices(4)) top = std::max(top, v.z);
  EXPECT_NEAR(top, -1.0, 1e-15);
}

TEST(BuildWorld, TotalMassOfAGranulateLatticeInTheWorld) {
  const Scenario s = scenario(R"([simulation]
end_time = 1
[[material]]
name = "wood"
density = 700
[[lattice]]
count = [5, 5, 4]
center = [0, 0, 0]
shape = "granulate"
triangles = 10
sizes = "nonuniform"
total_mass = 0.05
seed = 12
)");
  World w = world_of(s);
  double mass = 0.0;
  for (BodyId i = 0; i < w.body_count(); ++i) mass += w.inertia(i).mass;
  EXPECT_NEAR(mass / 0.05, 1.0, 1e-12);
}

TEST(BuildWorld, TracedBodiesAreWorldIds) {
  const Scenario s = scenario(R"([simulation]
end_time = 1
[[body]]
name = "floor"
shape = "plate"
[[body]]
name = "watched"
shape = "sphere"
radius = 0.01
position = [0, 0, 0.05]
trace = true
[[lattice]]
name = "grid"
count = [2, 1, 1]
center = [0, 0, 0.2]
radius = 0.01
trace = true
)");
  World w = world_of(s);
  const std::vector<BodyId> traced = s.traced_bodies();
  ASSERT_EQ(traced.size(), 3u);
  EXPECT_EQ(w.name(traced[0]), "watched");
  EXPECT_EQ(w.name(traced[1]), "grid#0");
  EXPECT_EQ(w.name(traced[2]), "grid#1");
}

TEST(BuildWorld, HopperFloorAndLatticeRunHundredSteps) {
  const Scenario s = scenario(R"([simulation]
end_time = 1
domain = { min = [-0.3, -0.3, -0.2], max = [0.3, 0.3, 0.5] }
[[material]]
name = "wood"
[[body]]
shape = "hopper"
[[body]]
shape = "plate"
position = [0, 0, -0.06]
[[lattice]]
count = [3, 3, 2]
center = [0, 0, 0.15]
radius = 0.005544
[[lattice]]
count = [2, 2, 1]
center = [0, 0, 0.2]
shape = "granulate"
triangles = 10
radius = 0.005544
)");
  World w = world_of(s);
  ASSERT_EQ(w.body_count(), 2u + 18u + 4u);
  const double z0 = w.state(2).position.z;
  for (int i = 0; i < 100; ++i) {
    const StepStatus st = w.step();
    ASSERT_TRUE(st.ok()) << st.message;
  }
  EXPECT_EQ(w.step_count(), 100u);
  EXPECT_LT(w.state(2).position.z, z0);  // falling
  for (BodyId i = 0; i < w.body_count(); ++i) EXPECT_TRUE(w.active(i));
}

// Every example in scenarios/ must parse, validate, build and run a few steps.
TEST(BuildWorld, EveryExampleScenarioRuns) {
  const std::filesystem::path dir = std::filesystem::path(TRIDEM_SOURCE_DIR) / "scenarios";
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".toml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_GE(files.size(), 7u);
  for (const auto& file : files) {
    SCOPED_TRACE(file.string());
    auto s = load_scenario(file);
    ASSERT_TRUE(s.has_value()) << s.error().message;
    EXPECT_GT(s->particle_count(), 0u);
    auto w = build_world(*s);
    ASSERT_TRUE(w.has_value()) << w.error().message;
    EXPECT_EQ(w->body_count(), s->bodies.size());
    for (int i = 0; i < 20; ++i) {
      const StepStatus st = w->step();
      ASSERT_TRUE(st.ok()) << st.message;
    }
  }
}

}  // namespace
}  // namespace tridem
