// World: the bodies, their materials and shapes, the contacts, and the time step (SPEC §1–§5).
//
// The step is a short list of named stages (docs/architecture.md says what each reads and
// writes), each timed into a Profile:
//   1. broad phase    — world geometry of moving meshes, candidate body pairs (Verlet list)
//   2. narrow phase   — contact patches of every candidate pair (threads over pairs)
//   3. contact update — patches matched to the last step's: tangential springs carried over
//   4. forces         — the contact law per patch (threads), gathered per body in fixed point
//   5. integration    — rigid-body update (threads), domain check, status
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "tridem/contact/material.hpp"
#include "tridem/core/result.hpp"
#include "tridem/dynamics/rigid_body.hpp"
#include "tridem/geometry/mass_properties.hpp"
#include "tridem/geometry/triangle_mesh.hpp"
#include "tridem/math/quat.hpp"
#include "tridem/math/vec3.hpp"

namespace tridem {

enum class BodyKind : std::uint8_t { sphere, mesh };
// free: moves under forces; fixed: never moves; kinematic: moves with its prescribed linear and
// angular velocity, whatever the forces (a rotating mill, a moving wall).
enum class Motion : std::uint8_t { free, fixed, kinematic };

using BodyId = std::uint32_t;
using ShapeId = std::uint32_t;
using MaterialId = std::uint32_t;

struct WorldSettings {
  Vec3 gravity{0.0, 0.0, -9.81};  // m/s^2; z is up
  double contact_range = 0.001;   // ε [m], one range per pair (SPEC §2); 0 = overlap contact
  double dt = 0.0;                // s; 0 = automatic (auto_time_step), fixed at the first step
  // Automatic time step: this fraction of the shortest contact period (SPEC §4).
  double dt_fraction_of_contact_period = 0.05;
  // ... and no particle may move more than this fraction of ε per step (of its radius if ε = 0).
  double max_motion_fraction = 0.1;
  // Domain box: bodies whose centre leaves it are removed and reported. Default: unbounded.
  Aabb domain{{-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
               -std::numeric_limits<double>::infinity()},
              {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
               std::numeric_limits<double>::infinity()}};
  int threads = 0;    // 0 = all cores
  double skin = 0.0;  // Verlet skin [m]; 0 = automatic (ε, or 10 % of the smallest radius)
  // step() reports deep_penetration beyond this penetration δ [m]; 0 = automatic
  // (ε + 25 % of the smallest particle radius).
  double penetration_limit = 0.0;
  // step() reports energy_blow_up when the kinetic energy exceeds this factor times the energy
  // available at the start (kinetic + potential above the lowest body); 0 = off.
  double energy_blowup_factor = 10.0;
  // Narrow phase: cull the triangle pairs of two convex meshes by a separating plane (GJK)
  // before the exact kernel. It drops only pairs that are out of range, so turning it off
  // changes the cost, never the result (tests/world/determinism_test.cpp checks the hashes).
  bool separating_planes = true;
  // Narrow phase: keep a sphere's candidate triangles of a fixed mesh between steps while it
  // stays within half the Verlet skin (instead of a tree query per step). Same results either
  // way (tests/world/determinism_test.cpp).
  bool triangle_cache = true;
  // Narrow phase: keep two meshes' candidate triangle pairs between steps while neither body's
  // points have moved more than a tenth of the contact range in all (instead of a search per
  // step). Same results either way (tests/world/determinism_test.cpp).
  bool pair_cache = true;
  // Broad phase: make a free mesh's world triangle boxes only in a step where the narrow phase
  // reads them (the mesh is in a pair with a sphere, or with a body whose box meets its box);
  // its box then comes from its vertices. Same results either way
  // (tests/world/determinism_test.cpp).
  bool lazy_triangle_boxes = true;
  // Broad phase: make a free mesh's world vertices and box only in a step where the narrow phase
  // reads them (a sphere's query of the mesh's tree hits a triangle, or a mesh pair's boxes that
  // hold the two bodies' boxes meet); in free fall or a loose packing most are never read. Same
  // results either way (tests/world/determinism_test.cpp).
  bool lazy_world_vertices = true;
};

// A particle or an obstacle to add.
struct BodyDesc {
  std::string name;
  MaterialId material = 0;
  Motion motion = Motion::free;
  // Spheres: position is the centre. Meshes: position and orientation place the mesh's own frame
  // (its file coordinates) in the world, so a mesh added with the defaults lands where its file
  // says; the body's state is then kept at its centre of mass, in its principal frame.
  Vec3 position{0, 0, 0};
  Quat orientation{};
  Vec3 velocity{0, 0, 0};          // m/s, of the centre of mass
  Vec3 angular_velocity{0, 0, 0};  // rad/s, world frame
};

struct StepProfile {  // seconds
  double broad_phase = 0, narrow_phase = 0, contact_update = 0, forces = 0, integration = 0;
  double total() const {
    return broad_phase + narrow_phase + contact_update + forces + integration;
  }
  StepProfile& operator+=(const StepProfile& o) {
    broad_phase += o.broad_phase;
    narrow_phase += o.narrow_phase;
    contact_update += o.contact_update;
    forces += o.forces;
    integration += o.integration;
    return *this;
  }
  // The time spent between two readings of World::total_profile().
  friend StepProfile operator-(StepProfile a, const StepProfile& b) {
    a.broad_phase -= b.broad_phase;
    a.narrow_phase -= b.narrow_phase;
    a.contact_update -= b.contact_update;
    a.forces -= b.forces;
    a.integration -= b.integration;
    return a;
  }
};

enum class StepCode : std::uint8_t { ok, non_finite, deep_penetration, energy_blow_up };

// What a step reports; trouble is a status, never a crash: the caller decides to stop.
struct StepStatus {
  StepCode code = StepCode::ok;
  std::uint64_t step = 0;  // the step that found it (1-based count after the step)
  BodyId body = 0;         // the body concerned, when code != ok
  std::string message;     // names the step, the body and a suggestion
  bool ok() const { return code == StepCode::ok; }
};

// Per-step counters (the last step) and totals.
struct StepStats {
  std::size_t candidate_pairs = 0;        // body pairs from the broad phase
  bool neighbour_list_rebuilt = false;    // the broad phase rebuilt its Verlet list this step
  std::size_t triangle_pairs_tested = 0;  // pairs handed to mesh_mesh (cut lists)
  std::size_t triangle_pairs_culled = 0;  // candidate triangle pairs pruned by boxes before it
  std::size_t patches = 0;
  std::size_t cached_queries = 0;  // sphere–fixed-mesh pairs answered from the triangle cache
  std::size_t cached_pairs = 0;    // mesh pairs answered from the pair cache
  std::size_t boxed_meshes = 0;    // moving meshes whose triangle boxes were made this step
  std::size_t placed_meshes = 0;   // moving meshes whose world vertices were made this step
  std::size_t punch_through = 0;   // patches deeper than ε (real surfaces overlap)
  double max_penetration = 0.0;    // max δ over patches [m]
  std::vector<BodyId> removed;     // bodies that left the domain in this step
};

// A contact patch as the world keeps it between steps.
struct Contact {
  BodyId a = 0, b = 0;     // a < b unless a is a sphere and b a mesh (see docs/architecture.md)
  Vec3 normal{};           // unit, from b towards a
  Vec3 point{};            // world
  double penetration = 0;  // δ = ε − d [m], d the patch's smallest gap
  // δ the force law sees: the mean penetration over a flat patch's area (PatchGeometry::
  // force_distance), δ itself for point and edge contacts and for spheres.
  double force_penetration = 0;
  double area = 0;  // projected overlap area of facing faces [m²]; 0 for point contacts
  // ∫(ε − h) dA over a flat patch [m³] (PatchGeometry::pressure), and the largest area the patch
  // has had since it formed [m²]: the fixed reference area of its Winkler foundation, so that
  // force_penetration = pressure / reference_area (see World::Impl::contact_update).
  double pressure = 0;
  double reference_area = 0;
  Vec3 spring{};  // Cundall–Strack tangential displacement [m]
  // The normal and point in b's body frame: the patch's memory moves with b (a rotating drum
  // carries its contacts along), and is turned back into the world frame for the next step.
  // Zero for two spheres, whose next patch needs no memory of this one's geometry.
  Vec3 local_normal{};
  Vec3 local_point{};
  Vec3 force_on_a{};        // normal + tangential [N]
  double normal_force = 0;  // [N]
  bool sliding = false;
  std::uint32_t age = 0;  // steps the patch has persisted
};

class World {
 public:
  explicit World(WorldSettings settings = {});
  ~World();
  World(World&&) noexcept;
  World& operator=(World&&) noexcept;

  const WorldSettings& settings() const;

  Result<MaterialId> add_material(const Material& material);
  const MaterialTable& materials() const;
  MaterialTable& materials();

  // A mesh shape, validated as a solid (the message names `source` and the defect). Shapes are
  // shared: many bodies may use one (100k copies of a granulate store one mesh).
  Result<ShapeId> add_mesh_shape(const TriangleMesh& mesh, std::string_view source);
  // Bodies. Free bodies get their mass from the material's density (spheres: 4/3 π r³ ρ; meshes:
  // exact mass properties). Refused with a message: bad radius, unknown material or shape,
  // non-finite state, non-unit orientation.
  Result<BodyId> add_sphere(double radius, const BodyDesc& desc);
  Result<BodyId> add_mesh(ShapeId shape, const BodyDesc& desc);

  // Advances by one time step.
  StepStatus step();
  // Steps until `time` (s); stops early on a status that is not ok and returns it.
  StepStatus run_until(double time);

  // The time step in use (fixed at the first step when automatic) and how it was chosen.
  double time_step() const;
  double auto_time_step() const;  // SPEC §4: contact period, lever term, motion per step
  double time() const;
  std::uint64_t step_count() const;

  // Bodies (ids are stable; removed bodies keep their id and are inactive).
  std::size_t body_count() const;
  bool active(BodyId id) const;
  BodyKind kind(BodyId id) const;
  Motion motion(BodyId id) const;
  const std::string& name(BodyId id) const;
  const BodyState& state(BodyId id) const;
  void set_state(BodyId id, const BodyState& s);  // e.g. for tests or a prescribed start
  const BodyInertia& inertia(BodyId id) const;
  double radius(BodyId id) const;  // sphere radius, or a mesh's bounding radius about its COM
  MaterialId material(BodyId id) const;
  ShapeId shape(BodyId id) const;                       // meshes only
  const TriangleMesh& shape_mesh(ShapeId shape) const;  // body frame: COM at 0, principal axes
  // World-frame vertex positions of a mesh body (at the current state).
  std::vector<Vec3> world_vertices(BodyId id) const;
  Vec3 force(BodyId id) const;   // total contact force of the last step [N]
  Vec3 torque(BodyId id) const;  // total contact torque of the last step [N m]

  const std::vector<Contact>& contacts() const;
  const StepProfile& profile() const;        // the last step
  const StepProfile& total_profile() const;  // summed over all steps
  const StepStats& stats() const;

  double kinetic_energy() const;  // free bodies [J]
  // Energy dissipated by contacts so far [J] (damping and friction), integrated per step.
  double dissipated_energy() const;

  // A 64-bit hash of the full dynamic state (positions, orientations, velocities, contacts and
  // their springs), for determinism tests.
  std::uint64_t state_hash() const;

  // Checkpoints (SPEC §5): everything the step depends on — step count, time, time step, body
  // states and activity, contact patches with their springs, the broad phase's reference
  // positions, the energy budget. `save_state` appends a versioned binary blob; `restore_state`
  // loads one into a world built from the same scenario (same bodies, shapes and materials),
  // refusing a blob from another version, another scene, or a truncated/corrupted one with a
  // message. A restored world continues bit-identically to one that never stopped.
  void save_state(std::vector<unsigned char>& out) const;
  Result<void> restore_state(const unsigned char* data, std::size_t size);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tridem
