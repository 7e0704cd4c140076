#include "tridem/scene/hopper_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "scene_geometry.hpp"
#include "tridem/dynamics/rigid_body.hpp"
#include "tridem/geometry/generators.hpp"

namespace tridem {

SymmetryMetrics symmetry_metrics(std::span<const double> x, std::span<const double> mass) {
  SymmetryMetrics r;
  const std::size_t n = std::min(x.size(), mass.size());
  if (n == 0) return r;
  double sx = 0, sxm = 0, sm = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sx += x[i];
    sxm += x[i] * mass[i];
    sm += mass[i];
  }
  const auto count = static_cast<double>(n);
  r.ie_x = sx / count;
  r.ie_m = sm > 0 ? sxm / sm : 0.0;
  double vx = 0, vm = 0;
  for (std::size_t i = 0; i < n; ++i) {
    r.m_x = std::max(r.m_x, std::abs(r.ie_x - x[i]));
    r.m_m = std::max(r.m_m, std::abs(r.ie_m - x[i]));
    vx += (x[i] - r.ie_x) * (x[i] - r.ie_x);
    vm += (x[i] - r.ie_m) * (x[i] - r.ie_m);
  }
  r.var_x = vx / count;
  r.var_m = vm / count;
  return r;
}

namespace {
// Where a centre lies: above the outlet plane, below it inside the funnel's footprint (through
// the outlet), or below it outside (it fell past the funnel). The footprint's edge is taken
// halfway between the outlet's inner and outer bottom edges (half-widths a0 and b0 = a0 + t L/H);
// a particle through the outlet has its centre inside a0, one past the outer wall outside b0.
enum Place : std::uint8_t { above = 0, through = 1, outside = 2 };

// The outlet plane and the footprint's edge, derived once from the scenario's hopper.
struct Outlet {
  Vec3 centre{0, 0, 0}, axis{0, 0, 1};
  double edge = INFINITY;  // half-width of the footprint (no hopper: everything goes through)
  bool vertical = true;    // axis along z: a square footprint; else its inscribed circle

  explicit Outlet(const Scenario& s) {
    if (!s.hopper) return;
    const HopperInfo& h = *s.hopper;
    centre = h.outlet_centre;
    axis = h.axis;
    const double a0 = 0.5 * h.outlet_width;
    const double b0 =
        a0 + hopper_wall_offset({h.top_width, h.outlet_width, h.height, h.wall_thickness});
    edge = 0.5 * (a0 + b0);
    vertical = axis.x == 0.0 && axis.y == 0.0;
  }
  double along(const Vec3& p) const { return dot(p - centre, axis); }
  Place place(const Vec3& p) const {
    const double a = along(p);
    if (!(a < 0.0)) return above;
    const Vec3 lateral = (p - centre) - a * axis;
    const double r = vertical ? std::max(std::abs(lateral.x), std::abs(lateral.y)) : norm(lateral);
    return r <= edge ? through : outside;
  }
};
}  // namespace

void DischargeTracker::update(const Scenario& s, const World& w) {
  const Outlet outlet(s);
  passed_.resize(w.body_count(), 0);
  for (std::size_t i = 0; i < passed_.size(); ++i) {
    const auto id = static_cast<BodyId>(i);
    if (!passed_[i] && w.active(id) && w.motion(id) == Motion::free)
      passed_[i] = outlet.place(w.state(id).position);
  }
}

HopperMetrics hopper_metrics(const Scenario& s, const World& w, const DischargeTracker* tracker) {
  HopperMetrics m;
  m.time = w.time();
  m.dissipated_energy = w.dissipated_energy();
  const Vec3 g = w.settings().gravity;
  const Outlet outlet(s);
  std::vector<double> x, mass;
  double lo = INFINITY, hi = -INFINITY, left = INFINITY, right = -INFINITY;
  const std::size_t n = std::min(w.body_count(), s.bodies.size());
  for (std::size_t i = 0; i < n; ++i) {
    const auto id = static_cast<BodyId>(i);
    if (w.motion(id) != Motion::free) continue;
    ++m.particles;
    const BodyState& st = w.state(id);
    const double along = outlet.along(st.position);
    const bool below = along < 0.0;
    m.below_outlet += below ? 1 : 0;
    // The tracker's verdict (where the centre first went below the outlet plane), else now.
    const std::uint8_t seen = tracker && i < tracker->passed().size() ? tracker->passed()[i] : 0;
    const std::uint8_t where =
        seen != above ? seen : static_cast<std::uint8_t>(outlet.place(st.position));
    m.discharged += where == through ? 1 : 0;
    m.spilled += where == outside ? 1 : 0;
    if (!w.active(id)) {
      ++m.removed;
      continue;
    }
    ++m.in_domain;
    const BodyInertia& in = w.inertia(id);
    x.push_back(st.position.x - outlet.centre.x);
    mass.push_back(in.mass);
    const double vt = 0.5 * in.mass * norm2(st.velocity);
    m.translational_kinetic_energy += vt;
    m.kinetic_energy += kinetic_energy(st, in);
    m.potential_energy -= in.mass * dot(g, st.position);
    if (below) {
      ++m.pile_particles;
      lo = std::min(lo, along);
      hi = std::max(hi, along);
      left = std::min(left, st.position.x);
      right = std::max(right, st.position.x);
    }
  }
  m.discharged_fraction =
      m.particles > 0 ? static_cast<double>(m.discharged) / static_cast<double>(m.particles) : 0;
  m.symmetry = symmetry_metrics(x, mass);
  m.x = std::move(x);
  m.mass = std::move(mass);
  if (m.pile_particles >= 2) {
    m.pile_height = hi - lo;
    m.pile_width = right - left;
  }
  return m;
}

OutletRatios outlet_ratios(const Scenario& s) {
  OutletRatios r;
  if (!s.hopper) return r;
  std::vector<double> shape_extent(s.shapes.size(), -1.0);
  double sum = 0;
  std::size_t count = 0;
  for (const ScenarioBody& b : s.bodies) {
    if (b.motion != Motion::free) continue;
    double e = 2.0 * b.radius;
    if (b.shape_kind != ShapeKind::sphere) {
      double& cached = shape_extent[b.shape];
      if (cached < 0) cached = norm(scene_detail::longest_extent(s.shapes[b.shape].mesh.vertices));
      e = cached;
    }
    r.max_extent = std::max(r.max_extent, e);
    sum += e;
    ++count;
  }
  if (count == 0) return r;
  r.mean_extent = sum / static_cast<double>(count);
  r.over_max_extent = s.hopper->outlet_width / r.max_extent;
  r.over_mean_extent = s.hopper->outlet_width / r.mean_extent;
  return r;
}

void hopper_row(const HopperMetrics& m, std::vector<double>& out) {
  const double row[kHopperSeriesColumns] = {m.time,
                                            static_cast<double>(m.discharged),
                                            m.discharged_fraction,
                                            static_cast<double>(m.spilled),
                                            static_cast<double>(m.removed),
                                            m.kinetic_energy,
                                            m.translational_kinetic_energy,
                                            m.dissipated_energy,
                                            m.potential_energy};
  out.insert(out.end(), row, row + kHopperSeriesColumns);
}

}  // namespace tridem
