// Bvh and the box helpers, checked against brute force (STYLE §11: an oracle for every
// accelerated search).
#include "tridem/collision/bvh.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <vector>

#include "tridem/collision/aabb.hpp"
#include "tridem/math/quat.hpp"
#include "tridem/math/random.hpp"

namespace tridem {
namespace {

// Every triangle whose box overlaps `box`, ascending: the definition the tree must reproduce.
std::vector<std::uint32_t> brute_force(const TriangleMesh& mesh, const Aabb& box) {
  std::vector<std::uint32_t> out;
  for (std::size_t i = 0; i < mesh.triangle_count(); ++i) {
    if (overlaps(bounds(mesh.triangle(i)), box)) out.push_back(static_cast<std::uint32_t>(i));
  }
  return out;
}

Vec3 random_point(Random& rng, const Aabb& b) {
  return {rng.uniform(b.min.x, b.max.x), rng.uniform(b.min.y, b.max.y),
          rng.uniform(b.min.z, b.max.z)};
}

// Random triangles of sizes from 1e-3 to 1 in a unit cube: a soup with every overlap pattern.
TriangleMesh random_soup(Random& rng, int n) {
  TriangleMesh m;
  for (int i = 0; i < n; ++i) {
    const Vec3 c{rng.uniform(), rng.uniform(), rng.uniform()};
    const double size = std::pow(10.0, rng.uniform(-3.0, 0.0));
    const auto v0 = static_cast<std::uint32_t>(m.vertices.size());
    for (int k = 0; k < 3; ++k) m.vertices.push_back(c + size * rng.unit_vector());
    m.triangles.push_back({v0, v0 + 1, v0 + 2});
  }
  return m;
}

// A latitude-longitude sphere (closed, shared vertices): the shape of a granule or a drum.
TriangleMesh uv_sphere(double radius, int rings, int sectors) {
  TriangleMesh m;
  m.vertices.push_back({0, 0, radius});
  for (int i = 1; i < rings; ++i) {
    const double theta = std::numbers::pi * i / rings;
    for (int j = 0; j < sectors; ++j) {
      const double phi = 2.0 * std::numbers::pi * j / sectors;
      m.vertices.push_back({radius * std::sin(theta) * std::cos(phi),
                            radius * std::sin(theta) * std::sin(phi), radius * std::cos(theta)});
    }
  }
  m.vertices.push_back({0, 0, -radius});
  const auto s = static_cast<std::uint32_t>(sectors);
  const auto ring = [&](int i, int j) {
    return 1 + static_cast<std::uint32_t>(i - 1) * s + static_cast<std::uint32_t>(j % sectors);
  };
  const auto south = static_cast<std::uint32_t>(m.vertices.size() - 1);
  for (int j = 0; j < sectors; ++j) m.triangles.push_back({0, ring(1, j), ring(1, j + 1)});
  for (int i = 1; i + 1 < rings; ++i) {
    for (int j = 0; j < sectors; ++j) {
      m.triangles.push_back({ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)});
      m.triangles.push_back({ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)});
    }
  }
  for (int j = 0; j < sectors; ++j) {
    m.triangles.push_back({ring(rings - 1, j), south, ring(rings - 1, j + 1)});
  }
  return m;
}

// A long thin strip along x: `quads` squares of 1 mm, two triangles each, 1 mm wide.
TriangleMesh strip(int quads) {
  TriangleMesh m;
  for (int i = 0; i <= quads; ++i) {
    m.vertices.push_back({1e-3 * i, 0, 0});
    m.vertices.push_back({1e-3 * i, 1e-3, 0});
  }
  for (int i = 0; i < quads; ++i) {
    const auto a = static_cast<std::uint32_t>(2 * i);
    m.triangles.push_back({a, a + 2, a + 3});
    m.triangles.push_back({a, a + 3, a + 1});
  }
  return m;
}

// Query boxes of every kind: log-uniform sizes from 1e-6 of the mesh to twice it, flat and
// point boxes, boxes around a vertex, boxes far away and boxes holding everything.
Aabb random_query(Random& rng, const TriangleMesh& mesh, const Aabb& all) {
  const Vec3 size = all.max - all.min;
  const double scale = std::max({size.x, size.y, size.z});
  const int kind = static_cast<int>(rng.next_u64() % 8);
  Vec3 c = random_point(rng, grown(all, 0.1 * scale));
  if (kind == 0) c = mesh.vertices[rng.next_u64() % mesh.vertices.size()];
  Vec3 h{};
  for (int k = 0; k < 3; ++k) h[k] = scale * std::pow(10.0, rng.uniform(-6.0, 0.3));
  if (kind == 1) h = {0, 0, 0};                                // a point
  if (kind == 2) h[static_cast<int>(rng.next_u64() % 3)] = 0;  // a flat box
  if (kind == 3) return grown(all, 0.01 * scale);              // everything
  if (kind == 4) c = all.max + Vec3{2 * scale, 0, 0};          // far away: nothing
  return {c - h, c + h};
}

void expect_matches_brute_force(const TriangleMesh& mesh, int leaf_size, int queries,
                                std::uint64_t seed) {
  const Bvh bvh = Bvh::build(mesh, leaf_size);
  ASSERT_EQ(bvh.triangle_count(), mesh.triangle_count());
  const Aabb all = bounds(mesh);
  // The median split bounds the depth whatever the shape: ceil(log2(leaves)) + 1.
  const double leaves = std::ceil(static_cast<double>(mesh.triangle_count()) / leaf_size);
  EXPECT_LE(bvh.depth(), static_cast<int>(std::ceil(std::log2(leaves))) + 1);
  Random rng(seed);
  std::vector<std::uint32_t> got;
  std::size_t empty = 0, full = 0;
  for (int q = 0; q < queries; ++q) {
    const Aabb box = random_query(rng, mesh, all);
    got.clear();
    bvh.query(box, got);
    const std::vector<std::uint32_t> want = brute_force(mesh, box);
    ASSERT_EQ(got, want) << "query " << q << " leaf_size " << leaf_size;
    empty += want.empty();
    full += want.size() == mesh.triangle_count();
    // The callback form visits the same set, each once.
    std::vector<std::uint32_t> visited;
    bvh.query(box, [&](std::uint32_t id) { visited.push_back(id); });
    std::sort(visited.begin(), visited.end());
    ASSERT_EQ(visited, want);
  }
  // The mix really covered both extremes.
  EXPECT_GT(empty, 0u);
  EXPECT_GT(full, 0u);
}

TEST(Aabb, OverlapIsClosedAndSeparatesOnEachAxis) {
  const Aabb a{{0, 0, 0}, {1, 1, 1}};
  EXPECT_TRUE(overlaps(a, a));
  EXPECT_TRUE(overlaps(a, Aabb{{1, 1, 1}, {2, 2, 2}}));              // touching at a corner
  EXPECT_TRUE(overlaps(a, Aabb{{0.5, 0.5, 0.5}, {0.5, 0.5, 0.5}}));  // a point inside
  EXPECT_TRUE(overlaps(a, Aabb{{-1, -1, -1}, {2, 2, 2}}));           // containing
  for (int k = 0; k < 3; ++k) {
    Aabb b = a;
    b.min[k] = 1.0 + 1e-12;
    b.max[k] = 2.0;
    EXPECT_FALSE(overlaps(a, b)) << k;
    EXPECT_FALSE(overlaps(b, a)) << k;
  }
  EXPECT_FALSE(overlaps(a, empty_aabb()));
  EXPECT_TRUE(is_empty(empty_aabb()));
  EXPECT_FALSE(is_empty(Aabb{{1, 1, 1}, {1, 1, 1}}));
}

TEST(Aabb, GrowMergeTriangleSphere) {
  const Aabb a{{0, 0, 0}, {1, 2, 3}};
  const Aabb g = grown(a, 0.5);
  EXPECT_EQ(g.min, (Vec3{-0.5, -0.5, -0.5}));
  EXPECT_EQ(g.max, (Vec3{1.5, 2.5, 3.5}));
  const Aabb u = merged(a, Aabb{{-1, 1, 1}, {0, 5, 2}});
  EXPECT_EQ(u.min, (Vec3{-1, 0, 0}));
  EXPECT_EQ(u.max, (Vec3{1, 5, 3}));
  const Aabb e = merged(empty_aabb(), a);
  EXPECT_EQ(e.min, a.min);
  EXPECT_EQ(e.max, a.max);
  EXPECT_TRUE(contains(u, a));
  EXPECT_FALSE(contains(a, u));
  const Aabb t = bounds(Triangle{{0, 5, -1}, {2, -3, 0}, {1, 1, 4}});
  EXPECT_EQ(t.min, (Vec3{0, -3, -1}));
  EXPECT_EQ(t.max, (Vec3{2, 5, 4}));
  const Aabb s = sphere_bounds({1, 2, 3}, 0.5);
  EXPECT_EQ(s.min, (Vec3{0.5, 1.5, 2.5}));
  EXPECT_EQ(s.max, (Vec3{1.5, 2.5, 3.5}));
  EXPECT_EQ(box_centre(a), (Vec3{0.5, 1, 1.5}));
  EXPECT_EQ(half_extents(a), (Vec3{0.5, 1, 1.5}));
}

TEST(Aabb, TransformedIsTheTightBoxOfTheRotatedCorners) {
  Random rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const Aabb b{{rng.uniform(-2, 0), rng.uniform(-2, 0), rng.uniform(-2, 0)},
                 {rng.uniform(0, 2), rng.uniform(0, 2), rng.uniform(0, 2)}};
    const Mat3 r = to_matrix(Quat::from_axis_angle(rng.unit_vector(), rng.uniform(0, 7)));
    const Vec3 t{rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5)};
    Aabb corners = empty_aabb();
    for (int k = 0; k < 8; ++k) {
      const Vec3 p{(k & 1) ? b.max.x : b.min.x, (k & 2) ? b.max.y : b.min.y,
                   (k & 4) ? b.max.z : b.min.z};
      corners = merged(corners, r * p + t);
    }
    const Aabb got = transformed(b, r, t);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(got.min[k], corners.min[k], 1e-12) << trial;
      EXPECT_NEAR(got.max[k], corners.max[k], 1e-12) << trial;
    }
  }
  // The identity and a quarter turn about z are exact.
  const Aabb b{{1, 2, 3}, {2, 4, 6}};
  const Aabb same = transformed(b, Mat3::identity(), {0, 0, 0});
  EXPECT_EQ(same.min, b.min);
  EXPECT_EQ(same.max, b.max);
  const Mat3 quarter{{0, -1, 0, 1, 0, 0, 0, 0, 1}};
  const Aabb turned = transformed(b, quarter, {10, 0, 0});
  EXPECT_EQ(turned.min, (Vec3{6, 1, 3}));
  EXPECT_EQ(turned.max, (Vec3{8, 2, 6}));
}

TEST(Bvh, EmptyMesh) {
  const Bvh bvh = Bvh::build(TriangleMesh{});
  EXPECT_TRUE(bvh.empty());
  EXPECT_EQ(bvh.depth(), 0);
  EXPECT_TRUE(is_empty(bvh.bounds()));
  std::vector<std::uint32_t> out{42};
  bvh.query(Aabb{{-1e300, -1e300, -1e300}, {1e300, 1e300, 1e300}}, out);
  EXPECT_EQ(out, (std::vector<std::uint32_t>{42}));
}

TEST(Bvh, SingleTriangle) {
  const TriangleMesh m = weld({{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}});
  const Bvh bvh = Bvh::build(m);
  EXPECT_EQ(bvh.node_count(), 1u);
  EXPECT_EQ(bvh.depth(), 1);
  EXPECT_EQ(bvh.bounds().max, (Vec3{1, 1, 0}));
  const auto hits = [&](const Aabb& b) {
    std::vector<std::uint32_t> out;
    bvh.query(b, out);
    return out.size();
  };
  EXPECT_EQ(hits({{0.2, 0.2, -1}, {0.3, 0.3, 1}}), 1u);
  EXPECT_EQ(hits({{0.2, 0.2, 0}, {0.2, 0.2, 0}}), 1u);  // a point in the flat box
  EXPECT_EQ(hits({{1, 1, 0}, {2, 2, 0}}), 1u);          // touching the box's corner
  EXPECT_EQ(hits({{0.2, 0.2, 1e-9}, {0.3, 0.3, 1}}), 0u);
  EXPECT_EQ(hits({{1.5, 0, 0}, {2, 1, 0}}), 0u);
  // Box test, not a triangle test: (0.9, 0.9) is outside the triangle but inside its box.
  EXPECT_EQ(hits({{0.9, 0.9, 0}, {0.95, 0.95, 0}}), 1u);
}

TEST(Bvh, RandomSoupsMatchBruteForce) {
  Random rng(1);
  for (int n : {2, 3, 5, 17, 100, 1000}) {
    const TriangleMesh m = random_soup(rng, n);
    for (int leaf : {1, 4, 16}) expect_matches_brute_force(m, leaf, 300, 100 + n + leaf);
  }
}

TEST(Bvh, SphereMatchesBruteForce) {
  const TriangleMesh m = uv_sphere(0.05, 40, 60);  // 4680 triangles
  expect_matches_brute_force(m, 4, 1000, 11);
}

TEST(Bvh, LongThinStripMatchesBruteForce) {
  const TriangleMesh m = strip(5000);  // 10^4 triangles, 5 m by 1 mm
  ASSERT_EQ(m.triangle_count(), 10000u);
  expect_matches_brute_force(m, 4, 1000, 12);
  // Small boxes along the strip hit only the few triangles around them.
  const Bvh bvh = Bvh::build(m);
  std::vector<std::uint32_t> out;
  bvh.query({{2.5, 0.5e-3, -1e-4}, {2.5, 0.5e-3, 1e-4}}, out);
  EXPECT_EQ(out, brute_force(m, {{2.5, 0.5e-3, -1e-4}, {2.5, 0.5e-3, 1e-4}}));
  EXPECT_LE(out.size(), 4u);
  EXPECT_GE(out.size(), 2u);
}

TEST(Bvh, CoincidentTrianglesStayBalanced) {
  // 1000 copies of one triangle: every centroid ties, the id breaks the tie.
  std::vector<Triangle> soup(1000, Triangle{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  TriangleMesh m = weld(soup);
  ASSERT_EQ(m.triangle_count(), 1000u);
  const Bvh bvh = Bvh::build(m, 4);
  EXPECT_LE(bvh.depth(), 9);  // ceil(log2(250)) + 1
  std::vector<std::uint32_t> out;
  bvh.query({{0.5, 0.5, 0}, {0.5, 0.5, 0}}, out);
  ASSERT_EQ(out.size(), 1000u);
  for (std::uint32_t i = 0; i < 1000; ++i) EXPECT_EQ(out[i], i);
}

TEST(Bvh, DegenerateBoxesOnVerticesAndPlanes) {
  const TriangleMesh m = uv_sphere(1.0, 12, 16);
  const Bvh bvh = Bvh::build(m, 2);
  std::vector<std::uint32_t> out;
  // A point box on each vertex finds at least the triangles that use the vertex.
  for (std::size_t v = 0; v < m.vertex_count(); ++v) {
    const Aabb p{m.vertices[v], m.vertices[v]};
    out.clear();
    bvh.query(p, out);
    ASSERT_EQ(out, brute_force(m, p));
    for (std::size_t t = 0; t < m.triangle_count(); ++t) {
      const auto& tri = m.triangles[t];
      if (tri[0] == v || tri[1] == v || tri[2] == v) {
        EXPECT_TRUE(std::binary_search(out.begin(), out.end(), static_cast<std::uint32_t>(t)));
      }
    }
  }
  // Planes (zero width on one axis) through the equator and beyond the poles.
  for (double z : {0.0, 0.5, 1.0, 1.0 + 1e-12}) {
    const Aabb plane{{-2, -2, z}, {2, 2, z}};
    out.clear();
    bvh.query(plane, out);
    ASSERT_EQ(out, brute_force(m, plane)) << z;
    EXPECT_EQ(out.empty(), z > 1.0);
  }
}

TEST(Bvh, QueryAppendsInAscendingOrder) {
  Random rng(3);
  const TriangleMesh m = random_soup(rng, 500);
  const Bvh bvh = Bvh::build(m);
  std::vector<std::uint32_t> out{7, 3};
  const Aabb box{{0.2, 0.2, 0.2}, {0.7, 0.7, 0.7}};
  bvh.query(box, out);
  ASSERT_GT(out.size(), 10u);
  EXPECT_EQ(out[0], 7u);
  EXPECT_EQ(out[1], 3u);
  EXPECT_TRUE(std::is_sorted(out.begin() + 2, out.end()));
  EXPECT_EQ(std::adjacent_find(out.begin() + 2, out.end()), out.end());  // no duplicates
}

TEST(Bvh, BuildIsDeterministic) {
  Random rng(5);
  const TriangleMesh m = random_soup(rng, 2000);
  const Bvh a = Bvh::build(m);
  const Bvh b = Bvh::build(m);
  ASSERT_EQ(a.node_count(), b.node_count());
  for (std::size_t i = 0; i < a.node_count(); ++i) {
    const Bvh::Node& x = a.nodes()[i];
    const Bvh::Node& y = b.nodes()[i];
    EXPECT_EQ(std::memcmp(&x.box, &y.box, sizeof(Aabb)), 0);
    EXPECT_EQ(x.offset, y.offset);
    EXPECT_EQ(x.count, y.count);
  }
}

TEST(Bvh, LeafSizeBelowOneMeansOne) {
  Random rng(9);
  const TriangleMesh m = random_soup(rng, 50);
  const Bvh bvh = Bvh::build(m, 0);
  for (const Bvh::Node& node : bvh.nodes()) EXPECT_LE(node.count, 1u);
  expect_matches_brute_force(m, 1, 200, 13);
}

}  // namespace
}  // namespace tridem
