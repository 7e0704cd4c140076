// Narrow phase: contact elements, patches and their persistence (SPEC §2). See the header for the
// pipeline; this file says why each step is the way it is.
#include "tridem/collision/narrow_phase.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <functional>
#include <limits>

#include "tridem/collision/aabb.hpp"
#include "tridem/geometry/closest_points.hpp"
#include "tridem/geometry/triangle_batch.hpp"

namespace tridem {
namespace {

using narrow_phase_detail::BehindTriangle;
using narrow_phase_detail::Element;
using narrow_phase_detail::ElementKind;
using narrow_phase_detail::FarTriangle;
using narrow_phase_detail::MatchCandidate;

// Elements (and patches) whose normals are within 60 degrees may merge (or continue).
constexpr double kNormalAgreement = 0.5;
// |cos| under which a face counts as edge-on to a gap direction: round-off on a perpendicular
// face (a cube's side face over a floor) must not make it "back-facing".
constexpr double kFacingTolerance = 1e-9;
// Barycentric margin for "the closest point lies strictly inside the triangle" (sphere–mesh):
// a point on a shared edge or vertex of two coplanar triangles must count as on the boundary.
constexpr double kInteriorTolerance = 1e-9;
// Relative tie tolerance between a front and a behind sphere element at the same closest point.
constexpr double kTieTolerance = 1e-12;
// Region boxes are grown by this fraction of the triangles' size on top of ε/2: clipped overlap
// polygons of neighbouring elements share edges that are computed twice and may differ in the
// last bits.
constexpr double kRegionTolerance = 1e-9;
constexpr double kDepthSlackFraction = 0.1;  // of NarrowPhaseParams::length_scale
constexpr std::uint32_t kNone = 0xffffffffu;
// Up to this many vertices in a pair's two meshes, their (vertex, element) keys are sorted by
// counting (a 2 kB table), else by std::sort.
constexpr std::size_t kCountingSortBuckets = 512;
constexpr double kInf = std::numeric_limits<double>::infinity();

Vec3 unit_normal(const Triangle& t) { return normalized(area_normal(t)); }

// ---------------------------------------------------------------------------------------------
// Boxes.

// Lower bound of the distance between the boxes (<= 0 when they overlap): the largest gap
// along an axis. Inlined: a call per candidate triangle was 2 % of the peers' sphere step.
[[gnu::always_inline]] inline double box_gap(const Aabb& a, const Aabb& b) {
  double g = -kInf;
  for (int i = 0; i < 3; ++i) g = std::max({g, a.min[i] - b.max[i], b.min[i] - a.max[i]});
  return g;
}
bool boxes_touch(const Aabb& a, const Aabb& b) {
  for (int i = 0; i < 3; ++i)
    if (a.min[i] > b.max[i] || b.min[i] > a.max[i]) return false;
  return true;
}
double largest_extent(const Aabb& b) {
  return std::max({b.max.x - b.min.x, b.max.y - b.min.y, b.max.z - b.min.z});
}

// ---------------------------------------------------------------------------------------------
// Overlap polygons.

// A convex polygon: a triangle cut by at most four planes has at most 7 corners. The capacity
// is larger so that a numerically non-convex sliver (round-off) can never overflow it.
struct Polygon {
  static constexpr int kCapacity = 16;
  std::array<Vec3, kCapacity + 1> v;  // one more: clip() writes a corner before counting it
  int n = 0;
};

// Sutherland & Hodgman, "Reentrant polygon clipping", CACM 17(1), 1974: the part of `in` with
// dot(m, x) <= offset, walking its edges once (fixed-size storage, no allocation). A polygon
// wholly inside is left as it is and one wholly outside emptied without walking it (30 % and 15 %
// of the calls in a granulate hopper); the walk gives the same in both cases. Returns true when
// the part was written to `out` (else it is `in`, which may have been emptied).
bool clip(Polygon& __restrict in, Polygon& __restrict out, const Vec3& m, double offset) {
  if (in.n == 0) return false;
  std::array<double, Polygon::kCapacity> d;
  int inside = 0;
  for (int i = 0; i < in.n; ++i) {
    d[i] = dot(m, in.v[i]) - offset;
    inside += d[i] <= 0.0 ? 1 : 0;
  }
  if (inside == in.n) return false;
  if (inside == 0) {
    in.n = 0;
    return false;
  }
  int n = 0;
  Vec3 s = in.v[in.n - 1];
  double ds = d[in.n - 1];
  for (int i = 0; i < in.n; ++i) {
    const Vec3 e = in.v[i];
    const double de = d[i];
    // Branch-free: both candidates are written at the end, and kept by counting them. The
    // crossing is divided out on every edge, also where ds = de (0/0 or x/0: IEEE flags and a
    // NaN corner that is never counted; nothing here traps on them).
    out.v[n] = s + (e - s) * (ds / (ds - de));
    n += static_cast<int>(((ds <= 0.0) != (de <= 0.0)) & (n < Polygon::kCapacity));
    out.v[n] = e;
    n += static_cast<int>((de <= 0.0) & (n < Polygon::kCapacity));
    s = e;
    ds = de;
  }
  out.n = n;
  return true;
}

// The part of t over `base` (inside base's prism along its unit normal nb) and at most `range`
// above base's plane. No lower bound: a part below the plane is overlap, which counts. The clips
// alternate between the two polygons of `buffers`; the result is one of them.
const Polygon& clip_over(const Triangle& t, const Triangle& base, const Vec3& nb, double range,
                         Polygon (&buffers)[2]) {
  int cur = 0;
  Polygon& p = buffers[0];
  p.v[0] = t.a, p.v[1] = t.b, p.v[2] = t.c;
  p.n = 3;
  const Vec3 c[3] = {base.a, base.b, base.c};
  for (int i = 0; i < 3 && buffers[cur].n > 0; ++i) {
    const Vec3 m = cross(c[(i + 1) % 3] - c[i], nb);  // outward side normal (base is CCW about nb)
    if (clip(buffers[cur], buffers[1 - cur], m, dot(m, c[i]))) cur = 1 - cur;
  }
  if (clip(buffers[cur], buffers[1 - cur], nb, dot(nb, base.a) + range)) cur = 1 - cur;
  return buffers[cur];
}

// The integrals of a planar polygon counter-clockwise about its unit normal n: its area and
// area × centroid, and ∫ w dA and ∫ w x dA for the linear weight w(x) = range − dot(nb, x −
// origin), the penetration below `range` above the plane (nb, origin). One fan from the first
// corner serves both (Bashein & Detmer, Graphics Gems IV, 1994), each triangle's area computed
// once; the weighted ones are exact for a linear weight on each fan triangle: ∫w = A (w0 + w1 +
// w2)/3 and ∫w x = A/12 (Σ w_i x_i + (Σ w_i)(Σ x_i)) (the quadrature of a linear function times a
// linear function over a triangle).
struct PolygonIntegrals {
  double area = 0.0;
  Vec3 moment{};
  double pressure = 0.0;
  Vec3 pressure_moment{};
};
PolygonIntegrals polygon_integrals(const Polygon& p, const Vec3& n, const Vec3& nb,
                                   const Vec3& origin, double range) {
  PolygonIntegrals r;
  if (p.n < 3) return r;
  auto w = [&](const Vec3& x) { return std::max(0.0, range - dot(nb, x - origin)); };
  const double w0 = w(p.v[0]);
  for (int i = 1; i + 1 < p.n; ++i) {
    const double a = 0.5 * dot(cross(p.v[i] - p.v[0], p.v[i + 1] - p.v[0]), n);
    r.area += a;
    r.moment += a * ((p.v[0] + p.v[i] + p.v[i + 1]) / 3.0);
    const double w1 = w(p.v[i]), w2 = w(p.v[i + 1]);
    const double sw = w0 + w1 + w2;
    r.pressure += a * sw / 3.0;
    r.pressure_moment += (a / 12.0) * (w0 * p.v[0] + w1 * p.v[i] + w2 * p.v[i + 1] +
                                       sw * (p.v[0] + p.v[i] + p.v[i + 1]));
  }
  if (!(r.area > 0.0)) r.area = 0.0, r.moment = {0.0, 0.0, 0.0};
  if (!(r.pressure > 0.0)) r.pressure = 0.0, r.pressure_moment = {0.0, 0.0, 0.0};
  return r;
}

// ---------------------------------------------------------------------------------------------
// Elements.

// The signed distance of the two triangles along the unit direction n: −s* with s* the largest s
// for which a + s n = b has a solution (a in A, b in B), i.e. where the ray s n leaves the
// Minkowski difference M = B − A; +inf if the ray misses M (their shadows along n do not overlap:
// moving A along n never touches B). M is the intersection of its supporting half-spaces
// m·x <= max b·m − min a·m over the facet normals of M — the face normals, the 9 edge × edge
// directions and, for the flat M of parallel triangles, the in-plane normals e × n of all edges
// (the 2D separating axes of the shadows) — so s* = min over m with m·n > 0 of
// (max b·m − min a·m)/(m·n), the ray enters at the max over m·n < 0, and every m ⊥ n must show
// overlapping intervals (Gilbert & Foo 1990; van den Bergen, "Collision Detection in Interactive
// 3D Environments", §4.3.4, ray cast against the Minkowski difference).
// Why not min a·n − max b·n alone (that axis is one of the terms, so this is never deeper): that
// 1-D projection reaches the far corners of a large triangle; with a remembered normal tilted by θ
// against a floor triangle of size L it is ~L sin θ too deep. When both agree to round-off the
// plain projection is returned, so an axis-aligned depth stays exact to the bit.
double directional_separation(const Triangle& a, const Triangle& b, const Vec3& n) {
  const Vec3 ea[3] = {a.b - a.a, a.c - a.b, a.a - a.c};
  const Vec3 eb[3] = {b.b - b.a, b.c - b.b, b.a - b.c};
  // The axis n itself (m·n = 1): exit −(min a·n − max b·n), entry max... exactly.
  const double an[3] = {dot(a.a, n), dot(a.b, n), dot(a.c, n)};
  const double bn[3] = {dot(b.a, n), dot(b.b, n), dot(b.c, n)};
  const double plain = std::min({an[0], an[1], an[2]}) - std::max({bn[0], bn[1], bn[2]});
  double exit = kInf;
  double entry = std::min({bn[0], bn[1], bn[2]}) - std::max({an[0], an[1], an[2]});
  auto axis = [&](const Vec3& m) {
    const double c = dot(m, n);
    const double a0 = dot(a.a, m), a1 = dot(a.b, m), a2 = dot(a.c, m);
    const double b0 = dot(b.a, m), b1 = dot(b.b, m), b2 = dot(b.c, m);
    const double amin = std::min({a0, a1, a2}), amax = std::max({a0, a1, a2});
    const double bmin = std::min({b0, b1, b2}), bmax = std::max({b0, b1, b2});
    if (c > 0.0) {
      exit = std::min(exit, (bmax - amin) / c);
      entry = std::max(entry, (bmin - amax) / c);
    } else if (c < 0.0) {
      exit = std::min(exit, (bmin - amax) / c);
      entry = std::max(entry, (bmax - amin) / c);
    } else if (amin > bmax || bmin > amax) {
      entry = kInf;  // separated across the ray: it misses M
    }
  };
  // Face normals and edge × edge directions, unless their direction is noise (the kernel's
  // sin² > 1e-16 rule) or they are exactly parallel to n (they repeat the plain projection).
  auto facet = [&](const Vec3& m, double scale2) {
    if (norm2(m) > 1e-16 * scale2 && norm2(cross(m, n)) > 0.0) axis(m);
  };
  for (int i = 0; i < 3; ++i) {
    const Vec3 la = cross(ea[i], n), lb = cross(eb[i], n);  // the shadows' edge normals
    if (norm2(la) > 0.0) axis(la);
    if (norm2(lb) > 0.0) axis(lb);
  }
  facet(cross(ea[0], a.c - a.a), norm2(ea[0]) * norm2(ea[2]));
  facet(cross(eb[0], b.c - b.a), norm2(eb[0]) * norm2(eb[2]));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) facet(cross(ea[i], eb[j]), norm2(ea[i]) * norm2(eb[j]));
  const double depth = -plain;  // the exit along m = n
  const double s = std::min(exit, depth);
  if (entry > s) return kInf;
  // Equal to round-off: the plain projection, exact for an axis-aligned n.
  if (depth - s <= 1e-12 * std::max(std::fabs(depth), std::fabs(s))) return plain;
  return -s;
}

// Are the element's faces turned towards each other (n_a·n_b < 0)? Without it the element carries
// no weight under any normal.
bool faces_turned_towards(const Element& e) { return -dot(e.face_a, e.face_b) > 0.0; }

// Do the element's faces face each other across the normal n (n_a·n < 0 < n_b·n, n_a·n_b < 0)?
// Only such a pair carries weight (weigh_element) and may deepen its patch through memory
// (may_continue).
bool faces_meet_along(const Element& e, const Vec3& n) {
  return dot(e.face_a, n) < 0.0 && dot(e.face_b, n) > 0.0 && faces_turned_towards(e);
}

// A deep element (intersecting, or wholly behind a face) without a remembered normal: it votes
// for an axis in fresh_overlap_normals.
bool deep_without_memory(const Element& e) {
  return e.kind != ElementKind::separated && e.previous < 0;
}

// A deep element takes the remembered normal along which it separates most (the separating-axis
// test restricted to the remembered axes: in a corner a pair pressed into the floor picks the
// floor's normal, one pressed into the wall the wall's) among those it may continue: its shadow
// along it must meet the other triangle, and its depth along it must not exceed
// max(previous depth, own depth) by more than `slack` (may_continue).
//
// The bound of that rule: element e at separation `sep` along the remembered normal n continues
// its patch when it is no deeper than its own distance, or the patch's last, by more than
// `slack`. The patch's last distance counts only for faces that meet across n, the elements that
// carry the flat contact (a face pressed deeper than the slack stays in its patch). For the
// others — edge-on faces, triangles at the end of a wall — only their own depth does: the
// patch's last distance is the smallest over its elements, so such an element measured along a
// normal that is not its own could make it deeper step after step. A granulate sliding off the
// funnel's lower rim at ε = 0 was so measured 1.2 mm deep, 12 µm more every step, with the real
// overlap microns, until the penetration check stopped the run; now the rim's pair leaves the
// wall's patch once it reads more than the slack deeper than its own depth.
bool may_continue(const Element& e, const Vec3& n, double sep, double previous_distance,
                  double slack) {
  const double previous = faces_meet_along(e, n) ? previous_distance : 0.0;
  return sep >= std::min({previous, e.distance, 0.0}) - slack;
}

bool assign_remembered(Element& e, const Triangle& ta, const Triangle& tb,
                       std::span<const PreviousPatch> previous, double slack) {
  int best = -1;
  double best_sep = 0.0;
  for (std::size_t k = 0; k < previous.size(); ++k) {
    const Vec3& n = previous[k].normal;
    if (!(norm2(n) > 0.0)) continue;
    const double sep = directional_separation(ta, tb, n);
    if (!(sep < kInf)) continue;  // its shadow along n misses: no contact along n
    if (may_continue(e, n, sep, previous[k].distance, slack) && (best < 0 || sep > best_sep))
      best = static_cast<int>(k), best_sep = sep;
  }
  if (best < 0) return false;
  e.normal = previous[static_cast<std::size_t>(best)].normal;
  e.distance = best_sep;
  e.previous = best;
  return true;
}

// Overlap polygons and region of a mesh–mesh element (SPEC §2: a facing face pair contributes its
// clipped overlap polygons, never a tie point). P_A is ta clipped to tb's prism and to "height
// above tb <= ε", P_B the same with the roles swapped; both are independent of the element's
// normal. The region (for grouping) is the box of both polygons and the closest points: the
// polygons of neighbouring pairs tile the band of width ε where the bodies meet.
void clip_element(Element& e, const Triangle& ta, const Triangle& tb, double range) {
  Polygon buffers_a[2], buffers_b[2];
  const Polygon& pa = clip_over(ta, tb, e.face_b, range, buffers_a);
  const Polygon& pb = clip_over(tb, ta, e.face_a, range, buffers_b);
  Aabb region{cwise_min(e.on_a, e.on_b), cwise_max(e.on_a, e.on_b)};
  for (int i = 0; i < pa.n; ++i)
    region.min = cwise_min(region.min, pa.v[i]), region.max = cwise_max(region.max, pa.v[i]);
  for (int i = 0; i < pb.n; ++i)
    region.min = cwise_min(region.min, pb.v[i]), region.max = cwise_max(region.max, pb.v[i]);
  const PolygonIntegrals ia = polygon_integrals(pa, e.face_a, e.face_b, tb.a, range);
  const PolygonIntegrals ib = polygon_integrals(pb, e.face_b, e.face_a, ta.a, range);
  e.overlap_area = ia.area + ib.area;
  e.overlap_moment = ia.moment + ib.moment;
  e.overlap_pressure = ia.pressure + ib.pressure;
  e.overlap_pressure_moment = ia.pressure_moment + ib.pressure_moment;
  const double size = std::max(largest_extent(bounds(ta)), largest_extent(bounds(tb)));
  const double g = 0.5 * range + kRegionTolerance * size;
  e.region = {region.min - Vec3{g, g, g}, region.max + Vec3{g, g, g}};
}

// Weight and weighted point from the element's normal: w = ½(|P_A| + |P_B|)·(−n_a·n_b), point =
// (|P_A| c_A + |P_B| c_B)/(|P_A| + |P_B|), in the gap. Only faces that face each other across the
// gap carry weight (n_a·n < 0 < n_b·n): a face turned away from the other body — the upper face
// at a sharp edge, the far side of a thin plate — cannot carry a flat contact. The factor
// −n_a·n_b is the projected area: perpendicular faces give nothing.
void weigh_element(Element& e) {
  const double facing = -dot(e.face_a, e.face_b);
  if (faces_meet_along(e, e.normal)) {
    e.weight = 0.5 * e.overlap_area * facing;
    e.weighted_point = (0.5 * facing) * e.overlap_moment;
    e.pressure = 0.5 * e.overlap_pressure * facing;
    e.pressure_moment = (0.5 * facing) * e.overlap_pressure_moment;
    // Nearly parallel faces (within 0.1°, where the closest points' direction is noise of the
    // order of the tilt) take the bisector; beyond 0.5° the closest points' direction (an edge or
    // a corner on a face gets that face's normal); a smoothstep in between keeps the normal
    // continuous as a block tilts.
    const double lo = 0.99996192306417131;  // cos 0.5°
    const double hi = 0.99999847691328769;  // cos 0.1°
    const double t = std::clamp((facing - lo) / (hi - lo), 0.0, 1.0);
    const double beta = t * t * (3.0 - 2.0 * t);
    e.face_normal = normalized(beta * normalized(e.face_b - e.face_a) + (1.0 - beta) * e.normal);
  } else {
    e.weight = 0.0;
    e.weighted_point = {0.0, 0.0, 0.0};
    e.pressure = 0.0;
    e.pressure_moment = {0.0, 0.0, 0.0};
  }
}

// ---------------------------------------------------------------------------------------------
// Grouping.

std::uint32_t find(std::vector<std::uint32_t>& parent, std::uint32_t i) {
  std::uint32_t r = i;
  while (parent[r] != r) r = parent[r];
  while (parent[i] != r) {
    const std::uint32_t next = parent[i];
    parent[i] = r;
    i = next;
  }
  return r;
}
// The smaller index becomes the root, so a set's root is its smallest element: deterministic.
void unite(std::vector<std::uint32_t>& parent, std::uint32_t a, std::uint32_t b) {
  const std::uint32_t ra = find(parent, a), rb = find(parent, b);
  if (ra < rb) parent[rb] = ra;
  if (rb < ra) parent[ra] = rb;
}

// Key of "element i touches vertex v of body `side`": sorting brings the elements that share a
// vertex together (no hash map: the order is the same on every run).
std::uint64_t vertex_key(std::uint32_t side, std::uint32_t vertex, std::uint32_t element) {
  assert(vertex < 0x80000000u);
  return (static_cast<std::uint64_t>(side) << 63) | (static_cast<std::uint64_t>(vertex) << 32) |
         element;
}

// Calls link(p, q), p < q, for every two elements that share a vertex (keys sorted).
template <class Link>
void for_each_vertex_sharing_pair(const std::vector<std::uint64_t>& keys, Link&& link) {
  std::size_t i = 0;
  while (i < keys.size()) {
    std::size_t j = i + 1;
    while (j < keys.size() && (keys[j] >> 32) == (keys[i] >> 32)) ++j;
    for (std::size_t q = i + 1; q < j; ++q)
      for (std::size_t p = i; p < q; ++p)
        link(static_cast<std::uint32_t>(keys[p]), static_cast<std::uint32_t>(keys[q]));
    i = j;
  }
}

// Numbers the groups by their smallest element (root_of(root) == root for every root) and
// lists the members of each group in ascending order.
template <class RootOf>
void collect_groups(NarrowPhaseScratch& s, std::uint32_t n, RootOf&& root_of) {
  s.group_of.assign(n, kNone);
  s.root.clear();
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t r = root_of(i);
    if (s.group_of[r] == kNone) {
      s.group_of[r] = static_cast<std::uint32_t>(s.root.size());
      s.root.push_back(r);
    }
    s.group_of[i] = s.group_of[r];
  }
  const auto groups = static_cast<std::uint32_t>(s.root.size());
  s.group_start.assign(groups + 1, 0);
  for (std::uint32_t i = 0; i < n; ++i) ++s.group_start[s.group_of[i] + 1];
  for (std::uint32_t g = 0; g < groups; ++g) s.group_start[g + 1] += s.group_start[g];
  s.members.resize(n);
  s.cursor.assign(s.group_start.begin(), s.group_start.end() - 1);
  for (std::uint32_t i = 0; i < n; ++i) s.members[s.cursor[s.group_of[i]]++] = i;
}

// A fresh overlap (deep elements with no remembered normal, or that rejected it: see
// assign_remembered). The SAT of one triangle pair is not the bodies' depth:
// the side triangle of a cube sunk into a tessellated floor overlaps the small floor triangle it
// pierces least along some tilted edge–edge axis, or along a horizontal axis at depth ~0 when the
// side face lies on a grid line; and the cube's bottom triangles, wholly inside the floor, have
// no SAT at all. So the deep elements (intersecting, or wholly behind a face) are taken by
// connected components (sharing a vertex, regions touching) and each component votes: among its
// elements' SAT axes and face normals (n_b, −n_a), the axis that most elements accept is chosen
// (ties: the larger least separation) and its acceptors are measured along it, d = min a·n −
// max b·n (directional_separation), as if it were remembered; the others vote again. An element
// accepts an axis if its separation along it is no deeper than its own signed distance by more than
// ε + ¼ min(triangle sizes): a fresh overlap is shallow (one step of motion), so a pair that
// overlaps a good part of a triangle along the axis belongs to another contact (the wall, when a
// cube is pushed into a floor and a wall at once). Leftover intersecting elements keep their own
// SAT; leftover elements wholly behind a face, and components with no intersecting element (the
// far side of a thin plate), are no contact. Returns true if elements were dropped (marked by
// kind = behind and previous = -2).
bool fresh_overlap_normals(NarrowPhaseScratch& s, const MeshView& mesh_a, const MeshView& mesh_b,
                           double range) {
  const auto n = static_cast<std::uint32_t>(s.elements.size());
  auto deep = [&](std::uint32_t i) { return deep_without_memory(s.elements[i]); };
  bool any = false;
  for (std::uint32_t i = 0; i < n; ++i) any |= deep(i);
  if (!any) return false;
  s.parent.resize(n);
  for (std::uint32_t i = 0; i < n; ++i) s.parent[i] = i;
  for_each_vertex_sharing_pair(s.keys, [&](std::uint32_t p, std::uint32_t q) {
    if (!deep(p) || !deep(q) || find(s.parent, p) == find(s.parent, q)) return;
    if (boxes_touch(s.elements[p].region, s.elements[q].region)) unite(s.parent, p, q);
  });
  s.group_keys.clear();
  for (std::uint32_t i = 0; i < n; ++i)
    if (deep(i)) s.group_keys.push_back((static_cast<std::uint64_t>(find(s.parent, i)) << 32) | i);
  std::sort(s.group_keys.begin(), s.group_keys.end());
  s.previous_taken.assign(n, 0);  // 1: measured along a voted axis
  auto less = [](const Vec3& a, const Vec3& b) {
    return a.x != b.x ? a.x < b.x : (a.y != b.y ? a.y < b.y : a.z < b.z);
  };
  auto element = [&](std::size_t k) -> Element& {
    return s.elements[static_cast<std::uint32_t>(s.group_keys[k])];
  };
  auto tolerance = [&](const Element& e) {
    return range + 0.25 * std::min(largest_extent(bounds(mesh_a.triangle(e.ta))),
                                   largest_extent(bounds(mesh_b.triangle(e.tb))));
  };
  bool dropped = false;
  std::size_t i = 0;
  while (i < s.group_keys.size()) {
    std::size_t j = i + 1;
    while (j < s.group_keys.size() && (s.group_keys[j] >> 32) == (s.group_keys[i] >> 32)) ++j;
    bool intersecting = false;
    for (std::size_t k = i; k < j; ++k)
      intersecting |= element(k).kind == ElementKind::intersecting;
    while (intersecting) {
      s.axes.clear();
      for (std::size_t k = i; k < j; ++k) {
        const Element& e = element(k);
        if (s.previous_taken[s.group_keys[k] & 0xffffffffu]) continue;
        if (e.kind == ElementKind::intersecting) s.axes.push_back(e.normal);
        s.axes.push_back(e.face_b);
        s.axes.push_back(-e.face_a);
      }
      if (s.axes.empty()) break;
      std::sort(s.axes.begin(), s.axes.end(), less);
      s.axes.erase(std::unique(s.axes.begin(), s.axes.end()), s.axes.end());
      Vec3 best_axis{};
      std::size_t best_count = 0;
      double best_least = -kInf;
      for (const Vec3& axis : s.axes) {
        if (!(norm2(axis) > 0.0)) continue;
        std::size_t count = 0;
        double least = kInf;
        for (std::size_t k = i; k < j; ++k) {
          const Element& e = element(k);
          if (s.previous_taken[s.group_keys[k] & 0xffffffffu]) continue;
          const double sep =
              directional_separation(mesh_a.triangle(e.ta), mesh_b.triangle(e.tb), axis);
          if (sep < kInf && sep >= e.distance - tolerance(e)) ++count, least = std::min(least, sep);
        }
        if (count > best_count || (count == best_count && count > 0 && least > best_least))
          best_axis = axis, best_count = count, best_least = least;
      }
      if (best_count == 0) break;
      for (std::size_t k = i; k < j; ++k) {
        Element& e = element(k);
        if (s.previous_taken[s.group_keys[k] & 0xffffffffu]) continue;
        const double sep =
            directional_separation(mesh_a.triangle(e.ta), mesh_b.triangle(e.tb), best_axis);
        if (!(sep < kInf && sep >= e.distance - tolerance(e))) continue;
        e.normal = best_axis;
        e.distance = sep;
        s.previous_taken[s.group_keys[k] & 0xffffffffu] = 1;
      }
    }
    for (std::size_t k = i; k < j; ++k) {
      Element& e = element(k);
      if (e.kind == ElementKind::behind && !s.previous_taken[s.group_keys[k] & 0xffffffffu])
        e.previous = -2, dropped = true;
    }
    i = j;
  }
  return dropped;
}

// ---------------------------------------------------------------------------------------------
// Patches.

// SPEC §2: normal = normalised Σ w n, point = Σ w p / Σ w, distance = min d, area = Σ w. A group
// without area (edge-on faces, point and edge contacts only) falls back to weights ε − d (the
// penetration, so the deepest element dominates) and the closest points' midpoints.
PatchGeometry aggregate(const std::vector<Element>& elements, std::span<const std::uint32_t> group,
                        double range) {
  PatchGeometry p;
  double w = 0.0, dmin = kInf, pw = 0.0;
  Vec3 wn{0.0, 0.0, 0.0}, wp{0.0, 0.0, 0.0}, pm{0.0, 0.0, 0.0};
  std::uint32_t deepest = group[0];
  for (const std::uint32_t i : group) {
    const Element& e = elements[i];
    w += e.weight;
    wn += e.weight * (e.weight > 0.0 ? e.face_normal : e.normal);
    wp += e.weighted_point;
    pw += e.pressure;
    pm += e.pressure_moment;
    if (e.distance < dmin) dmin = e.distance, deepest = i;
  }
  if (w > 0.0) {
    p.normal = normalized(wn);
    // The centre of pressure; the area centroid when the faces just touch the range (no
    // penetration anywhere yet).
    p.point = pw > 0.0 ? pm / pw : wp / w;
    p.area = w;
  } else {
    double u = 0.0;
    wn = wp = {0.0, 0.0, 0.0};
    for (const std::uint32_t i : group) u += std::max(0.0, range - elements[i].distance);
    for (const std::uint32_t i : group) {
      const Element& e = elements[i];
      const double ui = u > 0.0 ? std::max(0.0, range - e.distance) : 1.0;
      wn += ui * e.normal;
      wp += ui * (0.5 * (e.on_a + e.on_b));
    }
    p.normal = normalized(wn);
    p.point = wp / (u > 0.0 ? u : static_cast<double>(group.size()));
  }
  if (!(norm2(p.normal) > 0.0)) p.normal = elements[deepest].normal;
  p.distance = dmin;
  p.force_distance = w > 0.0 ? range - pw / w : dmin;
  p.pressure = w > 0.0 ? pw : 0.0;
  p.elements = static_cast<std::uint32_t>(group.size());
  return p;
}

// Each new patch continues at most one previous patch and vice versa. One old and one new patch
// match whenever they point the same way (n·n_prev > 0): a sliding or rolling body keeps its
// spring however far the point moves. Otherwise greedy by score n·n_prev − |p − p_prev| / L
// among pairs with n·n_prev >= cos 60° and |p − p_prev| <= L (L = length_scale; no distance
// limit and the distance only breaking ties when L = 0). Ties go to the lower indices.
void match_patches(std::span<const PatchGeometry> patches, std::span<const PreviousPatch> previous,
                   double length_scale, NarrowPhaseScratch& s) {
  s.match.assign(patches.size(), -1);
  if (patches.empty() || previous.empty()) return;
  if (patches.size() == 1 && previous.size() == 1) {
    if (dot(patches[0].normal, previous[0].normal) > 0.0) s.match[0] = 0;
    return;
  }
  s.match_candidates.clear();
  for (std::size_t g = 0; g < patches.size(); ++g) {
    for (std::size_t k = 0; k < previous.size(); ++k) {
      const double c = dot(patches[g].normal, previous[k].normal);
      if (!(c >= kNormalAgreement)) continue;
      const double r = distance(patches[g].point, previous[k].point);
      if (length_scale > 0.0 && !(r <= length_scale)) continue;
      const double score = length_scale > 0.0 ? c - r / length_scale : c;
      s.match_candidates.push_back(
          {score, static_cast<std::uint32_t>(g), static_cast<std::uint32_t>(k)});
    }
  }
  std::sort(s.match_candidates.begin(), s.match_candidates.end(),
            [&](const MatchCandidate& x, const MatchCandidate& y) {
              if (x.score != y.score) return x.score > y.score;
              const double rx = distance(patches[x.patch].point, previous[x.previous].point);
              const double ry = distance(patches[y.patch].point, previous[y.previous].point);
              if (rx != ry) return rx < ry;
              if (x.patch != y.patch) return x.patch < y.patch;
              return x.previous < y.previous;
            });
  s.previous_taken.assign(previous.size(), 0);
  for (const MatchCandidate& m : s.match_candidates) {
    if (s.match[m.patch] >= 0 || s.previous_taken[m.previous]) continue;
    s.match[m.patch] = static_cast<std::int32_t>(m.previous);
    s.previous_taken[m.previous] = 1;
  }
}

template <class T>
void sorted_unique(std::vector<T>& keys) {
  if (!std::is_sorted(keys.begin(), keys.end())) std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
}

bool have_boxes(const MeshView& m) {
  return !m.triangle_boxes.empty() && m.triangle_boxes.size() == m.triangles.size();
}

// Where p lies against the plane of t, whose area normal (pointing to the front) is n (tp's
// area normal or its negation), for a triangle whose normal is not noise (tp.well_shaped);
// `unknown` otherwise. `far`: more than `limit` in front, and so is every point of t
// (its distance from p exceeds the limit); `behind`: behind the plane; `near` otherwise. The
// heights are padded by 1e-9 of the coordinates' size, far above their round-off and that of the
// closest point (which lies in the plane to ~1e-15 of that size). `plane` gets the height times
// |n|, |n|² and the pad, which bound the distance from below (see FarTriangle).
enum class PlaneSide : std::uint8_t { unknown, far, near, behind };
PlaneSide plane_side(const Vec3& p, const Triangle& t, const Vec3& n, const TrianglePlane& tp,
                     double limit, FarTriangle& plane) {
  if (!tp.well_shaped) return PlaneSide::unknown;
  const double n2 = tp.n2;
  const double size = std::max(max_abs(p), tp.corner_size);
  const double pad = 1e-9 * size;
  const double lim = limit + pad;
  const double h = dot(p - t.a, n);  // |n| × the height
  plane = {h, n2, pad};
  if (h > 0.0 && h * h > lim * lim * n2) return PlaneSide::far;
  return h < 0.0 ? PlaneSide::behind : PlaneSide::near;
}

// Does a far triangle's distance from the centre possibly reach down to `len`? Its distance is at
// least its height minus the pad.
bool may_be_within(const FarTriangle& f, double len) {
  const double r = len + f.pad;
  return f.height_times_n * f.height_times_n <= r * r * f.n2;
}

// How far a sphere–mesh element lies from a remembered patch that may claim it (sphere_mesh's
// memory rule: it points against the patch's normal, and a claim needs this within the radius);
// infinite when it points along it.
double claim_distance(const Element& e, const PreviousPatch& p) {
  return dot(e.normal, p.normal) < 0.0 ? distance(e.on_b, p.point) : kInf;
}

// The distance of a far triangle from the centre (its closest point, in the canonical corner
// order like every sphere–triangle measurement).
__attribute__((always_inline)) inline double far_distance(const Vec3& centre, const MeshView& mesh,
                                                          const FarTriangle& f) {
  const Triangle tri = mesh.ordered_triangle(f.triangle, mesh.plane(f.triangle).order);
  return norm(centre - closest_point_on_canonical_triangle(centre, tri));
}

// The element of a sphere (centre, radius) and triangle t of a mesh (in the canonical corner
// order, area normal big_n: inward when reversed), appended to `elements` when it is in range; a
// front one out of range lowers far_front.
__attribute__((always_inline)) inline void add_sphere_element(
    const Vec3& centre, double radius, double range, std::uint32_t t, const Triangle& tri,
    const Vec3& big_n, bool reversed, std::vector<Element>& elements, double& far_front) {
  const Vec3 q = closest_point_on_canonical_triangle(centre, tri);
  const Vec3 v = centre - q;
  const double len = norm(v);
  const Vec3 nt = reversed ? -normalized(big_n) : normalized(big_n);
  // Built in place (an Element is ~440 bytes: a local copied in cost more than the rest of a
  // sphere's element), taken back when it is out of range.
  Element& e = elements.emplace_back();
  e.tb = t;
  e.on_b = q;
  if (len > 0.0 && dot(v, nt) >= 0.0) {
    e.distance = len - radius;
    e.normal = v / len;
  } else if (len > 0.0) {
    e.distance = -len - radius;
    e.normal = -v / len;
    e.kind = ElementKind::behind;
  } else if (norm2(nt) > 0.0) {
    e.distance = -radius;
    e.normal = nt;
    e.kind = ElementKind::behind;
  } else {  // the centre on a degenerate triangle: no direction
    elements.pop_back();
    return;
  }
  if (!(e.distance < range)) {
    if (e.kind == ElementKind::separated) far_front = std::min(far_front, len);
    elements.pop_back();
    return;
  }
  e.on_a = centre - radius * e.normal;
  // Barycentric coordinates of q (areas of the sub-triangles over the whole).
  const double nn = norm2(big_n);
  if (nn > 0.0) {
    const double la = dot(cross(tri.b - q, tri.c - q), big_n) / nn;
    const double lb = dot(cross(tri.c - q, tri.a - q), big_n) / nn;
    e.interior = std::min({la, lb, 1.0 - la - lb}) > kInteriorTolerance;
  }
}

// The elements of the sphere–mesh candidates set aside with the centre behind their plane
// (s.behind_triangles): those that the side rule or the memory of sphere_mesh may keep, put into
// their place in s.elements (in triangle order). Out of line: sphere_mesh's own loop, on every
// candidate of every pair, stays small enough for its calls to be inlined.
__attribute__((noinline)) void add_behind_elements(const Vec3& centre, double radius, double range,
                                                   const MeshView& mesh,
                                                   std::span<const PreviousPatch> previous,
                                                   NarrowPhaseScratch& s, double& far_front) {
  // The nearest front distance measured, front_bound: over the front elements out of range
  // (far_front) and those in range that no remembered patch claims (the test of sphere_mesh's
  // memory loop), the nearest_front its side rule starts from; and over the far triangles that
  // may be as near as a set-aside triangle's plane, which the side rule's own step measures too
  // when a behind element would stay (one whose distance is at most that element's is among
  // those it measures). Most such spheres touch nothing: all their front triangles are far.
  auto claimed = [&](const Element& e) {
    for (const PreviousPatch& p : previous)
      if (claim_distance(e, p) <= radius) return true;
    return false;
  };
  double front_bound = far_front;
  for (const Element& e : s.elements)
    if (e.kind == ElementKind::separated && !claimed(e))
      front_bound = std::min(front_bound, distance(centre, e.on_b));
  double deepest = 0.0;  // the deepest the centre lies behind a set-aside triangle's plane
  for (const BehindTriangle& b : s.behind_triangles)
    deepest = std::max(deepest, -b.plane.height_times_n / std::sqrt(b.plane.n2));
  for (const FarTriangle& f : s.far_triangles)
    if (may_be_within(f, deepest))
      front_bound = std::min(front_bound, far_distance(centre, mesh, f));
  // Is the centre deeper behind b's plane than front_bound, by b's pad (1e-9 of the
  // coordinates' size, far above the round-off of the heights and of the closest points)? Then
  // b's element would be behind and no nearer than that front distance, and the side rule drops
  // it, unless the memory keeps it: every remembered patch must either lie too far from the
  // triangle to claim it (its box more than R away) or put it out of range along its normal (at
  // every corner, so at every point of it: the height is linear). Then b is not measured.
  auto out_of_contention = [&](const BehindTriangle& b) {
    const FarTriangle& plane = b.plane;
    const double reach = front_bound + plane.pad;
    if (!(plane.height_times_n * plane.height_times_n >= reach * reach * plane.n2)) return false;
    const Aabb box = bounds(b.tri);
    for (const PreviousPatch& p : previous) {
      const Vec3 gap = cwise_max(cwise_max(box.min - p.point, p.point - box.max), Vec3{});
      if (norm2(gap) > (radius + plane.pad) * (radius + plane.pad)) continue;
      const double least =
          std::min({dot(centre - b.tri.a, p.normal), dot(centre - b.tri.b, p.normal),
                    dot(centre - b.tri.c, p.normal)}) -
          radius;
      if (!(least >= range + plane.pad)) return false;
    }
    return true;
  };
  for (const BehindTriangle& b : s.behind_triangles) {
    if (out_of_contention(b)) continue;
    const std::size_t before = s.elements.size();
    add_sphere_element(centre, radius, range, b.plane.triangle, b.tri, b.area_normal, b.reversed,
                       s.elements, far_front);
    if (s.elements.size() == before) continue;
    // Into its place: the elements stay in the candidates' (triangle) order.
    const auto at = std::upper_bound(s.elements.begin(), s.elements.end() - 1, b.plane.triangle,
                                     [](std::uint32_t t, const Element& e) { return t < e.tb; });
    std::rotate(at, s.elements.end() - 1, s.elements.end());
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------

TrianglePlane triangle_plane(const Triangle& t) {
  TrianglePlane tp;
  tp.order = mirror_canonical_order(t);
  const Vec3 v[3] = {t.a, t.b, t.c};
  const Triangle c{v[tp.order.corner[0]], v[tp.order.corner[1]], v[tp.order.corner[2]]};
  tp.area_normal = area_normal(c);
  tp.n2 = norm2(tp.area_normal);
  const Vec3 ab = c.b - c.a, ac = c.c - c.a;
  tp.well_shaped = tp.n2 > 1e-8 * norm2(ab) * norm2(ac);
  tp.corner_size = std::max({max_abs(c.a), max_abs(c.b), max_abs(c.c)});
  return tp;
}

void sphere_mesh(const Vec3& centre, double radius, const MeshView& mesh,
                 std::span<const std::uint32_t> candidate_triangles,
                 const NarrowPhaseParams& params, std::span<const PreviousPatch> previous,
                 NarrowPhaseScratch& scratch, std::vector<PatchGeometry>& out) {
  NarrowPhaseScratch& s = scratch;
  const double range = params.range;
  // In ascending order, once each (the tree's hits, and the world's cached lists, already are).
  std::span<const std::uint32_t> triangles = candidate_triangles;
  if (std::adjacent_find(triangles.begin(), triangles.end(), std::greater_equal<>{}) !=
      triangles.end()) {
    s.triangles.assign(triangles.begin(), triangles.end());
    sorted_unique(s.triangles);
    triangles = s.triangles;
  }

  // Elements: the analytic signed distance to each triangle (closest point q, v = c − q). A
  // centre behind the face's plane is inside the body: d = −|v| − R with the normal −v/|v|
  // pointing out of the face, so the normal stays put as the centre crosses the plane.
  const bool boxes = have_boxes(mesh);
  const Aabb sphere_box{centre - Vec3{radius, radius, radius},
                        centre + Vec3{radius, radius, radius}};
  s.elements.clear();
  s.far_triangles.clear();
  // The nearest front distance over all candidates, in range or not: the side rule below needs
  // it (outside a granulate, its nearest face may be just out of range while a far face, behind
  // whose plane the centre lies, is "in range" at d = −|v| − R).
  double far_front = kInf;
  // A triangle whose plane lies farther than R + ε in front of the centre is out of range and in
  // front (the closest point lies in the plane); most candidates against a large obstacle are
  // (83–97 % in the hoppers). Their distances only matter to the side rule, so they are measured
  // only when an element behind a face needs them.
  const double limit = radius + range + 1e-6 * (radius + range);
  // A triangle with the centre behind its plane (the far faces of a thick wall or of a plate:
  // 98 % of the closest points of the SPEC §6 sphere hopper, nearly all dropped by the side rule)
  // is set aside until the nearest front distance is known (out_of_contention below).
  s.behind_triangles.clear();
  for (const std::uint32_t t : triangles) {
    if (boxes && box_gap(sphere_box, mesh.triangle_boxes[t]) > range) continue;
    // On the canonical corner order (mirror_canonical), like closest_point_on_triangle: a sphere
    // and its mirror image against mirror-image triangles get mirror-image elements, bit for bit.
    const TrianglePlane tp = mesh.plane(t);
    const bool reversed = tp.order.reversed;
    const Triangle tri = mesh.ordered_triangle(t, tp.order);
    const Vec3& big_n = tp.area_normal;  // of the canonical order: inward when reversed
    FarTriangle plane;
    const PlaneSide side =
        params.plane_cull ? plane_side(centre, tri, reversed ? -big_n : big_n, tp, limit, plane)
                          : PlaneSide::unknown;
    plane.triangle = t;
    if (side == PlaneSide::far) {
      s.far_triangles.push_back(plane);
    } else if (side == PlaneSide::behind) {
      s.behind_triangles.push_back({plane, tri, big_n, reversed});
    } else {
      add_sphere_element(centre, radius, range, t, tri, big_n, reversed, s.elements, far_front);
    }
  }
  if (!s.behind_triangles.empty())
    add_behind_elements(centre, radius, range, mesh, previous, s, far_front);
  // Memory first (SPEC §2: a continued contact never flips). An element that points against a
  // remembered normal while its closest point lies within R of that patch's point is the same
  // contact seen from the far side — the centre has passed a thin wall's mid-plane or the wall
  // itself — and is measured along the remembered normal: d = (c − q)·n_prev − R. A genuine
  // contact on the opposite side (a sphere in a slot touching the other wall) lies ~2R away.
  if (!previous.empty()) {
    for (Element& e : s.elements) {
      double best = kInf;
      for (std::size_t k = 0; k < previous.size(); ++k) {
        const double r = claim_distance(e, previous[k]);
        if (r <= radius && r < best) best = r, e.previous = static_cast<std::int32_t>(k);
      }
      if (e.previous < 0) continue;
      e.normal = previous[static_cast<std::size_t>(e.previous)].normal;
      e.distance = dot(centre - e.on_b, e.normal) - radius;
      e.on_a = centre - radius * e.normal;
    }
    std::erase_if(s.elements, [&](const Element& e) { return !(e.distance < range); });
  }
  // Then the side of the centre. A behind element is the wrong side of an edge or a vertex when
  // a front element is at least as near: outside a sharp convex edge (exterior angle > 90°) the
  // centre is behind one face's plane while in front of the other's, at the same closest point;
  // above a thin plate the far face is behind and farther. And inside the body only the nearest
  // face counts (inside a thin plate the far face points the other way). The nearest feature
  // decides (Bærentzen & Aanæs, IEEE TVCG 11(3), 2005). Remembered elements are exempt.
  double nearest_front = far_front, nearest_behind = kInf;
  for (const Element& e : s.elements) {
    if (e.previous >= 0) continue;
    const double len = distance(centre, e.on_b);
    if (e.kind == ElementKind::separated) nearest_front = std::min(nearest_front, len);
    if (e.kind == ElementKind::behind) nearest_behind = std::min(nearest_behind, len);
  }
  auto wrong_side = [&](const Element& e) {
    if (e.previous >= 0 || e.kind != ElementKind::behind) return false;
    const double len = distance(centre, e.on_b);
    return nearest_front <= len * (1.0 + kTieTolerance) ||
           nearest_behind < len * (1.0 - kTieTolerance);
  };
  // The triangles put out of range by their plane are front triangles too. They can only drop
  // more behind elements (a smaller nearest front), so they are measured only when a behind
  // element would stay without them, and only those that may lie within that element's reach.
  double reach = -kInf;
  for (const Element& e : s.elements)
    if (e.kind == ElementKind::behind && !wrong_side(e))
      reach = std::max(reach, distance(centre, e.on_b) * (1.0 + kTieTolerance));
  if (reach >= 0.0)
    for (const FarTriangle& f : s.far_triangles)
      if (may_be_within(f, reach))
        nearest_front = std::min(nearest_front, far_distance(centre, mesh, f));
  std::erase_if(s.elements, wrong_side);
  const auto n = static_cast<std::uint32_t>(s.elements.size());
  if (n == 0) return;

  // Patches are the local minima of the distance over the surface: every element descends to its
  // neighbour (shares a vertex) of least (d, triangle) if that is less than its own; the ends of
  // the descent are the patches. An element whose closest point is strictly inside its triangle
  // is a genuine face contact and always a minimum: a sphere in a groove touches both faces (two
  // contacts) even when the faces are less than 60° apart, while on a tessellated plane (or any
  // convex surface) only one triangle can contain the closest point, so one patch whatever the
  // tessellation. No normal agreement is asked of a descent: an element with a strictly nearer
  // neighbour is not a minimum, whatever its direction — the neighbour triangle of a sphere deep
  // in a tessellated floor has its closest point on the shared edge, more than 60° off vertical.
  std::vector<std::uint32_t>& group_of = s.group_of;
  if (n == 1) {
    // One element (most pairs): its own group and patch, which the descent below also gives.
    s.root.assign(1, 0);
    group_of.assign(1, 0);
  } else {
    auto less = [&](std::uint32_t x, std::uint32_t y) {
      const Element &ex = s.elements[x], &ey = s.elements[y];
      return ex.distance < ey.distance || (ex.distance == ey.distance && ex.tb < ey.tb);
    };
    s.parent.assign(n, kNone);
    auto offer = [&](std::uint32_t from, std::uint32_t to) {
      if (s.elements[from].interior || !less(to, from)) return;
      if (s.parent[from] == kNone || less(to, s.parent[from])) s.parent[from] = to;
    };
    if (params.convex_pair) {
      // A sphere and a convex mesh: one contact, the nearest element.
      std::uint32_t best = 0;
      for (std::uint32_t i = 1; i < n; ++i)
        if (less(i, best)) best = i;
      for (std::uint32_t i = 0; i < n; ++i) s.parent[i] = i == best ? kNone : best;
    } else {
      s.keys.clear();
      for (std::uint32_t i = 0; i < n; ++i)
        for (const std::uint32_t v : mesh.triangles[s.elements[i].tb])
          s.keys.push_back(vertex_key(1, v, i));
      std::sort(s.keys.begin(), s.keys.end());
      for_each_vertex_sharing_pair(s.keys, [&](std::uint32_t p, std::uint32_t q) {
        offer(p, q);
        offer(q, p);
      });
    }
    // Roots: descents strictly decrease (d, triangle), so they end. The group is numbered by its
    // smallest element, not by its root.
    s.group_of.assign(n, kNone);
    auto root_of = [&](std::uint32_t i) {
      while (s.parent[i] != kNone) i = s.parent[i];
      return i;
    };
    s.root.clear();
    std::vector<std::uint32_t>& root_group = s.group_start;  // root element -> group, temporarily
    root_group.assign(n, kNone);
    for (std::uint32_t i = 0; i < n; ++i) {
      const std::uint32_t r = root_of(i);
      if (root_group[r] == kNone) {
        root_group[r] = static_cast<std::uint32_t>(s.root.size());
        s.root.push_back(r);
      }
      group_of[i] = root_group[r];
    }
  }
  const auto groups = static_cast<std::uint32_t>(s.root.size());
  s.patches.clear();
  for (std::uint32_t g = 0; g < groups; ++g) {
    const Element& e = s.elements[s.root[g]];
    PatchGeometry p;
    p.normal = e.normal;
    p.distance = e.distance;
    p.point = centre - p.normal * (radius + 0.5 * p.distance);
    p.area = 0.0;
    s.patches.push_back(p);
  }
  for (std::uint32_t i = 0; i < n; ++i) ++s.patches[group_of[i]].elements;

  match_patches(s.patches, previous, params.length_scale, s);
  for (std::uint32_t g = 0; g < groups; ++g) {
    PatchGeometry p = s.patches[g];
    const std::int32_t k = s.match[g];
    if (k >= 0) {
      const Vec3& np = previous[static_cast<std::size_t>(k)].normal;
      // A continued patch never flips (the centre pushed through a thin wall): keep the
      // remembered normal and measure along it.
      if (dot(p.normal, np) < 0.0) {
        p.normal = np;
        p.distance = dot(centre - s.elements[s.root[g]].on_b, np) - radius;
        p.point = centre - p.normal * (radius + 0.5 * p.distance);
      }
      p.previous = k;
    }
    p.force_distance = p.distance;
    out.push_back(p);
  }
}

namespace {

// The keys (a << 32) | b of triangle pairs, in their order.
void pair_keys(std::span<const TrianglePair> pairs, std::vector<std::uint64_t>& keys) {
  keys.clear();
  for (const TrianglePair& c : pairs) keys.push_back((static_cast<std::uint64_t>(c.a) << 32) | c.b);
}

// Appends to `batch` the pairs of `keys` ((a << 32) | b) whose triangle boxes are within `limit`
// of each other (all of them when the meshes have no boxes), in the order of `keys`, with their
// triangles' coordinates.
void append_near(const MeshView& mesh_a, const MeshView& mesh_b,
                 std::span<const std::uint64_t> keys, double limit, TrianglePairBatch& batch) {
  const bool boxes = have_boxes(mesh_a) && have_boxes(mesh_b);
  const std::size_t first = batch.keys.size();
  for (const std::uint64_t key : keys) {
    const auto a = static_cast<std::uint32_t>(key >> 32), b = static_cast<std::uint32_t>(key);
    if (boxes && box_gap(mesh_a.triangle_boxes[a], mesh_b.triangle_boxes[b]) > limit) continue;
    batch.keys.push_back(key);
  }
  const std::size_t n = batch.keys.size();
  batch.a.resize(n);
  batch.b.resize(n);
  for (std::size_t i = first; i < n; ++i) {
    const std::uint64_t key = batch.keys[i];
    batch.a.set(i, mesh_a.triangle(static_cast<std::uint32_t>(key >> 32)));
    batch.b.set(i, mesh_b.triangle(static_cast<std::uint32_t>(key)));
  }
}

}  // namespace

void measure_pairs(TrianglePairBatch& batch, bool points) {
  const std::size_t n = batch.size();
  batch.distance.resize(n);
  batch.flags.resize(n);
  if (points) batch.points.resize(6 * n);
  triangle_distances(batch.a, batch.b, n, batch.distance.data(), batch.flags.data(),
                     points ? batch.points.data() : nullptr);
}

std::size_t mesh_mesh_collect(const MeshView& mesh_a, const MeshView& mesh_b,
                              std::span<const TrianglePair> candidates, double range,
                              NarrowPhaseScratch& scratch, TrianglePairBatch& batch) {
  // Candidates sorted and deduplicated: the result does not depend on the caller's order.
  pair_keys(candidates, scratch.keys);
  sorted_unique(scratch.keys);
  const std::size_t first = batch.size();
  append_near(mesh_a, mesh_b, scratch.keys, range, batch);
  return first;
}

void keep_pairs_within(const MeshView& mesh_a, const MeshView& mesh_b,
                       std::vector<TrianglePair>& pairs, double limit, NarrowPhaseScratch& s,
                       std::vector<double>& distances) {
  pair_keys(pairs, s.keys);
  TrianglePairBatch& batch = s.batch;
  batch.clear();
  append_near(mesh_a, mesh_b, s.keys, limit, batch);
  measure_pairs(batch, false);
  pairs.clear();
  distances.clear();
  for (std::size_t i = 0; i < batch.size(); ++i) {
    // Intersecting pairs (distance 0) stay whatever the limit, 0 too; a NaN (coordinates that
    // are not finite) keeps the pair.
    if (!(batch.flags[i] & kPairIntersecting) && batch.distance[i] >= limit) continue;
    const std::uint64_t key = batch.keys[i];
    pairs.push_back({static_cast<std::uint32_t>(key >> 32), static_cast<std::uint32_t>(key)});
    distances.push_back(batch.distance[i]);
  }
}

void mesh_mesh(const MeshView& mesh_a, const MeshView& mesh_b,
               std::span<const TrianglePair> candidates, const NarrowPhaseParams& params,
               std::span<const PreviousPatch> previous, NarrowPhaseScratch& scratch,
               std::vector<PatchGeometry>& out) {
  TrianglePairBatch& batch = scratch.batch;
  batch.clear();
  mesh_mesh_collect(mesh_a, mesh_b, candidates, params.range, scratch, batch);
  measure_pairs(batch);
  mesh_mesh_patches(mesh_a, mesh_b, batch, 0, batch.size(), params, previous, scratch, out);
}

void mesh_mesh_patches(const MeshView& mesh_a, const MeshView& mesh_b,
                       const TrianglePairBatch& batch, std::size_t begin, std::size_t end,
                       const NarrowPhaseParams& params, std::span<const PreviousPatch> previous,
                       NarrowPhaseScratch& scratch, std::vector<PatchGeometry>& out) {
  NarrowPhaseScratch& s = scratch;
  assert(end <= batch.size() && batch.points.size() >= 6 * end && "measured with points");
  const double range = params.range;
  const double slack =
      params.length_scale > 0.0 ? range + kDepthSlackFraction * params.length_scale : kInf;

  // The pairs that pass the box pre-test go through the batched exact kernel first
  // (triangle_batch.hpp): its distance is closest_points()'s bit for bit, which for separated
  // pairs is signed_closest_points()'s, so dropping the pairs it puts out of range drops exactly
  // the ones the full query below would drop; intersecting pairs (signed distance <= 0) always go
  // on. The full query then runs on the few pairs in range only.
  s.elements.clear();
  for (std::size_t i = begin; i < end; ++i) {
    if (!(batch.flags[i] & kPairIntersecting) && !(batch.distance[i] < range)) continue;
    const std::uint64_t key = batch.keys[i];
    const auto a = static_cast<std::uint32_t>(key >> 32), b = static_cast<std::uint32_t>(key);
    const Triangle ta = mesh_a.triangle(a), tb = mesh_b.triangle(b);
    // Apart: the kernel's distance and points are the reference's, and so is the normal
    // signed_closest_points() makes of them. Touching, intersecting or a gap below round-off
    // (no usable normal): the full signed query.
    SignedClosestPoints c;
    const double* q = batch.points.data() + 6 * i;
    const double kd = batch.distance[i];
    const Vec3 qa{q[0], q[1], q[2]}, qb{q[3], q[4], q[5]};
    const Vec3 kn = kd > 0.0 ? (qa - qb) / kd : Vec3{};
    if (!(batch.flags[i] & kPairIntersecting) && kd > 0.0 && is_finite(kn))
      c = {kd, kn, qa, qb, false};
    else
      c = signed_closest_points(ta, tb);
    if (!(c.distance < range)) continue;
    // Built in place (an Element is ~440 bytes): taken back when memory puts it out of range.
    Element& e = s.elements.emplace_back();
    e.ta = a;
    e.tb = b;
    e.distance = c.distance;
    e.normal = c.normal;
    e.on_a = c.on_a;
    e.on_b = c.on_b;
    e.face_a = unit_normal(ta);
    e.face_b = unit_normal(tb);
    if (c.intersecting) {
      e.kind = ElementKind::intersecting;
    } else if (dot(c.normal, e.face_a) > kFacingTolerance ||
               dot(c.normal, e.face_b) < -kFacingTolerance) {
      // The gap must lie in front of both faces (n_a·n <= 0 <= n_b·n). Otherwise the pair looks
      // through a body: a triangle wholly inside the other body (pushed below a floor), or the
      // far face of a thin part. For a genuine contact between convex features at least one
      // triangle around each feature passes (−n lies in the feature's normal cone, a positive
      // combination of its faces' normals), with the same distance.
      e.kind = ElementKind::behind;
    }
    if (e.kind != ElementKind::separated) {
      // Chicken and egg (the remembered normal is needed before grouping, which needs normals):
      // deep elements are measured along a remembered normal *before* grouping, chosen by
      // assign_remembered; after matching, those of a continued patch are re-measured along that
      // patch's normal if they chose another. Deep elements with no usable memory vote for an
      // axis (fresh_overlap_normals).
      assign_remembered(e, ta, tb, previous, slack);
      if (!(e.distance < range)) {
        s.elements.pop_back();
        continue;
      }
    }
    // The overlap polygons give the weight, which only faces turned towards each other carry
    // (weigh_element, whatever the normal), and the region, which a convex pair reads only for
    // deep elements without memory (fresh_overlap_normals: it groups by nothing else). So an
    // element of a convex pair with neither is not clipped (8 % of the elements of the 1k
    // granulate hopper); its fields stay zero, as clipping would leave its weight.
    if (faces_turned_towards(e) || deep_without_memory(e) || !params.convex_pair)
      clip_element(e, ta, tb, range);
  }
  if (s.elements.empty()) return;

  // Calls f(side, vertex) for the six corners of element i, A's first.
  auto corners = [&](std::uint32_t i, auto&& f) {
    for (const std::uint32_t v : mesh_a.triangles[s.elements[i].ta]) f(0u, v);
    for (const std::uint32_t v : mesh_b.triangles[s.elements[i].tb]) f(1u, v);
  };
  auto vertex_keys = [&] {
    const auto n = static_cast<std::uint32_t>(s.elements.size());
    const std::size_t va = mesh_a.vertices.size(), buckets = va + mesh_b.vertices.size();
    s.keys.clear();
    if (buckets > kCountingSortBuckets) {
      for (std::uint32_t i = 0; i < n; ++i)
        corners(i, [&](std::uint32_t side, std::uint32_t v) {
          s.keys.push_back(vertex_key(side, v, i));
        });
      std::sort(s.keys.begin(), s.keys.end());
      return;
    }
    // Few vertices (two granulates): a counting sort by (side, vertex), A's vertices first, is
    // the sorted order: each bucket is filled in ascending element order, and keys within a
    // bucket differ only in the element. A std::sort of the ~60 keys was 3 % of the 1k granulate
    // hopper's step.
    const auto bucket = [&](std::uint32_t side, std::uint32_t v) { return side * va + v; };
    s.vertex_starts.assign(buckets + 1, 0);
    for (std::uint32_t i = 0; i < n; ++i)
      corners(i,
              [&](std::uint32_t side, std::uint32_t v) { ++s.vertex_starts[bucket(side, v) + 1]; });
    for (std::size_t b = 0; b < buckets; ++b) s.vertex_starts[b + 1] += s.vertex_starts[b];
    s.keys.resize(6 * static_cast<std::size_t>(n));
    for (std::uint32_t i = 0; i < n; ++i)
      corners(i, [&](std::uint32_t side, std::uint32_t v) {
        s.keys[s.vertex_starts[bucket(side, v)]++] = vertex_key(side, v, i);
      });
  };
  // The (vertex, element) keys serve the grouping of a pair that is not convex and the vote of
  // deep elements without memory (fresh_overlap_normals); a convex pair without those needs none.
  const bool fresh_deep = std::any_of(s.elements.begin(), s.elements.end(), deep_without_memory);
  if (!params.convex_pair || fresh_deep) vertex_keys();
  if (fresh_overlap_normals(s, mesh_a, mesh_b, range)) {
    std::erase_if(s.elements, [](const Element& e) { return e.previous == -2; });
    if (s.elements.empty()) return;
    if (!params.convex_pair) vertex_keys();
  }
  for (Element& e : s.elements) weigh_element(e);
  const auto n = static_cast<std::uint32_t>(s.elements.size());

  // Grouping. Elements are neighbours when their A-triangles or their B-triangles share a vertex
  // (the same triangle included) and their contact regions touch (so two feet of a concave body
  // stay two contacts even when one large triangle reaches from one foot to the other).
  //  1. Elements with weight (facing faces) join by union–find when their normals also agree
  //     within 60° (a body wedged between two walls keeps two contacts).
  //  2. An element without weight is attached to its best weighted neighbour (largest n·n', then
  //     smallest d, then index), whatever the angle, without joining that neighbour's set to
  //     anything else. Such elements are edge-on faces or pairs that meet across a seam: a bottom
  //     triangle of a cube over one floor triangle and the neighbouring floor triangle have their
  //     closest points across the shared edge, up to ~60° off vertical; a floor triangle beside a
  //     sunken side face is 90° off. These are triangle-local artefacts of one flat contact,
  //     which must neither make a patch of their own nor bridge two real contacts (the corner
  //     edge of a cube pushed into a floor and a wall belongs to both). A genuine contact has
  //     weight: at least one face at a vertex or edge of A faces B (−n lies in the feature's
  //     normal cone), and its sliver within ε of B has area.
  //  3. The remaining weightless elements (point and edge contacts, fresh overlaps) join among
  //     themselves by union–find with normal agreement.
  s.parent.resize(n);
  s.target.assign(n, kNone);
  for (std::uint32_t i = 0; i < n; ++i) s.parent[i] = i;
  // Is x a better weighted neighbour than y for p?
  auto better = [&](std::uint32_t p, std::uint32_t x, std::uint32_t y) {
    const Element& e = s.elements[p];
    const double cx = dot(e.normal, s.elements[x].normal), cy = dot(e.normal, s.elements[y].normal);
    if (cx != cy) return cx > cy;
    if (s.elements[x].distance != s.elements[y].distance)
      return s.elements[x].distance < s.elements[y].distance;
    return x < y;
  };
  auto offer_weighted = [&](std::uint32_t p, std::uint32_t q) {  // p weightless, q weighted
    if (s.target[p] == kNone || better(p, q, s.target[p])) s.target[p] = q;
  };
  if (!params.convex_pair)
    for_each_vertex_sharing_pair(s.keys, [&](std::uint32_t p, std::uint32_t q) {
      const Element &ep = s.elements[p], &eq = s.elements[q];
      const bool wp = ep.weight > 0.0, wq = eq.weight > 0.0;
      if (wp && wq) {
        if (find(s.parent, p) != find(s.parent, q) &&
            dot(ep.normal, eq.normal) >= kNormalAgreement && boxes_touch(ep.region, eq.region))
          unite(s.parent, p, q);
        return;
      }
      if (!(wp || wq) || !boxes_touch(ep.region, eq.region)) return;
      if (wq) offer_weighted(p, q);
      if (wp) offer_weighted(q, p);
    });
  bool loose = false;  // weightless elements attached to nothing: step 3
  for (std::uint32_t i = 0; i < n && !params.convex_pair; ++i)
    loose |= !(s.elements[i].weight > 0.0) && s.target[i] == kNone;
  if (loose)
    for_each_vertex_sharing_pair(s.keys, [&](std::uint32_t p, std::uint32_t q) {
      const Element &ep = s.elements[p], &eq = s.elements[q];
      if (ep.weight > 0.0 || eq.weight > 0.0 || s.target[p] != kNone || s.target[q] != kNone)
        return;
      if (find(s.parent, p) != find(s.parent, q) && dot(ep.normal, eq.normal) >= kNormalAgreement &&
          boxes_touch(ep.region, eq.region))
        unite(s.parent, p, q);
    });
  s.cursor.resize(n);
  for (std::uint32_t i = 0; i < n; ++i)
    s.cursor[i] = params.convex_pair ? 0 : find(s.parent, s.target[i] != kNone ? s.target[i] : i);
  std::vector<std::uint32_t>& parent = s.parent;
  for (std::uint32_t i = 0; i < n; ++i) parent[i] = s.cursor[i];
  collect_groups(s, n, [&](std::uint32_t i) { return parent[i]; });
  const auto groups = static_cast<std::uint32_t>(s.root.size());
  auto members = [&](std::uint32_t g) {
    return std::span<const std::uint32_t>(s.members.data() + s.group_start[g],
                                          s.group_start[g + 1] - s.group_start[g]);
  };

  s.patches.clear();
  for (std::uint32_t g = 0; g < groups; ++g)
    s.patches.push_back(aggregate(s.elements, members(g), range));
  match_patches(s.patches, previous, params.length_scale, s);

  for (std::uint32_t g = 0; g < groups; ++g) {
    PatchGeometry p = s.patches[g];
    const std::int32_t k = s.match[g];
    if (k >= 0) {
      const Vec3& np = previous[static_cast<std::size_t>(k)].normal;
      bool changed = false;
      for (const std::uint32_t i : members(g)) {
        Element& e = s.elements[i];
        if (e.kind == ElementKind::separated || e.previous < 0 || e.previous == k) continue;
        const Triangle ta = mesh_a.triangle(e.ta), tb = mesh_b.triangle(e.tb);
        // The rule of assign_remembered (may_continue): along the patch's normal the element may
        // be no deeper than its own depth or (facing) the patch's last by more than the slack. A
        // deeper one belongs to another contact and keeps its own measure: a weightless pair at
        // the end of one wall, attached to the contact with the other wall through a particle
        // triangle touching both (a granulate wedged in the funnel's outlet corner, sliding past
        // the walls' lower rim, was measured 23 mm deep along the other wall's normal and stopped
        // a study run).
        const double sep = directional_separation(ta, tb, np);
        if (!may_continue(e, np, sep, previous[static_cast<std::size_t>(k)].distance, slack))
          continue;
        e.normal = np;
        e.distance = sep;
        e.previous = k;
        weigh_element(e);
        changed = true;
      }
      if (changed) p = aggregate(s.elements, members(g), range);
      if (dot(p.normal, np) < 0.0) p.normal = np;  // a continued patch never flips
      p.previous = k;
    }
    out.push_back(p);
  }
}

}  // namespace tridem
