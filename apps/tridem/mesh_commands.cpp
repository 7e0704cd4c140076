#include "mesh_commands.hpp"

#include <cmath>
#include <string>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "tridem/tridem.hpp"

namespace tridem::cli {
namespace {

nlohmann::json to_json(const Vec3& v) { return {v.x, v.y, v.z}; }
nlohmann::json to_json(const Mat3& m) {
  return {{m(0, 0), m(0, 1), m(0, 2)}, {m(1, 0), m(1, 1), m(1, 2)}, {m(2, 0), m(2, 1), m(2, 2)}};
}
std::string fmt_vec(const Vec3& v) { return fmt::format("{:.9g}  {:.9g}  {:.9g}", v.x, v.y, v.z); }

struct MeshInfoOptions {
  std::string file;
  double scale = 1.0;
  double density = 1.0;
  bool json = false;
};

// Prints what a user needs to know before simulating a mesh as a particle or an obstacle.
// Exit codes: 0 a valid solid; 1 the file could not be read or parsed; 3 the mesh was read but
// is not a valid solid (its defect is printed; mass properties are left out).
int run_mesh_info(const MeshInfoOptions& o) {
  if (!(o.density > 0.0) || !std::isfinite(o.density)) {
    fmt::print(stderr, "tridem mesh-info: --density must be a finite number > 0, got {}\n",
               o.density);
    return 1;
  }
  Result<TriangleMesh> loaded = load_mesh(o.file, o.scale);
  if (!loaded) {
    fmt::print(stderr, "tridem mesh-info: {}\n", loaded.error().message);
    return 1;
  }
  const TriangleMesh& mesh = *loaded;
  const MeshCheck check = check_mesh(mesh);
  const bool solid = check.defect.empty();
  const Aabb box = bounds(mesh);

  MassProperties mp;
  if (solid) mp = mass_properties(mesh, o.density);

  if (o.json) {
    nlohmann::json j;
    j["file"] = o.file;
    j["scale"] = o.scale;
    j["triangles"] = mesh.triangle_count();
    j["vertices"] = mesh.vertex_count();
    j["closed"] = check.closed;
    j["valid_solid"] = solid;
    j["defect"] = solid ? nlohmann::json(nullptr) : nlohmann::json(check.defect);
    j["bounds"] = {{"min", to_json(box.min)}, {"max", to_json(box.max)}};
    j["density"] = o.density;
    if (solid) {
      j["volume"] = mp.volume;
      j["mass"] = mp.mass;
      j["center_of_mass"] = to_json(mp.center_of_mass);
      j["inertia"] = to_json(mp.inertia);
      j["principal_moments"] = to_json(mp.principal_moments);
      j["principal_axes"] = to_json(mp.principal_axes);
    } else {
      for (const char* k :
           {"volume", "mass", "center_of_mass", "inertia", "principal_moments", "principal_axes"})
        j[k] = nullptr;
    }
    fmt::print("{}\n", j.dump(2));
  } else {
    fmt::print("file:               {}{}\n", o.file,
               o.scale != 1.0 ? fmt::format(" (scaled by {})", o.scale) : "");
    fmt::print("triangles:          {}\n", mesh.triangle_count());
    fmt::print("vertices:           {}\n", mesh.vertex_count());
    fmt::print("closed:             {}\n",
               check.closed ? "yes (watertight, consistently oriented)" : "no");
    fmt::print("bounds [m]:         min {}\n                    max {}\n", fmt_vec(box.min),
               fmt_vec(box.max));
    if (solid) {
      fmt::print("volume [m^3]:       {:.9g}\n", mp.volume);
      fmt::print("mass [kg]:          {:.9g}  (density {:g} kg/m^3)\n", mp.mass, o.density);
      fmt::print("centre of mass [m]: {}\n", fmt_vec(mp.center_of_mass));
      fmt::print("inertia about the centre of mass [kg m^2]:\n");
      for (int r = 0; r < 3; ++r)
        fmt::print("                    {}\n", fmt_vec(mp.inertia.row(r)));
      fmt::print("principal moments:  {}\n", fmt_vec(mp.principal_moments));
      fmt::print("principal axes (columns):\n");
      for (int r = 0; r < 3; ++r)
        fmt::print("                    {}\n", fmt_vec(mp.principal_axes.row(r)));
    }
  }
  if (!solid) {
    fmt::print(stderr, "tridem mesh-info: {}: not a valid solid: {}\n", o.file, check.defect);
    return 3;
  }
  return 0;
}

// Writes a generated mesh, or reports the generator's or the writer's error.
int write_generated(const Result<TriangleMesh>& mesh, const std::string& out, bool ascii) {
  if (!mesh) {
    fmt::print(stderr, "tridem mesh-gen: {}\n", mesh.error().message);
    return 1;
  }
  const Result<void> written =
      ascii ? write_stl(*mesh, out, StlFormat::ascii) : write_mesh(*mesh, out);
  if (!written) {
    fmt::print(stderr, "tridem mesh-gen: {}\n", written.error().message);
    return 1;
  }
  fmt::print("wrote {} ({} triangles, {} vertices)\n", out, mesh->triangle_count(),
             mesh->vertex_count());
  return 0;
}

}  // namespace

void add_mesh_commands(CLI::App& app, int& exit_code) {
  // --- mesh-info ---------------------------------------------------------------------------
  auto info = std::make_shared<MeshInfoOptions>();
  CLI::App* mi = app.add_subcommand(
      "mesh-info",
      "Triangles, vertices, watertightness, volume, centre of mass, inertia of a mesh");
  mi->add_option("file", info->file, "STL (ASCII or binary) or OBJ file")->required();
  mi->add_option("--scale", info->scale, "Multiply coordinates by this factor (e.g. 0.001 for mm)");
  mi->add_option("--density", info->density, "Density in kg/m^3 for mass and inertia")
      ->capture_default_str();
  mi->add_flag("--json", info->json, "Print one JSON object");
  mi->callback([info, &exit_code] { exit_code = run_mesh_info(*info); });

  // --- mesh-gen ----------------------------------------------------------------------------
  CLI::App* mg = app.add_subcommand("mesh-gen", "Generate a mesh and write it as STL or OBJ");
  mg->require_subcommand(1);
  struct GenCommon {
    std::string out;
    bool ascii = false;
  };
  auto add_common = [](CLI::App* sub, GenCommon& c) {
    sub->add_option("-o,--output", c.out, "Output file (.stl binary, or .obj)")->required();
    sub->add_flag("--ascii", c.ascii, "Write ASCII STL instead of binary");
  };

  auto gran = std::make_shared<std::pair<GranulateParams, GenCommon>>();
  CLI::App* g = mg->add_subcommand(
      "granulate", "Convex hull of random points around a sphere (radii uniform in [0.75, 1] r)");
  g->add_option("--radius", gran->first.radius, "Sphere radius r [m]")->capture_default_str();
  g->add_option("--triangles", gran->first.triangles, "Triangle count (even, >= 4)")
      ->capture_default_str();
  g->add_option("--volume", gran->first.volume, "Rescale to this volume [m^3]");
  g->add_option("--seed", gran->first.seed, "Random seed")->capture_default_str();
  add_common(g, gran->second);
  g->callback([gran, &exit_code] {
    exit_code = write_generated(make_granulate(gran->first), gran->second.out, gran->second.ascii);
  });

  struct Ico {
    double radius = 1.0;
    int subdivisions = 2;
    GenCommon c;
  };
  auto ico = std::make_shared<Ico>();
  CLI::App* i = mg->add_subcommand("icosphere", "Subdivided icosahedron (20 * 4^s triangles)");
  i->add_option("--radius", ico->radius, "Radius [m]")->capture_default_str();
  i->add_option("--subdivisions", ico->subdivisions, "Subdivision levels s")->capture_default_str();
  add_common(i, ico->c);
  i->callback([ico, &exit_code] {
    exit_code =
        write_generated(make_icosphere(ico->radius, ico->subdivisions), ico->c.out, ico->c.ascii);
  });

  struct Box {
    std::vector<double> size{1.0, 1.0, 1.0};
    int divisions = 1;
    GenCommon c;
  };
  auto box = std::make_shared<Box>();
  CLI::App* b = mg->add_subcommand("box", "Box centred at the origin");
  b->add_option("--size", box->size, "Edge lengths X Y Z [m]")->expected(3)->capture_default_str();
  b->add_option("--divisions", box->divisions, "Grid divisions per face edge")
      ->capture_default_str();
  add_common(b, box->c);
  b->callback([box, &exit_code] {
    exit_code =
        write_generated(make_box({box->size[0], box->size[1], box->size[2]}, box->divisions),
                        box->c.out, box->c.ascii);
  });

  auto hop = std::make_shared<std::pair<HopperParams, GenCommon>>();
  CLI::App* h = mg->add_subcommand(
      "hopper", "Square hopper funnel (SPEC §6): outlet in z = 0, top opening in z = height");
  h->add_option("--top-width", hop->first.top_width, "Top opening edge [m]")->capture_default_str();
  h->add_option("--outlet-width", hop->first.outlet_width, "Outlet edge [m]")
      ->capture_default_str();
  h->add_option("--height", hop->first.height, "Height [m]")->capture_default_str();
  h->add_option("--wall-thickness", hop->first.wall_thickness, "Wall thickness [m]")
      ->capture_default_str();
  add_common(h, hop->second);
  h->callback([hop, &exit_code] {
    exit_code = write_generated(make_hopper(hop->first), hop->second.out, hop->second.ascii);
  });

  struct Plate {
    double width = 0.32, depth = 0.32, thickness = 0.005;
    GenCommon c;
  };
  auto plate = std::make_shared<Plate>();
  CLI::App* p = mg->add_subcommand("plate", "Floor plate centred on the z axis, top face in z = 0");
  p->add_option("--width", plate->width, "Extent in x [m]")->capture_default_str();
  p->add_option("--depth", plate->depth, "Extent in y [m]")->capture_default_str();
  p->add_option("--thickness", plate->thickness, "Extent in z [m]")->capture_default_str();
  add_common(p, plate->c);
  p->callback([plate, &exit_code] {
    exit_code = write_generated(make_plate(plate->width, plate->depth, plate->thickness),
                                plate->c.out, plate->c.ascii);
  });
}

}  // namespace tridem::cli
