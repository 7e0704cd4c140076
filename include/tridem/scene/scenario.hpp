// Scenario files (SPEC §8): one TOML file describes the simulation, the materials, the bodies,
// the particle generators and the output. docs/scenario-reference.md lists every key.
//
// Loading is all-or-nothing: the file is parsed, every key checked (unknown keys, misspellings,
// types, ranges, NaN/inf, missing files, unknown names), the generators are expanded into
// concrete bodies with their meshes, and the initial configuration is checked for overlaps with
// the real geometry. Any problem is an Error whose message reads
//   FILE:LINE:COLUMN: key 'body[3].radius': must be > 0, got -1
// and nothing is simulated. A Scenario that loaded is ready for build_world (build_world.hpp).
//
// Body order (and so body ids in the World): the [[body]] entries in file order, then the
// particles of every [[lattice]], then of every [[random_packing]], then of every
// [[particle_list]], each kind in file order. Scenario::bodies[i] becomes BodyId i.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "tridem/contact/material.hpp"
#include "tridem/core/result.hpp"
#include "tridem/geometry/triangle_mesh.hpp"
#include "tridem/math/quat.hpp"
#include "tridem/math/vec3.hpp"
#include "tridem/world/world.hpp"

namespace tridem {

// Where something was declared in the scenario file (1-based; 0 = unknown).
struct SourceLocation {
  std::uint32_t line = 0;
  std::uint32_t column = 0;
};

// Output settings for the CLI. Intervals are in seconds of simulated time; 0 = never.
struct OutputSpec {
  std::filesystem::path dir;  // as written (relative = to the working directory of the run)
  double vtk_every = 0.0;     // ParaView snapshot interval
  double trace_every = 0.0;   // trace (CSV) interval of the traced bodies
  double checkpoint_every = 0.0;
  bool png = true;         // a picture of the final state
  double png_every = 0.0;  // pictures during the run
  // The hopper series (discharge curve, energy budget: hopper.csv). Scenarios with a hopper
  // default to kDefaultHopperEvery, others to never; < 0 only before loading has decided.
  double hopper_every = -1.0;
};
inline constexpr double kDefaultHopperEvery = 0.01;  // s

// A mesh the World will hold as one shape (shared by every body that names it).
struct ScenarioShape {
  TriangleMesh mesh;   // in its own frame (file coordinates for files; generators: centred)
  std::string source;  // for messages: the file, or a description ("granulate lattice[0]#12")
  bool solid = true;   // closed and valid; open surfaces may only be obstacles
};

// What a body was declared as (for reports; the World only sees spheres and meshes).
enum class ShapeKind : std::uint8_t { sphere, box, icosphere, granulate, mesh, hopper, plate };
std::string_view shape_kind_name(ShapeKind kind);

// One concrete body, as it will be added to the World.
struct ScenarioBody {
  std::string name;
  ShapeKind shape_kind = ShapeKind::sphere;
  double radius = 0.0;         // spheres: the radius [m]
  std::uint32_t shape = 0;     // meshes: index into Scenario::shapes
  std::uint32_t material = 0;  // index into Scenario::materials
  Motion motion = Motion::free;
  // Spheres: the centre. Meshes: the pose of the mesh's own frame (BodyDesc semantics).
  Vec3 position{0, 0, 0};
  Quat orientation{};
  Vec3 velocity{0, 0, 0};          // m/s
  Vec3 angular_velocity{0, 0, 0};  // rad/s, world frame
  bool trace = false;
  // Volume of the body [m^3] (spheres: 4/3 π r³; meshes: the mesh's exact volume; 0 for an
  // open surface). Free bodies weigh density × volume.
  double volume = 0.0;
  // The table that declared it ("body[2]", "lattice[0]") and, for generated particles, its
  // index inside the generator (else -1).
  std::string origin;
  std::int64_t index = -1;
  SourceLocation where;
  std::uint32_t group = 0;  // index into Scenario::groups
};

// One declaration that produced bodies: a [[body]] or a generator, with what it decided.
struct ScenarioGroup {
  std::string kind;  // "body", "lattice", "random_packing", "particle_list"
  std::string name;  // its `name`, or its origin ("lattice[0]") when unnamed
  std::string origin;
  SourceLocation where;
  std::size_t first = 0, count = 0;  // bodies [first, first + count)
  ShapeKind shape_kind = ShapeKind::sphere;
  Vec3 pitch{0, 0, 0};             // lattice: the centre-to-centre spacing used [m]
  double max_bounding_radius = 0;  // largest particle bounding radius about its centre [m]
  double total_volume = 0;         // of its bodies [m^3]
  double total_mass = 0;           // free bodies: density × volume [kg]
};

// An explicit material-pair override ([[material_pair]]).
struct MaterialPairSpec {
  std::uint32_t a = 0, b = 0;  // indices into Scenario::materials
  ContactParams params;
  SourceLocation where;
};

// The first hopper body, for the hopper experiment's metrics (SPEC §6).
struct HopperInfo {
  std::size_t body = 0;  // index into Scenario::bodies (= BodyId)
  Vec3 outlet_centre{};  // world, m: the centre of the outlet square
  Vec3 axis{0, 0, 1};    // world, unit: from the outlet towards the top opening
  double top_width = 0, outlet_width = 0, height = 0, wall_thickness = 0;  // m
};

struct Scenario {
  std::string name;                // the file name as given (used in messages)
  std::filesystem::path base_dir;  // relative mesh and particle files are resolved against it

  // [simulation]
  WorldSettings world;     // gravity, contact range, dt (0 = auto), domain, threads, ...
  double end_time = 0.0;   // s
  std::uint64_t seed = 1;  // default seed of the generators
  std::optional<double> stop_when_at_rest;  // kinetic-energy threshold [J]
  bool has_domain = false;                  // world.domain was given

  std::vector<Material> materials;  // at least one ("default" when the file declares none)
  std::vector<MaterialPairSpec> pairs;
  std::vector<ScenarioShape> shapes;
  std::vector<ScenarioBody> bodies;
  std::vector<ScenarioGroup> groups;
  OutputSpec output;
  std::optional<HopperInfo> hopper;

  // Ids (after build_world) of the bodies with trace = true, ascending.
  std::vector<BodyId> traced_bodies() const;
  // Free bodies (particles) and their total mass [kg].
  std::size_t particle_count() const;
  double particle_mass() const;
};

// Reads and checks a scenario file; relative paths inside it are relative to its folder.
//
// `overrides` ("KEY=VALUE", the CLI's --set) change the file's keys before anything is checked,
// as if the file said so: KEY is a dotted path with indices for arrays of tables
// ("lattice[0].count", "simulation.end_time", "material[1].friction", "lattice[0].count[2]"; an
// array of one table may omit its index: "lattice.count"), VALUE a TOML value ([30, 30, 12],
// 0.5, "granulate"; a single bare word is a string). Missing tables are created. Errors about an
// overridden value name the --set instead of a line: "FILE: --set KEY=VALUE: key '...': ...".
Result<Scenario> load_scenario(const std::filesystem::path& path,
                               std::span<const std::string> overrides = {});

// The same from a string (tests). `name` is used in messages; relative paths are resolved
// against name's parent folder (the working directory if it has none).
Result<Scenario> parse_scenario(std::string_view toml, std::string_view name,
                                std::span<const std::string> overrides = {});

// The initial-overlap check load_scenario runs (exposed for scenarios assembled in code): no two
// bodies of which at least one is free may intersect with their real geometry — spheres
// exactly, meshes by exact triangle–triangle tests plus a containment test (winding number) for
// a body wholly inside a closed one. Bodies may touch or lie within the contact range. Obstacles
// are not checked against each other (walls often meet). The message names both bodies, where
// they were declared and the depth.
Result<void> check_overlaps(const Scenario& scenario);

}  // namespace tridem
