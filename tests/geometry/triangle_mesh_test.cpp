#include "tridem/geometry/triangle_mesh.hpp"

#include <gtest/gtest.h>

namespace tridem {
namespace {

TEST(Weld, MergesBitIdenticalCornersOnly) {
  const std::vector<Triangle> soup{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}},
                                   {{1, 0, 0}, {1, 1, 0}, {0, 1, 0}},
                                   {{-0.0, 0, 0}, {1, 0, 1e-300}, {0, 1, 0}}};
  const TriangleMesh m = weld(soup);
  // (1,0,1e-300) differs from (1,0,0); -0.0 equals +0.0.
  ASSERT_EQ(m.vertex_count(), 5u);
  ASSERT_EQ(m.triangle_count(), 3u);
  EXPECT_EQ(m.triangles[0], (std::array<std::uint32_t, 3>{0, 1, 2}));
  EXPECT_EQ(m.triangles[1], (std::array<std::uint32_t, 3>{1, 3, 2}));
  EXPECT_EQ(m.triangles[2], (std::array<std::uint32_t, 3>{0, 4, 2}));
  EXPECT_EQ(m.triangle(1).b, (Vec3{1, 1, 0}));
}

TEST(Bounds, EmptyAndScaled) {
  TriangleMesh m;
  EXPECT_EQ(bounds(m).min, (Vec3{0, 0, 0}));
  m = weld({{{0, -1, 2}, {3, 0, 0}, {1, 1, -4}}});
  scale_and_translate(m, 2.0, {1, 0, 0});
  const Aabb b = bounds(m);
  EXPECT_EQ(b.min, (Vec3{1, -2, -8}));
  EXPECT_EQ(b.max, (Vec3{7, 2, 4}));
}

}  // namespace
}  // namespace tridem
