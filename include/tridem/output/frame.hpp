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
  std::uint32_t body;  // body id
  Vec3 centre;         // m
  double radius;       // m
  Vec3 velocity;       // m/s
  Vec3 angular_velocity;  // rad/s
};

struct FrameMesh {
  std::uint32_t body;  // body id
  bool obstacle;       // fixed or kinematic (drawn and written apart from the particles)
  std::vector<Vec3> vertices;                             // world frame, m
  std::vector<std::array<std::uint32_t, 3>> triangles;    // indices into vertices
  Vec3 velocity;       // of the centre of mass, m/s
  Vec3 angular_velocity;  // rad/s
};

struct Frame {
  double time = 0.0;          // s
  std::uint64_t step = 0;
  std::vector<FrameSphere> spheres;
  std::vector<FrameMesh> meshes;
};

}  // namespace tridem
