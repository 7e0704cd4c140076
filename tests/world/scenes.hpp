// Small scenes shared by the world tests: a world with one material, a floor, cubes, spheres.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <string>

#include "tridem/tridem.hpp"

namespace tridem::test {

inline TriangleMesh value(Result<TriangleMesh> r) {
  EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().message);
  return std::move(r).value();
}

inline Material material(double k = 1e4, double zeta = 0.1, double mu = 0.5, double mu_r = 0.0,
                         double density = 700.0) {
  Material m;
  m.name = "test";
  m.density = density;
  m.stiffness = k;
  m.damping = zeta;
  m.friction = mu;
  m.rolling_friction = mu_r;
  return m;
}

// The mesh with each triangle cut into four at its edges' midpoints, `times` times (4^times as
// many triangles; shared edges get the same midpoint, so a closed mesh stays closed).
inline TriangleMesh subdivided(TriangleMesh m, int times) {
  for (int k = 0; k < times; ++k) {
    std::vector<Triangle> soup;
    for (std::size_t t = 0; t < m.triangle_count(); ++t) {
      const Triangle x = m.triangle(t);
      const Vec3 ab = 0.5 * (x.a + x.b), bc = 0.5 * (x.b + x.c), ca = 0.5 * (x.c + x.a);
      for (const Triangle& y : {Triangle{x.a, ab, ca}, Triangle{ab, x.b, bc}, Triangle{ca, bc, x.c},
                                Triangle{ab, bc, ca}})
        soup.push_back(y);
    }
    m = weld(soup);
  }
  return m;
}

// A body's triangles in world coordinates (its body-frame mesh posed as the world poses it).
inline std::vector<Triangle> world_triangles(const World& w, BodyId b) {
  std::vector<Triangle> out;
  const std::vector<Vec3> v = w.world_vertices(b);
  for (const auto& t : w.shape_mesh(w.shape(b)).triangles)
    out.push_back({v[t[0]], v[t[1]], v[t[2]]});
  return out;
}

// A world with the given settings and material 0.
inline World make_world(WorldSettings s, const Material& m = material()) {
  World w(s);
  auto id = w.add_material(m);
  EXPECT_TRUE(id.has_value());
  return w;
}

// A fixed obstacle: the mesh where it is (its frame is the world's).
inline BodyId add_obstacle(World& w, const TriangleMesh& mesh, const std::string& name) {
  auto shape = w.add_mesh_shape(mesh, name);
  EXPECT_TRUE(shape.has_value()) << (shape ? "" : shape.error().message);
  BodyDesc d;
  d.name = name;
  d.motion = Motion::fixed;
  auto id = w.add_mesh(*shape, d);
  EXPECT_TRUE(id.has_value()) << (id ? "" : id.error().message);
  return *id;
}

// A fixed floor plate with its top face in z = 0: width x depth, `divisions` per face edge
// (divisions = 1 gives the 12-triangle box: the top face is one triangle pair).
inline BodyId add_floor(World& w, double size = 1.0, int divisions = 1) {
  TriangleMesh plate = value(make_box({size, size, 0.1}, divisions));
  scale_and_translate(plate, 1.0, {0, 0, -0.05});
  return add_obstacle(w, plate, "floor");
}

// A free cube of edge `edge`, centre at `centre`.
inline BodyId add_cube(World& w, double edge, const Vec3& centre, int divisions = 1,
                       const Vec3& velocity = {0, 0, 0}) {
  auto shape = w.add_mesh_shape(value(make_box({edge, edge, edge}, divisions)), "cube");
  EXPECT_TRUE(shape.has_value()) << (shape ? "" : shape.error().message);
  BodyDesc d;
  d.name = "cube";
  d.position = centre;
  d.velocity = velocity;
  auto id = w.add_mesh(*shape, d);
  EXPECT_TRUE(id.has_value()) << (id ? "" : id.error().message);
  return *id;
}

// A free granulate of its own shape (make_granulate with that radius, triangle count and seed),
// placed, moving and turned as d says.
inline void add_granulate(World& w, const BodyDesc& d, double radius, int triangles,
                          std::uint64_t seed) {
  auto mesh = make_granulate({.radius = radius, .triangles = triangles, .seed = seed});
  auto shape = w.add_mesh_shape(value(std::move(mesh)), "granulate");
  ASSERT_TRUE(shape.has_value()) << shape.error().message;
  auto id = w.add_mesh(*shape, d);
  EXPECT_TRUE(id.has_value()) << (id ? "" : id.error().message);
}

inline BodyId add_sphere(World& w, double r, const Vec3& centre, const Vec3& velocity = {0, 0, 0},
                         const Vec3& omega = {0, 0, 0}) {
  BodyDesc d;
  d.name = "sphere";
  d.position = centre;
  d.velocity = velocity;
  d.angular_velocity = omega;
  auto id = w.add_sphere(r, d);
  EXPECT_TRUE(id.has_value()) << (id ? "" : id.error().message);
  return *id;
}

// The SPEC §6 funnel (body 0: `funnel`, the default hopper or a finer cut of it) with a floor
// plate of 0.3 m closing its outlet (body 1, `floor_divisions` per face edge), in a domain of
// ±0.3 m by −0.2 to 0.5 m, with the wood-like material of the funnel tests (k = 1e4 N/m,
// damping 0.2, μ = 0.4, μ_r = 0.05). The domain is set here; the rest of `s` is the caller's.
inline World funnel_world(WorldSettings s, const TriangleMesh& funnel, int floor_divisions = 1) {
  s.domain = {{-0.3, -0.3, -0.2}, {0.3, 0.3, 0.5}};
  World w = make_world(s, material(1e4, 0.2, 0.4, 0.05));
  add_obstacle(w, funnel, "hopper");
  add_floor(w, 0.3, floor_divisions);
  return w;
}

// Bodies on a 3 x 3 x `layers` lattice inside the SPEC §6 funnel (24 mm pitch, the lowest layer
// at z = 20 mm; the funnel's half-width is 25 mm at the outlet, 53 mm at 50 mm), each turned at
// random and thrown at `speed` in a random direction, spun at `spin` about another (no draw when
// 0): a sphere of radius 5 mm where triangles(ix, iy, iz) is 0, else a granulate of that many
// triangles and radius 5.2 mm, its own shape.
template <class Triangles>
void add_funnel_lattice(World& w, Random& rng, int layers, double speed, double spin,
                        Triangles&& triangles) {
  for (int iz = 0; iz < layers; ++iz)
    for (int iy = 0; iy < 3; ++iy)
      for (int ix = 0; ix < 3; ++ix) {
        BodyDesc d;
        d.position = Vec3{(ix - 1) * 0.024, (iy - 1) * 0.024, 0.02 + iz * 0.024};
        d.orientation = Quat::from_axis_angle(rng.unit_vector(), rng.uniform(0.0, 6.28));
        d.velocity = rng.unit_vector() * speed;
        if (spin != 0.0) d.angular_velocity = rng.unit_vector() * spin;
        const int n = triangles(ix, iy, iz);
        if (n == 0) {
          EXPECT_TRUE(w.add_sphere(0.005, d).has_value());
          continue;
        }
        add_granulate(w, d, 0.0052, n, rng.next_u64());
      }
}

}  // namespace tridem::test
