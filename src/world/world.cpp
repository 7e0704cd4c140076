// The world and its time step. The step is the list of stages in step(); each stage is a
// function of the Impl with the inputs and outputs named in docs/architecture.md.
#include "tridem/world/world.hpp"

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <numbers>
#include <numeric>
#include <span>

#include <fmt/core.h>
#include <omp.h>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

#include "fixed_point.hpp"
#include "tridem/collision/aabb.hpp"
#include "tridem/collision/broad_phase.hpp"
#include "tridem/collision/bvh.hpp"
#include "tridem/collision/narrow_phase.hpp"
#include "tridem/contact/contact_law.hpp"
#include "tridem/dynamics/integrator.hpp"
#include "tridem/geometry/convex_separation.hpp"
#include "tridem/geometry/mesh_validation.hpp"
#include "work_shares.hpp"

namespace tridem {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

constexpr double inf = std::numeric_limits<double>::infinity();

// Below these sizes a stage runs on one thread: waking a team costs more than the work (a few
// microseconds per region, and far more on a loaded machine where idle threads spin). Results do
// not depend on it: every stage assembles its output in a fixed order. From 512 bodies a second
// core pays in every stage, spheres included: the peers' 1000-sphere hopper 0.499 → 0.380 ms per
// step on 2 threads and the SPEC §6 one 0.630 → 0.437 ms, when their stages went from one thread
// to two (the threshold was 2048: docs/performance.md). 343 and 384 spheres gained 1.24× and
// 1.35× with it at 256; 512 leaves room for the hours when the host puts the two vCPUs far apart.
constexpr std::size_t kParallelItems = 512;  // bodies (or patches), for the per-body loops
constexpr std::int64_t kParallelPairs = 64;  // candidate pairs or contacts

// A mesh shape shared by every body that uses it.
struct MeshShape {
  std::string source;
  bool solid = false;      // a closed solid (can be a free particle); else a surface obstacle
  TriangleMesh principal;  // body frame of a free body: COM at 0, principal axes
  Bvh principal_bvh;
  TriangleMesh source_mesh;  // the mesh as given: body frame of an obstacle
  Bvh source_bvh;
  // The triangles' boxes in the body frame, by triangle id: the boxes the trees hold, computed
  // the same way (bounds of the triangle), for the brute-force search of small meshes.
  std::vector<Aabb> principal_boxes, source_boxes;
  MassProperties unit;           // at density 1, in the source frame (solids only)
  Quat principal_rotation;       // source -> principal frame rotation (columns of principal_axes)
  double bounding_radius = 0.0;  // max |vertex| in the principal frame
  bool convex = false;           // every vertex on or behind every face plane
  bool well_shaped = false;      // no sliver: see well_shaped()
};

// What update_mesh_world() reads of a free body's shape each step, kept apart from MeshShape
// (600 bytes, one line per body read from a different shape's block was a cache miss that held
// more than half of the world geometry's samples in the 10.8k hopper, whose granulates are all
// different): where the principal mesh's vertices and triangles start in the world's principal
// pools (World::Impl::principal_vertex_pool, principal_triangle_pool; solids only), and whether
// every vertex is a corner of some triangle (then the box of the vertices is the union of the
// triangles' boxes, bit for bit, and a free body's triangle boxes can wait: lazy_boxes()).
struct ShapePool {
  std::size_t vertex_begin = 0, triangle_begin = 0;
  bool every_vertex_used = false;
};

// A mesh body's world geometry (recomputed each step for moving meshes): views of its slots in
// the world's pools (World::Impl::world_vertex_pool and world_box_pool), which hold every body's
// in id order, so that the per-body loops walk memory in order instead of two heap blocks per
// body. The pools move only while bodies are added (push_body) and when start() trims them.
struct MeshWorld {
  std::span<Vec3> vertices;
  std::span<Aabb> triangle_boxes;
  Aabb box = empty_aabb();
  std::size_t vertex_begin = 0, box_begin = 0;  // the slots' offsets in the pools
  std::uint32_t obstacle = kNoIndex;            // its ObstacleGeometry, for a mesh not free
  std::uint32_t placement = kNoIndex;           // its Placement, for a free mesh
  static constexpr std::uint32_t kNoIndex = 0xffffffffu;  // no ObstacleGeometry or Placement
};

// How far the rotation from q0 to q moves a point at most `radius` from the centre: by at most
// 2 |q − q0| radius for the sign of q0 nearer q (q v q* − q0 v q0* = d v q* + q0 v d* with
// d = q − q0, each term of norm |d| |v| for unit quaternions). reuse_pairs and hold_box.
// One square root: the smaller norm is the root of the smaller square (the root is correctly
// rounded, so monotone), the bits of min(norm(q − q0), norm(q + q0)), NaN alike.
double turn_reach(const Quat& q, const Quat& q0, double radius) {
  const auto square = [](double w, double x, double y, double z) {
    return w * w + x * x + y * y + z * z;  // norm()'s sum
  };
  const double minus = square(q.w - q0.w, q.x - q0.x, q.y - q0.y, q.z - q0.z);
  const double plus = square(q.w + q0.w, q.x + q0.x, q.y + q0.y, q.z + q0.z);
  return 2.0 * std::sqrt(std::min(minus, plus)) * radius;
}

// A free mesh's pose when its world geometry was last made, and in a step whose broad phase left
// the making to the narrow phase (World::Impl::lazy_vertices), a box that holds its box at the
// step's pose: MeshWorld::box, made at that pose, carried along by the motion since (hold_box).
struct Placement {
  Vec3 position;
  Quat orientation;
  Aabb holding = empty_aabb();
};

// World to body frame of a mesh: p_body = rotation p + shift.
struct BodyFrame {
  Mat3 rotation = Mat3::identity();
  Vec3 shift{};
};

// What an obstacle's mesh keeps beside its world geometry (set with it; kept apart from MeshWorld,
// which every body has, spheres too). Every particle near an obstacle queries its tree in its
// frame each step, and the spheres near a fixed mesh measure its triangles in their canonical
// corner orders with their planes (MeshView::planes; sorting the corners at every query was 8 %
// of the peers' sphere hopper). The planes are kept for a fixed mesh only: a kinematic one moves.
struct ObstacleGeometry {
  BodyFrame to_body;
  std::vector<TrianglePlane> planes;
};

struct PatchOut {
  std::uint32_t pair;  // index into candidates
  PatchGeometry patch;
};

struct ThreadScratch {
  NarrowPhaseScratch narrow;
  std::vector<std::uint32_t> triangles;
  std::vector<TrianglePair> triangle_pairs;
  // The pair cache's lists written by this thread in this step and in the last (PairCache), and
  // each kept pair's kernel distance when its list was made.
  std::vector<TrianglePair> pair_pool, previous_pair_pool;
  // The triangle cache's lists written by this thread in this step and in the last
  // (TriangleCache), flat like the pair cache's, so that a step allocates nothing once they have
  // grown.
  std::vector<std::uint32_t> cache_pool, previous_cache_pool;
  std::vector<double> distance_pool, previous_distance_pool;
  std::vector<double> pair_distances;    // keep_pairs_within's distances of triangle_pairs
  std::vector<TrianglePair> near_pairs;  // the kept pairs that can be in range this step
  // Mesh–mesh candidate search: the scanned triangles that reach the other body's box (id, grown
  // world box, that box in the other body's frame) and the other body's triangles they may reach.
  std::vector<std::uint32_t> scan_hits, tree_hits;
  std::vector<Aabb> scan_boxes, scan_local;
  std::vector<PreviousPatch> previous;
  std::vector<PatchOut> out;
  std::vector<PatchGeometry> pair_out;
  // Mesh pairs whose triangle pairs wait in `batch` for one kernel run over a chunk of
  // candidates (narrow_phase): each with its slice, its parameters and its previous patches (from
  // previous_pool), finished by finish_mesh_pairs.
  struct PendingMeshPair {
    std::uint32_t pair = 0;
    std::size_t begin = 0, end = 0;
    NarrowPhaseParams params;
    std::uint32_t previous_begin = 0, previous_count = 0;
    std::int32_t first_previous = 0;  // the pair's first patch in previous_contacts
  };
  TrianglePairBatch batch;
  std::vector<PendingMeshPair> pending;
  std::vector<PreviousPatch> previous_pool;
  // Slabs along a plane between two convex meshes (see separating_slabs): each triangle's
  // highest (body a) or lowest (body b) n·(x − origin), by triangle id.
  std::vector<double> vertex_height, slab_a, slab_b;
  std::size_t tested = 0, culled = 0, cached = 0, cached_pairs = 0;
  std::size_t boxed = 0;   // lazy meshes whose triangle boxes this thread made
  std::size_t placed = 0;  // lazy meshes whose world vertices this thread made
};

// A plane between two meshes: normal n from a towards b and, for every triangle, its extent
// along n. A triangle pair (s, t) is at least slab_b[t] − slab_a[s] apart (convex_separation.hpp),
// so pairs beyond `limit` cannot be in range. `limit` is the range plus a margin, 1e-6 of the
// range and 1e-9 of the coordinates' size, orders of magnitude above the round-off of these dot
// products and of the kernel's distance (a few eps times the coordinates): a pair dropped here
// is one the kernel would have put out of range, so the contacts are the same bit for bit.
struct Slabs {
  bool active = false;
  double limit = 0.0;
  double a_top = 0.0, b_bottom = 0.0;  // max over slab_a, min over slab_b
};

struct Candidate {
  BodyId a, b;
};

// A closed mesh is convex when no vertex lies in front of any face plane, up to round-off of the
// plane equation (1e-12 of the mesh's size). O(V T): only meshes up to 5000 triangles are
// examined (particles); larger ones are taken as concave, which only costs the narrow phase its
// one-patch shortcut.
bool is_convex(const TriangleMesh& m) {
  if (m.triangles.size() > 5000) return false;
  const Aabb box = bounds(m);
  const double tol = 1e-12 * norm(box.max - box.min);
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    const Triangle tri = m.triangle(t);
    const Vec3 n = normalized(area_normal(tri));
    for (const Vec3& v : m.vertices)
      if (dot(n, v - tri.a) > tol) return false;
  }
  return true;
}

// Each triangle's box, by triangle id, as Bvh::build computes it.
std::vector<Aabb> local_boxes(const TriangleMesh& m) {
  std::vector<Aabb> boxes(m.triangle_count());
  for (std::size_t t = 0; t < boxes.size(); ++t) boxes[t] = bounds(m.triangle(t));
  return boxes;
}

// A triangle's normal made from any two of its edges is good to ~ε / sin(angle) of the angle
// between them: with the sine of each of its angles at least this, to ~1e-12.
constexpr double kSliverSine = 1e-4;
// n: the triangle's area normal cross(b − a, c − a).
bool well_shaped(const Triangle& x, const Vec3& n) {
  const double ab = norm(x.b - x.a), bc = norm(x.c - x.b), ca = norm(x.a - x.c);
  return norm(n) > kSliverSine * std::max({ab * ca, ab * bc, bc * ca});
}
bool well_shaped(const Triangle& x) { return well_shaped(x, cross(x.b - x.a, x.c - x.a)); }
// No sliver among the mesh's triangles (the face-plane cull of the narrow phase trusts the
// normals of a scanned mesh's triangles through the kernel's distance).
bool well_shaped(const TriangleMesh& m) {
  for (std::size_t t = 0; t < m.triangle_count(); ++t)
    if (!well_shaped(m.triangle(t))) return false;
  return true;
}

// The largest absolute coordinate of a box: the size against which round-off is measured.
double max_abs(const Aabb& b) { return std::max(max_abs(b.min), max_abs(b.max)); }

// The threshold of the separating-plane culls (the GJK slabs and the face planes) for two bodies
// in boxes a and b: the range plus 1e-6 of it plus 1e-9 of the coordinates' size, orders of
// magnitude above the round-off of the heights and of the kernel's distance.
double cull_limit(double range, const Aabb& a, const Aabb& b) {
  return range + 1e-6 * range + 1e-9 * max_abs(merged(a, b));
}

// Above this many scanned triangles and this many tree triangles near them, a large tree mesh's
// candidate pairs come from a tree query per scanned triangle instead of box tests of all of
// them against all of them.
constexpr std::size_t kPairsByTreeQuery = 32;

// The face-plane cull tests at most this many vertices of the scanned body per tree triangle.
constexpr std::size_t kFacePlaneVertices = 256;

// Up to this many triangles in the queried mesh, the mesh–mesh candidate search tests boxes
// directly instead of querying the tree (the same pairs: see mesh_mesh_pair).
constexpr std::size_t kBruteForceTriangles = 64;

// The slack of the mesh-pair cache, as a fraction of the box margin (the contact range): a pair
// keeps its candidates while its two bodies' points have moved by less than this in all. Larger
// keeps them longer and sends more pairs to the kernel (measured in docs/performance.md).
constexpr double kPairSlack = 0.1;

// FNV-1a over raw bytes: a stable state hash for determinism tests.
struct Hasher {
  std::uint64_t h = 1469598103934665603ULL;
  void bytes(const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ c[i]) * 1099511628211ULL;
  }
  template <class T>
  void add(const T& v) {
    bytes(&v, sizeof v);
  }
};

}  // namespace

struct World::Impl {
  WorldSettings settings;
  MaterialTable materials;
  std::vector<MeshShape> shapes;

  // Bodies, structure of arrays; ids are indices.
  std::vector<std::string> names;
  std::vector<BodyKind> kinds;
  std::vector<Motion> motions;
  std::vector<std::uint8_t> active;
  std::vector<MaterialId> body_material;
  std::vector<ShapeId> body_shape;
  std::vector<double> radii;  // sphere radius or bounding radius
  std::vector<BodyState> states;
  std::vector<BodyInertia> inertias;
  std::vector<Vec3> forces, torques;
  std::vector<MeshWorld> mesh_world;                // one per body (empty for spheres)
  std::vector<ObstacleGeometry> obstacle_geometry;  // by MeshWorld::obstacle
  std::vector<Placement> placements;                // by MeshWorld::placement
  std::vector<Vec3> world_vertex_pool;
  std::vector<Aabb> world_box_pool;
  // The body-frame vertices and triangles of the free bodies' shapes (their principal meshes),
  // copied shape after shape: what update_mesh_world() reads for every free body each step,
  // contiguous instead of scattered over the shapes' own heap blocks. By shape: a shape used by
  // many bodies is stored once.
  std::vector<Vec3> principal_vertex_pool;
  std::vector<std::array<std::uint32_t, 3>> principal_triangle_pool;
  std::vector<ShapePool> shape_pools;  // by shape, beside `shapes`

  // Broad phase over free bodies.
  std::vector<BodyId> particles;  // free bodies, removed ones too (see broad_phase), ascending id
  std::vector<BodyId> obstacles;  // active fixed and kinematic bodies, ascending id
  // Active free and kinematic bodies, ascending id: the items of the per-body loops that move
  // bodies (world meshes, integration), so that each thread gets an equal share of the bodies
  // that have work. Over all ids, removed particles (a fifth of the spilling 10.8k hopper, most
  // of them in the lower ids) left the first thread 40 % fewer bodies than the second.
  std::vector<BodyId> moving;
  std::vector<Vec3> particle_centres;
  std::vector<double> particle_axes[3];  // the centres' x, y and z apart (packed box tests)
  std::vector<double> particle_radii;
  std::unique_ptr<BroadPhase> broad;
  std::vector<Candidate> candidates;
  std::vector<Candidate> obstacle_candidates;  // scratch of broad_phase
  // broad_phase's obstacle candidates found in threads: thread t's, obstacle after obstacle, and
  // where each obstacle's run ends in it.
  std::vector<std::vector<Candidate>> thread_obstacle_candidates;
  std::vector<std::vector<std::size_t>> thread_obstacle_ends;
  // The candidates among particles, oriented and in order: they change only when the Verlet list
  // is rebuilt or a body is added or removed, so broad_phase() keeps them between steps. Valid
  // while the list's rebuild count and active_version are the ones recorded here.
  std::vector<Candidate> particle_candidates;
  std::uint64_t particle_candidates_rebuild = 0, particle_candidates_version = 0;
  // Bumped when particle_candidates is made; the candidates are the merge of the particle
  // candidates of merged_epoch and of merged_obstacle_candidates (0: none made yet).
  std::uint64_t particle_candidates_epoch = 0, merged_epoch = 0;
  std::vector<Candidate> merged_obstacle_candidates;
  // Bumped whenever a body is added, removed or restored (the active flags change).
  std::uint64_t active_version = 1;
  // The active_version at which broad_phase() made moving, particles and obstacles.
  std::uint64_t body_lists_version = 0;
  // By body: 2 e + 2 when its triangle boxes (box_step) or its world vertices (vertex_step) were
  // made in the step of broad phase number e, 2 e + 1 while a thread makes them (once_this_step;
  // lazy_boxes and lazy_vertices bodies only).
  std::vector<std::uint64_t> box_step, vertex_step;
  std::uint64_t box_epoch = 0;
  // Scratch of narrow_phase: by candidate, its patch count, then (prefix sums) its first patch.
  std::vector<std::uint32_t> patch_offsets;

  // Contacts: sorted by (min id, max id) of their pair, then by the narrow phase's order.
  std::vector<Contact> contacts, previous_contacts;
  // pair_key of each contact's bodies, beside them: the narrow phase's merge walk reads the last
  // step's keys in a row of 8-byte entries instead of one line of each 200-byte contact.
  std::vector<std::uint64_t> contact_keys, previous_contact_keys;
  std::vector<std::int32_t> patch_previous;  // per new contact: index into previous_contacts
  std::vector<ThreadScratch> scratch;
  WorkShares pair_shares;  // the narrow phase's pairs, handed out to its threads
  // Per contact: torques on a and b.
  std::vector<Vec3> contact_torque_a, contact_torque_b;
  // The same step's force on a and the two bodies of each contact, packed: the gather below reads
  // these instead of the 200-byte contacts.
  std::vector<Vec3> contact_force;
  std::vector<std::array<std::uint32_t, 2>> contact_bodies;
  // Gather lists: for body i, entries body_contacts[offsets[i] .. offsets[i+1]) hold
  // 2 * contact + side (side 0: the contact's a, 1: its b).
  std::vector<std::uint32_t> gather_offsets, gather_entries, gather_cursor;
  // Per body, written by the threads of integrate(): what the check found (a BodyCheck), the
  // kinetic energy, and the body's term of the mechanical energy (kinetic + gravitational; also
  // written by body_energy_terms() at the start); per contact, its elastic energy. The sums over
  // them run serially in id order, so they are the same bits as one serial loop.
  std::vector<std::uint8_t> body_check;
  std::vector<double> body_kinetic, body_energy;
  std::vector<double> contact_energy;
  // Per thread of integrate(), what it found in its share of the bodies: whether any was not
  // fine (non-finite, or outside the domain), and the sum of their kinetic energies in id order.
  struct IntegrateShare {
    double kinetic = 0.0;
    bool trouble = false;
  };
  std::vector<IntegrateShare> integrate_shares;

  double dt = 0.0;
  double time = 0.0;
  std::uint64_t steps = 0;
  bool started = false;
  // Whether this step's pair stages (narrow phase, force law) run in threads: not for a small
  // scene of cheap pairs (fewer bodies than kParallelItems and fewer than kParallelPairs
  // mesh–mesh pairs), whose stages cost less than the second core costs in fork/join and in the
  // state lines the two cores then exchange (docs/performance.md). Set by narrow_phase(). Speed
  // only: results do not depend on it.
  bool threaded_pairs = false;
  // Whether the loops over the moving bodies run in threads.
  bool thread_moving() const { return moving.size() >= kParallelItems; }
  double energy_reference = 0.0;
  double penetration_limit = 0.0;
  // Margin by which boxes are grown before they are compared: ε, or with ε = 0 a small fraction
  // of the smallest particle, so that overlapping (and wholly inside) triangles are still found.
  double box_margin = 0.0;
  double dissipated = 0.0;
  double previous_energy = 0.0;  // KE + PE + elastic at the end of the last step

  StepProfile profile, total_profile;
  StepStats stats;

  int thread_count() const {
    return settings.threads > 0 ? settings.threads : std::max(1, omp_get_max_threads());
  }

  // ---- body geometry ----------------------------------------------------------------------
  const TriangleMesh& body_mesh(BodyId id) const {
    const MeshShape& s = shapes[body_shape[id]];
    return motions[id] == Motion::free ? s.principal : s.source_mesh;
  }
  const Bvh& body_bvh(BodyId id) const {
    const MeshShape& s = shapes[body_shape[id]];
    return motions[id] == Motion::free ? s.principal_bvh : s.source_bvh;
  }
  const std::vector<Aabb>& body_local_boxes(BodyId id) const {
    const MeshShape& s = shapes[body_shape[id]];
    return motions[id] == Motion::free ? s.principal_boxes : s.source_boxes;
  }
  // A free mesh whose triangle boxes wait until the narrow phase needs them (need_triangle_boxes):
  // its box is then the box of its vertices, the same bits as the union of its triangles' boxes.
  bool lazy_boxes(BodyId id) const {
    return settings.lazy_triangle_boxes && motions[id] == Motion::free &&
           shape_pools[body_shape[id]].every_vertex_used;
  }
  // A free mesh whose world vertices and box wait until the narrow phase needs them
  // (need_world_vertices); until then holding_box() stands in for its box.
  bool lazy_vertices(BodyId id) const {
    return settings.lazy_world_vertices && motions[id] == Motion::free;
  }
  // A box that holds mesh id's world box whether or not this step's is made yet.
  const Aabb& holding_box(BodyId id) const {
    const MeshWorld& w = mesh_world[id];
    return lazy_vertices(id) ? placements[w.placement].holding : w.box;
  }
  // A lazy body's holding box for this step, from the box made at its last placement (x0, q0):
  // a vertex R v + x is there at R0 v + x0, moved by x − x0 and by (R − R0) v, at most
  // turn_reach of the bounding radius; and within the bounding sphere's box. Both padded by 1e-9
  // of the coordinates' size, far above the round-off of the vertices and of the boxes. In a
  // free fall it stays as tight as the box itself.
  void hold_box(BodyId id) {
    const MeshWorld& w = mesh_world[id];
    Placement& pl = placements[w.placement];
    const BodyState& s = states[id];
    const double r = radii[id];
    const double pad = 1e-9 * (max_abs(s.position) + max_abs(pl.position) + r);
    const Vec3 shift = s.position - pl.position;
    const Aabb moved = grown(Aabb{w.box.min + shift, w.box.max + shift},
                             turn_reach(s.orientation, pl.orientation, r) + pad);
    const Aabb sphere = grown(sphere_bounds(s.position, r), pad);
    pl.holding = {cwise_max(moved.min, sphere.min), cwise_min(moved.max, sphere.max)};
  }
  // The mesh's triangles: a free body's from the pools (the same values as body_mesh(id)'s), an
  // obstacle's from its shape.
  std::span<const std::array<std::uint32_t, 3>> world_triangles(BodyId id) const {
    if (motions[id] != Motion::free) return body_mesh(id).triangles;
    return {principal_triangle_pool.data() + shape_pools[body_shape[id]].triangle_begin,
            mesh_world[id].triangle_boxes.size()};
  }
  // Each triangle's box from the world vertices.
  void update_triangle_boxes(BodyId id) {
    MeshWorld& w = mesh_world[id];
    const auto triangles = world_triangles(id);
    for (std::size_t t = 0; t < triangles.size(); ++t) {
      const auto& tri = triangles[t];
      w.triangle_boxes[t] =
          bounds(Triangle{w.vertices[tri[0]], w.vertices[tri[1]], w.vertices[tri[2]]});
    }
  }
  // The world geometry of mesh `id` at its pose: vertices and box, and unless the triangle boxes
  // may wait (lazy_boxes), the triangles' boxes.
  void update_mesh_world(BodyId id, bool with_triangle_boxes = true) {
    // A free body's mesh from the pools (the same values as body_mesh(id)'s), an obstacle's
    // from its shape.
    MeshWorld& w = mesh_world[id];
    std::span<const Vec3> vertices =
        motions[id] == Motion::free
            ? std::span<const Vec3>(
                  principal_vertex_pool.data() + shape_pools[body_shape[id]].vertex_begin,
                  w.vertices.size())
            : std::span<const Vec3>(body_mesh(id).vertices);
    const Mat3 r = to_matrix(states[id].orientation);
    const Vec3 x = states[id].position;
    if (motions[id] == Motion::free) {
      // Made here on the body's first update (adding it, serial).
      if (w.placement == MeshWorld::kNoIndex) {
        w.placement = static_cast<std::uint32_t>(placements.size());
        placements.emplace_back();
      }
      placements[w.placement].position = x;
      placements[w.placement].orientation = states[id].orientation;
    }
    // The vertices, and their box as they are made (scalars in registers, see below). Stored
    // coordinate by coordinate: a Vec3 made on the stack and copied was read back in 16 bytes
    // right after its 8-byte stores, a store-forwarding stall per vertex.
    double lx = inf, ly = inf, lz = inf, hx = -inf, hy = -inf, hz = -inf;
    for (std::size_t i = 0; i < vertices.size(); ++i) {
      const Vec3 v = r * vertices[i] + x;
      Vec3& out = w.vertices[i];
      out.x = v.x;
      out.y = v.y;
      out.z = v.z;
      lx = lx < v.x ? lx : v.x;
      ly = ly < v.y ? ly : v.y;
      lz = lz < v.z ? lz : v.z;
      hx = hx > v.x ? hx : v.x;
      hy = hy > v.y ? hy : v.y;
      hz = hz > v.z ? hz : v.z;
    }
    if (!with_triangle_boxes) {
      assert(lazy_boxes(id));
      w.box = {{lx, ly, lz}, {hx, hy, hz}};
      return;
    }
    update_triangle_boxes(id);
    if (motions[id] != Motion::free) {
      // Made here on the body's first update (adding it, serial); a kinematic mesh's later
      // updates, in the threads, only rewrite its own entry.
      if (w.obstacle == MeshWorld::kNoIndex) {
        w.obstacle = static_cast<std::uint32_t>(obstacle_geometry.size());
        obstacle_geometry.emplace_back();
      }
      ObstacleGeometry& o = obstacle_geometry[w.obstacle];
      o.to_body.rotation = transpose(r);
      o.to_body.shift = -(o.to_body.rotation * x);
      o.planes.clear();
      if (motions[id] == Motion::fixed)
        for (const auto& tri : world_triangles(id))
          o.planes.push_back(
              triangle_plane(Triangle{w.vertices[tri[0]], w.vertices[tri[1]], w.vertices[tri[2]]}));
    }
    // The union of the triangles' boxes, in scalars that stay in registers: merged() into w.box
    // at every triangle, it was stored and reloaded at every triangle (the box stores may alias
    // it), and merged() into a local Aabb it was spilled to the stack and reloaded in halves,
    // which stalled store forwarding (2× the broad phase of the 10.8k hopper). The comparisons
    // are merged()'s, operand for operand: the same bits. (Not the vertices' box: a vertex on no
    // triangle would be in it.)
    lx = ly = lz = inf;
    hx = hy = hz = -inf;
    for (const Aabb& b : w.triangle_boxes) {
      lx = lx < b.min.x ? lx : b.min.x;
      ly = ly < b.min.y ? ly : b.min.y;
      lz = lz < b.min.z ? lz : b.min.z;
      hx = hx > b.max.x ? hx : b.max.x;
      hy = hy > b.max.y ? hy : b.max.y;
      hz = hz > b.max.z ? hz : b.max.z;
    }
    w.box = {{lx, ly, lz}, {hx, hy, hz}};
  }
  MeshView view(BodyId id) const {
    const MeshWorld& w = mesh_world[id];
    std::span<const TrianglePlane> planes;
    if (w.obstacle != MeshWorld::kNoIndex) planes = obstacle_geometry[w.obstacle].planes;
    return {w.vertices, body_mesh(id).triangles, w.triangle_boxes, planes};
  }
  // The world-to-body frame of mesh `id`: an obstacle's as kept, a particle's from its pose.
  BodyFrame to_body_frame(BodyId id) const {
    const MeshWorld& w = mesh_world[id];
    if (w.obstacle != MeshWorld::kNoIndex) return obstacle_geometry[w.obstacle].to_body;
    const Mat3 rt = transpose(to_matrix(states[id].orientation));
    return {rt, -(rt * states[id].position)};
  }
  Aabb body_box(BodyId id) const {
    if (kinds[id] == BodyKind::sphere) return sphere_bounds(states[id].position, radii[id]);
    return mesh_world[id].box;
  }

  // ---- set-up -----------------------------------------------------------------------------
  // Appends one body to every per-body array; returns its id.
  BodyId push_body(const BodyDesc& desc, BodyKind kind, ShapeId shape, double radius,
                   const BodyState& state, const BodyInertia& inertia) {
    const auto id = static_cast<BodyId>(states.size());
    names.push_back(desc.name);
    kinds.push_back(kind);
    motions.push_back(desc.motion);
    active.push_back(1);
    ++active_version;
    body_material.push_back(desc.material);
    body_shape.push_back(shape);
    radii.push_back(radius);
    states.push_back(state);
    inertias.push_back(inertia);
    forces.push_back({});
    torques.push_back({});
    mesh_world.emplace_back();
    if (kind == BodyKind::mesh) {
      // The body's slots at the ends of the pools; when a pool moves, every body's views are
      // pointed at it again (bodies are added before the first step only).
      const TriangleMesh& m = body_mesh(id);
      MeshWorld& w = mesh_world.back();
      w.vertex_begin = world_vertex_pool.size();
      w.box_begin = world_box_pool.size();
      const Vec3* vertices_before = world_vertex_pool.data();
      const Aabb* boxes_before = world_box_pool.data();
      world_vertex_pool.resize(world_vertex_pool.size() + m.vertices.size());
      world_box_pool.resize(world_box_pool.size() + m.triangles.size());
      const bool moved =
          world_vertex_pool.data() != vertices_before || world_box_pool.data() != boxes_before;
      point_mesh_world(moved ? 0 : id, id);
    }
    return id;
  }
  // Points the world-geometry views of the mesh bodies first..last at their pool slots.
  void point_mesh_world(BodyId first, BodyId last) {
    for (BodyId j = first; j <= last; ++j) {
      if (kinds[j] != BodyKind::mesh) continue;
      const TriangleMesh& m = body_mesh(j);
      MeshWorld& w = mesh_world[j];
      w.vertices = {world_vertex_pool.data() + w.vertex_begin, m.vertices.size()};
      w.triangle_boxes = {world_box_pool.data() + w.box_begin, m.triangles.size()};
    }
  }
  void start();
  double compute_auto_dt() const;
  double body_energy_term(std::size_t i, double kinetic) const {
    return kinetic - inertias[i].mass * dot(settings.gravity, states[i].position);
  }
  void body_energy_terms();
  double mechanical_energy();

  // ---- stages -----------------------------------------------------------------------------
  void broad_phase();
  template <class F>
  bool once_this_step(std::uint64_t& stamp_word, F&& make);
  std::uint64_t ready_stamp() const { return 2 * box_epoch + 2; }  // of box_step, vertex_step
  void need_world_vertices(BodyId id, ThreadScratch& ts);
  [[gnu::noinline]] void make_world_vertices(BodyId id, ThreadScratch& ts);
  void need_triangle_boxes(BodyId id, ThreadScratch& ts);
  void narrow_phase();
  void contact_update();
  void compute_forces();
  // Body i's total contact force and torque of the last step: the exact fixed-point sums over
  // its gather entries (zero before the first step).
  void gather(std::size_t i, Vec3& force, Vec3& torque) const;
  // The same for any body: a free body's as the force stage kept them, an obstacle's gathered
  // on request.
  void totals(BodyId id, Vec3& force, Vec3& torque) const {
    if (motions[id] == Motion::free) {
      force = forces[id];
      torque = torques[id];
    } else {
      gather(id, force, torque);
    }
  }
  StepStatus integrate();

  bool two_spheres(const Candidate& c) const {
    return kinds[c.a] == BodyKind::sphere && kinds[c.b] == BodyKind::sphere;
  }
  // The patch of candidate k, two spheres, appended to ts.out: returns 1, or 0 when apart.
  std::uint32_t sphere_pair(std::uint32_t k, const Candidate& c, ThreadScratch& ts);
  // The patches of candidate k, a sphere (a) and a mesh, appended to ts.out: returns their count.
  std::uint32_t sphere_mesh_pair(std::uint32_t k, const Candidate& c, ThreadScratch& ts);
  // Candidate k, two meshes: its triangle pairs left pending for finish_mesh_pairs (none when
  // it has no patch).
  void mesh_mesh_pair(std::uint32_t k, ThreadScratch& ts);
  [[gnu::noinline]] void mesh_pair_search(std::uint32_t k, bool scan_a, ThreadScratch& ts);
  // The last step's patches of candidate k, carried to the world frame into ts.previous: returns
  // the index of the first in previous_contacts.
  std::int32_t previous_patches(std::uint32_t k, const Candidate& c, ThreadScratch& ts) const;
  NarrowPhaseParams pair_params(const Candidate& c) const;
  void finish_mesh_pairs(ThreadScratch& ts);
  void append_patches(ThreadScratch& ts, std::uint32_t k, std::int32_t first_previous);
  Slabs separating_slabs(std::uint32_t k, double slack, ThreadScratch& ts);
  // Candidate triangles of a sphere near a fixed mesh, kept between steps (by candidate, keys in
  // plane_keys): the tree's hits for the sphere's query box grown by cache_slack, reused while
  // the centre has moved less than half the slack in every coordinate.
  struct Pose {
    Vec3 position{};
    Quat orientation{};
  };
  struct TriangleCache {
    Vec3 centre{};
    Pose mesh_pose{};  // the mesh's pose when cached (set_state may move a fixed body)
    bool valid = false;
    // The tree's hits: [begin, begin + count) of thread `pool`'s cache_pool (previous_cache_pool
    // once the step is over). A vector per entry allocated whenever a list outgrew the one it
    // had inherited: in a settled heap of 640 spheres on a floor, one step in 45 did.
    std::uint32_t pool = 0, begin = 0, count = 0;
  };
  std::vector<TriangleCache> triangle_cache, previous_triangle_cache;
  // Candidate triangle pairs of two meshes kept between steps (by candidate, like the triangle
  // cache; WorldSettings::pair_cache): built with every cull's threshold raised by pair_slack,
  // they hold every pair that can come within range while the two bodies' points have moved
  // relative to each other by less than the slack since (reuse_pairs). An empty list is kept
  // too: a pair out of range by more than the slack.
  struct PairCache {
    Pose a, b;
    // The list: pairs [begin, begin + count) of thread `pool`'s pair_pool (previous_pair_pool
    // once the step is over), their distances at poses a and b at the same place of its
    // distance_pool: flat per-thread lists, so that a step allocates nothing once they have grown.
    std::uint32_t pool = 0, begin = 0, count = 0;
  };
  std::vector<PairCache> pair_cache, previous_pair_cache;
  // By candidate, 1 when its PairCache holds a list (apart: the many pairs whose boxes miss write
  // a byte, not a 120-byte entry).
  std::vector<std::uint8_t> pair_cached, previous_pair_cached;
  double pair_slack = 0.0;
  bool reuse_pairs(std::uint32_t k, ThreadScratch& ts, PairCache& cur, double& moved);
  void keep_pairs(std::uint32_t k, ThreadScratch& ts, PairCache& cache,
                  std::span<const TrianglePair> pairs, std::span<const double> distances);
  static std::span<const TrianglePair> kept_pairs(const ThreadScratch& ts, const PairCache& c) {
    return {ts.pair_pool.data() + c.begin, c.count};
  }
  static std::span<const double> kept_distances(const ThreadScratch& ts, const PairCache& c) {
    return {ts.distance_pool.data() + c.begin, c.count};
  }
  // By candidate: its patches in previous_contacts, and its index among the last step's
  // candidates (kNoCandidate for a new pair).
  std::vector<std::pair<std::uint32_t, std::uint32_t>> previous_range;
  std::vector<std::uint32_t> previous_candidate;
  static constexpr std::uint32_t kNoCandidate = std::numeric_limits<std::uint32_t>::max();
  double cache_slack = 0.0;
  std::span<const std::uint32_t> cached_triangles(std::uint32_t k, const Vec3& centre,
                                                  double radius, const Mat3& rt, const Vec3& tt,
                                                  BodyId mesh, ThreadScratch& ts);
  // Separating planes of this step's and the last step's mesh pairs, by candidate (keys sorted
  // as the candidates are): the next step's GJK starts from them (a cache of guesses only).
  std::vector<std::uint64_t> plane_keys, previous_plane_keys;
  std::vector<Vec3> plane_normals, previous_plane_normals;
  static std::uint64_t pair_key(const Candidate& c) {
    const auto [lo, hi] = std::minmax(c.a, c.b);
    return (static_cast<std::uint64_t>(lo) << 32) | hi;
  }
};

// =============================================================================================
// Set-up

World::World(WorldSettings settings) : impl_(std::make_unique<Impl>()) {
  impl_->settings = settings;
}
World::~World() = default;
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;

const WorldSettings& World::settings() const { return impl_->settings; }

Result<MaterialId> World::add_material(const Material& material) {
  return impl_->materials.add(material);
}
const MaterialTable& World::materials() const { return impl_->materials; }
MaterialTable& World::materials() { return impl_->materials; }

Result<ShapeId> World::add_mesh_shape(const TriangleMesh& mesh, std::string_view source) {
  const MeshCheck check = check_mesh(mesh);
  MeshShape s;
  ShapePool pool;
  s.source = std::string(source);
  s.solid = check.defect.empty();
  if (!s.solid) {
    // An open surface (an STL wall) can still be an obstacle, if it is otherwise clean.
    const bool surface = check.boundary_edges > 0 && check.non_manifold_edges == 0 &&
                         check.misoriented_edges == 0 && check.degenerate_triangles == 0 &&
                         check.bad_indices == 0 && check.non_finite_vertices == 0 &&
                         !mesh.triangles.empty();
    if (!surface) return Error{std::string(source) + ": " + check.defect};
  }
  s.source_mesh = mesh;
  s.well_shaped = well_shaped(mesh);
  s.source_bvh = Bvh::build(mesh);
  s.source_boxes = local_boxes(mesh);
  if (s.solid) {
    s.unit = mass_properties(mesh, 1.0);
    const Mat3 p = s.unit.principal_axes;  // columns: principal axes in the source frame
    s.principal_rotation = from_matrix(p);
    s.principal = mesh;
    for (Vec3& v : s.principal.vertices) {
      v = transpose(p) * (v - s.unit.center_of_mass);
      s.bounding_radius = std::max(s.bounding_radius, norm(v));
    }
    s.principal_bvh = Bvh::build(s.principal);
    s.principal_boxes = local_boxes(s.principal);
    s.convex = is_convex(mesh);
    s.well_shaped = s.well_shaped && well_shaped(s.principal);
    std::vector<std::uint8_t> used(mesh.vertices.size(), 0);
    for (const auto& tri : mesh.triangles)
      for (const std::uint32_t v : tri) used[v] = 1;
    pool.every_vertex_used = std::find(used.begin(), used.end(), 0) == used.end();
    pool.vertex_begin = impl_->principal_vertex_pool.size();
    pool.triangle_begin = impl_->principal_triangle_pool.size();
    impl_->principal_vertex_pool.insert(impl_->principal_vertex_pool.end(),
                                        s.principal.vertices.begin(), s.principal.vertices.end());
    impl_->principal_triangle_pool.insert(impl_->principal_triangle_pool.end(),
                                          s.principal.triangles.begin(),
                                          s.principal.triangles.end());
  }
  impl_->shapes.push_back(std::move(s));
  impl_->shape_pools.push_back(pool);
  return static_cast<ShapeId>(impl_->shapes.size() - 1);
}

namespace {
Result<void> check_desc(const BodyDesc& d, const MaterialTable& materials, const char* what) {
  const std::string who = fmt::format("{} '{}'", what, d.name);
  if (d.material >= materials.size())
    return Error{fmt::format("{}: unknown material id {}", who, d.material)};
  if (!is_finite(d.position) || !is_finite(d.velocity) || !is_finite(d.angular_velocity))
    return Error{fmt::format("{}: position, velocity and angular_velocity must be finite", who)};
  const double qn = norm(d.orientation);
  if (!std::isfinite(qn) || std::abs(qn - 1.0) > 1e-6)
    return Error{fmt::format("{}: orientation must be a unit quaternion [w, x, y, z], has norm {}",
                             who, qn)};
  return {};
}
}  // namespace

Result<BodyId> World::add_sphere(double radius, const BodyDesc& desc) {
  Impl& w = *impl_;
  if (w.started) return Error{"bodies must be added before the first step"};
  if (!(radius > 0.0) || !std::isfinite(radius))
    return Error{
        fmt::format("sphere '{}': radius must be a finite number > 0, got {}", desc.name, radius)};
  if (auto ok = check_desc(desc, w.materials, "sphere"); !ok) return ok.error();
  BodyInertia inertia = BodyInertia::infinite();
  if (desc.motion == Motion::free) {
    const double rho = w.materials.material(desc.material).density;
    const double mass = 4.0 / 3.0 * std::numbers::pi * radius * radius * radius * rho;
    const double i = 0.4 * mass * radius * radius;
    inertia = BodyInertia::of(mass, {i, i, i});
  }
  BodyState state{desc.position, normalized(desc.orientation), desc.velocity,
                  desc.angular_velocity};
  if (desc.motion == Motion::fixed) state.velocity = state.angular_velocity = {};
  return w.push_body(desc, BodyKind::sphere, 0, radius, state, inertia);
}

Result<BodyId> World::add_mesh(ShapeId shape, const BodyDesc& desc) {
  Impl& w = *impl_;
  if (w.started) return Error{"bodies must be added before the first step"};
  if (shape >= w.shapes.size())
    return Error{fmt::format("mesh '{}': unknown shape id {}", desc.name, shape)};
  if (auto ok = check_desc(desc, w.materials, "mesh"); !ok) return ok.error();
  const MeshShape& s = w.shapes[shape];
  BodyState state{desc.position, normalized(desc.orientation), desc.velocity,
                  desc.angular_velocity};
  BodyInertia inertia = BodyInertia::infinite();
  double radius = 0.0;
  if (desc.motion == Motion::free) {
    if (!s.solid)
      return Error{
          fmt::format("mesh '{}': {} is an open surface, it can only be a fixed or "
                      "kinematic obstacle",
                      desc.name, s.source)};
    const double rho = w.materials.material(desc.material).density;
    auto checked = BodyInertia::checked(s.unit.mass * rho, s.unit.principal_moments * rho);
    if (!checked) return Error{fmt::format("mesh '{}': {}", desc.name, checked.error().message)};
    inertia = *checked;
    // The body frame is the principal frame at the COM: x_com = R c + x, R_body = R P.
    state.position = rotate(state.orientation, s.unit.center_of_mass) + desc.position;
    state.orientation = normalized(state.orientation * s.principal_rotation);
    radius = s.bounding_radius;
  } else if (desc.motion == Motion::fixed) {
    state.velocity = state.angular_velocity = {};
  }
  const BodyId id = w.push_body(desc, BodyKind::mesh, shape, radius, state, inertia);
  w.update_mesh_world(id);
  if (desc.motion != Motion::free) {
    double r = 0.0;
    for (const Vec3& v : w.mesh_world[id].vertices) r = std::max(r, distance(v, state.position));
    w.radii[id] = r;
  }
  return id;
}

double World::Impl::compute_auto_dt() const {
  // SPEC §4. (1) A fraction of the shortest contact period π sqrt(m_eff / k): the stiffest pair
  // constants in use, and the lightest effective mass, with the lever term for meshes (a contact
  // off the centre of mass sees less than m: contact_effective_mass), halved for
  // particle–particle pairs (two equal bodies: m_eff = m/2). (2) No particle moves more than a
  // fraction of ε (of its radius when ε = 0) per step at the speed it could reach falling
  // through the scene's height, or its current speed if larger.
  double k_max = 0.0;
  std::vector<std::uint8_t> used(materials.size(), 0);
  for (std::size_t i = 0; i < states.size(); ++i) used[body_material[i]] = 1;
  for (std::uint32_t a = 0; a < materials.size(); ++a)
    for (std::uint32_t b = 0; b < materials.size(); ++b)
      if (used[a] && used[b])
        k_max = std::max({k_max, materials.pair(a, b).k_n, materials.pair(a, b).k_t});
  double m_min = inf, r_min = inf, v_max = 0.0;
  std::size_t free_count = 0;
  Aabb scene = empty_aabb();
  for (std::size_t i = 0; i < states.size(); ++i) {
    scene = merged(scene, body_box(static_cast<BodyId>(i)));
    if (motions[i] != Motion::free) continue;
    ++free_count;
    const BodyInertia& m = inertias[i];
    // Spheres are pushed through their centre; meshes anywhere on their surface, whose worst case
    // is at a vertex of its hull (contact_effective_mass).
    const double m_lever =
        kinds[i] == BodyKind::sphere
            ? m.mass
            : contact_effective_mass(m.mass, m.inertia, shapes[body_shape[i]].principal.vertices);
    m_min = std::min(m_min, m_lever);
    r_min = std::min(r_min, radii[i]);
    v_max = std::max(v_max, norm(states[i].velocity) + norm(states[i].angular_velocity) * radii[i]);
  }
  // Nothing moves under contact forces: any step does; 1 ms keeps kinematic motion smooth.
  if (free_count == 0 || k_max == 0.0) return 1e-3;
  const double m_eff = free_count > 1 ? 0.5 * m_min : m_min;
  double h = settings.dt_fraction_of_contact_period * contact_period(m_eff, k_max);
  const Vec3 extent = is_empty(scene) ? Vec3{0, 0, 0} : scene.max - scene.min;
  const double g = norm(settings.gravity);
  // The scene box's extent along gravity: Σ |extent_i g_i| / |g|.
  const Vec3& gv = settings.gravity;
  const double height =
      g > 0
          ? (extent.x * std::abs(gv.x) + extent.y * std::abs(gv.y) + extent.z * std::abs(gv.z)) / g
          : 0.0;
  const double v_fall = std::sqrt(2.0 * g * height);
  const double v = std::max(v_max, v_fall);
  const double length = settings.contact_range > 0 ? settings.contact_range : r_min;
  if (v > 0) h = std::min(h, settings.max_motion_fraction * length / v);
  return h;
}

// The bodies' terms of the mechanical energy for the current states, where integrate() has not
// written them (at the start).
void World::Impl::body_energy_terms() {
  const auto nb = static_cast<std::int64_t>(states.size());
  body_energy.resize(states.size());
#pragma omp parallel for schedule(static) \
    num_threads(thread_count()) if (static_cast <std::size_t>(nb) >= kParallelItems)
  for (std::int64_t ii = 0; ii < nb; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    if (active[i] && motions[i] == Motion::free)
      body_energy[i] = body_energy_term(i, tridem::kinetic_energy(states[i], inertias[i]));
  }
}

double World::Impl::mechanical_energy() {
  // Kinetic + gravitational potential (relative to the origin) of the free bodies, from their
  // terms in body_energy (integrate() or body_energy_terms() wrote them for the current
  // states), + elastic energy stored in the contacts (½ k δ² normal, ½ k_t |ξ|² tangential).
  // The terms are evaluated by the threads and summed in id order, then contact order: the bits
  // of one serial loop, for any thread count.
  const int nt = thread_count();
  const auto nc = static_cast<std::int64_t>(contacts.size());
  contact_energy.resize(contacts.size());
#pragma omp parallel for schedule(static) \
    num_threads(nt) if (static_cast <std::size_t>(nc) >= kParallelItems)
  for (std::int64_t kk = 0; kk < nc; ++kk) {
    const Contact& c = contacts[static_cast<std::size_t>(kk)];
    const ContactParams& p = materials.pair(body_material[c.a], body_material[c.b]);
    contact_energy[static_cast<std::size_t>(kk)] =
        0.5 * p.k_n * c.force_penetration * c.force_penetration + 0.5 * p.k_t * norm2(c.spring);
  }
  double e = 0.0;
  for (std::size_t i = 0; i < states.size(); ++i)
    if (active[i] && motions[i] == Motion::free) e += body_energy[i];
  for (const double t : contact_energy) e += t;
  return e;
}

void World::Impl::start() {
  started = true;
  // The pools grew by doubling while the bodies were added: what is not used goes back (up to a
  // third of the world geometry's memory), and the views follow the moved pools.
  world_vertex_pool.shrink_to_fit();
  world_box_pool.shrink_to_fit();
  principal_vertex_pool.shrink_to_fit();
  principal_triangle_pool.shrink_to_fit();
  placements.shrink_to_fit();
  if (!states.empty()) point_mesh_world(0, static_cast<BodyId>(states.size() - 1));
  dt = settings.dt > 0 ? settings.dt : compute_auto_dt();
  double r_min = inf;
  for (std::size_t i = 0; i < states.size(); ++i)
    if (motions[i] == Motion::free) r_min = std::min(r_min, radii[i]);
  if (!std::isfinite(r_min)) r_min = 0.0;
  const double eps = settings.contact_range;
  const double skin = settings.skin > 0 ? settings.skin : (eps > 0 ? eps : 0.1 * r_min);
  broad = std::make_unique<BroadPhase>(skin > 0 ? skin : 1e-3, eps);
  ++active_version;  // a new list: the kept particle pairs are not its
  penetration_limit =
      settings.penetration_limit > 0 ? settings.penetration_limit : eps + 0.25 * r_min;
  box_margin = eps > 0 ? eps : 0.05 * r_min;
  cache_slack = skin > 0 ? skin : box_margin;
  pair_slack = kPairSlack * box_margin;
  scratch.resize(static_cast<std::size_t>(thread_count()));
  // The energy that can be turned into motion: kinetic plus potential above the lowest body.
  double lowest = inf;
  const double g = norm(settings.gravity);
  const Vec3 down = g > 0 ? settings.gravity / g : Vec3{0, 0, 0};
  for (std::size_t i = 0; i < states.size(); ++i)
    lowest = std::min(lowest, -dot(down, states[i].position) - radii[i]);
  double e = 0.0;
  for (std::size_t i = 0; i < states.size(); ++i) {
    if (motions[i] != Motion::free) continue;
    e += tridem::kinetic_energy(states[i], inertias[i]) +
         inertias[i].mass * g * (-dot(down, states[i].position) - lowest);
  }
  energy_reference = std::max(e, 1e-30);
  body_energy_terms();
  previous_energy = mechanical_energy();
}

// =============================================================================================
// Stage 1: broad phase. Reads states; writes mesh world geometry and the candidate pairs.

void World::Impl::broad_phase() {
  const int nt = thread_count();
  // The lists of moving bodies, particles and obstacles depend only on the bodies' motions and
  // active flags, which change only with active_version (a body added, removed or restored):
  // they are made again only then, not in two serial passes over every body each step.
  const bool lists_stale = body_lists_version != active_version;
  if (lists_stale) {
    moving.clear();
    for (std::size_t i = 0; i < states.size(); ++i)
      if (active[i] && motions[i] != Motion::fixed) moving.push_back(static_cast<BodyId>(i));
  }
  const auto nm = static_cast<std::int64_t>(moving.size());
  // World geometry of moving meshes, each on the thread that integrates the body (whether the
  // last step's pair stages ran in threads: this step's are decided after the broad phase); a
  // free mesh's waits for the narrow phase (lazy_vertices).
  std::size_t placed = 0, boxed = 0;
#pragma omp parallel for schedule(static) num_threads(nt) if (thread_moving()) \
    reduction(+ : placed, boxed)
  for (std::int64_t kk = 0; kk < nm; ++kk) {
    const BodyId i = moving[static_cast<std::size_t>(kk)];
    if (kinds[i] != BodyKind::mesh) continue;
    if (lazy_vertices(i)) {
      hold_box(i);
      continue;
    }
    const bool boxes = !lazy_boxes(i);
    update_mesh_world(i, boxes);
    ++placed;
    boxed += boxes;
  }
  // The narrow phase adds the lazy ones it places and boxes.
  stats.placed_meshes = placed;
  stats.boxed_meshes = boxed;
  ++box_epoch;
  box_step.resize(states.size(), 0);
  vertex_step.resize(states.size(), 0);
  // A removed particle stays in the broad phase's list where it was removed (its state no longer
  // changes), so that a removal does not force a rebuild of the Verlet list, which it did while
  // the 10.8k hopper spills (a rebuild every 3 steps, 1.6 ms per step); its pairs are skipped
  // below. The list keeps holding every pair of the others within range: it only depends on
  // their displacements since the rebuild.
  if (lists_stale) {
    particles.clear();
    obstacles.clear();
    for (std::size_t i = 0; i < states.size(); ++i) {
      if (motions[i] == Motion::free)
        particles.push_back(static_cast<BodyId>(i));
      else if (active[i])
        obstacles.push_back(static_cast<BodyId>(i));
    }
    body_lists_version = active_version;
  }
  particle_centres.resize(particles.size());
  for (std::vector<double>& v : particle_axes) v.resize(particles.size());
  particle_radii.resize(particles.size());
  const auto np = static_cast<std::int64_t>(particles.size());
  // In the threads (static, like the per-body loops), so that the states stay with the core that
  // integrates them: on this project's machine a cache line read by the other core costs ~0.2 µs
  // when its owner next writes it, and a serial pass here halved the second thread's speed.
  // The Verlet list's displacement check is made in the same pass (BroadPhase::holds), which
  // saves it a second one over the centres.
  const bool check = broad->holds_count(particles.size());
  bool held = check;
#pragma omp parallel for schedule(static) num_threads(nt) \
    if (particles.size() >= kParallelItems) reduction(&& : held)
  for (std::int64_t kk = 0; kk < np; ++kk) {
    const auto k = static_cast<std::size_t>(kk);
    const Vec3& c = states[particles[k]].position;
    const double r = radii[particles[k]];
    particle_centres[k] = c;
    particle_axes[0][k] = c.x;
    particle_axes[1][k] = c.y;
    particle_axes[2][k] = c.z;
    particle_radii[k] = r;
    if (check) held = held && broad->holds(k, c, r);
  }
  broad->set_threads(nt);
  stats.neighbour_list_rebuilt = broad->update(particle_centres, particle_radii, held);

  // Candidates in a canonical order: particle pairs in ascending (a, b), then every particle
  // against the obstacles whose box it may touch. Orientation of a pair: a sphere is always a;
  // otherwise the lower id is a.
  obstacle_candidates.clear();
  auto oriented = [&](BodyId i, BodyId j) {
    const bool swap = (kinds[i] == BodyKind::mesh && kinds[j] == BodyKind::sphere) ||
                      (kinds[i] == kinds[j] && j < i);
    return swap ? Candidate{j, i} : Candidate{i, j};
  };
  // Sort by (min id, max id) so contacts can be matched to the previous step's by merge.
  const auto by_key = [](const Candidate& x, const Candidate& y) {
    const auto kx = std::minmax(x.a, x.b), ky = std::minmax(y.a, y.b);
    return kx < ky;
  };
  // The particle pairs, rebuilt with the list or when the active flags changed: the broad
  // phase's pairs are sorted and particles ascend, so they come in order (the sort is a guard).
  // Their building was 5 % of the peers' sphere step when it ran every step.
  if (broad->rebuild_count() != particle_candidates_rebuild ||
      active_version != particle_candidates_version) {
    particle_candidates.clear();
    for (const auto& [pi, pj] : broad->pairs())
      if (active[particles[pi]] && active[particles[pj]])
        particle_candidates.push_back(oriented(particles[pi], particles[pj]));
    if (!std::is_sorted(particle_candidates.begin(), particle_candidates.end(), by_key))
      std::sort(particle_candidates.begin(), particle_candidates.end(), by_key);
    particle_candidates_rebuild = broad->rebuild_count();
    particle_candidates_version = active_version;
    ++particle_candidates_epoch;
  }
  // Every particle against each obstacle's box, obstacle after obstacle, in ascending particle
  // order. From 512 particles each thread tests its static share of them (the share whose
  // centres it gathered above) into its own list, and the lists are joined obstacle by obstacle
  // and thread by thread: the order of the serial loop.
  const double reach = box_margin;
  // Every particle's box against an obstacle's box: overlaps(ob, sphere_bounds(c, r)), the same
  // comparisons, two particles at a time in SSE2 registers (the centres' axes apart) into a mask
  // of 64 particles whose set bits are then taken. With a branch per comparison it was 6 % of
  // the peers' sphere step.
  auto obstacle_pairs = [&](std::size_t lo, std::size_t hi, std::vector<Candidate>& out,
                            std::vector<std::size_t>* ends) {
    const double* x = particle_axes[0].data();
    const double* y = particle_axes[1].data();
    const double* z = particle_axes[2].data();
    const double* r = particle_radii.data();
    for (BodyId o : obstacles) {
      const Aabb ob = grown(body_box(o), reach);
      for (std::size_t b = lo; b < hi; b += 64) {
        const std::size_t end = std::min(b + 64, hi);
        std::uint64_t mask = 0;
        std::size_t k = b;
#ifdef __SSE2__
        const __m128d lox = _mm_set1_pd(ob.min.x), hix = _mm_set1_pd(ob.max.x);
        const __m128d loy = _mm_set1_pd(ob.min.y), hiy = _mm_set1_pd(ob.max.y);
        const __m128d loz = _mm_set1_pd(ob.min.z), hiz = _mm_set1_pd(ob.max.z);
        for (; k + 2 <= end; k += 2) {
          const __m128d rv = _mm_loadu_pd(r + k);
          const __m128d xv = _mm_loadu_pd(x + k), yv = _mm_loadu_pd(y + k),
                        zv = _mm_loadu_pd(z + k);
          __m128d h = _mm_and_pd(_mm_cmple_pd(lox, _mm_add_pd(xv, rv)),
                                 _mm_cmple_pd(_mm_sub_pd(xv, rv), hix));
          h = _mm_and_pd(h, _mm_and_pd(_mm_cmple_pd(loy, _mm_add_pd(yv, rv)),
                                       _mm_cmple_pd(_mm_sub_pd(yv, rv), hiy)));
          h = _mm_and_pd(h, _mm_and_pd(_mm_cmple_pd(loz, _mm_add_pd(zv, rv)),
                                       _mm_cmple_pd(_mm_sub_pd(zv, rv), hiz)));
          mask |= static_cast<std::uint64_t>(_mm_movemask_pd(h)) << (k - b);
        }
#endif
        for (; k < end; ++k)
          if (overlaps(ob, sphere_bounds({x[k], y[k], z[k]}, r[k])))
            mask |= std::uint64_t{1} << (k - b);
        for (; mask != 0; mask &= mask - 1) {
          const std::size_t j = b + static_cast<std::size_t>(std::countr_zero(mask));
          if (active[particles[j]]) out.push_back(oriented(particles[j], o));
        }
      }
      if (ends) ends->push_back(out.size());
    }
  };
  if (particles.size() >= kParallelItems && nt > 1) {
    thread_obstacle_candidates.resize(static_cast<std::size_t>(nt));
    thread_obstacle_ends.resize(static_cast<std::size_t>(nt));
    int threads = 1;
#pragma omp parallel num_threads(nt)
    {
      const auto t = static_cast<std::size_t>(omp_get_thread_num());
      const auto team = static_cast<std::size_t>(omp_get_num_threads());
#pragma omp single nowait
      threads = static_cast<int>(team);
      const StaticShare share = static_share(particles.size(), t, team);
      std::vector<Candidate>& out = thread_obstacle_candidates[t];
      std::vector<std::size_t>& ends = thread_obstacle_ends[t];
      out.clear();
      ends.clear();
      obstacle_pairs(share.begin, share.end, out, &ends);
    }
    for (std::size_t oi = 0; oi < obstacles.size(); ++oi)
      for (std::size_t t = 0; t < static_cast<std::size_t>(threads); ++t) {
        const std::vector<Candidate>& from = thread_obstacle_candidates[t];
        const std::size_t begin = oi == 0 ? 0 : thread_obstacle_ends[t][oi - 1];
        obstacle_candidates.insert(obstacle_candidates.end(), from.begin() + begin,
                                   from.begin() + thread_obstacle_ends[t][oi]);
      }
  } else {
    obstacle_pairs(0, particles.size(), obstacle_candidates, nullptr);
  }
  // The obstacle pairs are sorted and merged into the particle pairs. A pair of bodies appears
  // once and its orientation is a function of the pair, so this is the order a sort of the
  // whole list gives. They are already sorted when the obstacles' ids are below the particles'
  // (each obstacle's pairs then come in ascending particle order, obstacle after obstacle).
  if (!std::is_sorted(obstacle_candidates.begin(), obstacle_candidates.end(), by_key))
    std::sort(obstacle_candidates.begin(), obstacle_candidates.end(), by_key);
  // Most steps neither list changed: the candidates are the last merge's, and copying the
  // particle pairs again (0.17 M instructions per step of the 10.8k hopper, on one core) is
  // skipped.
  const auto same = [](const Candidate& x, const Candidate& y) { return x.a == y.a && x.b == y.b; };
  if (merged_epoch != particle_candidates_epoch ||
      !std::equal(obstacle_candidates.begin(), obstacle_candidates.end(),
                  merged_obstacle_candidates.begin(), merged_obstacle_candidates.end(), same)) {
    candidates.resize(particle_candidates.size() + obstacle_candidates.size());
    std::merge(particle_candidates.begin(), particle_candidates.end(), obstacle_candidates.begin(),
               obstacle_candidates.end(), candidates.begin(), by_key);
    merged_epoch = particle_candidates_epoch;
    // Grown to the capacity of obstacle_candidates, in the step that grew that: no step
    // allocates for this copy alone (a new high of the count differs from the last list).
    if (merged_obstacle_candidates.capacity() < obstacle_candidates.capacity())
      merged_obstacle_candidates.reserve(obstacle_candidates.capacity());
    merged_obstacle_candidates.assign(obstacle_candidates.begin(), obstacle_candidates.end());
  }
  stats.candidate_pairs = candidates.size();
}

// make() run once in this step for a body's stamp (box_step or vertex_step): the threads may ask
// for one body at once; the first makes it, the others wait. True for the thread that made it.
template <class F>
bool World::Impl::once_this_step(std::uint64_t& stamp_word, F&& make) {
  std::atomic_ref<std::uint64_t> stamp(stamp_word);
  const std::uint64_t busy = 2 * box_epoch + 1, ready = ready_stamp();
  std::uint64_t seen = stamp.load(std::memory_order_acquire);
  if (seen == ready) return false;
  if (seen != busy && stamp.compare_exchange_strong(seen, busy, std::memory_order_acquire)) {
    make();
    stamp.store(ready, std::memory_order_release);
    return true;
  }
  while (stamp.load(std::memory_order_acquire) != ready) {
  }
  return false;
}

// A free mesh's world vertices and box, made the first time in this step that the narrow phase
// needs them (with its triangle boxes unless those may wait too). In a free fall or a loose
// packing most Verlet-list pairs of meshes are apart by the boxes that hold theirs (hold_box),
// so most bodies' vertices are never read: their making was 31 % of the instructions of the
// 10.8k hopper's step at 0.1 s. The vertices and box of a body whose vertex_step is not this
// step's are stale; nothing reads them.
inline void World::Impl::need_world_vertices(BodyId id, ThreadScratch& ts) {
  if (!lazy_vertices(id)) return;  // made in the broad phase
  // Most calls find them made (a body is in several pairs): that test inline, the making out of
  // line.
  if (std::atomic_ref<std::uint64_t>(vertex_step[id]).load(std::memory_order_acquire) !=
      ready_stamp())
    make_world_vertices(id, ts);
}
void World::Impl::make_world_vertices(BodyId id, ThreadScratch& ts) {
  if (once_this_step(vertex_step[id], [&] { update_mesh_world(id, !lazy_boxes(id)); })) {
    ++ts.placed;
    ts.boxed += !lazy_boxes(id);
  }
}

// A free mesh's triangle boxes, made the first time in this step that the narrow phase needs them
// (after its vertices). Most mesh pairs of the Verlet list are apart by their boxes, and a
// particle in a hopper away from the walls meets no triangle of the funnel's tree, so in free
// fall or a loose packing most bodies' triangle boxes are never read: they were half of the
// instructions of the 10.8k hopper's step at 0.1 s. The boxes of a body whose box_step is not
// this step's are stale; nothing reads them.
void World::Impl::need_triangle_boxes(BodyId id, ThreadScratch& ts) {
  if (!lazy_boxes(id)) return;  // made with the vertices
  if (once_this_step(box_step[id], [&] { update_triangle_boxes(id); })) ++ts.boxed;
}

// =============================================================================================
// Stage 2: narrow phase. Reads candidates, states, mesh world geometry and the previous step's
// contacts; writes the new contacts' geometry (normal, point, penetration) and their match.

// Two convex meshes: GJK on their world vertices gives a separating plane unless they overlap
// (then nothing is culled). Concave meshes are left out: the hull of a funnel holds what is in it.
Slabs World::Impl::separating_slabs(std::uint32_t k, double slack, ThreadScratch& ts) {
  const Candidate c = candidates[k];
  Slabs out;
  if (!settings.separating_planes || !shapes[body_shape[c.a]].convex ||
      !shapes[body_shape[c.b]].convex)
    return out;
  const MeshWorld& wa = mesh_world[c.a];
  const MeshWorld& wb = mesh_world[c.b];
  const Vec3 origin = 0.5 * (states[c.a].position + states[c.b].position);
  // The guess: the plane this pair had last step (the pair's orientation is the same every
  // step), else its last contact normal (b towards a), else the line between the centres. A
  // good guess ends GJK in an iteration or two; any guess gives a valid plane.
  Vec3 guess = states[c.b].position - states[c.a].position;
  const std::uint32_t pk = previous_candidate[k];
  if (pk != kNoCandidate && norm2(previous_plane_normals[pk]) > 0)
    guess = previous_plane_normals[pk];
  else if (!ts.previous.empty())
    guess = -ts.previous.front().normal;
  out.limit = cull_limit(settings.contact_range, wa.box, wb.box) + slack;
  // GJK may stop as soon as the pair is known to be out of range, and need not pin the plane
  // down further than 1e-4 of the squared distance (the slabs are then looser by ~5e-5 of it).
  const Separation sep = separate(wa.vertices, wb.vertices, origin, guess, out.limit, 1e-4);
  plane_normals[k] = sep.normal;
  if (!(norm2(sep.normal) > 0.0)) return out;
  out.active = true;
  out.a_top = -inf;
  out.b_bottom = inf;
  auto heights = [&](const MeshWorld& w, BodyId id, bool top, std::vector<double>& slab) {
    ts.vertex_height.resize(w.vertices.size());
    for (std::size_t i = 0; i < w.vertices.size(); ++i)
      ts.vertex_height[i] = dot(sep.normal, w.vertices[i] - origin);
    const auto& tris = body_mesh(id).triangles;
    slab.resize(tris.size());
    for (std::size_t t = 0; t < tris.size(); ++t) {
      const double h0 = ts.vertex_height[tris[t][0]], h1 = ts.vertex_height[tris[t][1]],
                   h2 = ts.vertex_height[tris[t][2]];
      slab[t] = top ? std::max({h0, h1, h2}) : std::min({h0, h1, h2});
    }
  };
  heights(wa, c.a, true, ts.slab_a);
  heights(wb, c.b, false, ts.slab_b);
  for (const double h : ts.slab_a) out.a_top = std::max(out.a_top, h);
  for (const double h : ts.slab_b) out.b_bottom = std::min(out.b_bottom, h);
  return out;
}

std::span<const std::uint32_t> World::Impl::cached_triangles(std::uint32_t k, const Vec3& centre,
                                                             double radius, const Mat3& rt,
                                                             const Vec3& tt, BodyId mesh,
                                                             ThreadScratch& ts) {
  TriangleCache& cur = triangle_cache[k];
  cur.pool = static_cast<std::uint32_t>(&ts - scratch.data());
  cur.begin = static_cast<std::uint32_t>(ts.cache_pool.size());
  if (const std::uint32_t pk = previous_candidate[k]; pk != kNoCandidate) {
    TriangleCache& prev = previous_triangle_cache[pk];
    const Vec3 d = centre - prev.centre;
    const double half = 0.5 * cache_slack;
    const BodyState& pose = states[mesh];
    if (prev.valid && std::abs(d.x) <= half && std::abs(d.y) <= half && std::abs(d.z) <= half &&
        prev.mesh_pose.position == pose.position &&
        prev.mesh_pose.orientation == pose.orientation) {
      const std::vector<std::uint32_t>& from = scratch[prev.pool].previous_cache_pool;
      ts.cache_pool.insert(ts.cache_pool.end(), from.begin() + prev.begin,
                           from.begin() + prev.begin + prev.count);
      cur.count = prev.count;
      cur.centre = prev.centre;
      // Field by field: as one 56-byte struct copy GCC emits `rep movsl` here, whatever the
      // memcpy strategy, and its start-up was 2 % of the peers' sphere step.
      cur.mesh_pose.position = prev.mesh_pose.position;
      cur.mesh_pose.orientation = prev.mesh_pose.orientation;
      cur.valid = true;
      ++ts.cached;
      return {ts.cache_pool.data() + cur.begin, cur.count};
    }
  }
  const Aabb wide = grown(sphere_bounds(centre, radius), box_margin + cache_slack);
  body_bvh(mesh).query(transformed(wide, rt, tt), ts.cache_pool);  // appends
  cur.count = static_cast<std::uint32_t>(ts.cache_pool.size() - cur.begin);
  cur.centre = centre;
  cur.mesh_pose = {states[mesh].position, states[mesh].orientation};
  cur.valid = true;
  return {ts.cache_pool.data() + cur.begin, cur.count};
}

// Two triangles of two bodies come nearer by at most the change of the relative position of
// their points: |Δ(c_a − c_b)| + 2 |Δq_a| R_a + 2 |Δq_b| R_b for points at most R from their
// body's centre (the rotation q1 q0* by θ moves a point by 2 sin(θ/2) |r| ≤ 4 sin(θ/4) R, and
// |q1 − q0| = 2 sin(θ/4) for the sign of q0 nearer q1). Every cull of the search compares the
// two bodies with each other, so a common motion (a lattice falling as one) changes nothing. The
// pair's list is reused while the bound stays below the slack, less 1e-6 of it and 1e-9 of the
// coordinates' size for the round-off of the bound and of the world vertices.
// `moved` gets the bound plus its round-off pad: no kept pair is nearer now than its distance
// when the list was made less that.
bool World::Impl::reuse_pairs(std::uint32_t k, ThreadScratch& ts, PairCache& cur, double& moved) {
  const std::uint32_t pk = previous_candidate[k];
  if (pk == kNoCandidate || !previous_pair_cached[pk]) return false;
  const PairCache& prev = previous_pair_cache[pk];
  const Candidate c = candidates[k];
  auto turn = [&](BodyId id, const Quat& q0) {
    return turn_reach(states[id].orientation, q0, radii[id]);
  };
  const Vec3& pa = states[c.a].position;
  const Vec3& pb = states[c.b].position;
  const double size = std::max({max_abs(pa), max_abs(pb), radii[c.a], radii[c.b]});
  const double motion = norm((pa - pb) - (prev.a.position - prev.b.position)) +
                        turn(c.a, prev.a.orientation) + turn(c.b, prev.b.orientation);
  const double pad = 1e-6 * pair_slack + 1e-9 * size;
  if (!(motion <= pair_slack - pad)) return false;
  moved = motion + pad;
  cur.a = prev.a;
  cur.b = prev.b;
  const ThreadScratch& from = scratch[prev.pool];
  keep_pairs(k, ts, cur,
             std::span<const TrianglePair>(from.previous_pair_pool.data() + prev.begin, prev.count),
             std::span<const double>(from.previous_distance_pool.data() + prev.begin, prev.count));
  return true;
}

// Candidate k's list becomes `pairs`, appended to this thread's pool.
void World::Impl::keep_pairs(std::uint32_t k, ThreadScratch& ts, PairCache& cache,
                             std::span<const TrianglePair> pairs,
                             std::span<const double> distances) {
  cache.pool = static_cast<std::uint32_t>(&ts - scratch.data());
  cache.begin = static_cast<std::uint32_t>(ts.pair_pool.size());
  cache.count = static_cast<std::uint32_t>(pairs.size());
  ts.pair_pool.insert(ts.pair_pool.end(), pairs.begin(), pairs.end());
  ts.distance_pool.insert(ts.distance_pool.end(), distances.begin(), distances.end());
  pair_cached[k] = 1;
}

std::uint32_t World::Impl::sphere_pair(std::uint32_t k, const Candidate& c, ThreadScratch& ts) {
  const Vec3& pa = states[c.a].position;
  const Vec3& pb = states[c.b].position;
  const double eps = settings.contact_range;
  // Most pairs are apart, and are dropped before anything else is read or written.
  if (spheres_beyond_reach(pa, radii[c.a], pb, radii[c.b], eps)) return 0;
  // Written in place (taken back when apart): a local patch copied in was read back in 8-byte
  // words just after its 4-byte fields were stored, a store-forwarding stall per contact.
  PatchOut& po = ts.out.emplace_back();
  po.pair = k;
  if (!sphere_sphere(pa, radii[c.a], pb, radii[c.b], eps, po.patch)) {
    ts.out.pop_back();
    return 0;
  }
  // It continues the pair's last patch if it had one (whose geometry is not needed).
  const auto [lo, hi] = previous_range[k];
  po.patch.previous = lo == hi ? -1 : static_cast<std::int32_t>(lo);
  return 1;
}

inline std::int32_t World::Impl::previous_patches(std::uint32_t k, const Candidate& c,
                                                  ThreadScratch& ts) const {
  // Found for every candidate at once in narrow_phase.
  const auto lo = previous_contacts.begin() + previous_range[k].first;
  const auto hi = previous_contacts.begin() + previous_range[k].second;
  const BodyState& sb = states[c.b];
  ts.previous.clear();
  for (auto it = lo; it != hi; ++it) {
    // The memory moves with b: its normal and point are kept in b's frame. (The pair's
    // orientation is canonical and the same every step, so normals need no flip.)
    ts.previous.push_back({rotate(sb.orientation, it->local_normal),
                           rotate(sb.orientation, it->local_point) + sb.position,
                           settings.contact_range - it->penetration});
  }
  return static_cast<std::int32_t>(lo - previous_contacts.begin());
}

inline NarrowPhaseParams World::Impl::pair_params(const Candidate& c) const {
  // The narrow phase's memory rules work at the scale of the smaller body.
  NarrowPhaseParams params;
  params.range = settings.contact_range;
  params.length_scale = std::min(motions[c.a] == Motion::free ? radii[c.a] : inf,
                                 motions[c.b] == Motion::free ? radii[c.b] : inf);
  if (!std::isfinite(params.length_scale)) params.length_scale = 0.0;
  const auto convex = [&](BodyId id) {
    return kinds[id] == BodyKind::sphere || shapes[body_shape[id]].convex;
  };
  params.convex_pair =
      motions[c.a] == Motion::free && motions[c.b] == Motion::free && convex(c.a) && convex(c.b);
  return params;
}

std::uint32_t World::Impl::sphere_mesh_pair(std::uint32_t k, const Candidate& c,
                                            ThreadScratch& ts) {
  const Vec3& centre = states[c.a].position;
  const double radius = radii[c.a];
  // The triangles of mesh b near the sphere: b's tree queried in b's body frame.
  const Aabb box = grown(sphere_bounds(centre, radius), box_margin);
  // An obstacle's world geometry is made in the broad phase, a free mesh's below (lazily).
  const MeshWorld& mw = mesh_world[c.b];
  const BodyFrame frame = to_body_frame(c.b);
  const Mat3& rt = frame.rotation;
  std::size_t kept = 0;  // the near triangles: the first `kept` of ts.triangles
  if (motions[c.b] == Motion::fixed && settings.triangle_cache) {
    // A fixed mesh: the tree hits of a box grown by the slack, kept while the sphere stays
    // within half of it. The current query box lies inside that box (with room to spare for
    // round-off), so the hits whose boxes overlap the current query are the tree's own hits.
    const std::span<const std::uint32_t> hits =
        cached_triangles(k, centre, radius, rt, frame.shift, c.b, ts);
    if (!hits.empty()) {
      const Aabb local = transformed(box, rt, frame.shift);
      const std::vector<Aabb>& lb = body_local_boxes(c.b);
      // Written in place, into a buffer that only grows (push_back and resize are calls).
      if (ts.triangles.size() < hits.size()) ts.triangles.resize(hits.size());
      for (std::uint32_t t : hits)
        if (overlaps(lb[t], local) && overlaps(mw.triangle_boxes[t], box)) ts.triangles[kept++] = t;
    }
  } else {
    ts.triangles.clear();
    body_bvh(c.b).query(transformed(box, rt, frame.shift), ts.triangles);
    if (!ts.triangles.empty()) {
      need_world_vertices(c.b, ts);
      need_triangle_boxes(c.b, ts);
    }
    // Keep those whose world box really overlaps (the local box is conservative).
    for (std::uint32_t t : ts.triangles)
      if (overlaps(mw.triangle_boxes[t], box)) ts.triangles[kept++] = t;
  }
  ts.culled += mw.triangle_boxes.size() - kept;  // all of b's triangles but these
  ts.tested += kept;
  if (kept == 0) return 0;  // no element, so no patch (4 in 10 of the peers' sphere–mesh pairs)
  const std::int32_t first_previous = previous_patches(k, c, ts);
  ts.pair_out.clear();
  sphere_mesh(centre, radius, view(c.b), std::span<const std::uint32_t>(ts.triangles.data(), kept),
              pair_params(c), ts.previous, ts.narrow, ts.pair_out);
  append_patches(ts, k, first_previous);
  return static_cast<std::uint32_t>(ts.pair_out.size());
}

void World::Impl::mesh_mesh_pair(std::uint32_t k, ThreadScratch& ts) {
  const Candidate c = candidates[k];
  // Two meshes: the one with fewer triangles is scanned, the other's tree is queried. Every
  // triangle box grown by the margin lies in the scanned body's box grown by it (its triangles'
  // boxes lie in the body's box, and rounding the grown bounds is monotone), so when that box
  // misses the tree body's box there is no candidate and no patch: most Verlet-list pairs, so
  // this test comes before anything else is read. It needs no triangle box: those are read only
  // after need_triangle_boxes. Boxes that hold the bodies' boxes (holding_box) meet whenever the
  // boxes do (growing and the overlap test are monotone): a pair they drop, the boxes drop.
  assert(kinds[c.a] == BodyKind::mesh && kinds[c.b] == BodyKind::mesh);
  const bool scan_a =
      mesh_world[c.a].triangle_boxes.size() <= mesh_world[c.b].triangle_boxes.size();
  const BodyId scan = scan_a ? c.a : c.b, tree = scan_a ? c.b : c.a;
  const MeshWorld& ws = mesh_world[scan];
  const MeshWorld& wt = mesh_world[tree];
  const std::size_t all_pairs = ws.triangle_boxes.size() * wt.triangle_boxes.size();
  // First by the boxes that hold them (a free mesh's own is not made yet): in a free fall most
  // pairs are apart by those already.
  if (!overlaps(grown(holding_box(scan), box_margin), holding_box(tree))) {
    ts.culled += all_pairs;
    return;
  }
  need_world_vertices(scan, ts);
  need_world_vertices(tree, ts);
  if (!overlaps(grown(ws.box, box_margin), wt.box)) {
    ts.culled += all_pairs;
    return;
  }
  mesh_pair_search(k, scan_a, ts);
}

// Two meshes whose boxes meet (mesh_mesh_pair, scanning a or b): their candidate triangle pairs
// and the kernel's batch. Out of line: as part of mesh_mesh_pair, with the box tests before it,
// the compiler no longer inlined its push_back and sorts (+2.5 % of the granulate hopper's
// instructions); apart, it has the code it had.
void World::Impl::mesh_pair_search(std::uint32_t k, bool scan_a, ThreadScratch& ts) {
  const Candidate c = candidates[k];
  const double eps = settings.contact_range;
  const BodyId scan = scan_a ? c.a : c.b, tree = scan_a ? c.b : c.a;
  const MeshWorld& ws = mesh_world[scan];
  const MeshWorld& wt = mesh_world[tree];
  const std::size_t all_pairs = ws.triangle_boxes.size() * wt.triangle_boxes.size();
  const std::int32_t first_previous = previous_patches(k, c, ts);
  ts.pair_out.clear();
  const NarrowPhaseParams params = pair_params(c);
  const BodyFrame frame = to_body_frame(tree);
  const Mat3& rt = frame.rotation;
  const Vec3& tt = frame.shift;
  // Reused from an earlier step while the bodies have moved less than the slack, else searched
  // with every threshold raised by it (when the cache is on) and kept.
  PairCache& cache = pair_cache[k];
  const bool caching = settings.pair_cache;
  double moved = 0.0;  // how much nearer a kept pair can be than when its list was made
  if (caching && reuse_pairs(k, ts, cache, moved)) {
    plane_normals[k] = previous_plane_normals[previous_candidate[k]];
    ++ts.cached_pairs;
  } else {
    const double slack = caching ? pair_slack : 0.0;
    const double margin = box_margin + slack;
    ts.triangle_pairs.clear();
    // The search: on return, ts.triangle_pairs holds the pairs (none when the pair is culled).
    [&] {
      // A large tree mesh (an obstacle) is queried once, with the scanned body's grown box
      // carried into its frame and padded by 1e-9 of the coordinates' size, far above the
      // round-off by which a carried triangle box could poke out of it: the hits hold every
      // triangle the tree would return for any scanned triangle's box, in ascending id order.
      // With none (most particles in a hopper, away from its walls) the pair has no candidate.
      const bool large_tree = wt.triangle_boxes.size() > kBruteForceTriangles;
      if (large_tree) {
        const Aabb body = grown(ws.box, margin);
        const Vec3& p = states[tree].position;
        const double size = max_abs(body) + max_abs(p);
        ts.triangles.clear();
        body_bvh(tree).query(grown(transformed(body, rt, tt), 1e-9 * size), ts.triangles);
        if (ts.triangles.empty()) return;
      }
      // A plane between two convex meshes: no candidate when they are out of range of each other
      // (most pairs that pass the box test), else only the triangles near the plane.
      const Slabs slabs = separating_slabs(k, slack, ts);
      if (slabs.active && slabs.b_bottom - slabs.a_top > slabs.limit) return;
      // Can triangle s of the scanned body, t of the tree body, come within range?
      const std::vector<double>& scan_slab = scan_a ? ts.slab_a : ts.slab_b;
      const std::vector<double>& tree_slab = scan_a ? ts.slab_b : ts.slab_a;
      auto near_plane_scan = [&](std::uint32_t s) {
        return !slabs.active || (scan_a ? slabs.b_bottom - scan_slab[s] <= slabs.limit
                                        : scan_slab[s] - slabs.a_top <= slabs.limit);
      };
      auto near_plane_tree = [&](std::uint32_t t) {
        return !slabs.active || (scan_a ? tree_slab[t] - slabs.a_top <= slabs.limit
                                        : slabs.b_bottom - tree_slab[t] <= slabs.limit);
      };
      auto slabs_meet = [&](std::uint32_t s, std::uint32_t t) {
        return !slabs.active || (scan_a ? tree_slab[t] - scan_slab[s] <= slabs.limit
                                        : scan_slab[s] - tree_slab[t] <= slabs.limit);
      };
      need_triangle_boxes(scan, ts);
      need_triangle_boxes(tree, ts);
      const Aabb tree_box = grown(wt.box, margin);
      // A pair (s, t) is a candidate when s's box grown by the margin, sbox, overlaps the tree
      // body's grown box, t's box in the tree's frame overlaps sbox carried into that frame (the
      // tree query), and t's world box overlaps sbox.
      ts.scan_hits.clear();
      ts.scan_boxes.clear();
      ts.scan_local.clear();
      Aabb reach = empty_aabb();  // the union of the sboxes that pass the first test
      for (std::uint32_t s = 0; s < ws.triangle_boxes.size(); ++s) {
        if (!near_plane_scan(s)) continue;
        const Aabb sbox = grown(ws.triangle_boxes[s], margin);
        if (!overlaps(sbox, tree_box)) continue;
        ts.scan_hits.push_back(s);
        ts.scan_boxes.push_back(sbox);
        ts.scan_local.push_back(transformed(sbox, rt, tt));
        reach = merged(reach, sbox);
      }
      const auto hits = static_cast<std::uint32_t>(ts.scan_hits.size());
      // The heights over t's plane of the scanned triangles' corners (of all the scanned body's
      // vertices when they are fewer): true when they all lie beyond the limit on one side.
      const auto& scan_tris = body_mesh(scan).triangles;
      const auto& tree_tris = body_mesh(tree).triangles;
      const bool all_vertices = ws.vertices.size() <= 3 * static_cast<std::size_t>(hits);
      // Where no GJK plane culls (a body that is not convex: between two convex bodies the face
      // planes drop 1.5 % more pairs and cost more than those pairs, measured), for a scanned
      // body without slivers (the kernel's distance is then as good as the heights) and of few
      // enough vertices to test per tree triangle.
      const bool face_planes =
          settings.separating_planes && !slabs.active && shapes[body_shape[scan]].well_shaped &&
          std::min(ws.vertices.size(), 3 * static_cast<std::size_t>(hits)) <= kFacePlaneVertices;
      const double face_limit = face_planes ? cull_limit(eps, ws.box, wt.box) + slack : 0.0;
      auto beyond_face_plane = [&](std::uint32_t t) {
        const Vec3& p0 = wt.vertices[tree_tris[t][0]];
        const Triangle tri{p0, wt.vertices[tree_tris[t][1]], wt.vertices[tree_tris[t][2]]};
        // A sliver's normal is noise: with every angle's sine at least kSliverSine the heights
        // are within ~1e-11 of the coordinates' size; thinner triangles are not tested.
        const Vec3 n = cross(tri.b - p0, tri.c - p0);
        if (!well_shaped(tri, n)) return false;
        const Vec3 u = n / norm(n);
        double h_min = inf, h_max = -inf;
        auto straddles = [&](const Vec3& v) {
          const double h = dot(u, v - p0);
          h_min = std::min(h_min, h);
          h_max = std::max(h_max, h);
          return h_min <= face_limit && h_max >= -face_limit;
        };
        if (all_vertices) {
          for (const Vec3& v : ws.vertices)
            if (straddles(v)) return false;
        } else {
          for (const std::uint32_t s : ts.scan_hits)
            for (const std::uint32_t v : scan_tris[s])
              if (straddles(ws.vertices[v])) return false;
        }
        return h_min > face_limit || h_max < -face_limit;
      };
      if (hits > 0) {
        // The tree's triangles that can meet an sbox: only t whose world box overlaps `reach` can
        // overlap one (reach contains each exactly). A small tree mesh is tested box by box; a
        // large one's are among the hits of its query above (the tree returns exactly the
        // triangles whose local box overlaps the query box: every node's box is the exact union
        // of its children's).
        const std::vector<Aabb>& local = body_local_boxes(tree);
        ts.tree_hits.clear();
        auto offer = [&](std::uint32_t t) {
          if (overlaps(reach, wt.triangle_boxes[t]) && near_plane_tree(t))
            ts.tree_hits.push_back(t);
        };
        if (large_tree) {
          for (const std::uint32_t t : ts.triangles) offer(t);
        } else {
          for (std::uint32_t t = 0; t < wt.triangle_boxes.size(); ++t) offer(t);
        }
        // A tree triangle with every scanned triangle beyond its plane by more than the range,
        // all on one side, is out of range of each of them (two triangles are at least as far
        // apart as one is from the other's plane when it lies on one side of it): an obstacle's
        // triangle with a particle wholly in front of it. The margin over the range (the slabs'
        // limit) is orders of magnitude above the round-off of these heights and of the kernel's
        // distance, so a dropped triangle is one the kernel would have put out of range.
        if (face_planes && !ts.tree_hits.empty())
          std::erase_if(ts.tree_hits, [&](std::uint32_t t) { return beyond_face_plane(t); });
        // The pair test is the tree query's own (t's local box against the carried sbox) and the
        // world boxes'. Looping over a then b gives the canonical order with no sort.
        auto hit = [&](std::uint32_t i, std::uint32_t t) {
          return overlaps(ts.scan_boxes[i], wt.triangle_boxes[t]) &&
                 overlaps(local[t], ts.scan_local[i]) && slabs_meet(ts.scan_hits[i], t);
        };
        if (large_tree && hits > kPairsByTreeQuery && ts.tree_hits.size() > kPairsByTreeQuery) {
          // Many on both sides (two large meshes): hits × tree_hits box tests would cost more
          // than a tree query per scanned triangle, whose hits (the same test as `hit`'s second)
          // are kept when they are among tree_hits; then the canonical order by a sort.
          for (std::uint32_t i = 0; i < hits; ++i) {
            ts.triangles.clear();
            body_bvh(tree).query(ts.scan_local[i], ts.triangles);
            for (const std::uint32_t t : ts.triangles) {
              if (!std::binary_search(ts.tree_hits.begin(), ts.tree_hits.end(), t) || !hit(i, t))
                continue;
              ts.triangle_pairs.push_back(scan_a ? TrianglePair{ts.scan_hits[i], t}
                                                 : TrianglePair{t, ts.scan_hits[i]});
            }
          }
          std::sort(ts.triangle_pairs.begin(), ts.triangle_pairs.end(),
                    [](const TrianglePair& x, const TrianglePair& y) {
                      return x.a != y.a ? x.a < y.a : x.b < y.b;
                    });
        } else if (scan_a) {
          for (std::uint32_t i = 0; i < hits; ++i)
            for (const std::uint32_t t : ts.tree_hits)
              if (hit(i, t)) ts.triangle_pairs.push_back({ts.scan_hits[i], t});
        } else {
          for (const std::uint32_t t : ts.tree_hits)
            for (std::uint32_t i = 0; i < hits; ++i)
              if (hit(i, t)) ts.triangle_pairs.push_back({t, ts.scan_hits[i]});
        }
      }
    }();
    if (caching) {
      // Only the pairs within the range plus the slack by the exact kernel: the others cannot
      // come within range while the list is reused, so the steps that reuse it skip them.
      ts.pair_distances.clear();
      if (!ts.triangle_pairs.empty())
        keep_pairs_within(view(c.a), view(c.b), ts.triangle_pairs, eps + slack, ts.narrow,
                          ts.pair_distances);
      cache.a = {states[c.a].position, states[c.a].orientation};
      cache.b = {states[c.b].position, states[c.b].orientation};
      keep_pairs(k, ts, cache, ts.triangle_pairs, ts.pair_distances);
    }
  }
  std::span<const TrianglePair> pairs = ts.triangle_pairs;
  if (caching) {
    // Of the kept pairs, those that can be in range now: a pair that was farther than the range
    // by more than the bodies have moved since is out of range and apart (its distance is at
    // least that bound, and positive), and mesh_mesh() would drop it. The bound must be
    // positive too: with ε = 0 an intersecting pair (distance 0) is not below the range, but
    // mesh_mesh() keeps it.
    const std::span<const TrianglePair> kept = kept_pairs(ts, cache);
    const std::span<const double> distance = kept_distances(ts, cache);
    ts.near_pairs.clear();
    for (std::size_t i = 0; i < kept.size(); ++i) {
      const double least = distance[i] - moved;
      if (!(least >= eps && least > 0.0)) ts.near_pairs.push_back(kept[i]);
    }
    pairs = ts.near_pairs;
  }
  ts.tested += pairs.size();
  ts.culled += all_pairs - pairs.size();
  // The pair's triangle pairs wait for the kernel with the others of this chunk
  // (finish_mesh_pairs); a pair none of whose boxes come within range has no patch.
  if (pairs.empty()) return;
  need_triangle_boxes(c.a, ts);  // when the pairs come from the pair cache
  need_triangle_boxes(c.b, ts);
  const std::size_t begin =
      mesh_mesh_collect(view(c.a), view(c.b), pairs, eps, ts.narrow, ts.batch);
  if (ts.batch.size() == begin) return;
  ts.pending.push_back({k, begin, ts.batch.size(), params,
                        static_cast<std::uint32_t>(ts.previous_pool.size()),
                        static_cast<std::uint32_t>(ts.previous.size()), first_previous});
  ts.previous_pool.insert(ts.previous_pool.end(), ts.previous.begin(), ts.previous.end());
}

// Candidate k's patches in ts.pair_out onto ts.out, their previous patch counted in
// previous_contacts (from the pair's first one there).
void World::Impl::append_patches(ThreadScratch& ts, std::uint32_t k, std::int32_t first_previous) {
  for (PatchGeometry& p : ts.pair_out) {
    if (p.previous >= 0) p.previous += first_previous;
    ts.out.push_back({k, p});
  }
}

// The mesh pairs of a chunk that mesh_mesh_pair left pending: their triangle pairs through the
// kernel in one batch, then each pair's patches (the same bits as one kernel run per pair: its
// lanes are independent), appended to ts.out with the pair's patch count.
void World::Impl::finish_mesh_pairs(ThreadScratch& ts) {
  if (ts.pending.empty()) return;
  measure_pairs(ts.batch);
  for (const ThreadScratch::PendingMeshPair& m : ts.pending) {
    const Candidate c = candidates[m.pair];
    ts.pair_out.clear();
    mesh_mesh_patches(view(c.a), view(c.b), ts.batch, m.begin, m.end, m.params,
                      std::span<const PreviousPatch>(ts.previous_pool.data() + m.previous_begin,
                                                     m.previous_count),
                      ts.narrow, ts.pair_out);
    append_patches(ts, m.pair, m.first_previous);
    patch_offsets[static_cast<std::size_t>(m.pair) + 1] =
        static_cast<std::uint32_t>(ts.pair_out.size());
  }
  ts.pending.clear();
  ts.previous_pool.clear();
  ts.batch.clear();
}

void World::Impl::narrow_phase() {
  const int nt = thread_count();
  // The last step's contacts become the memory that this step's patches are matched against.
  std::swap(contacts, previous_contacts);
  std::swap(contact_keys, previous_contact_keys);
  for (ThreadScratch& ts : scratch) {
    ts.out.clear();
    ts.tested = ts.culled = ts.cached = ts.cached_pairs = ts.boxed = ts.placed = 0;
    std::swap(ts.pair_pool, ts.previous_pair_pool);
    ts.pair_pool.clear();
    std::swap(ts.cache_pool, ts.previous_cache_pool);
    ts.cache_pool.clear();
    std::swap(ts.distance_pool, ts.previous_distance_pool);
    ts.distance_pool.clear();
  }
  const auto n = static_cast<std::int64_t>(candidates.size());
  std::swap(plane_keys, previous_plane_keys);
  std::swap(plane_normals, previous_plane_normals);
  plane_keys.resize(candidates.size());
  plane_normals.resize(candidates.size());  // each zeroed before its pair is taken, below
  for (std::size_t k = 0; k < candidates.size(); ++k) plane_keys[k] = pair_key(candidates[k]);
  // Each candidate's patches and its own entry of the last step: all three lists are sorted by
  // key, so one merge walk finds them all (a binary search per pair strode through the 200-byte
  // contacts and was repeated for the last step's planes and triangle caches).
  previous_range.resize(candidates.size());
  previous_candidate.resize(candidates.size());
  // The same pairs as last step (the Verlet list held and no particle crossed an obstacle's
  // box: most steps): pair k was pair k, and every last contact's key is a pair's, so the walk
  // needs no search (the general walk below was 0.4 M instructions per step of the 10.8k
  // hopper, on one core while the other waited). The same ranges as the general walk's; should
  // a contact's key not be met (no contact is made but from a pair), the general walk runs.
  const auto same_pairs = [&] {
    if (plane_keys != previous_plane_keys) return false;
    std::iota(previous_candidate.begin(), previous_candidate.end(), std::uint32_t{0});
    const std::size_t np = previous_contact_keys.size();
    std::size_t j = 0;
    for (std::size_t k = 0; k < candidates.size(); ++k) {
      std::size_t e = j;
      while (e < np && previous_contact_keys[e] == plane_keys[k]) ++e;
      previous_range[k] = {static_cast<std::uint32_t>(j), static_cast<std::uint32_t>(e)};
      j = e;
    }
    return j == np;
  };
  if (!same_pairs()) {
    std::size_t j = 0, q = 0;
    for (std::size_t k = 0; k < candidates.size(); ++k) {
      const std::uint64_t kk = plane_keys[k];
      const std::size_t np = previous_contact_keys.size();
      while (j < np && previous_contact_keys[j] < kk) ++j;
      std::size_t e = j;
      while (e < np && previous_contact_keys[e] == kk) ++e;
      previous_range[k] = {static_cast<std::uint32_t>(j), static_cast<std::uint32_t>(e)};
      j = e;
      while (q < previous_plane_keys.size() && previous_plane_keys[q] < kk) ++q;
      previous_candidate[k] = q < previous_plane_keys.size() && previous_plane_keys[q] == kk
                                  ? static_cast<std::uint32_t>(q)
                                  : kNoCandidate;
    }
  }
  patch_offsets.resize(candidates.size() + 1);  // by candidate k, its patch count at k + 1
  patch_offsets[0] = 0;
  // Not reset: an entry is read next step only by the same pair (a sphere near a fixed mesh,
  // which rewrites its entry every step), and the other entries are never read.
  std::swap(triangle_cache, previous_triangle_cache);
  triangle_cache.resize(candidates.size());
  std::swap(pair_cache, previous_pair_cache);
  pair_cache.resize(candidates.size());
  std::swap(pair_cached, previous_pair_cached);
  pair_cached.assign(candidates.size(), 0);  // set by the mesh pairs that keep a list
  // Chunks of 16 pairs or more, about 64 per thread: taking a chunk is an atomic operation,
  // which costs ~0.5 µs when another core touched it last and the two vCPUs sit on separate dies
  // (docs/performance.md), while a Verlet-list pair of a free fall is a box test of ~40 ns.
  const auto chunk =
      static_cast<std::uint32_t>(std::max<std::int64_t>(16, n / (64 * std::max(nt, 1))));
  threaded_pairs = n >= kParallelPairs && states.size() >= kParallelItems;
  if (n >= kParallelPairs && !threaded_pairs) {
    std::int64_t mesh_pairs = 0;
    for (std::size_t k = 0; k < candidates.size() && mesh_pairs < kParallelPairs; ++k)
      mesh_pairs +=
          kinds[candidates[k].a] == BodyKind::mesh && kinds[candidates[k].b] == BodyKind::mesh;
    threaded_pairs = mesh_pairs >= kParallelPairs;
  }
  // Each thread works through its own share of the pairs first (work_shares.hpp): the pairs
  // come sorted by body, so the bodies whose pairs a thread found are mostly those it
  // integrates, and their lines do not cross between the cores.
#pragma omp parallel num_threads(nt) if (threaded_pairs)
  {
    const int t = omp_get_thread_num();
    ThreadScratch& ts = scratch[static_cast<std::size_t>(t)];
#pragma omp single
    pair_shares.reset(static_cast<std::uint32_t>(n), omp_get_num_threads(), chunk);
    std::uint32_t begin = 0, end = 0;
    while (pair_shares.next(t, begin, end)) {
      for (std::uint32_t k = begin; k < end; ++k) {
        const Candidate& c = candidates[k];
        plane_normals[k] = Vec3{};  // none unless separating_slabs finds one (mesh pairs)
        // Two spheres (most pairs of a sphere flow): one patch at most, without the set-up that
        // mesh pairs need.
        if (two_spheres(c)) {
          patch_offsets[static_cast<std::size_t>(k) + 1] = sphere_pair(k, c, ts);
          continue;
        }
        if (kinds[c.a] == BodyKind::sphere) {  // a sphere and a mesh (the sphere is always a)
          patch_offsets[static_cast<std::size_t>(k) + 1] = sphere_mesh_pair(k, c, ts);
          continue;
        }
        const std::size_t before = ts.out.size();
        mesh_mesh_pair(k, ts);
        patch_offsets[static_cast<std::size_t>(k) + 1] =
            static_cast<std::uint32_t>(ts.out.size() - before);
      }
      // A pending mesh pair's count above is 0; finishing the chunk's sets it. Each pair's
      // patches stay together in ts.out, which is all the gather below needs.
      finish_mesh_pairs(ts);
    }
  }
  stats.triangle_pairs_tested = stats.triangle_pairs_culled = stats.cached_queries = 0;
  stats.cached_pairs = 0;
  for (const ThreadScratch& ts : scratch) {
    stats.triangle_pairs_tested += ts.tested;
    stats.triangle_pairs_culled += ts.culled;
    stats.cached_queries += ts.cached;
    stats.cached_pairs += ts.cached_pairs;
    stats.boxed_meshes += ts.boxed;
    stats.placed_meshes += ts.placed;
  }
  // Gather in candidate order: a candidate's patches start at the sum of the counts of the
  // candidates before it, so each thread writes the patches it found straight to their place
  // (one pair's patches come from one thread, in order): the same list for any thread count,
  // and (from 2048 patches, below) each patch is written by the core that computed it.
  for (std::size_t k = 0; k < candidates.size(); ++k) patch_offsets[k + 1] += patch_offsets[k];
  const std::size_t total = patch_offsets[candidates.size()];
  contacts.resize(total);
  contact_keys.resize(total);
  patch_previous.resize(total);
  // In threads from 2048 patches, each patch then written by the core that computed it: below,
  // the threads' region cost more than the ~20 ns a patch takes (the peers' 846 sphere patches:
  // 0.028 ms on 2 threads, 0.019 on one), and the serial contact update then reads contacts one
  // core wrote (0.012 → 0.006 ms).
#pragma omp parallel num_threads(static_cast <int>(scratch.size())) if (total >= 4 * kParallelItems)
  {
    // With the region's threads one per scratch (or one thread for all when it is serial).
    const auto t0 = static_cast<std::size_t>(omp_get_thread_num());
    const auto step = static_cast<std::size_t>(omp_get_num_threads());
    for (std::size_t t = t0; t < scratch.size(); t += step) {
      std::uint32_t pair = kNoCandidate;
      std::uint32_t slot = 0;
      for (const PatchOut& po : scratch[t].out) {
        slot = po.pair == pair ? slot + 1 : patch_offsets[po.pair];
        pair = po.pair;
        const Candidate& c = candidates[po.pair];
        Contact& ct = contacts[slot];
        ct = Contact{};
        ct.a = c.a;
        ct.b = c.b;
        ct.normal = po.patch.normal;
        ct.point = po.patch.point;
        ct.penetration = settings.contact_range - po.patch.distance;
        ct.area = po.patch.area;
        ct.force_penetration = settings.contact_range - po.patch.force_distance;
        ct.pressure = po.patch.pressure;
        ct.reference_area = ct.area;
        // The memory in b's frame, which the next step's sphere_mesh_pair and mesh_mesh_pair
        // read; a sphere pair's patch reads none of it (sphere_pair), so its stays zero.
        if (!two_spheres(c)) {
          const Quat to_b = conjugate(states[c.b].orientation);
          ct.local_normal = rotate(to_b, ct.normal);
          ct.local_point = rotate(to_b, ct.point - states[c.b].position);
        }
        patch_previous[slot] = po.patch.previous;
        contact_keys[slot] = plane_keys[po.pair];
      }
    }
  }
}

// =============================================================================================
// Stage 3: contact update. Reads the matches; carries tangential springs and ages over.

void World::Impl::contact_update() {
  std::size_t punch = 0;
  double max_pen = 0.0;
  for (std::size_t i = 0; i < contacts.size(); ++i) {
    Contact& c = contacts[i];
    const std::int32_t p = patch_previous[i];
    if (p >= 0) {
      const Contact& old = previous_contacts[static_cast<std::size_t>(p)];
      c.spring = old.spring;  // rotated into the new tangent plane by the law
      c.age = old.age + 1;
      c.reference_area = std::max(c.reference_area, old.reference_area);
    }
    // A flat patch is a Winkler foundation of fixed stiffness per area κ = k/A_ref: normal force
    // κ ∫(ε − h) dA at the centre of pressure, which is the exact resultant (force and couple) of
    // the pressure field and derives from the potential ½ κ ∫(ε − h)² dA. With κ = k/A for the
    // current in-range area A instead, a face tilted so that part of it leaves the range (a block
    // on a slope: the friction couple moves the centre of pressure beyond the kern) stiffens as
    // it lifts, the law is not conservative and pumps a rocking/hopping limit cycle; the block
    // creeps down a slope it should rest on. A_ref is the largest area the patch has had since it
    // formed: tessellation-independent, equal to A for a face in full contact (so k δ there), and
    // only ever lowering the stored energy when it grows.
    if (c.area > 0.0 && c.reference_area > 0.0) c.force_penetration = c.pressure / c.reference_area;
    max_pen = std::max(max_pen, c.penetration);
    if (settings.contact_range > 0 && c.penetration > settings.contact_range) ++punch;
  }
  stats.patches = contacts.size();
  stats.punch_through = punch;
  stats.max_penetration = max_pen;
}

// =============================================================================================
// Stage 4: forces. Reads contacts and states; writes each contact's force and history, then
// every body's total force and torque, gathered in a fixed order in fixed point (exact sums, so
// the result depends neither on the thread count nor on the order contacts were found).

void World::Impl::compute_forces() {
  const int nt = thread_count();
  const auto n = static_cast<std::int64_t>(contacts.size());
  contact_torque_a.resize(contacts.size());
  contact_torque_b.resize(contacts.size());
  contact_force.resize(contacts.size());
  contact_bodies.resize(contacts.size());
  const double step_dt = dt;
  // In one contiguous share per thread (not in round-robin chunks): the contacts are in pair
  // order, so each thread mostly reads the contacts its narrow phase wrote (work_shares.hpp).
#pragma omp parallel for schedule(static) num_threads(nt) if (threaded_pairs && n >= kParallelPairs)
  for (std::int64_t k = 0; k < n; ++k) {
    Contact& c = contacts[static_cast<std::size_t>(k)];
    const BodyState& sa = states[c.a];
    const BodyState& sb = states[c.b];
    const BodyInertia& ma = inertias[c.a];
    const BodyInertia& mb = inertias[c.b];
    ContactKinematics kin;
    kin.normal = c.normal;
    kin.penetration = c.force_penetration;
    kin.relative_velocity = point_velocity(sa, c.point) - point_velocity(sb, c.point);
    kin.relative_angular_velocity = sa.angular_velocity - sb.angular_velocity;
    kin.effective_mass = 1.0 / (ma.inv_mass + mb.inv_mass);
    const bool sphere_a = kinds[c.a] == BodyKind::sphere, sphere_b = kinds[c.b] == BodyKind::sphere;
    // A sphere is always a in a sphere–mesh pair (broad_phase orders pairs so), so the rolling
    // radius is a's: R_a R_b/(R_a + R_b) for two spheres, R_a against a mesh, 0 for two meshes.
    kin.rolling_radius = sphere_a && sphere_b ? radii[c.a] * radii[c.b] / (radii[c.a] + radii[c.b])
                                              : (sphere_a ? radii[c.a] : 0.0);
    TangentialHistory history{c.spring};
    const ContactParams& params = materials.pair(body_material[c.a], body_material[c.b]);
    const ContactResult r = LinearSpringDashpotLaw::evaluate(params, kin, history, step_dt);
    c.spring = history.spring;
    c.force_on_a = r.force;
    c.normal_force = r.normal_force;
    c.sliding = r.sliding;
    // A flat patch is a distributed contact: its dashpot, spread over the area A, also resists
    // the faces' relative rocking. For damping c_n per patch spread uniformly, the torque about
    // the patch point is −(c_n/A) ∫ (r × n)(r × n)ᵀ dA · ω, i.e. −c_n (J/A) ω_t with J/A the
    // area's polar-per-axis second moment; we take J/A = A/(4π) (a disc; a square gives A/12).
    // Without it the rocking of a block on its face is undamped and the one-point force can
    // sustain a chattering limit cycle (a block creeping down a slope it should rest on).
    Vec3 rocking{0.0, 0.0, 0.0};
    if (c.area > 0.0 && r.normal_force > 0.0) {
      const Vec3 w_rel = kin.relative_angular_velocity;
      const Vec3 w_t = w_rel - dot(w_rel, c.normal) * c.normal;
      const double c_n = params.damping_ratio * 2.0 * std::sqrt(kin.effective_mass * params.k_n);
      rocking = (-c_n * c.area / (4.0 * std::numbers::pi)) * w_t;
      // Coulomb friction spread over the area also resists spinning about the normal (a point
      // contact cannot: a granulate resting on a face would otherwise spin forever). For a
      // uniform pressure on a disc of the same area the torque is (2/3) μ F_n R, R = sqrt(A/π);
      // regularised below ω_0 like the rolling torque so that it stops instead of chattering.
      const double w_n = dot(w_rel, c.normal);
      const double r_twist = (2.0 / 3.0) * std::sqrt(c.area / std::numbers::pi);
      const double scale =
          std::max(std::abs(w_n), params.rolling_omega0 > 0.0 ? params.rolling_omega0
                                                              : std::numeric_limits<double>::min());
      rocking -= (params.mu * r.normal_force * r_twist * w_n / scale) * c.normal;
    }
    contact_force[static_cast<std::size_t>(k)] = r.force;
    contact_bodies[static_cast<std::size_t>(k)] = {c.a, c.b};
    contact_torque_a[static_cast<std::size_t>(k)] =
        cross(c.point - sa.position, r.force) + r.rolling_torque + rocking;
    contact_torque_b[static_cast<std::size_t>(k)] =
        cross(c.point - sb.position, -r.force) - r.rolling_torque - rocking;
  }

  // Gather lists by a counting sort on the body (deterministic, O(contacts + bodies)).
  const std::size_t nb = states.size();
  gather_offsets.assign(nb + 1, 0);
  for (const auto& [a, b] : contact_bodies) {
    ++gather_offsets[a + 1];
    ++gather_offsets[b + 1];
  }
  for (std::size_t i = 0; i < nb; ++i) gather_offsets[i + 1] += gather_offsets[i];
  gather_entries.resize(2 * contacts.size());
  gather_cursor.assign(gather_offsets.begin(), gather_offsets.end() - 1);
  for (std::size_t k = 0; k < contact_bodies.size(); ++k) {
    gather_entries[gather_cursor[contact_bodies[k][0]]++] = static_cast<std::uint32_t>(2 * k);
    gather_entries[gather_cursor[contact_bodies[k][1]]++] = static_cast<std::uint32_t>(2 * k + 1);
  }
  // Only the free bodies' sums are needed to move them; an obstacle's (half of the entries in a
  // hopper: every particle on the funnel is one) is summed when asked for (World::force).
  const auto nbi = static_cast<std::int64_t>(nb);
#pragma omp parallel for schedule(static) \
    num_threads(nt) if (static_cast <std::size_t>(nbi) >= kParallelItems)
  for (std::int64_t ii = 0; ii < nbi; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    if (motions[i] == Motion::free) gather(i, forces[i], torques[i]);
  }
}

void World::Impl::gather(std::size_t i, Vec3& force, Vec3& torque) const {
  // The terms of entry e: the contact's force (negated for its b) and the body's torque.
  const auto force_of = [&](std::uint32_t e) {
    const std::uint32_t entry = gather_entries[e];
    return entry & 1u ? -contact_force[entry >> 1] : contact_force[entry >> 1];
  };
  const auto torque_of = [&](std::uint32_t e) {
    const std::uint32_t entry = gather_entries[e];
    return entry & 1u ? contact_torque_b[entry >> 1] : contact_torque_a[entry >> 1];
  };
  // A body with one or two contacts (a third of the peers' spheres) sums one or two terms:
  // FixedSum::single and FixedSum::pair give the same bits mostly without the integers, and a
  // body with none gets the empty sums' +0. Up to ShortSum::max_terms terms, the sums of
  // ShortSum, exact in doubles for terms of every contact of a granular flow, give the same bits
  // too; the fixed point sums the others, and both of a body's sums when any of their six
  // components is not exact in doubles.
  const std::uint32_t begin = i + 1 < gather_offsets.size() ? gather_offsets[i] : 0;
  const std::uint32_t end = i + 1 < gather_offsets.size() ? gather_offsets[i + 1] : 0;
  switch (end - begin) {
    case 0:
      force = torque = Vec3{0.0, 0.0, 0.0};
      return;
    case 1:
      force = FixedVec3::single(force_of(begin));
      torque = FixedVec3::single(torque_of(begin));
      return;
    case 2:
      force = FixedVec3::pair(force_of(begin), force_of(begin + 1));
      torque = FixedVec3::pair(torque_of(begin), torque_of(begin + 1));
      return;
    default:
      break;
  }
  if (end - begin <= ShortSum::max_terms) {
    ShortVec3 f, t;
    for (std::uint32_t e = begin; e < end; ++e) {
      f.add(force_of(e));
      t.add(torque_of(e));
    }
    if (f.exact() && t.exact()) {
      force = f.value();
      torque = t.value();
      return;
    }
  }
  FixedVec3 f, t;
  for (std::uint32_t e = begin; e < end; ++e) {
    f.add(force_of(e));
    t.add(torque_of(e));
  }
  force = f.value();
  torque = t.value();
}

// =============================================================================================
// Stage 5: integration. Reads forces; writes states; removes bodies that left the domain and
// reports trouble.

StepStatus World::Impl::integrate() {
  const int nt = thread_count();
  const double step_dt = dt;
  const Vec3 g = settings.gravity;
  // Each free body is moved, its kinetic energy (for the blow-up test) and its term of the
  // energy budget are kept, and it is checked: a non-finite state, or outside the domain
  // (removed below).
  enum BodyCheck : std::uint8_t { kFine, kNonFinite, kOutside };
  body_check.resize(states.size());
  body_kinetic.resize(states.size());
  body_energy.resize(states.size());
  const Aabb& d = settings.domain;
  // The bodies that broad_phase() listed as moving (none has been removed since), in the same
  // shares of the threads as their world meshes: those of broad_phase's schedule(static) loop
  // over them (static_share, work_shares.hpp).
  // The free bodies of a share go to integrate_free_batch kBatch at a time (the same bits as one
  // by one), and are checked after it: a non-finite state, or outside the domain (removed below).
  const std::size_t nm = moving.size();
  auto integrate_share = [&](std::size_t lo, std::size_t hi, IntegrateShare& out) {
    out = IntegrateShare{};
    constexpr std::size_t kBatch = 4 * kFreeBodyLanes;
    FreeBody batch[kBatch];
    BodyId ids[kBatch];
    double kinetic[kBatch];
    std::size_t n = 0;
    auto flush = [&] {
      integrate_free_batch(std::span<const FreeBody>(batch, n), g, step_dt,
                           std::span<double>(kinetic, n));
      for (std::size_t k = 0; k < n; ++k) {
        const BodyId i = ids[k];
        const BodyState& s = states[i];
        body_kinetic[i] = kinetic[k];
        body_energy[i] = body_energy_term(i, body_kinetic[i]);
        if (!is_finite(s.position) || !is_finite(s.velocity) || !is_finite(s.angular_velocity))
          body_check[i] = kNonFinite;
        else if (s.position.x < d.min.x || s.position.y < d.min.y || s.position.z < d.min.z ||
                 s.position.x > d.max.x || s.position.y > d.max.y || s.position.z > d.max.z)
          body_check[i] = kOutside;
        else
          body_check[i] = kFine;
        out.trouble = out.trouble || body_check[i] != kFine;
        out.kinetic += kinetic[k];
      }
      n = 0;
    };
    for (std::size_t kk = lo; kk < hi; ++kk) {
      const BodyId i = moving[kk];
      if (motions[i] == Motion::kinematic) integrate_kinematic(states[i], step_dt);
      if (motions[i] != Motion::free) continue;
      batch[n] = {&states[i], &inertias[i], &forces[i], &torques[i]};
      ids[n++] = i;
      if (n == kBatch) flush();
    }
    flush();
  };
  std::size_t shares = 1;
  integrate_shares.resize(std::max(integrate_shares.size(), static_cast<std::size_t>(nt)));
  if (thread_moving() && nt > 1) {
#pragma omp parallel num_threads(nt)
    {
      const auto t = static_cast<std::size_t>(omp_get_thread_num());
      const auto team = static_cast<std::size_t>(omp_get_num_threads());
#pragma omp single nowait
      shares = team;
      const StaticShare share = static_share(nm, t, team);
      integrate_share(share.begin, share.end, integrate_shares[t]);
    }
  } else {
    integrate_share(0, nm, integrate_shares[0]);
  }
  ++steps;
  time = static_cast<double>(steps) * dt;

  // A serial pass over the bodies (0.26 M instructions per step of the 10.8k hopper, on one
  // core while the other waited) is needed only when a share found trouble, or to compare the
  // kinetic energy with the blow-up bound when the shares' sums cannot decide. Those sums of
  // n >= 0 terms (in another order than id order) and the serial sum each lie within
  // γ = (n − 1) u / (1 − (n − 1) u) of the exact sum, u = 2^-53, so an estimate below the bound
  // by a relative 4 n u leaves the serial sum below it too: the same decision.
  bool trouble = false;
  double kinetic_estimate = 0.0;
  for (std::size_t t = 0; t < shares; ++t) {
    trouble = trouble || integrate_shares[t].trouble;
    kinetic_estimate += integrate_shares[t].kinetic;
  }
  const double blowup = settings.energy_blowup_factor * energy_reference;
  const double band = 4.0 * static_cast<double>(nm + 1) * 0x1.0p-53;
  const bool undecided =
      settings.energy_blowup_factor > 0 && !(kinetic_estimate < blowup * (1.0 - band));
  StepStatus status;
  status.step = steps;
  stats.removed.clear();
  double ke = 0.0;
  // In id order: the first non-finite body names the trouble, leavers are deactivated and
  // listed, and the kinetic energy is summed (the bits of one serial loop).
  for (std::size_t i = 0; (trouble || undecided) && i < states.size(); ++i) {
    if (!active[i] || motions[i] != Motion::free) continue;
    if (body_check[i] == kNonFinite) {
      if (status.ok()) {
        status.code = StepCode::non_finite;
        status.body = static_cast<BodyId>(i);
        status.message = fmt::format(
            "step {}: body {} ('{}') has a non-finite position or velocity; the time step {:g} s "
            "may be too large for its contacts (try a smaller dt or a softer stiffness)",
            steps, i, names[i], dt);
      }
      continue;
    }
    if (body_check[i] == kOutside) {
      active[i] = 0;
      ++active_version;
      stats.removed.push_back(static_cast<BodyId>(i));
      continue;
    }
    ke += body_kinetic[i];
  }
  if (status.ok() && stats.max_penetration > penetration_limit) {
    for (const Contact& c : contacts) {
      if (c.penetration != stats.max_penetration) continue;
      status.code = StepCode::deep_penetration;
      status.body = motions[c.a] == Motion::free ? c.a : c.b;
      status.message = fmt::format(
          "step {}: bodies {} ('{}') and {} ('{}') overlap by {:g} m, beyond the limit {:g} m; "
          "the contact is too soft for the impact speed (raise the stiffness or lower dt)",
          steps, c.a, names[c.a], c.b, names[c.b], c.penetration, penetration_limit);
      break;
    }
  }
  if (status.ok() && settings.energy_blowup_factor > 0 && (trouble || undecided) && ke > blowup) {
    std::size_t worst = 0;
    double worst_ke = -1.0;
    for (std::size_t i = 0; i < states.size(); ++i) {
      if (!active[i] || motions[i] != Motion::free) continue;
      const double e = tridem::kinetic_energy(states[i], inertias[i]);
      if (e > worst_ke) worst_ke = e, worst = i;
    }
    status.code = StepCode::energy_blow_up;
    status.body = static_cast<BodyId>(worst);
    status.message = fmt::format(
        "step {}: kinetic energy {:g} J exceeds {:g} times the energy available at the start "
        "({:g} J); body {} ('{}') is the fastest. The time step {:g} s is likely too large",
        steps, ke, settings.energy_blowup_factor, energy_reference, worst, names[worst], dt);
  }
  return status;
}

// =============================================================================================
// The step

StepStatus World::step() {
  Impl& w = *impl_;
  if (!w.started) w.start();
  // Runs one stage and records its wall time in the profile.
  auto timed = [](double& seconds, auto&& stage) {
    const auto t0 = Clock::now();
    stage();
    seconds = seconds_since(t0);
  };
  StepStatus status;
  timed(w.profile.broad_phase, [&] { w.broad_phase(); });
  timed(w.profile.narrow_phase, [&] { w.narrow_phase(); });
  timed(w.profile.contact_update, [&] { w.contact_update(); });
  timed(w.profile.forces, [&] { w.compute_forces(); });
  timed(w.profile.integration, [&] { status = w.integrate(); });

  // Energy budget: what the contacts dissipated is what the mechanical energy lost (kinematic
  // bodies doing work would show up here too).
  const double e = w.mechanical_energy();
  w.dissipated += w.previous_energy - e;
  w.previous_energy = e;

  w.total_profile += w.profile;
  return status;
}

StepStatus World::run_until(double t) {
  if (!impl_->started) impl_->start();
  StepStatus status;
  while (impl_->time + 0.5 * impl_->dt < t) {
    status = step();
    if (!status.ok()) return status;
  }
  return status;
}

// =============================================================================================
// Accessors

double World::time_step() const { return impl_->started ? impl_->dt : auto_time_step(); }
double World::auto_time_step() const {
  return impl_->settings.dt > 0 ? impl_->settings.dt : impl_->compute_auto_dt();
}
double World::time() const { return impl_->time; }
std::uint64_t World::step_count() const { return impl_->steps; }
std::size_t World::body_count() const { return impl_->states.size(); }
bool World::active(BodyId id) const { return impl_->active[id] != 0; }
BodyKind World::kind(BodyId id) const { return impl_->kinds[id]; }
Motion World::motion(BodyId id) const { return impl_->motions[id]; }
const std::string& World::name(BodyId id) const { return impl_->names[id]; }
const BodyState& World::state(BodyId id) const { return impl_->states[id]; }
void World::set_state(BodyId id, const BodyState& s) {
  impl_->states[id] = s;
  if (impl_->kinds[id] == BodyKind::mesh) impl_->update_mesh_world(id);
}
const BodyInertia& World::inertia(BodyId id) const { return impl_->inertias[id]; }
double World::radius(BodyId id) const { return impl_->radii[id]; }
MaterialId World::material(BodyId id) const { return impl_->body_material[id]; }
ShapeId World::shape(BodyId id) const { return impl_->body_shape[id]; }
const TriangleMesh& World::shape_mesh(ShapeId shape) const {
  const auto& s = impl_->shapes[shape];
  return s.solid ? s.principal : s.source_mesh;
}
std::vector<Vec3> World::world_vertices(BodyId id) const {
  const TriangleMesh& m = impl_->body_mesh(id);
  const BodyState& s = impl_->states[id];
  const Mat3 r = to_matrix(s.orientation);
  std::vector<Vec3> out(m.vertices.size());
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = r * m.vertices[i] + s.position;
  return out;
}
Vec3 World::force(BodyId id) const {
  Vec3 f, t;
  impl_->totals(id, f, t);
  return f;
}
Vec3 World::torque(BodyId id) const {
  Vec3 f, t;
  impl_->totals(id, f, t);
  return t;
}
const std::vector<Contact>& World::contacts() const { return impl_->contacts; }
const StepProfile& World::profile() const { return impl_->profile; }
const StepProfile& World::total_profile() const { return impl_->total_profile; }
const StepStats& World::stats() const { return impl_->stats; }

double World::kinetic_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < impl_->states.size(); ++i)
    if (impl_->active[i] && impl_->motions[i] == Motion::free)
      e += tridem::kinetic_energy(impl_->states[i], impl_->inertias[i]);
  return e;
}
double World::dissipated_energy() const { return impl_->dissipated; }

std::uint64_t World::state_hash() const {
  Hasher h;
  const Impl& w = *impl_;
  h.add(w.steps);
  for (std::size_t i = 0; i < w.states.size(); ++i) {
    h.add(w.active[i]);
    h.add(w.states[i]);
  }
  for (const Contact& c : w.contacts) {
    h.add(c.a);
    h.add(c.b);
    h.add(c.normal);
    h.add(c.point);
    h.add(c.penetration);
    h.add(c.spring);
  }
  return h.h;
}

}  // namespace tridem

// =============================================================================================
// Checkpoints

namespace tridem {
namespace {

constexpr char kMagic[8] = {'T', 'R', 'D', 'M', 'S', 'T', 'A', 'T'};
constexpr std::uint32_t kFormat = 1;

struct Writer {
  std::vector<unsigned char>& out;
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const unsigned char*>(&v);
    out.insert(out.end(), p, p + sizeof v);
  }
  template <class T>
  void put_vector(const std::vector<T>& v) {
    put(static_cast<std::uint64_t>(v.size()));
    for (const T& x : v) put(x);
  }
};

struct Reader {
  const unsigned char* p;
  const unsigned char* end;
  bool ok = true;
  template <class T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    T v{};
    if (static_cast<std::size_t>(end - p) < sizeof v) {
      ok = false;
      return v;
    }
    std::memcpy(&v, p, sizeof v);
    p += sizeof v;
    return v;
  }
  template <class T>
  bool get_vector(std::vector<T>& v, std::uint64_t expected_max) {
    const auto n = get<std::uint64_t>();
    if (!ok || n > expected_max || n * sizeof(T) > static_cast<std::uint64_t>(end - p)) {
      ok = false;
      return false;
    }
    v.resize(n);
    for (T& x : v) x = get<T>();
    return ok;
  }
};

// What identifies the scene a blob belongs to: body kinds, motions, materials, shapes, radii.
std::uint64_t scene_signature(const std::vector<BodyKind>& kinds,
                              const std::vector<Motion>& motions,
                              const std::vector<MaterialId>& materials,
                              const std::vector<ShapeId>& shapes,
                              const std::vector<double>& radii) {
  Hasher h;
  for (std::size_t i = 0; i < kinds.size(); ++i) {
    h.add(kinds[i]);
    h.add(motions[i]);
    h.add(materials[i]);
    h.add(shapes[i]);
    h.add(radii[i]);
  }
  return h.h;
}

}  // namespace

void World::save_state(std::vector<unsigned char>& out) const {
  const Impl& w = *impl_;
  const std::size_t start = out.size();  // the blob is appended: its checksum starts here
  Writer wr{out};
  for (char c : kMagic) wr.put(c);
  wr.put(kFormat);
  wr.put(static_cast<std::uint64_t>(w.states.size()));
  wr.put(scene_signature(w.kinds, w.motions, w.body_material, w.body_shape, w.radii));
  wr.put(static_cast<std::uint8_t>(w.started));
  wr.put(w.dt);
  wr.put(w.time);
  wr.put(w.steps);
  wr.put(w.energy_reference);
  wr.put(w.penetration_limit);
  wr.put(w.dissipated);
  wr.put(w.previous_energy);
  wr.put_vector(w.states);
  wr.put_vector(w.active);
  wr.put_vector(w.contacts);
  const bool has_broad = w.broad != nullptr;
  wr.put(static_cast<std::uint8_t>(has_broad));
  if (has_broad) {
    const auto c = w.broad->reference_centres();
    const auto r = w.broad->reference_radii();
    wr.put_vector(std::vector<Vec3>(c.begin(), c.end()));
    wr.put_vector(std::vector<double>(r.begin(), r.end()));
  }
  Hasher h;  // a checksum over the blob catches corruption
  h.bytes(out.data() + start, out.size() - start);
  wr.put(h.h);
}

Result<void> World::restore_state(const unsigned char* data, std::size_t size) {
  Impl& w = *impl_;
  if (size < sizeof kMagic + 2 * sizeof(std::uint64_t) ||
      std::memcmp(data, kMagic, sizeof kMagic) != 0)
    return Error{"not a tridem checkpoint (bad magic)"};
  {
    Hasher h;
    h.bytes(data, size - sizeof(std::uint64_t));
    std::uint64_t stored;
    std::memcpy(&stored, data + size - sizeof stored, sizeof stored);
    if (stored != h.h) return Error{"checkpoint is corrupted or truncated (checksum mismatch)"};
  }
  Reader rd{data + sizeof kMagic, data + size - sizeof(std::uint64_t)};
  const auto format = rd.get<std::uint32_t>();
  if (format != kFormat)
    return Error{fmt::format("checkpoint format {} is not this version's ({})", format, kFormat)};
  const auto bodies = rd.get<std::uint64_t>();
  const auto signature = rd.get<std::uint64_t>();
  if (bodies != w.states.size() ||
      signature != scene_signature(w.kinds, w.motions, w.body_material, w.body_shape, w.radii))
    return Error{fmt::format(
        "checkpoint belongs to another scene ({} bodies; this one has {}, or their shapes, "
        "materials or motions differ)",
        bodies, w.states.size())};
  const bool started = rd.get<std::uint8_t>() != 0;
  const double dt = rd.get<double>();
  const double time = rd.get<double>();
  const auto steps = rd.get<std::uint64_t>();
  const double energy_reference = rd.get<double>();
  const double penetration_limit = rd.get<double>();
  const double dissipated = rd.get<double>();
  const double previous_energy = rd.get<double>();
  std::vector<BodyState> states;
  std::vector<std::uint8_t> active;
  std::vector<Contact> contacts;
  rd.get_vector(states, bodies);
  rd.get_vector(active, bodies);
  rd.get_vector(contacts, std::numeric_limits<std::uint32_t>::max());
  const bool has_broad = rd.get<std::uint8_t>() != 0;
  std::vector<Vec3> ref_centres;
  std::vector<double> ref_radii;
  if (has_broad) {
    rd.get_vector(ref_centres, bodies);
    rd.get_vector(ref_radii, bodies);
  }
  if (!rd.ok || rd.p != rd.end || states.size() != bodies || active.size() != bodies)
    return Error{"checkpoint is truncated or malformed"};
  for (const Contact& c : contacts)
    if (c.a >= bodies || c.b >= bodies)
      return Error{"checkpoint has a contact between unknown bodies"};

  w.states = std::move(states);
  w.active = std::move(active);
  ++w.active_version;
  w.contacts = std::move(contacts);
  w.contact_keys.clear();
  for (const Contact& c : w.contacts) w.contact_keys.push_back(Impl::pair_key({c.a, c.b}));
  w.previous_contacts.clear();
  if (started) {
    if (!w.started) w.start();
    w.dt = dt;
    w.energy_reference = energy_reference;
    w.penetration_limit = penetration_limit;
    if (has_broad) w.broad->rebuild(ref_centres, ref_radii);
  }
  w.time = time;
  w.steps = steps;
  w.dissipated = dissipated;
  w.previous_energy = previous_energy;
  for (std::size_t i = 0; i < w.states.size(); ++i)
    if (w.kinds[i] == BodyKind::mesh) w.update_mesh_world(static_cast<BodyId>(i));
  return {};
}

}  // namespace tridem
