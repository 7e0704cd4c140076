// Scenario files: parsing, the checks of bad input (each message names FILE:LINE:COLUMN and the
// key), and the generators (lattice pitch, sizes, masses, volumes, random packing, particle
// lists). Oracles: closed forms for masses and volumes, brute-force exact geometry for overlaps.
#include "tridem/scene/scenario.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "tridem/geometry/closest_points.hpp"
#include "tridem/geometry/mass_properties.hpp"

namespace tridem {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::StartsWith;

constexpr double kPi = std::numbers::pi;

// A header every scenario below needs; 2 lines, so a test's own lines start at line 3.
constexpr std::string_view kSim = "[simulation]\nend_time = 1.0\n";

Result<Scenario> parse(const std::string& body) {
  return parse_scenario(std::string(kSim) + body, "test.toml");
}

std::string error_of(const std::string& body) {
  auto r = parse(body);
  EXPECT_FALSE(r.has_value()) << "parsed although it should not:\n" << body;
  return r ? std::string() : r.error().message;
}

Scenario ok(const std::string& body) {
  auto r = parse(body);
  EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().message);
  return r ? std::move(r).value() : Scenario{};
}

// A fresh folder for files a test writes.
std::filesystem::path temp_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("tridem_scenario_test_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

void write_file(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

// The minimum distance between the surfaces of two mesh bodies (brute force over all triangle
// pairs), posed as the World will pose them.
double mesh_distance(const Scenario& s, const ScenarioBody& a, const ScenarioBody& b) {
  auto posed = [&](const ScenarioBody& x) {
    TriangleMesh m = s.shapes[x.shape].mesh;
    for (Vec3& v : m.vertices) v = rotate(x.orientation, v) + x.position;
    return m;
  };
  const TriangleMesh ma = posed(a), mb = posed(b);
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < ma.triangle_count(); ++i)
    for (std::size_t j = 0; j < mb.triangle_count(); ++j)
      d = std::min(d, closest_points(ma.triangle(i), mb.triangle(j)).distance);
  return d;
}

// ---- the format -----------------------------------------------------------------------------

TEST(Scenario, MinimalFileHasTheDocumentedDefaults) {
  const Scenario s = ok("");
  EXPECT_EQ(s.end_time, 1.0);
  EXPECT_EQ(s.world.dt, 0.0);  // auto
  EXPECT_EQ(s.world.gravity, (Vec3{0, 0, -9.81}));
  EXPECT_EQ(s.world.contact_range, 0.001);
  EXPECT_EQ(s.world.threads, 0);
  EXPECT_FALSE(s.stop_when_at_rest.has_value());
  EXPECT_FALSE(s.has_domain);
  ASSERT_EQ(s.materials.size(), 1u);
  EXPECT_EQ(s.materials[0].name, "default");
  EXPECT_EQ(s.materials[0].stiffness, 1e4);
  EXPECT_TRUE(s.bodies.empty());
  EXPECT_EQ(s.output.dir, std::filesystem::path("output/test"));
  EXPECT_TRUE(s.output.png);
}

TEST(Scenario, ReadsSimulationAndOutput) {
  const Scenario s = parse_scenario(R"([simulation]
end_time = 2.5
dt = 1e-5
gravity = [0, -9.81, 0]
contact_range = 0
seed = 99
threads = 2
stop_when_at_rest = 1e-6
domain = { min = [-1, -2, -3], max = [1, 2, 3] }
dt_fraction = 0.02
skin = 0.0005
[output]
dir = "out/here"
vtk_every = 0.01
trace_every = 0.001
checkpoint_every = 0.5
png = false
png_every = 0.1
)",
                                    "dir/run.toml")
                         .value();
  EXPECT_EQ(s.end_time, 2.5);
  EXPECT_EQ(s.world.dt, 1e-5);
  EXPECT_EQ(s.world.gravity, (Vec3{0, -9.81, 0}));
  EXPECT_EQ(s.world.contact_range, 0.0);
  EXPECT_EQ(s.seed, 99u);
  EXPECT_EQ(s.world.threads, 2);
  EXPECT_EQ(*s.stop_when_at_rest, 1e-6);
  EXPECT_TRUE(s.has_domain);
  EXPECT_EQ(s.world.domain.min, (Vec3{-1, -2, -3}));
  EXPECT_EQ(s.world.domain.max, (Vec3{1, 2, 3}));
  EXPECT_EQ(s.world.dt_fraction_of_contact_period, 0.02);
  EXPECT_EQ(s.world.skin, 0.0005);
  EXPECT_EQ(s.output.dir, std::filesystem::path("out/here"));
  EXPECT_EQ(s.output.vtk_every, 0.01);
  EXPECT_EQ(s.output.trace_every, 0.001);
  EXPECT_EQ(s.output.checkpoint_every, 0.5);
  EXPECT_FALSE(s.output.png);
  EXPECT_EQ(s.output.png_every, 0.1);
  EXPECT_EQ(s.base_dir, std::filesystem::path("dir"));
}

TEST(Scenario, ReadsBodiesOfEveryShape) {
  const Scenario s = ok(R"(
[[material]]
name = "steel"
density = 7800
[[body]]
name = "ball"
shape = "sphere"
radius = 0.01
position = [0, 0, 0.5]
velocity = [1, 0, 0]
angular_velocity = [0, 0, 3]
trace = true
[[body]]
shape = "box"
size = [0.1, 0.2, 0.3]
divisions = 2
position = [1, 0, 0]
orientation = [1, 0, 0, 1]
[[body]]
shape = "icosphere"
radius = 0.02
subdivisions = 1
position = [2, 0, 0]
[[body]]
shape = "granulate"
radius = 0.01
triangles = 10
position = [3, 0, 0]
[[body]]
shape = "hopper"
position = [0, 5, 0]
[[body]]
shape = "plate"
width = 0.5
depth = 0.4
thickness = 0.02
position = [0, 0, -1]
material = "steel"
)");
  ASSERT_EQ(s.bodies.size(), 6u);
  const ScenarioBody& ball = s.bodies[0];
  EXPECT_EQ(ball.name, "ball");
  EXPECT_EQ(ball.shape_kind, ShapeKind::sphere);
  EXPECT_EQ(ball.radius, 0.01);
  EXPECT_EQ(ball.motion, Motion::free);
  EXPECT_EQ(ball.position, (Vec3{0, 0, 0.5}));
  EXPECT_EQ(ball.velocity, (Vec3{1, 0, 0}));
  EXPECT_EQ(ball.angular_velocity, (Vec3{0, 0, 3}));
  EXPECT_TRUE(ball.trace);
  EXPECT_EQ(ball.where.line, 7u);  // the [[body]] header (the text starts with a newline)
  EXPECT_EQ(s.bodies[1].name, "body[1]");
  EXPECT_EQ(s.shapes[s.bodies[1].shape].mesh.triangle_count(), 12u * 4u);
  // The orientation is normalised: [1, 0, 0, 1] is 90 degrees about z.
  EXPECT_NEAR(s.bodies[1].orientation.w, std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(s.bodies[1].orientation.z, std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(s.bodies[1].volume, 0.1 * 0.2 * 0.3, 1e-15);
  EXPECT_EQ(s.shapes[s.bodies[2].shape].mesh.triangle_count(), 80u);
  EXPECT_EQ(s.shapes[s.bodies[3].shape].mesh.triangle_count(), 10u);
  // A [[body]] granulate weighs what its sphere weighs (SPEC §6).
  EXPECT_NEAR(s.bodies[3].volume / (4.0 / 3.0 * kPi * 1e-6), 1.0, 1e-12);
  EXPECT_EQ(s.bodies[4].motion, Motion::fixed);  // obstacles by default
  EXPECT_EQ(s.bodies[5].motion, Motion::fixed);
  EXPECT_EQ(s.bodies[5].material, 0u);  // the only declared material
  EXPECT_EQ(s.materials.size(), 1u);
  ASSERT_TRUE(s.hopper.has_value());
  EXPECT_EQ(s.hopper->body, 4u);
  EXPECT_EQ(s.hopper->outlet_centre, (Vec3{0, 5, 0}));
  EXPECT_EQ(s.hopper->axis, (Vec3{0, 0, 1}));
  EXPECT_EQ(s.hopper->outlet_width, 0.05);
  EXPECT_EQ(s.traced_bodies(), (std::vector<BodyId>{0}));
  EXPECT_EQ(s.particle_count(), 4u);
  EXPECT_EQ(s.groups.size(), 6u);
}

TEST(Scenario, MeshFilesAreRelativeToTheScenarioFolder) {
  const auto dir = temp_dir("mesh");
  std::filesystem::create_directories(dir / "meshes");
  write_file(dir / "meshes" / "tet.obj",
             "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n");
  write_file(dir / "run.toml", R"([simulation]
end_time = 1
[[body]]
shape = "mesh"
file = "meshes/tet.obj"
scale = 0.01
[[body]]
shape = "mesh"
file = "meshes/tet.obj"
scale = 0.01
position = [1, 0, 0]
)");
  auto s = load_scenario(dir / "run.toml");
  ASSERT_TRUE(s.has_value()) << s.error().message;
  ASSERT_EQ(s->bodies.size(), 2u);
  EXPECT_EQ(s->shapes.size(), 1u);  // one file, one shape
  EXPECT_NEAR(s->bodies[0].volume, 1e-6 / 6.0, 1e-18);
}

TEST(Scenario, OpenMeshIsAnObstacleOnly) {
  const auto dir = temp_dir("open");
  write_file(dir / "sheet.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n");
  write_file(dir / "fixed.toml",
             "[simulation]\nend_time = 1\n[[body]]\nshape = \"mesh\"\n"
             "file = \"sheet.obj\"\nmotion = \"fixed\"\n");
  auto fixed = load_scenario(dir / "fixed.toml");
  ASSERT_TRUE(fixed.has_value()) << fixed.error().message;
  EXPECT_FALSE(fixed->shapes[0].solid);
  write_file(dir / "free.toml",
             "[simulation]\nend_time = 1\n[[body]]\nshape = \"mesh\"\nfile = \"sheet.obj\"\n");
  auto free = load_scenario(dir / "free.toml");
  ASSERT_FALSE(free.has_value());
  EXPECT_THAT(free.error().message, StartsWith((dir / "free.toml").string() + ":5:8: key "
                                                                              "'body[0].file': "));
  EXPECT_THAT(free.error().message, HasSubstr("open surface"));
}

// ---- bad input: every class, with FILE:LINE:COLUMN and the key --------------------------------

TEST(ScenarioErrors, TomlSyntaxError) {
  EXPECT_THAT(error_of("[[body]\nshape = 1\n"), StartsWith("test.toml:3:"));
}

TEST(ScenarioErrors, MissingFileIsNamed) {
  auto r = load_scenario("/nonexistent/dir/x.toml");
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().message, "/nonexistent/dir/x.toml: cannot open the scenario file");
}

TEST(ScenarioErrors, UnknownTopLevelTableSuggestsTheRightOne) {
  EXPECT_THAT(error_of("[[bodies]]\nshape = \"sphere\"\n"),
              StartsWith("test.toml:3:3: key 'bodies': unknown key; did you mean 'body'?"));
}

TEST(ScenarioErrors, MisspeltKeyInsideATable) {
  EXPECT_THAT(error_of("[[body]]\nshape = \"sphere\"\nradious = 0.01\n"),
              StartsWith("test.toml:5:1: key 'body[0].radious': unknown key; did you mean "
                         "'radius'?"));
  EXPECT_THAT(parse_scenario("[simulation]\nend_tme = 1\n", "t.toml").error().message,
              StartsWith("t.toml:2:1: key 'simulation.end_tme': unknown key; did you mean "
                         "'end_time'?"));
  // Inside an inline table.
  EXPECT_THAT(parse_scenario("[simulation]\nend_time = 1\ndomain = { min = [0, 0, 0], maks = "
                             "[1, 1, 1] }\n",
                             "t.toml")
                  .error()
                  .message,
              StartsWith("t.toml:3:29: key 'simulation.domain.maks': unknown key; did you mean "
                         "'max'?"));
  EXPECT_THAT(error_of("[[material]]\nname = \"a\"\nfriciton = 0.3\n"),
              HasSubstr("key 'material[0].friciton': unknown key; did you mean 'friction'?"));
  EXPECT_THAT(error_of("[[lattice]]\ncount = [1, 1, 1]\ncentre = [0, 0, 0]\nradius = 0.01\n"),
              HasSubstr("key 'lattice[0].centre': unknown key; did you mean 'center'?"));
}

TEST(ScenarioErrors, KeyThatDoesNotApplyToTheShape) {
  EXPECT_THAT(error_of("[[body]]\nshape = \"sphere\"\nradius = 0.01\nsize = [1, 1, 1]\n"),
              StartsWith("test.toml:6:1: key 'body[0].size': does not apply to shape 'sphere'"));
}

TEST(ScenarioErrors, WrongType) {
  EXPECT_THAT(error_of("[[body]]\nshape = \"sphere\"\nradius = \"big\"\n"),
              StartsWith("test.toml:5:10: key 'body[0].radius': must be a number, got \"big\""));
  EXPECT_THAT(error_of("[[body]]\nshape = \"sphere\"\nradius = 0.01\nposition = [0, 0]\n"),
              StartsWith("test.toml:6:12: key 'body[0].position': must be an array of 3 numbers "
                         "[x, y, z], got an array of 2"));
  EXPECT_THAT(error_of("[[body]]\nshape = \"sphere\"\nradius = 0.01\ntrace = 1\n"),
              StartsWith("test.toml:6:9: key 'body[0].trace': must be true or false, got 1"));
  EXPECT_THAT(error_of("[[lattice]]\ncount = [2, 2.5, 2]\ncenter = [0, 0, 0]\nradius = 0.01\n"),
              StartsWith("test.toml:4:13: key 'lattice[0].count[1]': must be an integer, got "
                         "2.5"));
  EXPECT_THAT(error_of("[body]\nshape = \"sphere\"\n"),
              StartsWith("test.toml:3:1: key 'body': must be an array of tables: write [[body]]"));
  EXPECT_THAT(parse_scenario("simulation = 3\n", "t.toml").error().message,
              StartsWith("t.toml:1:14: key 'simulation': must be a table"));
}

TEST(ScenarioErrors, MissingRequiredField) {
  EXPECT_THAT(parse_scenario("", "t.toml").error().message,
              HasSubstr("key 'simulation': missing (required: a [simulation] table"));
  EXPECT_THAT(parse_scenario("[simulation]\ndt = 1e-5\n", "t.toml").error().message,
              StartsWith("t.toml:1:1: key 'simulation.end_time': missing"));
  EXPECT_THAT(error_of("[[body]]\nradius = 0.01\n"),
              StartsWith("test.toml:3:1: key 'body[0].shape': missing (required: sphere, box, "));
  EXPECT_THAT(error_of("[[body]]\nshape = \"sphere\"\n"),
              StartsWith("test.toml:3:1: key 'body[0].radius': missing (required: the sphere's "
                         "radius in m)"));
  EXPECT_THAT(error_of("[[material]]\ndensity = 700\n"),
              StartsWith("test.toml:3:1: key 'material[0].name': missing"));
}

TEST(ScenarioErrors, NegativeRadiusAndDensity) {
  EXPECT_EQ(error_of("[[body]]\nshape = \"sphere\"\nradius = -1\n"),
            "test.toml:5:10: key 'body[0].radius': must be > 0, got -1");
  EXPECT_THAT(error_of("[[material]]\nname = \"wood\"\ndensity = -700\n"),
              StartsWith("test.toml:5:11: key 'material[0].density': must be > 0, got -700"));
  EXPECT_THAT(error_of("[[lattice]]\ncount = [1, 1, 1]\ncenter = [0, 0, 0]\nradius = 0\n"),
              StartsWith("test.toml:6:10: key 'lattice[0].radius': must be > 0, got 0"));
}

TEST(ScenarioErrors, NegativeFriction) {
  EXPECT_THAT(error_of("[[material]]\nname = \"wood\"\nfriction = -0.1\n"),
              StartsWith("test.toml:5:12: key 'material[0].friction': must be >= 0, got -0.1"));
  EXPECT_THAT(error_of("[[material]]\nname = \"a\"\n[[material_pair]]\nmaterials = [\"a\", "
                       "\"a\"]\nrolling_friction = -1\n"),
              StartsWith("test.toml:7:20: key 'material_pair[0].rolling_friction': must be >= 0"));
}

TEST(ScenarioErrors, NanAndInfinity) {
  EXPECT_EQ(error_of("[[body]]\nshape = \"sphere\"\nradius = nan\n"),
            "test.toml:5:10: key 'body[0].radius': must be a finite number, got nan");
  EXPECT_THAT(parse_scenario("[simulation]\nend_time = 1\ngravity = [0, 0, -inf]\n", "t.toml")
                  .error()
                  .message,
              StartsWith("t.toml:3:18: key 'simulation.gravity[2]': must be a finite number, got "
                         "-inf"));
  EXPECT_THAT(parse_scenario("[simulation]\nend_time = inf\n", "t.toml").error().message,
              StartsWith("t.toml:2:12: key 'simulation.end_time': must be a finite number"));
}

TEST(ScenarioErrors, MissingMeshFile) {
  EXPECT_THAT(error_of("[[body]]\nshape = \"mesh\"\nfile = \"no/such.stl\"\n"),
              StartsWith("test.toml:5:8: key 'body[0].file': mesh file 'no/such.stl' not found "
                         "(looked for no/such.stl)"));
}

TEST(ScenarioErrors, UnknownMaterialName) {
  EXPECT_EQ(error_of("[[material]]\nname = \"wood\"\n[[body]]\nshape = \"sphere\"\nradius = "
                     "0.01\nmaterial = \"wod\"\n"),
            "test.toml:8:12: key 'body[0].material': unknown material 'wod' (declared: wood); did "
            "you mean 'wood'?");
  EXPECT_THAT(error_of("[[material]]\nname = \"wood\"\n[[material_pair]]\nmaterials = [\"wood\", "
                       "\"steel\"]\n"),
              StartsWith("test.toml:6:22: key 'material_pair[0].materials': unknown material "
                         "'steel'"));
  EXPECT_THAT(error_of("[[material]]\nname = \"wood\"\n[[material]]\nname = \"wood\"\n"),
              StartsWith("test.toml:6:8: key 'material[1].name': material 'wood' is declared "
                         "twice"));
}

TEST(ScenarioErrors, UnknownShapeAndMotion) {
  EXPECT_EQ(error_of("[[body]]\nshape = \"sphre\"\n"),
            "test.toml:4:9: key 'body[0].shape': must be one of sphere, box, icosphere, "
            "granulate, mesh, hopper, plate, got \"sphre\"; did you mean 'sphere'?");
  EXPECT_THAT(error_of("[[body]]\nshape = \"sphere\"\nradius = 1\nmotion = \"static\"\n"),
              StartsWith("test.toml:6:10: key 'body[0].motion': must be one of free, fixed, "
                         "kinematic, got \"static\""));
  EXPECT_THAT(error_of("[[lattice]]\ncount = [1, 1, 1]\ncenter = [0, 0, 0]\nradius = "
                       "0.01\nshape = \"hopper\"\n"),
              StartsWith("test.toml:7:9: key 'lattice[0].shape': must be one of sphere, "
                         "granulate, icosphere, box"));
  EXPECT_THAT(
      parse_scenario("[simulation]\nend_time = 1\ndt = \"fast\"\n", "t.toml").error().message,
      StartsWith("t.toml:3:6: key 'simulation.dt': must be a time step in s or \"auto\""));
}

TEST(ScenarioErrors, OtherRangesAndConsistency) {
  EXPECT_THAT(error_of("[[body]]\nshape = \"sphere\"\nradius = 1\nmotion = \"fixed\"\nvelocity = "
                       "[1, 0, 0]\n"),
              StartsWith("test.toml:7:12: key 'body[0].velocity': a fixed body never moves"));
  EXPECT_THAT(error_of("[[body]]\nshape = \"box\"\nsize = [1, 1, 1]\norientation = [0, 0, 0, "
                       "0]\n"),
              StartsWith("test.toml:6:15: key 'body[0].orientation': must be a non-zero "
                         "quaternion"));
  EXPECT_THAT(parse_scenario("[simulation]\nend_time = 1\ndomain = { min = [0, 0, 0], max = [1, "
                             "0, 1] }\n",
                             "t.toml")
                  .error()
                  .message,
              HasSubstr("key 'simulation.domain.max': must exceed min on every axis"));
  EXPECT_THAT(error_of("[[body]]\nname = \"a\"\nshape = \"sphere\"\nradius = 1\n[[body]]\nname = "
                       "\"a\"\nshape = \"sphere\"\nradius = 1\nposition = [5, 0, 0]\n"),
              StartsWith("test.toml:8:8: key 'body[1].name': 'a' is already the name of body[0]"));
  EXPECT_THAT(error_of("[[body]]\nshape = \"granulate\"\nradius = 1\ntriangles = 11\n"),
              StartsWith("test.toml:6:13: key 'body[0].triangles': "));
  EXPECT_THAT(error_of("[[lattice]]\ncount = [2, 2, 2]\nradius = 0.01\n"),
              HasSubstr("key 'lattice[0].count': give exactly one of center"));
  EXPECT_THAT(error_of("[[lattice]]\ncount = [2, 2, 2]\ncenter = [0, 0, 0]\nradius = "
                       "0.01\ntotal_mass = 1\n"),
              StartsWith("test.toml:7:14: key 'lattice[0].total_mass': give radius or "
                         "total_mass, not both"));
  EXPECT_THAT(error_of("[[lattice]]\ncount = [2, 2, 2]\ncenter = [0, 0, 0]\nradius = "
                       "0.01\nsize_ratio = 3\n"),
              StartsWith("test.toml:7:1: key 'lattice[0].size_ratio': does not apply here (shape "
                         "'sphere', sizes 'uniform')"));
}

// ---- overlapping initial bodies --------------------------------------------------------------

TEST(ScenarioOverlap, SpheresExactly) {
  // Touching exactly is allowed; 1 µm of overlap is not.
  ok("[[body]]\nshape = \"sphere\"\nradius = 0.5\n[[body]]\nshape = \"sphere\"\nradius = "
     "0.5\nposition = [1, 0, 0]\n");
  const std::string e = error_of(
      "[[body]]\nshape = \"sphere\"\nradius = 0.5\n[[body]]\nname = \"b\"\nshape = "
      "\"sphere\"\nradius = 0.5\nposition = [0.999999, 0, 0]\n");
  EXPECT_THAT(e, StartsWith("test.toml:6:1: key 'body[1]': body[1] (sphere 'b') at [0.999999, 0, "
                            "0] overlaps body[0] (sphere 'body[0]') at [0, 0, 0], declared at "
                            "test.toml:3:1 by 1e-06 m"));
}

TEST(ScenarioOverlap, ParticleInsideAWallIsRefused) {
  // A sphere wholly inside a thick fixed box: no surface is near it, the winding number is.
  EXPECT_THAT(error_of("[[body]]\nshape = \"box\"\nsize = [1, 1, 1]\nmotion = \"fixed\"\n[[body]]"
                       "\nshape = \"sphere\"\nradius = 0.1\n"),
              AllOf(StartsWith("test.toml:7:1: key 'body[1]': "), HasSubstr("lie one inside")));
  // A granulate lattice dropped into the hopper's wall.
  EXPECT_THAT(error_of("[[body]]\nshape = \"hopper\"\n[[lattice]]\ncount = [2, 1, 1]\ncenter = "
                       "[0.05, 0, 0.05]\nshape = \"granulate\"\ntriangles = 10\nradius = 0.005\n"),
              AllOf(StartsWith("test.toml:5:1: key 'lattice[0]': particle 1 of lattice[0]"),
                    HasSubstr("overlaps body[0] (hopper 'body[0]')")));
  // A box inside a box (meshes, containment) and two crossing boxes.
  EXPECT_THAT(error_of("[[body]]\nshape = \"box\"\nsize = [1, 1, 1]\n[[body]]\nshape = "
                       "\"box\"\nsize = [0.1, 0.1, 0.1]\n"),
              HasSubstr("lie one inside"));
  EXPECT_THAT(error_of("[[body]]\nshape = \"box\"\nsize = [1, 1, 1]\n[[body]]\nshape = "
                       "\"box\"\nsize = [1, 1, 1]\nposition = [0.9, 0.3, 0]\n"),
              HasSubstr("overlaps body[0] (box 'body[0]')"));
  // Resting exactly on a plate (coplanar faces) is contact, not overlap.
  ok("[[body]]\nshape = \"plate\"\n[[body]]\nshape = \"box\"\nsize = [0.1, 0.1, "
     "0.1]\nposition = [0, 0, 0.05]\n[[body]]\nshape = \"sphere\"\nradius = 0.05\nposition = "
     "[0.1, 0, 0.05]\n");
}

TEST(ScenarioOverlap, TooSmallLatticeSpacingIsRefused) {
  EXPECT_THAT(error_of("[[lattice]]\ncount = [3, 3, 1]\ncenter = [0, 0, 0]\nshape = "
                       "\"granulate\"\ntriangles = 10\nradius = 0.005\nspacing = 0.012\n"),
              AllOf(StartsWith("test.toml:3:1: key 'lattice[0]': particle "),
                    HasSubstr("(real geometry)")));
}

// ---- lattices ----------------------------------------------------------------------------------

TEST(Lattice, AutomaticPitchKeepsTenTriangleGranulatesApart) {
  const Scenario s = ok(R"([[lattice]]
count = [3, 3, 3]
center = [0, 0, 0]
shape = "granulate"
triangles = 10
radius = 0.005
seed = 3
)");
  ASSERT_EQ(s.bodies.size(), 27u);
  const ScenarioGroup& g = s.groups[0];
  // The hulls of 7 points rescaled to the sphere's volume reach well past r: a pitch of 2r + ε
  // (the sphere lattice's) would make them intersect.
  EXPECT_GT(g.max_bounding_radius, 1.5 * 0.005);
  EXPECT_DOUBLE_EQ(g.pitch.x, 2.0 * g.max_bounding_radius + 0.001);
  // Brute force over all pairs: every surface pair at least ε apart.
  double dmin = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < 27; ++i)
    for (std::size_t j = i + 1; j < 27; ++j)
      dmin = std::min(dmin, mesh_distance(s, s.bodies[i], s.bodies[j]));
  EXPECT_GE(dmin, 0.001 * (1 - 1e-9));
}

TEST(Lattice, CompactPitchIsTighterAndStillApart) {
  const std::string text = R"([[lattice]]
count = [4, 4, 2]
center = [0, 0, 0]
shape = "granulate"
triangles = 10
radius = 0.005
random_orientation = true
seed = 5
spacing = "compact"
)";
  const Scenario s = ok(text);
  const ScenarioGroup& g = s.groups[0];
  EXPECT_LT(g.pitch.x, 2.0 * g.max_bounding_radius + 0.001);
  double dmin = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < s.bodies.size(); ++i)
    for (std::size_t j = i + 1; j < s.bodies.size(); ++j)
      dmin = std::min(dmin, mesh_distance(s, s.bodies[i], s.bodies[j]));
  EXPECT_GE(dmin, 0.001 * (1 - 1e-9));
  EXPECT_LT(dmin, 0.001 * 1.01);  // and tight: some pair is about ε apart
}

TEST(Lattice, CentredLatticeIsMirrorSymmetricBitForBit) {
  const Scenario s = ok("[[lattice]]\ncount = [4, 3, 2]\ncenter = [0, 0, 1]\nradius = 0.01\n");
  ASSERT_EQ(s.bodies.size(), 24u);
  for (std::size_t k = 0; k < 2; ++k)
    for (std::size_t j = 0; j < 3; ++j)
      for (std::size_t i = 0; i < 4; ++i) {
        const Vec3 p = s.bodies[(k * 3 + j) * 4 + i].position;
        const Vec3 mirror = s.bodies[(k * 3 + j) * 4 + (3 - i)].position;
        EXPECT_EQ(p.x, -mirror.x);
        EXPECT_EQ(p.y, s.bodies[(k * 3 + (2 - j)) * 4 + i].position.y * -1.0);
      }
  EXPECT_EQ(s.bodies[0].position.x, -1.5 * s.groups[0].pitch.x);
  EXPECT_EQ(s.groups[0].pitch.x, 0.021);
}

TEST(Lattice, OriginSpacingAndJitter) {
  const Scenario s =
      ok("[[lattice]]\ncount = [2, 1, 1]\norigin = [1, 2, 3]\nspacing = [0.1, "
         "0.2, 0.3]\nradius = 0.01\n");
  EXPECT_EQ(s.bodies[0].position, (Vec3{1, 2, 3}));
  EXPECT_EQ(s.bodies[1].position, (Vec3{1.1, 2, 3}));
  const Scenario j =
      ok("[[lattice]]\ncount = [3, 3, 3]\norigin = [0, 0, 0]\nradius = "
         "0.01\njitter = 0.002\nseed = 4\n");
  const double pitch = j.groups[0].pitch.x;
  EXPECT_DOUBLE_EQ(pitch, 0.02 + 0.001 + 0.004);  // 2 r + ε + 2 jitter
  for (std::size_t n = 0; n < j.bodies.size(); ++n) {
    const Vec3 grid{static_cast<double>(n % 3) * pitch, static_cast<double>((n / 3) % 3) * pitch,
                    static_cast<double>(n / 9) * pitch};
    const Vec3 d = j.bodies[n].position - grid;
    EXPECT_LE(std::max({std::abs(d.x), std::abs(d.y), std::abs(d.z)}), 0.002 + 1e-15);
  }
  EXPECT_NE(j.bodies[0].position, (Vec3{0, 0, 0}));
}

TEST(Lattice, TotalMassIsExactForEveryShape) {
  for (const std::string shape : {"sphere", "granulate", "icosphere"}) {
    for (const std::string sizes : {"uniform", "nonuniform"}) {
      const Scenario s =
          ok("[[material]]\nname = \"wood\"\ndensity = 700\n[[lattice]]\ncount = "
             "[4, 3, 2]\ncenter = [0, 0, 0]\nshape = \"" +
             shape + "\"\nsizes = \"" + sizes + "\"\n" +
             (shape == "granulate" ? "triangles = 10\n" : "") + "total_mass = 0.0123\n");
      // Masses from the bodies' exact volumes (mass_properties of each mesh), independently.
      double mass = 0.0;
      for (const ScenarioBody& b : s.bodies) {
        const double v = b.shape_kind == ShapeKind::sphere
                             ? 4.0 / 3.0 * kPi * b.radius * b.radius * b.radius
                             : mass_properties(s.shapes[b.shape].mesh, 1.0).volume;
        mass += 700.0 * v;
      }
      EXPECT_NEAR(mass / 0.0123, 1.0, 1e-12) << shape << " " << sizes;
      EXPECT_NEAR(s.particle_mass() / 0.0123, 1.0, 1e-12) << shape << " " << sizes;
    }
  }
  // Boxes: the given size is the reference shape, rescaled to the total mass.
  const Scenario b =
      ok("[[lattice]]\ncount = [2, 2, 2]\ncenter = [0, 0, 0]\nshape = "
         "\"box\"\nsize = [1, 2, 3]\ntotal_mass = 0.5\n");
  EXPECT_NEAR(b.particle_mass() / 0.5, 1.0, 1e-12);
}

TEST(Lattice, UniformTotalMassSetsTheRadiusFromCountAndDensity) {
  // SPEC §6: 1000 wood spheres of 0.5 kg are 11.1 mm in diameter.
  const Scenario s =
      ok("[[material]]\nname = \"wood\"\ndensity = 700\n[[lattice]]\ncount = "
         "[10, 10, 10]\ncenter = [0, 0, 0]\ntotal_mass = 0.5\n");
  const double r = std::cbrt(3.0 * 0.5 / (4.0 * kPi * 700.0 * 1000.0));
  for (const ScenarioBody& b : s.bodies) EXPECT_NEAR(b.radius, r, 1e-15);
  EXPECT_NEAR(2.0 * r, 0.0111, 0.0001);
}

TEST(Lattice, NonUniformRadiiLieInRTwoRBeforeRescaling) {
  const Scenario s =
      ok("[[lattice]]\ncount = [10, 10, 2]\norigin = [0, 0, 0]\nradius = "
         "0.01\nsizes = \"nonuniform\"\nseed = 8\n");
  double lo = 1.0, hi = 0.0;
  for (const ScenarioBody& b : s.bodies) {
    EXPECT_GE(b.radius, 0.01);
    EXPECT_LE(b.radius, 0.02);
    lo = std::min(lo, b.radius);
    hi = std::max(hi, b.radius);
  }
  EXPECT_LT(lo, 0.0105);  // the range is used
  EXPECT_GT(hi, 0.0195);
  // The pitch follows the largest particle.
  EXPECT_DOUBLE_EQ(s.groups[0].pitch.x, 2.0 * hi + 0.001);
}

TEST(Lattice, GranulatesGetTheVolumesOfTheirSphereCounterparts) {
  // The study's code gave granulates 35 % of their spheres' mass (SPEC §9). Same seed: the
  // sphere lattice and the granulate lattice have the same sizes, particle by particle.
  const std::string common =
      "count = [3, 3, 3]\ncenter = [0, 0, 0]\nsizes = "
      "\"nonuniform\"\nradius = 0.004\nseed = 11\n";
  const Scenario spheres = ok("[[lattice]]\n" + common);
  const Scenario granulates = ok("[[lattice]]\nshape = \"granulate\"\ntriangles = 10\n" + common);
  ASSERT_EQ(spheres.bodies.size(), granulates.bodies.size());
  for (std::size_t i = 0; i < spheres.bodies.size(); ++i) {
    const double r = spheres.bodies[i].radius;
    const double v_sphere = 4.0 / 3.0 * kPi * r * r * r;
    const double v_granulate =
        mass_properties(granulates.shapes[granulates.bodies[i].shape].mesh, 1.0).volume;
    EXPECT_NEAR(v_granulate / v_sphere, 1.0, 1e-12) << i;
    EXPECT_NEAR(granulates.bodies[i].volume / v_sphere, 1.0, 1e-12) << i;
  }
  // Every granulate its own shape: 27 shapes, and no two alike.
  EXPECT_EQ(granulates.shapes.size(), 27u);
  EXPECT_NE(granulates.shapes[0].mesh.vertices[0], granulates.shapes[1].mesh.vertices[0]);
}

TEST(Lattice, SameSeedSameScenarioOtherSeedOtherShapes) {
  const std::string text =
      "[[lattice]]\ncount = [2, 2, 2]\ncenter = [0, 0, 0]\nshape = "
      "\"granulate\"\nradius = 0.005\nsizes = \"nonuniform\"\njitter = "
      "0.001\nrandom_orientation = true\nseed = ";
  const Scenario a = ok(text + "1\n"), b = ok(text + "1\n"), c = ok(text + "2\n");
  for (std::size_t i = 0; i < a.bodies.size(); ++i) {
    EXPECT_EQ(a.bodies[i].position, b.bodies[i].position);
    EXPECT_EQ(a.bodies[i].orientation, b.bodies[i].orientation);
    EXPECT_EQ(a.shapes[a.bodies[i].shape].mesh.vertices, b.shapes[b.bodies[i].shape].mesh.vertices);
  }
  EXPECT_NE(a.shapes[0].mesh.vertices, c.shapes[0].mesh.vertices);
}

// ---- particle lists ---------------------------------------------------------------------------

TEST(Lattice, MassPerParticleKeepsTheSizeWhenTheCountChanges) {
  // SPEC §6: a run with fewer particles keeps the particle size (total mass = N m). 0.5 g of
  // wood: r = cbrt(3 m / (4 π ρ)), to round-off of cbrt (1e-15 relative).
  const double r = std::cbrt(3.0 * 0.0005 / (4.0 * kPi * 700.0));
  for (const char* count : {"[2, 2, 2]", "[5, 4, 3]"}) {
    const Scenario s =
        ok(std::string("[[material]]\nname = \"wood\"\ndensity = 700.0\n[[lattice]]\ncount = ") +
           count + "\ncenter = [0, 0, 0]\nmass_per_particle = 0.0005\n");
    EXPECT_NEAR(s.bodies[0].radius, r, 1e-15 * r) << count;
    EXPECT_NEAR(s.particle_mass(), 0.0005 * static_cast<double>(s.bodies.size()), 1e-15) << count;
  }
  // Non-uniform: the mean mass is kept, whatever the count (Σ ρ V = N m to round-off).
  for (const char* count : {"[3, 3, 3]", "[6, 5, 4]"}) {
    const Scenario s = ok(std::string("[[lattice]]\ncount = ") + count +
                          "\ncenter = [0, 0, 0]\nsizes = \"nonuniform\"\nmass_per_particle = "
                          "0.0005\nseed = 3\n");
    const double n = static_cast<double>(s.bodies.size());
    EXPECT_NEAR(s.particle_mass() / (0.0005 * n), 1.0, 1e-12) << count;
  }
  EXPECT_THAT(error_of("[[lattice]]\ncount = [1, 1, 1]\ncenter = [0, 0, 0]\ntotal_mass = 1.0\n"
                       "mass_per_particle = 0.5\nsizes = \"nonuniform\"\n"),
              AllOf(HasSubstr("test.toml:7:"), HasSubstr("lattice[0].mass_per_particle"),
                    HasSubstr("not both")));
  EXPECT_THAT(error_of("[[lattice]]\ncount = [1, 1, 1]\ncenter = [0, 0, 0]\nradius = 0.01\n"
                       "mass_per_particle = 0.5\n"),
              AllOf(HasSubstr("lattice[0].mass_per_particle"), HasSubstr("radius")));
}

TEST(Lattice, BottomCenterPutsTheLowestLayerThereAndStaysSymmetric) {
  const Scenario s =
      ok("[[lattice]]\ncount = [2, 3, 4]\nbottom_center = [0, 0, 0.5]\nradius = 0.01\n");
  const double pitch = s.groups[0].pitch.z;
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(s.bodies[i].position.z, 0.5) << i;
  EXPECT_EQ(s.bodies[23].position.z, 0.5 + 3 * pitch);
  EXPECT_EQ(s.bodies[0].position.x, -s.bodies[1].position.x);
  EXPECT_EQ(s.bodies[0].position.y, -s.bodies[4].position.y);
  EXPECT_THAT(error_of("[[lattice]]\ncount = [1, 1, 1]\ncenter = [0, 0, 0]\nbottom_center = "
                       "[0, 0, 0]\nradius = 0.01\n"),
              HasSubstr("give exactly one of center"));
}

TEST(Lattice, UprightGranulatesStandOnTheirLongestExtentAndPackCompactly) {
  // Each granulate's two farthest vertices end up on one vertical line (to round-off of the
  // rotation, 1e-12 of the length), and the compact pitch is taller than wide and still keeps
  // every pair at least ε apart with the real geometry (brute force over all triangle pairs).
  const Scenario s = ok(R"([[lattice]]
count = [3, 3, 2]
center = [0, 0, 0]
shape = "granulate"
triangles = 10
radius = 0.005
seed = 9
upright = true
spacing = "compact"
)");
  for (const ScenarioBody& b : s.bodies) {
    const std::vector<Vec3>& v = s.shapes[b.shape].mesh.vertices;
    double best = -1;
    Vec3 d{};
    for (std::size_t i = 0; i < v.size(); ++i)
      for (std::size_t j = i + 1; j < v.size(); ++j)
        if (norm2(v[j] - v[i]) > best) best = norm2(v[j] - v[i]), d = v[j] - v[i];
    const Vec3 w = rotate(b.orientation, d);
    EXPECT_NEAR(std::abs(w.z), norm(w), 1e-12 * norm(w));
  }
  const Vec3 pitch = s.groups[0].pitch;
  EXPECT_GT(pitch.z, pitch.x);
  double dmin = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < s.bodies.size(); ++i)
    for (std::size_t j = i + 1; j < s.bodies.size(); ++j)
      dmin = std::min(dmin, mesh_distance(s, s.bodies[i], s.bodies[j]));
  EXPECT_GE(dmin, 0.001 * (1 - 1e-9));
  EXPECT_THAT(error_of("[[lattice]]\ncount = [1, 1, 1]\ncenter = [0, 0, 0]\nshape = "
                       "\"granulate\"\nradius = 0.01\nupright = true\nrandom_orientation = true\n"),
              HasSubstr("not both"));
}

// ---- --set KEY=VALUE --------------------------------------------------------------------------

TEST(Overrides, SetKeysAsIfTheFileSaidSo) {
  const std::string text = std::string(kSim) +
                           "[[material]]\nname = \"wood\"\nfriction = 0.5\n"
                           "[[lattice]]\ncount = [2, 2, 2]\ncenter = [0, 0, 0]\nradius = 0.01\n";
  const std::vector<std::string> o = {"lattice[0].count=[3, 1, 2]", "simulation.end_time=2.5",
                                      "material.friction=0.25",     "lattice.count[2]=4",
                                      "lattice.shape=granulate",    "output.hopper_every=0.5",
                                      "simulation.seed=7"};
  auto r = parse_scenario(text, "test.toml", o);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->bodies.size(), 3u * 1u * 4u);
  EXPECT_EQ(r->end_time, 2.5);
  EXPECT_EQ(r->materials[0].friction, 0.25);
  EXPECT_EQ(r->bodies[0].shape_kind, ShapeKind::granulate);  // a bare word is a string
  EXPECT_EQ(r->output.hopper_every, 0.5);                    // [output] created
  EXPECT_EQ(r->seed, 7u);
}

TEST(Overrides, ErrorsNameTheSet) {
  const std::string text = std::string(kSim) +
                           "[[lattice]]\ncount = [2, 2, 2]\ncenter = [0, 0, 0]\nradius = 0.01\n"
                           "[[lattice]]\ncount = [1, 1, 1]\ncenter = [1, 1, 1]\nradius = 0.01\n";
  auto err = [&](const std::string& o) {
    const std::vector<std::string> v{o};
    auto r = parse_scenario(text, "test.toml", v);
    EXPECT_FALSE(r) << o;
    return r ? std::string() : r.error().message;
  };
  // A bad value: the usual message, located at the --set instead of a line.
  EXPECT_THAT(err("lattice[0].radius=-1"),
              AllOf(StartsWith("test.toml: --set lattice[0].radius=-1"),
                    HasSubstr("key 'lattice[0].radius'"), HasSubstr("must be > 0")));
  EXPECT_THAT(err("lattice[1].radus=0.1"),
              AllOf(StartsWith("test.toml: --set lattice[1].radus=0.1"), HasSubstr("radius")));
  EXPECT_THAT(err("lattice.count=[1,1,1]"), HasSubstr("has 2 entries: say which"));
  EXPECT_THAT(err("lattice[2].count=[1,1,1]"), HasSubstr("there is no [2]"));
  EXPECT_THAT(err("count"), HasSubstr("must read KEY=VALUE"));
  EXPECT_THAT(err("simulation.end_time=[1,"), HasSubstr("is not a TOML value"));
  EXPECT_THAT(err("simulation.end_time.x=1"), HasSubstr("is a value, not a table"));
  EXPECT_THAT(err("lattice[0].radius=nan"), HasSubstr("finite"));
  EXPECT_THAT(err("lattice[0].center=nan"), HasSubstr("must be an array of 3 numbers"));
}

TEST(ParticleList, ReadsThePeersFormat) {
  const auto dir = temp_dir("list");
  // As gen_setup.py writes particles.txt: "%.9e %.9e %.9e %.9e".
  write_file(dir / "particles.txt",
             "# x y z r\n"
             "1.000000000e-02 -2.000000000e-02 3.000000000e-02 5.000000000e-03\n"
             "\n"
             "  4.5e-2\t0 0.03 0.005   # a comment\r\n"
             "+0.08 0 0.03 0.004\n");
  write_file(dir / "run.toml", R"([simulation]
end_time = 1
[[particle_list]]
file = "particles.txt"
offset = [0, 0, 1]
[[particle_list]]
name = "grains"
file = "particles.txt"
shape = "granulate"
triangles = 10
offset = [1, 0, 1]
)");
  auto s = load_scenario(dir / "run.toml");
  ASSERT_TRUE(s.has_value()) << s.error().message;
  ASSERT_EQ(s->bodies.size(), 6u);
  EXPECT_EQ(s->bodies[0].position, (Vec3{0.01, -0.02, 1.03}));
  EXPECT_EQ(s->bodies[0].radius, 0.005);
  EXPECT_EQ(s->bodies[1].position, (Vec3{0.045, 0, 1.03}));
  EXPECT_EQ(s->bodies[2].radius, 0.004);
  EXPECT_EQ(s->bodies[3].shape_kind, ShapeKind::granulate);
  EXPECT_EQ(s->bodies[3].name, "grains#0");
  EXPECT_NEAR(s->bodies[5].volume / (4.0 / 3.0 * kPi * 0.004 * 0.004 * 0.004), 1.0, 1e-12);
}

TEST(ParticleList, ErrorsNameTheFileAndLine) {
  const auto dir = temp_dir("list_errors");
  const std::string toml = "[simulation]\nend_time = 1\n[[particle_list]]\nfile = \"p.txt\"\n";
  write_file(dir / "run.toml", toml);
  auto expect = [&](const std::string& content, const std::string& message) {
    write_file(dir / "p.txt", content);
    auto s = load_scenario(dir / "run.toml");
    ASSERT_FALSE(s.has_value());
    EXPECT_THAT(s.error().message, StartsWith((dir / "p.txt").string() + message));
    EXPECT_THAT(s.error().message, HasSubstr("run.toml:3:1"));
  };
  expect("0 0 0 0.01\n# ok\n0 0 1 0.01 7\n", ":3: expected 4 numbers 'x y z r', got 5 fields");
  expect("0 0 0 0.01\n0 0 1 abc\n", ":2: 'abc' is not a number");
  expect("0 0 0 -0.01\n", ":1: radius must be > 0, got -0.01");
  expect("0 0 nan 0.01\n", ":1: 'nan' is not a finite number");
  write_file(dir / "p.txt", "# nothing\n");
  EXPECT_THAT(load_scenario(dir / "run.toml").error().message, HasSubstr("holds no particles"));
  std::filesystem::remove(dir / "p.txt");
  EXPECT_THAT(load_scenario(dir / "run.toml").error().message,
              HasSubstr("key 'particle_list[0].file': particle file 'p.txt' not found"));
  // Two listed spheres that overlap are refused like any other bodies.
  write_file(dir / "p.txt", "0 0 0 0.01\n0.015 0 0 0.01\n");
  EXPECT_THAT(load_scenario(dir / "run.toml").error().message,
              HasSubstr("key 'particle_list[0]': particle 1 of particle_list[0]"));
}

// ---- random packing
// ------------------------------------------------------------------------------

TEST(RandomPacking, NoOverlapsInsideTheBoxDeterministic) {
  const std::string text = R"([[body]]
shape = "plate"
width = 1
depth = 1
[[random_packing]]
count = 150
box = { min = [-0.05, -0.05, 0], max = [0.05, 0.05, 0.1] }
radius = 0.004
sizes = "nonuniform"
seed = )";
  const Scenario a = ok(text + "3\n");
  ASSERT_EQ(a.bodies.size(), 151u);
  const double eps = a.world.contact_range;
  for (std::size_t i = 1; i < a.bodies.size(); ++i) {
    const ScenarioBody& b = a.bodies[i];
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(b.position[k] - b.radius, (k == 2 ? 0.0 : -0.05) - 1e-15);
      EXPECT_LE(b.position[k] + b.radius, (k == 2 ? 0.1 : 0.05) + 1e-15);
    }
    for (std::size_t j = i + 1; j < a.bodies.size(); ++j)  // all pairs
      EXPECT_GE(distance(b.position, a.bodies[j].position), b.radius + a.bodies[j].radius + eps);
    // Clear of the plate (its top at z = 0) by ε too.
    EXPECT_GE(b.position.z - b.radius, eps);
  }
  const Scenario again = ok(text + "3\n");
  const Scenario other = ok(text + "4\n");
  for (std::size_t i = 0; i < a.bodies.size(); ++i)
    EXPECT_EQ(a.bodies[i].position, again.bodies[i].position);
  EXPECT_NE(a.bodies[1].position, other.bodies[1].position);
}

TEST(RandomPacking, GranulatesAreApartWithTheirRealGeometry) {
  const Scenario s = ok(R"([[random_packing]]
count = 12
box = { min = [0, 0, 0], max = [0.06, 0.06, 0.06] }
shape = "granulate"
triangles = 10
radius = 0.004
random_orientation = true
)");
  for (std::size_t i = 0; i < s.bodies.size(); ++i)
    for (std::size_t j = i + 1; j < s.bodies.size(); ++j)
      EXPECT_GE(mesh_distance(s, s.bodies[i], s.bodies[j]), 0.001 * (1 - 1e-9));
}

TEST(RandomPacking, SaysHowManyItPlacedWhenItCannot) {
  EXPECT_THAT(error_of("[[random_packing]]\ncount = 50\nbox = { min = [0, 0, 0], max = [0.05, "
                       "0.05, 0.05] }\nradius = 0.01\nmax_attempts = 200\n"),
              AllOf(StartsWith("test.toml:3:1: key 'random_packing[0]': placed "),
                    HasSubstr(" of 50 particles"), HasSubstr("in 200 attempts")));
  EXPECT_THAT(error_of("[[random_packing]]\ncount = 1\nbox = { min = [0, 0, 0], max = [0.01, "
                       "0.01, 0.01] }\nradius = 0.01\n"),
              HasSubstr("key 'random_packing[0].box': is too small for particle 0"));
}

}  // namespace
}  // namespace tridem
