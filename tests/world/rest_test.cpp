// Bodies at rest stay at rest; bodies dropped into a box settle; free rigid bodies keep their
// invariants; the same shape gives the same physics whatever its tessellation.
#include <gtest/gtest.h>

#include <cmath>

#include "scenes.hpp"

namespace tridem {
namespace {

using test::add_cube;
using test::add_floor;
using test::add_sphere;
using test::value;

constexpr double g = 9.81;

TEST(Rest, CubeOnFloorStaysAtRestFor1e5Steps) {
  // Started at its equilibrium gap (δ = m g / k), a cube must not drift, creep or jitter: after
  // 1e5 steps its centre is within 1e-9 m of the start (the static deflection itself is 7e-7 m),
  // it has not turned, and its speed in the last steps is no larger than in the first ones.
  const double k = 1e4, rho = 700, edge = 0.01, eps = 0.001;
  World w = test::make_world(WorldSettings{}, test::material(k));
  const BodyId floor = add_floor(w);
  const double m = edge * edge * edge * rho;
  const BodyId cube = add_cube(w, edge, {0.01, -0.02, edge / 2 + eps - m * g / k});
  const Vec3 x0 = w.state(cube).position;
  double v_early = 0.0, v_late = 0.0;
  for (int i = 0; i < 100000; ++i) {
    ASSERT_TRUE(w.step().ok());
    const double v = norm(w.state(cube).velocity);
    if (i < 1000) v_early = std::max(v_early, v);
    if (i >= 99000) v_late = std::max(v_late, v);
  }
  EXPECT_LT(distance(w.state(cube).position, x0), 1e-9);
  EXPECT_LE(v_late, std::max(v_early, 1e-12));
  EXPECT_LT(norm(w.state(cube).angular_velocity), 1e-9);
  EXPECT_EQ(w.contacts().size(), 1u);
  EXPECT_NEAR(w.force(cube).z, m * g, 1e-9 * m * g);  // the floor carries the weight
  // And is pushed back by as much (an obstacle's sums are made on request): exactly, both sums
  // being exact over the one contact force. The two torques differ by the couple of that force
  // between the centres, (x_floor − x_cube) × F (the rolling and rocking torques cancel), to the
  // round-off of the terms: a few ulps of the levers times the force.
  ASSERT_EQ(w.motion(floor), Motion::fixed);
  EXPECT_EQ(w.force(floor), -w.force(cube));
  const Contact& c = w.contacts()[0];
  const Vec3 xa = w.state(c.a).position, xb = w.state(c.b).position;  // force_on_a acts on c.a
  const Vec3 couple = cross(xb - xa, c.force_on_a);
  const double levers = distance(c.point, xa) + distance(c.point, xb);
  EXPECT_LT(norm(w.torque(cube) + w.torque(floor) - couple), 1e-15 * levers * norm(c.force_on_a));
  EXPECT_GT(norm(w.torque(floor)), 1e-3 * levers * norm(c.force_on_a));  // not trivially 0
}

TEST(Rest, GranulatesDroppedIntoABoxSettle) {
  // Eight granulates of 20 triangles dropped from a lattice into a box of fixed plates come to
  // rest: the kinetic energy falls below 1e-9 J (from 3e-4 J of potential energy), none escapes.
  WorldSettings s;
  s.domain = {{-0.2, -0.2, -0.1}, {0.2, 0.2, 0.5}};
  // ζ_n = ζ_t = 0.3: flat contacts need tangential damping to stop ringing (friction_test.cpp).
  Material m = test::material(1e4, 0.3, 0.5);
  m.tangential_damping = 0.3;
  World w = test::make_world(s, m);
  add_floor(w, 0.12);
  for (int side = 0; side < 4; ++side) {  // walls 0.1 m high around a 0.08 m square
    const bool along_x = side < 2;
    const double sign = side % 2 ? 1.0 : -1.0;
    TriangleMesh wall = value(make_box(along_x ? Vec3{0.01, 0.1, 0.1} : Vec3{0.1, 0.01, 0.1}));
    scale_and_translate(wall, 1.0,
                        along_x ? Vec3{sign * 0.045, 0, 0.05} : Vec3{0, sign * 0.045, 0.05});
    auto shape = w.add_mesh_shape(wall, "wall");
    ASSERT_TRUE(shape.has_value());
    BodyDesc d;
    d.motion = Motion::fixed;
    ASSERT_TRUE(w.add_mesh(*shape, d).has_value());
  }
  const double r = 0.0055;
  for (int i = 0; i < 8; ++i) {
    auto mesh = make_granulate({.radius = r,
                                .triangles = 20,
                                .volume = 7.14e-7,
                                .seed = static_cast<std::uint64_t>(i + 1)});
    ASSERT_TRUE(mesh.has_value());
    auto shape = w.add_mesh_shape(*mesh, "granulate");
    ASSERT_TRUE(shape.has_value());
    BodyDesc d;
    d.position = {(i % 2 - 0.5) * 0.025, (i / 2 % 2 - 0.5) * 0.025, 0.02 + (i / 4) * 0.025};
    ASSERT_TRUE(w.add_mesh(*shape, d).has_value());
  }
  StepStatus st;
  double ke = 1.0;
  while (w.time() < 3.0 && ke > 1e-9) {
    for (int i = 0; i < 1000; ++i) {
      st = w.step();
      ASSERT_TRUE(st.ok()) << st.message;
    }
    ke = w.kinetic_energy();
  }
  EXPECT_LT(ke, 1e-9) << "after " << w.time() << " s";
  for (BodyId b = 0; b < w.body_count(); ++b) EXPECT_TRUE(w.active(b));
}

TEST(FreeBody, AsymmetricMeshConservesMomentumAndEnergyAndDoesNotDeform) {
  // No contacts, no gravity: world angular momentum is conserved to round-off by the splitting
  // integrator (1e-12 relative over 2e5 steps), the kinetic energy without drift to O((ω dt)²)
  // = 1e-5, and the mesh is rigid: every vertex distance to the centre stays the same to 1e-15 m.
  WorldSettings s;
  s.gravity = {0, 0, 0};
  s.dt = 1e-4;
  World w = test::make_world(s);
  const TriangleMesh body = value(make_box({0.01, 0.02, 0.03}));
  auto shape = w.add_mesh_shape(body, "brick");
  ASSERT_TRUE(shape.has_value());
  BodyDesc d;
  d.angular_velocity = {30.0, 5.0, 12.0};
  d.orientation = Quat::from_axis_angle({1, 2, 3}, 0.7);
  const BodyId b = *w.add_mesh(*shape, d);
  const Vec3 l0 = angular_momentum(w.state(b), w.inertia(b));
  const double e0 = w.kinetic_energy();
  const std::vector<Vec3> v0 = w.world_vertices(b);
  const Vec3 c0 = w.state(b).position;
  for (int i = 0; i < 200000; ++i) ASSERT_TRUE(w.step().ok());
  const Vec3 l1 = angular_momentum(w.state(b), w.inertia(b));
  EXPECT_LT(distance(l1, l0), 1e-12 * norm(l0));
  EXPECT_NEAR(w.kinetic_energy(), e0, 1e-5 * e0);
  const std::vector<Vec3> v1 = w.world_vertices(b);
  for (std::size_t i = 0; i < v0.size(); ++i)
    EXPECT_NEAR(distance(v1[i], w.state(b).position), distance(v0[i], c0), 1e-15);
  // More than 100 turns were made: |ω| t / 2π.
  EXPECT_GT(norm(d.angular_velocity) * w.time() / (2 * M_PI), 100.0);
}

// One landing and one slide; returns (restitution, resting normal force, sliding acceleration).
struct CubePhysics {
  double restitution, resting_force, sliding_acceleration;
};
CubePhysics cube_physics(int cube_divisions, int floor_divisions) {
  const double k = 1e4, zeta = 0.1, edge = 0.01, rho = 700, eps = 0.001, mu = 0.3;
  CubePhysics out{};
  {  // landing flat, no gravity
    WorldSettings s;
    s.gravity = {0, 0, 0};
    s.dt = 1e-6;
    World w = test::make_world(s, test::material(k, zeta, mu));
    add_floor(w, 0.1, floor_divisions);
    const BodyId c =
        add_cube(w, edge, {0.0013, 0.0021, edge / 2 + eps + 1e-5}, cube_divisions, {0, 0, -0.5});
    while (w.time() < 0.005) EXPECT_TRUE(w.step().ok());
    out.restitution = w.state(c).velocity.z / 0.5;
  }
  {  // resting, then sliding under a tilted gravity (tan θ = 0.5 > μ)
    WorldSettings s;
    s.gravity = {g * 0.4472135955, 0, -g * 0.894427191};
    World w = test::make_world(s, test::material(k, zeta, mu));
    add_floor(w, 0.2, floor_divisions);
    const double m = edge * edge * edge * rho;
    const BodyId c =
        add_cube(w, edge, {0, 0, edge / 2 + eps - m * g * 0.894427191 / k}, cube_divisions);
    EXPECT_TRUE(w.run_until(0.02).ok());
    out.resting_force = w.force(c).z;
    const double v1 = w.state(c).velocity.x;
    EXPECT_TRUE(w.run_until(0.1).ok());
    out.sliding_acceleration = (w.state(c).velocity.x - v1) / 0.08;
  }
  return out;
}

TEST(Tessellation, SamePhysicsFor12And1200TrianglesAndCoarseOrFineFloors) {
  // SPEC §2: one patch per flat contact, so the force does not grow with the triangle count.
  // Patch normal, point and depth agree to round-off whatever the tessellation; after thousands
  // of steps the trajectories agree to 1e-6 relative.
  const CubePhysics ref = cube_physics(1, 1);
  for (auto [cube_div, floor_div] : {std::pair{10, 1}, std::pair{1, 20}, std::pair{10, 20}}) {
    SCOPED_TRACE(::testing::Message() << "cube " << 12 * cube_div * cube_div << " triangles, floor "
                                      << 12 * floor_div * floor_div);
    const CubePhysics p = cube_physics(cube_div, floor_div);
    EXPECT_NEAR(p.restitution, ref.restitution, 1e-6 * ref.restitution);
    EXPECT_NEAR(p.resting_force, ref.resting_force, 1e-6 * ref.resting_force);
    EXPECT_NEAR(p.sliding_acceleration, ref.sliding_acceleration, 1e-6 * ref.sliding_acceleration);
  }
  EXPECT_GT(ref.restitution, 0.5);
  EXPECT_GT(ref.sliding_acceleration, 0.5);
}

}  // namespace
}  // namespace tridem
