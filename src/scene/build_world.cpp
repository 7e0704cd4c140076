// A World from a Scenario, and the real-geometry checks of the initial configuration.
#include "tridem/scene/build_world.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

#include "scene_geometry.hpp"
#include "tridem/geometry/closest_points.hpp"

namespace tridem {
namespace scene_detail {

PosedBody pose_sphere(const Vec3& centre, double radius) {
  PosedBody p;
  p.sphere = true;
  p.centre = centre;
  p.radius = radius;
  p.box = {centre - Vec3{radius, radius, radius}, centre + Vec3{radius, radius, radius}};
  return p;
}

PosedBody pose_body(const Scenario& scenario, const ScenarioBody& body) {
  if (body.shape_kind == ShapeKind::sphere) return pose_sphere(body.position, body.radius);
  const ScenarioShape& shape = scenario.shapes[body.shape];
  PosedBody p;
  p.sphere = false;
  p.closed = shape.solid;
  p.mesh.triangles = shape.mesh.triangles;
  p.mesh.vertices.reserve(shape.mesh.vertices.size());
  // The same placement as World::add_mesh: the mesh's own frame posed by (orientation, position).
  for (const Vec3& v : shape.mesh.vertices)
    p.mesh.vertices.push_back(rotate(body.orientation, v) + body.position);
  p.box = bounds(p.mesh);
  p.centre = box_centre(p.box);
  for (const Vec3& v : p.mesh.vertices) p.radius = std::max(p.radius, distance(v, p.centre));
  p.bvh = Bvh::build(p.mesh);
  return p;
}

double winding_number(const TriangleMesh& mesh, const Vec3& p) {
  // Σ Ω_t / 4π with the solid angle of each triangle seen from p:
  // tan(Ω/2) = a·(b×c) / (|a||b||c| + (a·b)|c| + (b·c)|a| + (c·a)|b|).
  double sum = 0.0;
  for (const auto& t : mesh.triangles) {
    const Vec3 a = mesh.vertices[t[0]] - p, b = mesh.vertices[t[1]] - p,
               c = mesh.vertices[t[2]] - p;
    const double la = norm(a), lb = norm(b), lc = norm(c);
    const double num = dot(a, cross(b, c));
    const double den = la * lb * lc + dot(a, b) * lc + dot(b, c) * la + dot(c, a) * lb;
    sum += 2.0 * std::atan2(num, den);
  }
  return sum / (4.0 * std::numbers::pi);
}

namespace {

bool inside(const PosedBody& mesh_body, const Vec3& p) {
  if (!mesh_body.closed) return false;
  const Aabb& b = mesh_body.box;
  if (p.x < b.min.x || p.y < b.min.y || p.z < b.min.z || p.x > b.max.x || p.y > b.max.y ||
      p.z > b.max.z)
    return false;
  return winding_number(mesh_body.mesh, p) > 0.5;
}

Overlap sphere_sphere_overlap(const PosedBody& a, const PosedBody& b) {
  // Exact for spheres; the relative 1e-12 only forgives the round-off of "exactly touching".
  const double depth = a.radius + b.radius - distance(a.centre, b.centre);
  Overlap o;
  if (depth > 1e-12 * (a.radius + b.radius)) o = {true, false, depth};
  return o;
}

Overlap sphere_mesh_overlap(const PosedBody& s, const PosedBody& m) {
  double dmin = std::numeric_limits<double>::infinity();
  m.bvh.query(s.box, [&](std::uint32_t t) {
    dmin =
        std::min(dmin, distance(s.centre, closest_point_on_triangle(s.centre, m.mesh.triangle(t))));
  });
  const double tol = 1e-9 * s.radius;
  Overlap o;
  if (dmin < s.radius - tol) {
    o = {true, false, s.radius - dmin};
  } else if (inside(m, s.centre)) {
    o = {true, true, s.radius};
  }
  return o;
}

Overlap mesh_mesh_overlap(const PosedBody& a, const PosedBody& b) {
  // Iterate the smaller mesh's triangles against the larger one's tree.
  const bool swap = a.mesh.triangle_count() > b.mesh.triangle_count();
  const PosedBody& small = swap ? b : a;
  const PosedBody& large = swap ? a : b;
  const double tol = 1e-9 * std::min(a.radius, b.radius);
  Overlap o;
  for (std::size_t t = 0; t < small.mesh.triangle_count(); ++t) {
    const Triangle ts = small.mesh.triangle(t);
    large.bvh.query(grown(bounds(ts), tol), [&](std::uint32_t u) {
      const SignedClosestPoints c = signed_closest_points(ts, large.mesh.triangle(u));
      // Touching (coplanar faces, a corner on a face) gives a depth of 0 or round-off.
      if (c.intersecting && -c.distance > tol) {
        o.overlapping = true;
        o.depth = std::max(o.depth, -c.distance);
      }
    });
  }
  if (o.overlapping) return o;
  // No surface crossing: either apart or one wholly inside the other. Every tested vertex must
  // be inside, so that a vertex merely touching the other surface (winding number 1/2) does not
  // count.
  auto all_inside = [](const PosedBody& inner, const PosedBody& outer) {
    if (!outer.closed) return false;
    const std::size_t n = std::min<std::size_t>(inner.mesh.vertex_count(), 16);
    for (std::size_t i = 0; i < n; ++i)
      if (!inside(outer, inner.mesh.vertices[i])) return false;
    return n > 0;
  };
  if (all_inside(a, b) || all_inside(b, a)) o = {true, true, std::min(a.radius, b.radius)};
  return o;
}

}  // namespace

Overlap overlap(const PosedBody& a, const PosedBody& b) {
  if (!overlaps(a.box, b.box)) return {};
  if (a.sphere && b.sphere) return sphere_sphere_overlap(a, b);
  if (a.sphere) return sphere_mesh_overlap(a, b);
  if (b.sphere) return sphere_mesh_overlap(b, a);
  return mesh_mesh_overlap(a, b);
}

bool closer_than(const PosedBody& a, const PosedBody& b, double gap) {
  if (!overlaps(grown(a.box, gap), b.box)) return false;
  if (a.sphere && b.sphere) return distance(a.centre, b.centre) < a.radius + b.radius + gap;
  if (a.sphere || b.sphere) {
    const PosedBody& s = a.sphere ? a : b;
    const PosedBody& m = a.sphere ? b : a;
    bool close = false;
    m.bvh.query(grown(s.box, gap), [&](std::uint32_t t) {
      if (!close && distance(s.centre, closest_point_on_triangle(s.centre, m.mesh.triangle(t))) <
                        s.radius + gap)
        close = true;
    });
    return close || inside(m, s.centre);
  }
  const bool swap = a.mesh.triangle_count() > b.mesh.triangle_count();
  const PosedBody& small = swap ? b : a;
  const PosedBody& large = swap ? a : b;
  bool close = false;
  for (std::size_t t = 0; t < small.mesh.triangle_count() && !close; ++t) {
    const Triangle ts = small.mesh.triangle(t);
    large.bvh.query(grown(bounds(ts), gap), [&](std::uint32_t u) {
      if (close) return;
      const ClosestPoints c = closest_points(ts, large.mesh.triangle(u));
      close = c.intersecting || c.distance < gap;
    });
  }
  return close || mesh_mesh_overlap(a, b).contained;
}

PointGrid::Cell PointGrid::cell_of(const Vec3& p) const {
  auto c = [&](double x) {
    const double f = std::floor(x / cell_);
    // Far-away points share clamped cells: only more candidates, never a missed one.
    return static_cast<std::int64_t>(std::clamp(f, -1e15, 1e15));
  };
  return {c(p.x), c(p.y), c(p.z)};
}

std::uint64_t PointGrid::key(std::int64_t i, std::int64_t j, std::int64_t k) {
  // 21 bits per axis; cells that alias share a bucket, which costs only extra candidates.
  constexpr std::uint64_t mask = (std::uint64_t{1} << 21) - 1;
  return ((static_cast<std::uint64_t>(i) & mask) << 42) |
         ((static_cast<std::uint64_t>(j) & mask) << 21) | (static_cast<std::uint64_t>(k) & mask);
}

void PointGrid::insert(std::uint32_t id, const Vec3& p) {
  const Cell c = cell_of(p);
  cells_[key(c.i, c.j, c.k)].push_back(id);
}

}  // namespace scene_detail

namespace {

std::string location(const Scenario& s, const SourceLocation& w) {
  return fmt::format("{}:{}:{}", s.name, w.line, w.column);
}

std::string describe(const ScenarioBody& b) {
  const std::string at =
      fmt::format("at [{:.6g}, {:.6g}, {:.6g}]", b.position.x, b.position.y, b.position.z);
  if (b.index >= 0)
    return fmt::format("particle {} of {} ({} '{}') {}", b.index, b.origin,
                       shape_kind_name(b.shape_kind), b.name, at);
  return fmt::format("{} ({} '{}') {}", b.origin, shape_kind_name(b.shape_kind), b.name, at);
}

}  // namespace

Result<void> check_overlaps(const Scenario& s) {
  using namespace scene_detail;
  const std::size_t n = s.bodies.size();
  std::vector<PosedBody> posed;
  posed.reserve(n);
  for (const ScenarioBody& b : s.bodies) posed.push_back(pose_body(s, b));

  std::vector<std::uint32_t> free_ids, obstacle_ids;
  double r_max = 0.0;
  for (std::uint32_t i = 0; i < n; ++i) {
    if (s.bodies[i].motion == Motion::free) {
      free_ids.push_back(i);
      r_max = std::max(r_max, posed[i].radius);
    } else {
      obstacle_ids.push_back(i);
    }
  }
  // Candidate pairs (i < j): free pairs whose bounding spheres overlap (a grid with the largest
  // bounding diameter as its cell finds them all), free–obstacle pairs whose boxes overlap.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
  PointGrid grid(2.0 * r_max);
  for (std::uint32_t i : free_ids) grid.insert(i, posed[i].centre);
  for (std::uint32_t i : free_ids) {
    grid.for_near(posed[i].centre, [&](std::uint32_t j) {
      if (j > i && distance(posed[i].centre, posed[j].centre) < posed[i].radius + posed[j].radius)
        pairs.emplace_back(i, j);
    });
  }
  for (std::uint32_t o : obstacle_ids)
    for (std::uint32_t f : free_ids)
      if (overlaps(posed[o].box, posed[f].box)) pairs.emplace_back(std::min(o, f), std::max(o, f));
  // The first overlapping pair in body order is reported, whatever the grid's bucket order.
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  for (const auto& [i, j] : pairs) {
    const Overlap o = overlap(posed[i], posed[j]);
    if (!o.overlapping) continue;
    const ScenarioBody& a = s.bodies[i];
    const ScenarioBody& b = s.bodies[j];  // declared later: the error points at it
    std::string other = describe(a);
    if (a.origin != b.origin) other += fmt::format(", declared at {}", location(s, a.where));
    if (o.contained)
      return Error{
          fmt::format("{}: key '{}': {} and {} lie one inside the other (real geometry); "
                      "move them apart",
                      location(s, b.where), b.origin, describe(b), other)};
    return Error{fmt::format(
        "{}: key '{}': {} overlaps {} by {:.3g} m (real geometry); move them apart (bodies may "
        "touch or lie within the contact range, not intersect)",
        location(s, b.where), b.origin, describe(b), other, o.depth)};
  }
  return {};
}

Result<World> build_world(const Scenario& s) {
  World world(s.world);
  for (const Material& m : s.materials) {
    auto id = world.add_material(m);
    if (!id) return Error{fmt::format("{}: {}", s.name, id.error().message)};
  }
  for (const MaterialPairSpec& p : s.pairs) {
    auto ok = world.materials().set_pair(p.a, p.b, p.params);
    if (!ok)
      return Error{
          fmt::format("{}: key 'material_pair': {}", location(s, p.where), ok.error().message)};
  }
  std::vector<ShapeId> shape_ids;
  shape_ids.reserve(s.shapes.size());
  for (const ScenarioShape& shape : s.shapes) {
    auto id = world.add_mesh_shape(shape.mesh, shape.source);
    if (!id) return Error{fmt::format("{}: {}", s.name, id.error().message)};
    shape_ids.push_back(*id);
  }
  for (std::size_t i = 0; i < s.bodies.size(); ++i) {
    const ScenarioBody& b = s.bodies[i];
    BodyDesc d;
    d.name = b.name;
    d.material = b.material;
    d.motion = b.motion;
    d.position = b.position;
    d.orientation = b.orientation;
    d.velocity = b.velocity;
    d.angular_velocity = b.angular_velocity;
    auto id = b.shape_kind == ShapeKind::sphere ? world.add_sphere(b.radius, d)
                                                : world.add_mesh(shape_ids[b.shape], d);
    if (!id)
      return Error{
          fmt::format("{}: key '{}': {}", location(s, b.where), b.origin, id.error().message)};
    // Scenario::bodies[i] is BodyId i (traced_bodies and the hopper info rely on it).
    if (*id != i)
      return Error{fmt::format("{}: body ids out of order ({} became {})", s.name, i, *id)};
  }
  return world;
}

}  // namespace tridem
