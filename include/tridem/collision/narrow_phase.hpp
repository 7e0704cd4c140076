// Narrow phase: contact patches between two bodies (SPEC §2). Pure functions: geometry in,
// patches out. The world owns the bodies, the candidate search and the patches' history.
//
// A contact *element* is a triangle pair (or a sphere and a triangle, or two spheres) within the
// contact range ε. Elements of one body pair are grouped into *patches*: connected contact regions.
// Each patch is one contact for the force law: one normal (from B towards A), one point, one signed
// distance d (penetration δ = ε − d).
//
// Mesh–mesh, in order (the details and their reasons are in narrow_phase.cpp):
//  1. Elements: every candidate pair (a, b) with exact signed distance d < ε
//     (signed_closest_points; the pairs past the box pre-test go first through the batched
//     exact kernel of triangle_batch.hpp, whose distance is the same bit for bit, and only those
//     it finds in range or intersecting reach the full query). A separated pair whose gap lies
//     behind one of its faces looks through a body (a triangle wholly inside the other body, the
//     far face of a thin plate) and is "deep" like an intersecting pair.
//  2. Deep elements are measured along a remembered normal n when `previous` patches exist:
//     d = the signed distance of the two triangles along n (a ray cast in their Minkowski
//     difference; min_k a_k·n − max_k b_k·n, bit for bit, when n is a face normal), so depth
//     grows smoothly, never flips and never vanishes. Deep elements without a usable memory (none,
//     or much deeper along it than their own depth: another contact) vote per connected component
//     for the axis most of them accept among their SAT axes and face normals, and are measured
//     along it — a stand-in for the bodies' penetration depth, since one triangle pair's SAT on a
//     tessellated surface points anywhere. A component with no intersecting pair is no contact.
//  3. Weight and point: a pair of faces that face each other contributes its overlap polygons
//     (Sutherland–Hodgman clipping of each triangle by the other's prism and by "height ≤ ε"),
//     weight ½(area P_A + area P_B)·(−n_a·n_b), point the polygons' area-weighted centroid.
//  4. Grouping: elements are neighbours when their A-triangles or their B-triangles share a vertex
//     and their contact regions (polygons and closest points, grown by ε/2) touch. Weighted
//     elements join by union–find when their normals agree within 60°; a weightless element
//     (edge-on faces, pairs across a seam of a flat surface) is attached to its best weighted
//     neighbour without bridging; the rest join with normal agreement. Between two convex bodies
//     (convex_pair) all elements make one patch, so only step 2's vote reads regions there: an
//     element of such a pair whose faces do not face each other (no weight under any normal) and
//     that does not vote is not clipped.
//  5. Patch: normal = normalised Σ w n, point = Σ w p / Σ w, distance = min d, area = Σ w; a
//     patch without area (point or edge contacts only) uses weights ε − d and the closest points.
//  6. Persistence: each patch continues at most one previous patch (normal and point agreement);
//     its deep elements are then measured along that patch's normal and it never flips.
//
// Sphere–mesh: an element per triangle (analytic signed distance); the nearest feature decides
// inside/outside; patches are the local minima of d over the surface (a triangle containing the
// closest point in its interior is always one; with convex_pair only the global one), point
// c − n (R + d/2), area 0.
//
// Output order depends only on the input geometry: candidates are sorted and deduplicated first,
// and patches are ordered by their smallest (a, b) (mesh–mesh) or smallest triangle (sphere–mesh).
// No allocation once the scratch and `out` have grown to their working sizes.
//
// Candidates: the caller's boxes must be grown by at least ε. With ε = 0 a triangle wholly inside
// the other body is then no candidate (its box does not reach the surface) and a flat overlap
// has no area (its point falls back to the closest points); grow boxes by a small skin there.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "tridem/geometry/triangle.hpp"
#include "tridem/geometry/triangle_batch.hpp"
#include "tridem/geometry/triangle_mesh.hpp"
#include "tridem/math/vec3.hpp"

namespace tridem {

struct PatchGeometry {
  Vec3 normal{};          // unit, from B towards A
  Vec3 point{};           // world; in the gap, about d/2 off each surface
  double distance = 0.0;  // signed gap d: min over the patch's elements (< 0: surfaces overlap)
  double area = 0.0;      // projected overlap area of facing faces (0 for a point/edge contact)
  // The gap the force law sees. For a patch with facing faces (area > 0): ε minus the mean
  // penetration over the overlap area, ∫(ε − h) dA / A. The patch then acts as a Winkler
  // foundation of total stiffness k spread over A, applied at the centre of pressure, which is a
  // conservative force field (½ (k/A) ∫ p² dA); using the deepest point's penetration at the
  // centre of pressure is not, and feeds a rocking limit cycle of a block on its face. A level face
  // has uniform penetration, so this equals `distance` and the SPEC's k δ. Point and edge contacts
  // (area 0): `distance`.
  double force_distance = 0.0;
  // ∫(ε − h) dA over the facing faces' overlap [m³] (0 for point/edge contacts):
  // range − force_distance = pressure / area.
  double pressure = 0.0;
  std::uint32_t elements = 0;  // contact elements merged into the patch
  // Index into the `previous` patches passed in that this patch continues, or -1 for a new one.
  std::int32_t previous = -1;
};

// The previous step's patches of the same body pair: a patch is continued when it lies near and
// points the same way. A continued patch measures overlap (d < 0) along its remembered normal,
// so its normal never flips and its depth grows smoothly (SPEC §2). The normal must be a unit
// vector; a world whose body B rotates should carry it with B (store it in B's frame).
struct PreviousPatch {
  Vec3 normal{};
  Vec3 point{};
  // The previous step's distance (PatchGeometry::distance). Bounds how much deeper an element
  // may be along the remembered normal and still count as continuing it (see
  // NarrowPhaseParams::length_scale); 0 if unknown.
  double distance = 0.0;
};

struct NarrowPhaseParams {
  double range = 0.0;  // contact range ε of the pair (m), >= 0
  // A length (m) of the size of the smaller body of the pair, e.g. its bounding radius; 0 means
  // "no limit" (not recommended). (1) A previous patch is continued only by a patch whose point
  // lies within length_scale of its point (when the pair has more than one patch, old or new).
  // (2) A deep element continues a remembered normal only if its depth along it exceeds
  // max(previous depth, own depth) by less than ε + 0.1·length_scale: a pair that overlaps a
  // whole triangle's height along the old normal is a new contact in another direction (e.g. at
  // ε = 0 a cube resting on a floor slides into a wall), not the old contact grown deeper. The
  // previous depth counts only for an element whose faces meet across the old normal; the
  // others (edge-on faces, a wall's end) are bounded by their own depth alone.
  // Sphere–mesh uses the radius for its own memory rule; length_scale only for (1).
  double length_scale = 0.0;
  // Both bodies convex (granulates are convex hulls; the sphere counts as convex): then they touch
  // in one connected region with one contact normal, and all elements make one patch. Without
  // it, a deep overlap (beyond ε) of two convex meshes can show a small second patch where the
  // band of elements wraps around an edge more than 60° away (measured: 2–12 % of steps for
  // granulates overlapping by ~2ε while sliding; ~0.05 % within range).
  bool convex_pair = false;
  // Sphere–mesh: skip the closest point of a triangle whose plane alone puts it out of range, or
  // puts the centre deeper behind it than the nearest front triangle is away (when no remembered
  // patch can keep it). It changes no result; off only to test that.
  bool plane_cull = true;
};

// What the sphere–triangle measurement reads of a triangle besides its corners, for its corners
// in their canonical order (mirror_canonical): that order, the area normal of the ordered corners
// (inward when the order is reversed), its squared length, whether it is more than noise (the
// sine of the angle at the first corner above 1e-4: its direction good to ~1e-12), and the largest
// |coordinate| of the corners. triangle_plane() computes it; the world keeps it for a mesh that
// does not move (MeshView::planes), whose triangles the spheres near it measure every step.
struct TrianglePlane {
  CornerOrder order;
  bool well_shaped = false;
  Vec3 area_normal{};
  double n2 = 0.0;
  double corner_size = 0.0;
};
TrianglePlane triangle_plane(const Triangle& t);

// A mesh placed in the world: world-space vertices and per-triangle world boxes (computed once per
// step by the world), and the body's topology. triangle_boxes may be empty (then no box pre-test).
// planes, when not empty, holds each triangle's triangle_plane (kept by the world for a mesh that
// does not move), else it is computed at every use: the same values either way.
struct MeshView {
  std::span<const Vec3> vertices;                           // world frame
  std::span<const std::array<std::uint32_t, 3>> triangles;  // indices into vertices
  std::span<const Aabb> triangle_boxes;                     // world frame, not grown
  std::span<const TrianglePlane> planes;                    // empty, or one per triangle
  Triangle triangle(std::uint32_t t) const {
    const auto& i = triangles[t];
    return {vertices[i[0]], vertices[i[1]], vertices[i[2]]};
  }
  TrianglePlane plane(std::uint32_t t) const {
    return planes.empty() ? triangle_plane(triangle(t)) : planes[t];
  }
  // The triangle's corners in the order o (its canonical one).
  Triangle ordered_triangle(std::uint32_t t, const CornerOrder& o) const {
    const auto& i = triangles[t];
    return {vertices[i[o.corner[0]]], vertices[i[o.corner[1]]], vertices[i[o.corner[2]]]};
  }
};

// Two meshes: candidate triangle pairs (a of A, b of B), e.g. those whose range-grown boxes
// overlap. Duplicates and order do not matter.
struct TrianglePair {
  std::uint32_t a, b;
};

namespace narrow_phase_detail {

enum class ElementKind : std::uint8_t {
  separated,     // apart, the gap in front of both faces: exact distance and normal
  intersecting,  // the triangles share points: depth along a remembered or voted axis, or SAT
  behind,        // apart, but the gap lies behind a face (inside a body): memory or vote only
};

// One contact element (a triangle pair, or the sphere and one triangle).
struct Element {
  std::uint32_t ta = 0, tb = 0;    // triangle of A (0 for a sphere) and of B
  double distance = 0.0;           // signed d along `normal`
  Vec3 normal{};                   // unit, from B towards A
  Vec3 on_a{}, on_b{};             // closest points, or a common point when intersecting
  Vec3 face_a{}, face_b{};         // unit outward normals of the two triangles (mesh–mesh)
  double overlap_area = 0.0;       // |P_A| + |P_B|: areas of the clipped overlap polygons
  Vec3 overlap_moment{};           // |P_A| c_A + |P_B| c_B (area × centroid)
  double overlap_pressure = 0.0;   // ∫(ε − h) dA over P_A and P_B (h: height above the other)
  Vec3 overlap_pressure_moment{};  // ∫(ε − h) x dA over P_A and P_B
  double weight = 0.0;             // projected overlap area of the facing pair (mesh–mesh)
  Vec3 weighted_point{};           // weight × the overlap polygons' centroid
  // The same weighted by the local penetration ε − h (h the height above the other face), i.e.
  // ∫(ε − h) dA and ∫(ε − h) x dA over both polygons, times the facing factor: the centre of
  // pressure of a linear (Winkler) foundation. A tilted face's pressure shifts to its deeper side,
  // which gives the restoring moment that keeps a block on a slope flat (SPEC §2: the patch point).
  double pressure = 0.0;
  Vec3 pressure_moment{};
  // For a nearly parallel facing pair, the bisector of the two face normals, normalise(n_b − n_a):
  // the contact plane of two flat faces (blended into `normal` between 0.1° and 0.5° apart). The
  // closest points of two nearly parallel triangles jump between vertex–face and edge–edge features
  // as the tilt changes, so their direction is noise at the scale of the tilt; the bisector is
  // smooth and the same however the faces are tessellated.
  Vec3 face_normal{};
  Aabb region{};               // box of the contact region, grown: adjacency test
  std::int32_t previous = -1;  // previous patch whose normal `distance` is measured along
  ElementKind kind = ElementKind::separated;
  bool interior = false;  // sphere–mesh: the closest point lies strictly inside the triangle
};

// A sphere–mesh candidate put out of range by its plane: the height of the centre above it times
// the area normal's length |n|, |n|², and the round-off pad, in m (its distance is at least
// height − pad).
struct FarTriangle {
  double height_times_n = 0.0, n2 = 0.0, pad = 0.0;
  std::uint32_t triangle = 0;
};

// A sphere–mesh candidate with the centre behind its plane, set aside until the nearest front
// distance is known (see sphere_mesh): its plane as for a far triangle (with a negative height),
// the triangle in the canonical corner order and its area normal (inward when reversed).
struct BehindTriangle {
  FarTriangle plane;
  Triangle tri{};
  Vec3 area_normal{};
  bool reversed = false;
};

struct MatchCandidate {
  double score = 0.0;
  std::uint32_t patch = 0, previous = 0;
};

}  // namespace narrow_phase_detail

// Triangle pairs of one or more body pairs, measured together by the vectorised exact kernel
// (triangle_batch.hpp). A slice that mesh_mesh_collect appends is sorted by (a, b), without
// duplicates, and holds only the pairs whose triangle boxes lie within the range of each other.
struct TrianglePairBatch {
  std::vector<std::uint64_t> keys;  // (triangle of A << 32) | triangle of B
  TriangleBatch a, b;               // their world coordinates
  std::vector<double> distance;     // the kernel's, closest_points()'s bit for bit
  std::vector<std::uint8_t> flags;  // kPairIntersecting, kPairResolvedExactly
  std::vector<double> points;       // 6 per pair: the closest points on a and on b
  std::size_t size() const { return keys.size(); }
  void clear() {
    keys.clear();
    a.clear();
    b.clear();
  }
};

// Scratch memory reused between calls (no allocation in the step after warm-up). One per thread.
struct NarrowPhaseScratch {
  std::vector<std::uint64_t> keys;       // sorted candidates, then sorted (vertex, element) keys
  std::vector<std::uint32_t> triangles;  // sphere–mesh: the candidates sorted, when they were not
  std::vector<narrow_phase_detail::Element> elements;
  std::vector<std::uint32_t> parent;  // union–find (mesh–mesh), descent pointers (sphere–mesh)
  std::vector<std::uint32_t> group_of;     // element -> group
  std::vector<std::uint32_t> group_start;  // group -> first index into members
  std::vector<std::uint32_t> members;      // elements ordered by group
  std::vector<std::uint32_t> cursor;       // fill positions while ordering members
  std::vector<std::uint32_t> target;       // attachment of weightless elements (mesh–mesh)
  std::vector<std::uint64_t> group_keys;   // (group, element), sorted: fresh overlap groups
  std::vector<Vec3> axes;                  // candidate axes of a fresh overlap group
  std::vector<PatchGeometry> patches;      // provisional patches
  std::vector<std::uint32_t> root;         // group -> representative element (sphere–mesh)
  std::vector<narrow_phase_detail::MatchCandidate> match_candidates;
  std::vector<std::int32_t> match;  // group -> previous patch or -1
  std::vector<std::uint8_t> previous_taken;
  std::vector<std::uint32_t> vertex_starts;  // counting sort of the (vertex, element) keys
  // Mesh–mesh: the box-filtered candidate pairs as a batch for the vectorised exact kernel.
  TrianglePairBatch batch;
  // Sphere–mesh: candidates out of range by their plane, measured only if the side rule needs them.
  std::vector<narrow_phase_detail::FarTriangle> far_triangles;
  std::vector<narrow_phase_detail::BehindTriangle> behind_triangles;
};

// Most Verlet-list pairs are apart: the squared distance rejects them before the square root.
// Beyond a reach 1e-12 larger than R_A + R_B + range, the square (within 3 eps of |Δ|²), the
// root (within eps) and the sums (within eps of R_A + R_B) put d at or above the range by a
// margin a billion times their round-off, so only pairs sphere_sphere's own test would reject
// are rejected here (a NaN fails this comparison and goes on to it). Symmetric in A and B, and in
// x -> −x. True: sphere_sphere returns false; false: it decides.
inline bool spheres_beyond_reach(const Vec3& centre_a, double radius_a, const Vec3& centre_b,
                                 double radius_b, double range) {
  const Vec3 delta = centre_a - centre_b;
  const double reach = (radius_a + radius_b + range) * (1.0 + 1e-12);
  return dot(delta, delta) > reach * reach;
}

// Two spheres: at most one patch (returns false when d >= range). n = (c_A − c_B)/|c_A − c_B|,
// d = |c_A − c_B| − (R_A + R_B), point = (c_A + c_B)/2 + n (R_B − R_A)/2. Swapping A and B
// negates the normal and keeps the point and distance, bit for bit; mirroring both inputs in a
// coordinate plane mirrors the output bit for bit. Coincident centres: normal +z (degenerate).
// Inline: the world calls it for every sphere pair of its Verlet list.
inline bool sphere_sphere(const Vec3& centre_a, double radius_a, const Vec3& centre_b,
                          double radius_b, double range, PatchGeometry& out) {
  // Every operation is componentwise or symmetric in A and B, so the results are exactly
  // antisymmetric under the swap (a − b = −(b − a) in IEEE arithmetic; R_A + R_B = R_B + R_A;
  // (−n)·(−s) = n·s) and exactly equivariant under x -> −x (rounding is sign-symmetric).
  if (spheres_beyond_reach(centre_a, radius_a, centre_b, radius_b, range)) return false;
  const Vec3 delta = centre_a - centre_b;
  const double length = norm(delta);
  const double d = length - (radius_a + radius_b);
  if (!(d < range)) return false;
  const Vec3 n = length > 0.0 ? delta / length : Vec3{0.0, 0.0, 1.0};
  out = PatchGeometry{};
  out.normal = n;
  out.distance = d;
  out.force_distance = d;
  // Midway between the surface points c_A − R_A n and c_B + R_B n: in the gap, d/2 off each.
  out.point = 0.5 * (centre_a + centre_b) + n * (0.5 * (radius_b - radius_a));
  out.area = 0.0;
  out.elements = 1;
  out.previous = -1;
  return true;
}

// A sphere (A) against the candidate triangles of a mesh (B). Appends patches to `out`. Each
// patch is one local minimum of the sphere–surface distance: its element of minimum d, point
// c − n (R + d/2), area 0.
void sphere_mesh(const Vec3& centre, double radius, const MeshView& mesh,
                 std::span<const std::uint32_t> candidate_triangles,
                 const NarrowPhaseParams& params, std::span<const PreviousPatch> previous,
                 NarrowPhaseScratch& scratch, std::vector<PatchGeometry>& out);

// Two meshes. Appends patches to `out`. The three stages below, for one body pair.
void mesh_mesh(const MeshView& mesh_a, const MeshView& mesh_b,
               std::span<const TrianglePair> candidates, const NarrowPhaseParams& params,
               std::span<const PreviousPatch> previous, NarrowPhaseScratch& scratch,
               std::vector<PatchGeometry>& out);

// mesh_mesh() in stages, so that the exact kernel runs once on the triangle pairs of many body
// pairs (the ~10 pairs of one body pair take 1.64 chunks of 8 lanes, a quarter of them padding):
//  1. mesh_mesh_collect appends the body pair's candidates — sorted, deduplicated, and only
//     those whose triangle boxes lie within `range` of each other — to `batch`, and returns where
//     its slice begins (it ends at batch.size() on return);
//  2. measure_pairs measures every pair of the batch (with `points`, also the closest points);
//  3. mesh_mesh_patches makes the body pair's patches from its slice [begin, end), which must
//     have been measured with points.
// The patches are mesh_mesh()'s bit for bit however the slices share a batch: the kernel's
// lanes are independent.
std::size_t mesh_mesh_collect(const MeshView& mesh_a, const MeshView& mesh_b,
                              std::span<const TrianglePair> candidates, double range,
                              NarrowPhaseScratch& scratch, TrianglePairBatch& batch);
void measure_pairs(TrianglePairBatch& batch, bool points = true);
void mesh_mesh_patches(const MeshView& mesh_a, const MeshView& mesh_b,
                       const TrianglePairBatch& batch, std::size_t begin, std::size_t end,
                       const NarrowPhaseParams& params, std::span<const PreviousPatch> previous,
                       NarrowPhaseScratch& scratch, std::vector<PatchGeometry>& out);

// Two meshes: removes from `pairs` (keeping their order) the pairs that the exact kernel puts at
// `limit` or farther apart without intersecting; every pair that mesh_mesh() with a range below
// the limit would measure in range stays. `distances` gets the kept pairs' kernel distances (0
// for intersecting ones), in the same order. The pair cache keeps its lists with this at the
// range plus its slack: a pair farther apart stays out of range while the bodies move by less
// than the slack (the distance of two triangles changes by no more than their points move).
void keep_pairs_within(const MeshView& mesh_a, const MeshView& mesh_b,
                       std::vector<TrianglePair>& pairs, double limit, NarrowPhaseScratch& scratch,
                       std::vector<double>& distances);

// The draft's signatures: params = {range, length_scale = 0} (no distance limit on matching, no
// depth limit on continuing a remembered normal).
inline void sphere_mesh(const Vec3& centre, double radius, const MeshView& mesh,
                        std::span<const std::uint32_t> candidate_triangles, double range,
                        std::span<const PreviousPatch> previous, NarrowPhaseScratch& scratch,
                        std::vector<PatchGeometry>& out) {
  sphere_mesh(centre, radius, mesh, candidate_triangles, NarrowPhaseParams{range, 0.0}, previous,
              scratch, out);
}
inline void mesh_mesh(const MeshView& mesh_a, const MeshView& mesh_b,
                      std::span<const TrianglePair> candidates, double range,
                      std::span<const PreviousPatch> previous, NarrowPhaseScratch& scratch,
                      std::vector<PatchGeometry>& out) {
  mesh_mesh(mesh_a, mesh_b, candidates, NarrowPhaseParams{range, 0.0}, previous, scratch, out);
}

}  // namespace tridem
