// Mesh files: round trips, format details, and one test per malformed case with its message.
// Test meshes are built by hand here, so these tests do not depend on the generators.
#include "tridem/io/mesh_io.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

namespace tridem {
namespace {

namespace fs = std::filesystem;

// A fresh folder per test under the build tree.
fs::path scratch() {
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  const fs::path dir = fs::path(TRIDEM_BINARY_DIR) / "io_test_scratch" /
                       (std::string(info->test_suite_name()) + "." + info->name());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write_bytes(const fs::path& path, std::string_view bytes) {
  std::ofstream f(path, std::ios::binary);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(f.good()) << path;
}

std::string read_bytes(const fs::path& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

// Coordinates that are not exact in decimal or in float32, so precision loss would show.
TriangleMesh tetrahedron() {
  TriangleMesh m;
  m.vertices = {{0.1, -0.2, 1.0 / 3.0},
                {1.2345678901234567, 2e-7, -0.3},
                {-0.7, 1.1, 12345.678901234567},
                {0.25, 0.5, -1e-310}};  // a subnormal, which float32 cannot hold
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return m;
}

// Unit cube scaled by 0.3 (inexact in binary), 12 outward triangles.
TriangleMesh cube() {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.push_back({0.3 * (i & 1), 0.3 * ((i >> 1) & 1), 0.3 * ((i >> 2) & 1)});
  m.triangles = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                 {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  return m;
}

// Corner-by-corner equality of the triangles, with an optional map applied to the expected
// coordinates (float rounding for binary STL).
template <class Map>
void expect_same_triangles(const TriangleMesh& got, const TriangleMesh& want, Map map) {
  ASSERT_EQ(got.triangle_count(), want.triangle_count());
  for (std::size_t t = 0; t < want.triangle_count(); ++t) {
    const Triangle g = got.triangle(t), w = want.triangle(t);
    const Vec3 gc[3] = {g.a, g.b, g.c}, wc[3] = {w.a, w.b, w.c};
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a)
        EXPECT_EQ(gc[k][a], map(wc[k][a])) << "triangle " << t << " corner " << k << " axis " << a;
  }
}
double same(double x) { return x; }
double to_float(double x) { return static_cast<double>(static_cast<float>(x)); }

// The error message contains every fragment.
template <class T>
void expect_error(const Result<T>& r, std::initializer_list<std::string_view> fragments) {
  ASSERT_FALSE(r.has_value()) << "expected an error containing '" << *fragments.begin() << "'";
  for (std::string_view f : fragments)
    EXPECT_NE(r.error().message.find(f), std::string::npos)
        << "message: " << r.error().message << "\nmissing: " << f;
}

// A binary STL: header, count (defaults to the number of triangles), records, extra bytes.
std::string binary_stl(std::string_view header, const std::vector<std::array<float, 9>>& tris,
                       std::int64_t count = -1, std::string_view extra = {}) {
  std::string s(header.substr(0, 80));
  s.resize(80, ' ');
  const auto n =
      static_cast<std::uint32_t>(count < 0 ? static_cast<std::int64_t>(tris.size()) : count);
  for (int i = 0; i < 4; ++i) s += static_cast<char>((n >> (8 * i)) & 0xFF);
  auto put = [&](float f) {
    const auto u = std::bit_cast<std::uint32_t>(f);
    for (int i = 0; i < 4; ++i) s += static_cast<char>((u >> (8 * i)) & 0xFF);
  };
  for (const auto& t : tris) {
    put(0.0f), put(0.0f), put(-1.0f);  // a normal that disagrees with the winding below
    for (float f : t) put(f);
    s += std::string(2, '\0');
  }
  s += extra;
  return s;
}
const std::vector<std::array<float, 9>> two_triangles = {
    {{0, 0, 0, 1, 0, 0, 0, 1, 0}},  // counter-clockwise seen from +z
    {{1, 0, 0, 1, 1, 0, 0, 1, 0}}};

const char* const ascii_tri =
    "solid t\n"
    "facet normal 0 0 1\n"
    " outer loop\n"
    "  vertex 0 0 0\n"
    "  vertex 1 0 0\n"
    "  vertex 0 1 0\n"
    " endloop\n"
    "endfacet\n"
    "endsolid t\n";

const char* const obj_tet =
    "v 0 0 0\n"
    "v 1 0 0\n"
    "v 0 1 0\n"
    "v 0 0 1\n";

// --- Round trips --------------------------------------------------------------------------

TEST(RoundTrip, ObjIsExact) {
  const fs::path dir = scratch();
  for (const TriangleMesh& m : {tetrahedron(), cube()}) {
    ASSERT_TRUE(write_obj(m, dir / "m.obj"));
    const Result<TriangleMesh> r = load_mesh(dir / "m.obj");
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->vertices, m.vertices);  // bit-exact doubles, same order
    EXPECT_EQ(r->triangles, m.triangles);
  }
}

TEST(RoundTrip, AsciiStlIsExact) {
  const fs::path dir = scratch();
  for (const TriangleMesh& m : {tetrahedron(), cube()}) {
    ASSERT_TRUE(write_stl(m, dir / "m.stl", StlFormat::ascii));
    EXPECT_EQ(read_bytes(dir / "m.stl").substr(0, 6), "solid ");
    const Result<TriangleMesh> r = load_mesh(dir / "m.stl");
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->vertex_count(), m.vertex_count());  // welded back to the shared vertices
    expect_same_triangles(*r, m, same);
  }
}

TEST(RoundTrip, BinaryStlRoundsToFloat32Exactly) {
  // No tolerance: binary STL stores float32, so each coordinate must come back as exactly the
  // float nearest to the double written, widened again.
  const fs::path dir = scratch();
  for (const TriangleMesh& m : {tetrahedron(), cube()}) {
    ASSERT_TRUE(write_stl(m, dir / "m.stl", StlFormat::binary));
    EXPECT_EQ(fs::file_size(dir / "m.stl"), 84 + 50 * m.triangle_count());
    const Result<TriangleMesh> r = load_mesh(dir / "m.stl");
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->vertex_count(), m.vertex_count());
    expect_same_triangles(*r, m, to_float);
  }
  // The rounding is real (0.1 is not a float), so the test above would see a double writer.
  EXPECT_NE(to_float(0.1), 0.1);
}

// Vertex count after welding the triangle soup by exact coordinates.
std::size_t welded_vertex_count(const TriangleMesh& m) {
  std::vector<Triangle> soup;
  for (std::size_t t = 0; t < m.triangle_count(); ++t) soup.push_back(m.triangle(t));
  return weld(soup).vertex_count();
}

TEST(RoundTrip, StlAndObjConversionsKeepTopology) {
  const fs::path dir = scratch();
  for (const TriangleMesh& m : {tetrahedron(), cube()}) {
    // OBJ -> binary STL -> OBJ -> ASCII STL, each step loaded back.
    ASSERT_TRUE(write_mesh(m, dir / "a.obj"));
    const Result<TriangleMesh> a = load_mesh(dir / "a.obj");
    ASSERT_TRUE(a);
    ASSERT_TRUE(write_mesh(*a, dir / "b.stl"));
    const Result<TriangleMesh> b = load_mesh(dir / "b.stl");
    ASSERT_TRUE(b);
    ASSERT_TRUE(write_mesh(*b, dir / "c.obj"));
    const Result<TriangleMesh> c = load_mesh(dir / "c.obj");
    ASSERT_TRUE(c);
    ASSERT_TRUE(write_stl(*c, dir / "d.stl", StlFormat::ascii));
    const Result<TriangleMesh> d = load_mesh(dir / "d.stl");
    ASSERT_TRUE(d);
    for (const TriangleMesh* x : {&*a, &*b, &*c, &*d}) {
      EXPECT_EQ(x->triangle_count(), m.triangle_count());
      EXPECT_EQ(x->vertex_count(), m.vertex_count());
      EXPECT_EQ(welded_vertex_count(*x), welded_vertex_count(m));
    }
    // Corner by corner: exact except the one float32 step. STL welding renumbers vertices in
    // order of first appearance, so indices are compared through coordinates.
    expect_same_triangles(*a, m, same);
    expect_same_triangles(*b, m, to_float);
    EXPECT_EQ(c->vertices, b->vertices);
    EXPECT_EQ(c->triangles, b->triangles);
    EXPECT_EQ(d->vertices, c->vertices);  // c's vertices already appear in first-use order
    EXPECT_EQ(d->triangles, c->triangles);
  }
}

TEST(Writers, BinaryHeaderNamesTridemAndNotSolid) {
  const fs::path dir = scratch();
  ASSERT_TRUE(write_stl(cube(), dir / "c.stl"));
  const std::string bytes = read_bytes(dir / "c.stl");
  ASSERT_GE(bytes.size(), 84u);
  EXPECT_NE(bytes.substr(0, 5), "solid");  // naive readers would take it for ASCII
  EXPECT_NE(bytes.substr(0, 80).find("tridem"), std::string::npos);
  // Normals are written from the winding: the first triangle of the cube faces -z.
  float nz;
  std::memcpy(&nz, bytes.data() + 84 + 8, 4);
  EXPECT_EQ(nz, -1.0f);
}

TEST(Writers, OverwriteReplacesAndLeavesNoTemporaryFiles) {
  const fs::path dir = scratch();
  write_bytes(dir / "m.obj", "old content");
  ASSERT_TRUE(write_obj(cube(), dir / "m.obj"));
  ASSERT_TRUE(write_stl(cube(), dir / "m.stl"));
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"m.obj", "m.stl"}));
  EXPECT_EQ(read_bytes(dir / "m.obj").substr(0, 20), "# written by tridem ");
}

TEST(Writers, FailureNamesPathAndRemovesTemporary) {
  const fs::path dir = scratch();
  // Missing folder: the temporary file cannot even be created.
  const fs::path missing = dir / "no" / "such" / "m.stl";
  expect_error(write_stl(cube(), missing), {missing.string(), "cannot create a temporary file"});
  // Destination is a non-empty folder: rename fails, the temporary must be cleaned up.
  fs::create_directories(dir / "taken.obj" / "child");
  expect_error(write_obj(cube(), dir / "taken.obj"), {(dir / "taken.obj").string(), "rename"});
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 1);  // only taken.obj/
}

TEST(Writers, RefuseWhatLoadersWouldRefuse) {
  const fs::path dir = scratch();
  expect_error(write_mesh(TriangleMesh{}, dir / "e.obj"), {"e.obj", "no triangles"});
  TriangleMesh bad_index = cube();
  bad_index.triangles[3][1] = 8;
  expect_error(write_mesh(bad_index, dir / "b.stl"), {"b.stl", "triangle 3 refers to vertex 8"});
  TriangleMesh nan = cube();
  nan.vertices[5].y = std::nan("");
  expect_error(write_obj(nan, dir / "n.obj"), {"n.obj", "vertex 5", "non-finite"});
  TriangleMesh huge = cube();
  huge.vertices[2].z = 1e39;  // finite double, beyond float32
  expect_error(write_stl(huge, dir / "h.stl"), {"h.stl", "float32"});
  EXPECT_TRUE(write_stl(huge, dir / "h.stl", StlFormat::ascii));  // ASCII holds doubles
  expect_error(write_mesh(cube(), dir / "m.ply"), {"m.ply", "unknown mesh file extension"});
  EXPECT_FALSE(fs::exists(dir / "e.obj"));
  EXPECT_FALSE(fs::exists(dir / "b.stl"));
}

// --- STL format details -------------------------------------------------------------------

TEST(Stl, BinaryStartingWithSolidIsBinary) {
  const std::string bytes = binary_stl("solid written by some CAD tool", two_triangles);
  const Result<TriangleMesh> r = parse_stl(bytes, "b.stl");
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->triangle_count(), 2u);
  EXPECT_EQ(r->vertex_count(), 4u);  // the shared edge is welded
  // Orientation from the winding, not from the (opposite) normal stored in the file.
  EXPECT_EQ(r->triangles[0], (std::array<std::uint32_t, 3>{0, 1, 2}));
  EXPECT_EQ(r->vertices[1], (Vec3{1, 0, 0}));
}

TEST(Stl, AsciiToleratesCaseWhitespaceCrlfAndBom) {
  const std::string text =
      "\xEF\xBB\xBFSOLID My Part\r\n"
      "\tFacet NORMAL 0 0 1\r\n"
      "  outer   LOOP\r\n"
      "vertex 0 0 0 vertex +1 0 0\r\n"
      "\r\n"
      "  VERTEX 0 1.0e+00 -0\r\n"
      "  EndLoop\r\n"
      "EndFacet\r\n"
      "EndSolid My Part\r\n";
  const Result<TriangleMesh> r = parse_stl(text, "crlf.stl");
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->triangle_count(), 1u);
  EXPECT_EQ(r->triangle(0).b, (Vec3{1, 0, 0}));
  EXPECT_EQ(r->triangle(0).c, (Vec3{0, 1, 0}));
}

TEST(Stl, AsciiIgnoresNormalsEvenNan) {
  std::string text = ascii_tri;
  text.replace(text.find("0 0 1"), 5, "nan -nan inf");
  const Result<TriangleMesh> r = parse_stl(text, "n.stl");
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->triangle_count(), 1u);
}

TEST(Stl, AsciiMergesSeveralSolids) {
  const std::string text = std::string(ascii_tri) + ascii_tri;
  const Result<TriangleMesh> r = parse_stl(text, "two.stl");
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->triangle_count(), 2u);
  EXPECT_EQ(r->vertex_count(), 3u);
}

TEST(Stl, TextShorterThanBinaryHeaderIsAscii) {
  // No valid ASCII STL fits in 84 bytes, but a short text file must still get ASCII messages.
  expect_error(parse_stl("solid\nendsolid\n", "s.stl"), {"s.stl: no triangles"});
  expect_error(parse_stl("solid\nfacet normal 0 0 1\n", "f.stl"),
               {"f.stl:3: expected 'outer', found end of file"});
}

TEST(Stl, UnderflowRoundsToZeroAndScaleApplies) {
  std::string text = ascii_tri;
  text.replace(text.find("vertex 0 0 0"), 12, "vertex 1e-400 0 0");
  const Result<TriangleMesh> r = parse_stl(text, "u.stl", 2.0);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->triangle(0).a, (Vec3{0, 0, 0}));
  EXPECT_EQ(r->triangle(0).b, (Vec3{2, 0, 0}));
  const Result<TriangleMesh> b = parse_stl(binary_stl("x", two_triangles), "b.stl", 0.5);
  ASSERT_TRUE(b);
  EXPECT_EQ(b->triangle(1).b, (Vec3{0.5, 0.5, 0}));
}

// --- STL errors ---------------------------------------------------------------------------

TEST(StlErrors, Empty) {
  expect_error(parse_stl("", "e.stl"), {"e.stl: ", "empty file"});
  expect_error(parse_stl(" \n\t\r\n", "w.stl"), {"w.stl:3: ", "expected 'solid'"});
}

TEST(StlErrors, TruncatedBinary) {
  std::string bytes = binary_stl("x", two_triangles);
  bytes.resize(bytes.size() - 34);  // 150 bytes; two triangles need 184
  expect_error(parse_stl(bytes, "t.stl"),
               {"t.stl: truncated binary STL", "2 triangles (184 bytes)", "has 150 bytes"});
  // Shorter than the header itself.
  expect_error(parse_stl(bytes.substr(0, 83), "h.stl"), {"h.stl: ", "84-byte"});
}

TEST(StlErrors, TrailingBytes) {
  const std::string bytes = binary_stl("solid x", two_triangles, -1, std::string(7, '\0'));
  expect_error(parse_stl(bytes, "t.stl"), {"t.stl: binary STL with trailing bytes", "(184 bytes)",
                                           "has 191 bytes", "7 trailing"});
}

TEST(StlErrors, AbsurdCount) {
  // 2^32 - 1 triangles claimed by a 184-byte file: refused from the size, nothing allocated.
  const std::string bytes = binary_stl("x", two_triangles, 0xFFFFFFFF);
  expect_error(parse_stl(bytes, "a.stl"),
               {"a.stl: truncated", "4294967295 triangles (214748364834 bytes)"});
}

TEST(StlErrors, BinaryZeroTriangles) {
  expect_error(parse_stl(binary_stl("x", {}), "z.stl"), {"z.stl: no triangles"});
}

TEST(StlErrors, BinaryNanAndInf) {
  auto tris = two_triangles;
  tris[1][4] = std::numeric_limits<float>::quiet_NaN();
  expect_error(parse_stl(binary_stl("x", tris), "n.stl"),
               {"n.stl: triangle 1 (counting from 0)", "non-finite"});
  tris[1][4] = -std::numeric_limits<float>::infinity();
  expect_error(parse_stl(binary_stl("x", tris), "i.stl"), {"i.stl: triangle 1", "-inf"});
  // Finite as read, infinite after scaling.
  tris[1][4] = 3e38f;
  expect_error(parse_stl(binary_stl("x", tris), "s.stl", 1e300),
               {"s.stl: triangle 1", "times scale", "not finite"});
}

TEST(StlErrors, AsciiMissingEndloop) {
  std::string text = ascii_tri;
  text.erase(text.find(" endloop\n"), 9);
  expect_error(parse_stl(text, "m.stl"), {"m.stl:7: expected 'endloop', found 'endfacet'"});
}

TEST(StlErrors, AsciiBadNumber) {
  std::string text = ascii_tri;
  text.replace(text.find("vertex 1 0 0"), 12, "vertex 1 0 0..5");
  expect_error(parse_stl(text, "b.stl"), {"b.stl:5: expected a number (vertex z), found '0..5'"});
  text = ascii_tri;
  text.replace(text.find("vertex 1 0 0"), 12, "vertex 1 0");  // takes "vertex" as z
  expect_error(parse_stl(text, "c.stl"), {"c.stl:6: expected a number (vertex z)", "'vertex'"});
}

TEST(StlErrors, AsciiNanInfAndOverflow) {
  for (const char* bad : {"nan", "-nan", "inf", "-Infinity"}) {
    std::string text = ascii_tri;
    text.replace(text.find("vertex 0 1 0") + 9, 1, bad);
    expect_error(parse_stl(text, "n.stl"), {"n.stl:6: vertex y", "is not finite"});
  }
  std::string text = ascii_tri;
  text.replace(text.find("vertex 0 1 0") + 7, 1, "1e999");
  expect_error(parse_stl(text, "o.stl"), {"o.stl:6: vertex x '1e999' is out of range"});
  text = ascii_tri;
  text.replace(text.find("vertex 0 1 0") + 7, 1, "1e300");
  expect_error(parse_stl(text, "s.stl", 1e10), {"s.stl:6: vertex x 1e+300 times scale"});
}

TEST(StlErrors, AsciiWrongVertexCount) {
  std::string two = ascii_tri;
  two.erase(two.find("  vertex 0 1 0\n"), 15);
  expect_error(parse_stl(two, "two.stl"),
               {"two.stl:6: expected 'vertex' (a facet has 3; this one has 2), found 'endloop'"});
  std::string four = ascii_tri;
  four.insert(four.find(" endloop"), "  vertex 1 1 0\n");
  expect_error(parse_stl(four, "four.stl"),
               {"four.stl:7: expected 'endloop' (a facet has exactly 3 vertices)"});
}

TEST(StlErrors, AsciiStructure) {
  std::string text = ascii_tri;
  text.erase(text.find("endsolid"));
  expect_error(parse_stl(text, "e.stl"),
               {"e.stl:9: expected 'facet' or 'endsolid', found end of file"});
  expect_error(parse_stl("solid x\nfacet normal 0 0 1\nouter lop\n", "l.stl"),
               {"l.stl:3: expected 'loop', found 'lop'"});
  expect_error(parse_stl(std::string(ascii_tri) + "garbage", "g.stl"),
               {"g.stl:10: expected 'solid' or end of file after 'endsolid', found 'garbage'"});
  expect_error(parse_stl("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "obj.stl"),
               {"obj.stl:1: expected 'solid', found 'v'"});
}

// --- OBJ ------------------------------------------------------------------------------------

TEST(Obj, CornerFormsNegativeIndicesAndIgnoredStatements) {
  const std::string text = std::string("# a tetrahedron\nmtllib t.mtl\no t\ng all\ns 1\n") +
                           obj_tet +
                           "vt 0 0\nvt 1 0\nvn 0 0 1\nvp 0.5\nusemtl red\nl 1 2\np 3\n"
                           "f 1 3 2\n"
                           "f 1/1 2/2 4/1   # comment after a statement\n"
                           "f 1//1 4//1 3//1\n"
                           "f -3/1/1 -2/2/1 -1/1/1\n";
  const Result<TriangleMesh> r = parse_obj(text, "t.obj");
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->vertex_count(), 4u);
  const std::vector<std::array<std::uint32_t, 3>> want = {
      {0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  EXPECT_EQ(r->triangles, want);
}

TEST(Obj, NegativeIndicesAreRelativeToTheirLine) {
  const Result<TriangleMesh> r =
      parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 0 0 1\nf -4 -1 -3\n", "n.obj");
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->triangles, (std::vector<std::array<std::uint32_t, 3>>{{0, 1, 2}, {0, 3, 1}}));
}

TEST(Obj, PolygonsAreFanTriangulated) {
  const Result<TriangleMesh> r =
      parse_obj("v 0 0 0\nv 1 0 0\nv 2 1 0\nv 1 2 0\nv 0 1 0\nf 1 2 3 4 5\nf 1 2 3 4\n", "p.obj");
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->triangles, (std::vector<std::array<std::uint32_t, 3>>{
                              {0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 1, 2}, {0, 2, 3}}));
}

TEST(Obj, CrlfWAndColoursForwardReferencesAndScale) {
  const Result<TriangleMesh> r =
      parse_obj("f 1 2 3\r\nv 0 0 0 1\r\nv 1 0 0 0.5 0.5 0.5\r\nv +0 1.5e0 -0\r\n", "c.obj", 2.0);
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->vertex_count(), 3u);
  EXPECT_EQ(r->vertices[1], (Vec3{2, 0, 0}));
  EXPECT_EQ(r->vertices[2], (Vec3{0, 3, 0}));
}

TEST(ObjErrors, Empty) {
  expect_error(parse_obj("", "e.obj"), {"e.obj: empty file"});
  expect_error(parse_obj("# nothing\n\n", "c.obj"), {"c.obj: no triangles"});
  expect_error(parse_obj(obj_tet, "v.obj"), {"v.obj: no triangles (4 vertices, no faces)"});
}

TEST(ObjErrors, IndexZero) {
  expect_error(parse_obj(std::string(obj_tet) + "f 1 2 3\nf 0 1 2\n", "z.obj"),
               {"z.obj:6: vertex index 0 in '0' is invalid"});
  expect_error(parse_obj(std::string(obj_tet) + "f 1/0 2 3\n", "t.obj"),
               {"t.obj:5: bad face corner '1/0'"});
}

TEST(ObjErrors, IndexOutOfRange) {
  expect_error(parse_obj(std::string(obj_tet) + "f 1 2 3\nf 1 2 5\n", "r.obj"),
               {"r.obj:6: vertex index 5 out of range: the file has 4 vertices"});
  expect_error(parse_obj(std::string(obj_tet) + "f 1 2 99999999999\n", "h.obj"),
               {"h.obj:5: vertex index 99999999999 out of range"});
  expect_error(parse_obj(std::string(obj_tet) + "f 1 2 99999999999999999999\n", "o.obj"),
               {"o.obj:5: bad face corner '99999999999999999999'"});
}

TEST(ObjErrors, NegativeIndexOutOfRange) {
  expect_error(parse_obj("v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n", "n.obj"),
               {"n.obj:3: relative vertex index -3 out of range: only 2 vertices"});
  expect_error(parse_obj(std::string(obj_tet) + "f 1 2 -9223372036854775808\n", "m.obj"),
               {"m.obj:5: relative vertex index -9223372036854775808 out of range"});
}

TEST(ObjErrors, FaceWithTwoVertices) {
  expect_error(parse_obj(std::string(obj_tet) + "f 1 2\n", "f.obj"),
               {"f.obj:5: a face needs at least 3 vertices, found 2"});
  expect_error(parse_obj(std::string(obj_tet) + "f\n", "f0.obj"), {"f0.obj:5: ", "found 0"});
}

TEST(ObjErrors, BadCorner) {
  for (const char* bad : {"1/", "1//", "1/2/", "1/2/3/4", "/1", "a", "1.5", "+1", "1/x/2"}) {
    expect_error(parse_obj(std::string(obj_tet) + "f 1 2 " + bad + "\n", "b.obj"),
                 {"b.obj:5: bad face corner", bad});
  }
}

TEST(ObjErrors, BadVertices) {
  expect_error(parse_obj("v 1 2\n", "a.obj"), {"a.obj:1: 'v' takes x y z", "found 2 values"});
  expect_error(parse_obj("v 1 2 3 4 5\n", "b.obj"), {"b.obj:1: ", "found 5 values"});
  expect_error(parse_obj("v 1 2 3 4 5 6 7\n", "c.obj"), {"c.obj:1: ", "more than 6"});
  expect_error(parse_obj("\nv 1 2 x\n", "d.obj"),
               {"d.obj:2: expected a number (vertex z), found 'x'"});
  expect_error(parse_obj("v nan 0 0\n", "e.obj"), {"e.obj:1: vertex x nan is not finite"});
  expect_error(parse_obj("v 0 -inf 0\n", "f.obj"), {"f.obj:1: vertex y -inf is not finite"});
  expect_error(parse_obj("v 0 0 1e400\n", "g.obj"), {"g.obj:1: vertex z '1e400' is out of range"});
  expect_error(parse_obj("v 0 0 1e300\n", "h.obj", 1e300),
               {"h.obj:1: vertex z 1e+300 times scale 1e+300 is not finite"});
}

TEST(ObjErrors, UnknownAndFreeFormStatements) {
  expect_error(parse_obj(std::string(obj_tet) + "f 1 2 3\nfoo 1 2\n", "u.obj"),
               {"u.obj:6: unknown OBJ statement 'foo'"});
  expect_error(parse_obj(std::string(obj_tet) + "curv 0 1 1 2\n", "c.obj"),
               {"c.obj:5: free-form geometry ('curv') is not supported"});
  // A binary file read as OBJ: the keyword is shown escaped, not raw.
  expect_error(parse_obj(std::string("\x01\x02\xff", 3), "bin.obj"),
               {"bin.obj:1: unknown OBJ statement '\\x01\\x02\\xFF'"});
}

// --- Scale and load_mesh ------------------------------------------------------------------

TEST(Scale, MustBeFiniteAndPositive) {
  const fs::path dir = scratch();
  ASSERT_TRUE(write_obj(cube(), dir / "c.obj"));
  for (double s : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity(), -0.0}) {
    expect_error(parse_stl(ascii_tri, "a.stl", s), {"a.stl: scale must be a finite number > 0"});
    expect_error(parse_obj(obj_tet, "a.obj", s), {"a.obj: scale must be a finite number > 0"});
    expect_error(load_mesh(dir / "c.obj", s), {(dir / "c.obj").string(), "scale must be"});
  }
  expect_error(parse_obj(obj_tet, "a.obj", -1.0), {"got -1"});
}

TEST(LoadMesh, MissingFileAndUnknownExtension) {
  const fs::path dir = scratch();
  const fs::path missing = dir / "missing.stl";
  expect_error(load_mesh(missing), {missing.string() + ": cannot open", "No such file"});
  write_bytes(dir / "m.ply", "ply\n");
  expect_error(load_mesh(dir / "m.ply"),
               {(dir / "m.ply").string() + ": unknown mesh file extension '.ply'"});
  expect_error(load_mesh(dir / "noext"), {"noext: unknown mesh file extension (none)"});
  fs::create_directories(dir / "folder.obj");
  expect_error(load_mesh(dir / "folder.obj"), {"folder.obj: is a directory"});
}

TEST(LoadMesh, ExtensionIsCaseInsensitiveAndPathStartsMessages) {
  const fs::path dir = scratch();
  ASSERT_TRUE(write_mesh(cube(), dir / "UP.STL"));
  EXPECT_TRUE(load_mesh(dir / "UP.STL"));
  ASSERT_TRUE(write_mesh(cube(), dir / "Mixed.Obj"));
  EXPECT_TRUE(load_mesh(dir / "Mixed.Obj"));
  write_bytes(dir / "empty.stl", "");
  expect_error(load_mesh(dir / "empty.stl"), {(dir / "empty.stl").string() + ": empty file"});
  write_bytes(dir / "bad.obj", std::string(obj_tet) + "f 1 2 7\n");
  expect_error(load_mesh(dir / "bad.obj"), {(dir / "bad.obj").string() + ":5: vertex index 7"});
}

TEST(LoadMesh, RefusesFilesOver2GiB) {
  // A sparse file: the size is checked before any byte is read, so this is fast and uses no
  // disk space on file systems with holes.
  const fs::path dir = scratch();
  const fs::path big = dir / "big.stl";
  write_bytes(big, "solid");
  std::error_code ec;
  fs::resize_file(big, (std::uintmax_t{1} << 31) + 1, ec);
  if (ec) GTEST_SKIP() << "cannot make a sparse 2 GiB file here: " << ec.message();
  expect_error(load_mesh(big), {big.string(), "2147483649 bytes", "larger than 2 GiB"});
  fs::remove(big);
}

}  // namespace
}  // namespace tridem
