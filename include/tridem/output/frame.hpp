// Frame: what one snapshot of a simulation shows, in world coordinates, independent of the World
// (the output writers and the renderer read only this).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "tridem/math/vec3.hpp"

namespace tridem {

struct FrameSphere {
  std::uint32_t body;     // body id
  Vec3 centre;            // m
  double radius;          // m
  Vec3 velocity;          // m/s
  Vec3 angular_velocity;  // rad/s
};

struct FrameMesh {
  std::uint32_t body;          // body id
  bool obstacle;               // fixed or kinematic (drawn and written apart from the particles)
  std::vector<Vec3> vertices;  // world frame, m
  std::vector<std::array<std::uint32_t, 3>> triangles;  // indices into vertices
  Vec3 velocity;                                        // at `centre`, m/s
  Vec3 angular_velocity;                                // rad/s
  // The point `velocity` belongs to and the body turns about, world frame, m: the centre of mass
  // of a particle, the file-frame origin of an obstacle. With it a writer gives every vertex its
  // rigid-body velocity v + w x (p - centre), so a spinning particle or drum shows its surface
  // speed.
  Vec3 centre;
};

struct Frame {
  double time = 0.0;  // s
  std::uint64_t step = 0;
  std::vector<FrameSphere> spheres;
  std::vector<FrameMesh> meshes;
};

}  // namespace tridem
