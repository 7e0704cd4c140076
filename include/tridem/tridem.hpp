// tridem: DEM with triangle-mesh particles. The one header that reaches the whole public API.
#pragma once

#include "tridem/core/result.hpp"
#include "tridem/geometry/closest_points.hpp"
#include "tridem/geometry/generators.hpp"
#include "tridem/geometry/mass_properties.hpp"
#include "tridem/geometry/mesh_validation.hpp"
#include "tridem/geometry/triangle.hpp"
#include "tridem/geometry/triangle_mesh.hpp"
#include "tridem/io/mesh_io.hpp"
#include "tridem/math/mat3.hpp"
#include "tridem/math/quat.hpp"
#include "tridem/math/random.hpp"
#include "tridem/math/vec3.hpp"
#include "tridem/version.hpp"
