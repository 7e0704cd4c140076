// VtkSeriesWriter, write_vtp_mesh and TraceWriter: the files are parsed back here (XML header,
// the appended binary blocks decoded by hand); tests/output/read_vtk.py reads them with VTK.
//
// `vtk_writer_test --write-series DIR` writes the known series that read_vtk.py checks, and
// `vtk_writer_test --write-many DIR N` writes N snapshots as fast as it can, for read_vtk.py to
// kill it midway. Anything else runs the tests.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "tridem/output/trace_writer.hpp"
#include "tridem/output/vtk_writer.hpp"

namespace fs = std::filesystem;
using namespace tridem;

namespace {

// --- The known scene (read_vtk.py builds the same numbers) -----------------------------------
// Snapshot k: a tetrahedron (body 1) and a unit cube (body 2) falling, three spheres (bodies
// 10..12), a box floor obstacle (body 0) that moves down 1 cm at k = 2.
constexpr double times[] = {0.0, 0.5e-3, 1.25e-3, 2.0e-3};
constexpr std::uint64_t steps[] = {0, 50, 125, 200};

FrameMesh box_mesh(std::uint32_t body, bool obstacle, const Vec3& lo, const Vec3& hi) {
  FrameMesh m{};
  m.body = body;
  m.obstacle = obstacle;
  for (int k = 0; k < 8; ++k)
    m.vertices.push_back({k & 1 ? hi.x : lo.x, k & 2 ? hi.y : lo.y, k & 4 ? hi.z : lo.z});
  // Outward, counter-clockwise seen from outside.
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  m.centre = 0.5 * (lo + hi);
  m.velocity = {0, 0, 0};
  m.angular_velocity = {0, 0, 0};
  return m;
}

Frame scene(int k) {
  Frame f;
  f.time = times[k];
  f.step = steps[k];
  const double z = 0.1 * k;
  FrameMesh tet{};
  tet.body = 1;
  tet.obstacle = false;
  tet.vertices = {{0, 0, 2 + z}, {1, 0, 2 + z}, {0, 1, 2 + z}, {0, 0, 3 + z}};
  tet.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  tet.velocity = {0, 0, -1};
  tet.angular_velocity = {0, 0, 0};
  tet.centre = {0.25, 0.25, 2.25 + z};
  f.meshes.push_back(tet);
  FrameMesh cube = box_mesh(2, false, {2, 0, 2 + z}, {3, 1, 3 + z});
  cube.velocity = {1, 0, 0};
  cube.angular_velocity = {0, 0, 2};
  f.meshes.push_back(cube);
  const double drop = k >= 2 ? 0.01 : 0.0;
  f.meshes.push_back(box_mesh(0, true, {-1, -1, -0.2 - drop}, {4, 2, 0 - drop}));
  for (int i = 0; i < 3; ++i) {
    f.spheres.push_back({static_cast<std::uint32_t>(10 + i),
                         {static_cast<double>(i), -1, 0.5 + k},
                         0.1 * (i + 1),
                         {static_cast<double>(i), 0, static_cast<double>(-k)},
                         {0, static_cast<double>(i), 0}});
  }
  return f;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// --- A small reader for what the writer writes ------------------------------------------------
// The value of attribute `name` in the first element that starts with `element` and has
// Name="array" (when given).
std::string attr(const std::string& xml, const std::string& element, const std::string& name,
                 std::size_t from = 0) {
  const std::size_t at = xml.find("<" + element, from);
  if (at == std::string::npos) return "";
  const std::size_t end = xml.find('>', at);
  const std::string tag = xml.substr(at, end - at);
  const std::size_t k = tag.find(" " + name + "=\"");
  if (k == std::string::npos) return "";
  const std::size_t v = k + name.size() + 3;
  return tag.substr(v, tag.find('"', v) - v);
}

// Decodes an appended-raw DataArray named `name` (UInt64 byte count, then the values).
template <class T>
std::vector<T> appended_array(const std::string& file, const std::string& name) {
  const std::size_t at = file.find("Name=\"" + name + "\"");
  if (at == std::string::npos) return {};
  const std::size_t start = file.rfind("<DataArray", at);
  const std::string off = attr(file, "DataArray", "offset", start);
  const std::size_t data = file.find("<AppendedData encoding=\"raw\">");
  const std::size_t underscore = file.find('_', data);
  if (off.empty() || data == std::string::npos) return {};
  const std::size_t block = underscore + 1 + std::stoull(off);
  std::uint64_t bytes = 0;
  std::memcpy(&bytes, file.data() + block, sizeof bytes);
  std::vector<T> out(bytes / sizeof(T));
  std::memcpy(out.data(), file.data() + block + sizeof bytes, bytes);
  return out;
}

struct PvdEntry {
  double timestep;
  std::string part, file;
};

std::vector<PvdEntry> pvd_entries(const fs::path& p) {
  const std::string text = read_file(p);
  std::vector<PvdEntry> out;
  for (std::size_t at = text.find("<DataSet"); at != std::string::npos;
       at = text.find("<DataSet", at + 1))
    out.push_back({std::stod(attr(text, "DataSet", "timestep", at)),
                   attr(text, "DataSet", "part", at), attr(text, "DataSet", "file", at)});
  return out;
}

class OutputDir : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("tridem_vtk_test_" + std::to_string(::getpid())) /
           info->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_.parent_path()); }
  fs::path dir_;
};

// --- VtkSeriesWriter ---------------------------------------------------------------------------

TEST_F(OutputDir, SnapshotFilesHoldTheFrame) {
  VtkSeriesWriter w(dir_, "run");
  ASSERT_TRUE(w.write(scene(0)));
  const std::string particles = read_file(dir_ / "run_particles_000000.vtp");
  EXPECT_EQ(attr(particles, "Piece", "NumberOfPoints"), "12");  // 4 + 8
  EXPECT_EQ(attr(particles, "Piece", "NumberOfPolys"), "16");   // 4 + 12
  const auto body = appended_array<std::int32_t>(particles, "body_id");
  ASSERT_EQ(body.size(), 16u);
  EXPECT_EQ(body[0], 1);
  EXPECT_EQ(body[15], 2);
  // Rigid-body velocity of cube vertex 0 at (2, 0, 2): v + w x (p - c) = (1, 0, 0) +
  // (0, 0, 2) x (-0.5, -0.5, -0.5) = (2, -1, 0).
  const auto vel = appended_array<double>(particles, "velocity");
  ASSERT_EQ(vel.size(), 36u);
  EXPECT_EQ(vel[3 * 4 + 0], 2.0);
  EXPECT_EQ(vel[3 * 4 + 1], -1.0);
  EXPECT_EQ(vel[3 * 4 + 2], 0.0);
  const auto connectivity = appended_array<std::int64_t>(particles, "connectivity");
  ASSERT_EQ(connectivity.size(), 48u);
  EXPECT_EQ(connectivity[12], 4);  // the cube's first triangle starts after the tetrahedron
  EXPECT_EQ(appended_array<double>(particles, "TimeValue"), std::vector<double>{0.0});

  const std::string spheres = read_file(dir_ / "run_spheres_000000.vtp");
  EXPECT_EQ(attr(spheres, "Piece", "NumberOfPoints"), "3");
  EXPECT_EQ(attr(spheres, "Piece", "NumberOfVerts"), "3");
  EXPECT_EQ(appended_array<double>(spheres, "radius"), (std::vector<double>{0.1, 0.2, 0.1 * 3}));
  EXPECT_EQ(appended_array<double>(spheres, "diameter"),
            (std::vector<double>{0.2, 0.4, 2 * (0.1 * 3)}));
  EXPECT_EQ(appended_array<std::int32_t>(spheres, "body_id"),
            (std::vector<std::int32_t>{10, 11, 12}));
  EXPECT_EQ(appended_array<double>(spheres, "angular_velocity").size(), 9u);
  EXPECT_EQ(appended_array<double>(spheres, "Points")[3], 1.0);  // sphere 1 at x = 1

  const std::string obstacles = read_file(dir_ / "run_obstacles_000000.vtp");
  EXPECT_EQ(attr(obstacles, "Piece", "NumberOfPoints"), "8");
  EXPECT_EQ(attr(obstacles, "Piece", "NumberOfPolys"), "12");
  EXPECT_EQ(appended_array<std::int32_t>(obstacles, "body_id"), std::vector<std::int32_t>(12, 0));
  EXPECT_NE(particles.find("</VTKFile>"), std::string::npos);
}

TEST_F(OutputDir, PvdListsEverySnapshotAndReusesStillObstacles) {
  VtkSeriesWriter w(dir_, "run");
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE(w.write(scene(k)));
    // After every snapshot the collection lists exactly the snapshots written so far.
    const auto e = pvd_entries(dir_ / "run.pvd");
    ASSERT_EQ(e.size(), 3u * (k + 1));
    for (const auto& entry : e) EXPECT_TRUE(fs::exists(dir_ / entry.file)) << entry.file;
  }
  EXPECT_EQ(w.snapshot_count(), 3u);
  const auto e = pvd_entries(w.pvd_path());
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(e[3 * k].timestep, times[k]);
    EXPECT_EQ(e[3 * k].part, "0");
    EXPECT_EQ(e[3 * k + 1].part, "1");
    EXPECT_EQ(e[3 * k + 2].part, "2");
    EXPECT_EQ(e[3 * k + 1].file, "run_spheres_00000" + std::to_string(k) + ".vtp");
  }
  // The floor stood still from snapshot 0 to 1 and moved at 2.
  EXPECT_EQ(e[2].file, "run_obstacles_000000.vtp");
  EXPECT_EQ(e[5].file, "run_obstacles_000000.vtp");
  EXPECT_EQ(e[8].file, "run_obstacles_000002.vtp");
  EXPECT_FALSE(fs::exists(dir_ / "run_obstacles_000001.vtp"));
  // The per-kind collections.
  const auto spheres = pvd_entries(dir_ / "run_spheres.pvd");
  ASSERT_EQ(spheres.size(), 3u);
  EXPECT_EQ(spheres[2].file, "run_spheres_000002.vtp");
  EXPECT_EQ(spheres[2].timestep, times[2]);
  EXPECT_EQ(pvd_entries(dir_ / "run_obstacles.pvd")[1].file, "run_obstacles_000000.vtp");
}

TEST_F(OutputDir, EmptyFrameGivesValidFiles) {
  VtkSeriesWriter w(dir_, "empty");
  ASSERT_TRUE(w.write(Frame{}));
  for (const char* kind : {"particles", "spheres", "obstacles"}) {
    const std::string f = read_file(dir_ / ("empty_" + std::string(kind) + "_000000.vtp"));
    EXPECT_EQ(attr(f, "Piece", "NumberOfPoints"), "0") << kind;
    EXPECT_NE(f.find("</VTKFile>"), std::string::npos) << kind;
  }
  EXPECT_EQ(pvd_entries(dir_ / "empty.pvd").size(), 3u);
}

TEST_F(OutputDir, AsciiEncodingRoundTrips) {
  VtkSeriesWriter w(dir_, "txt", VtkEncoding::ascii);
  Frame f = scene(1);
  f.spheres[0].radius = std::nextafter(0.1, 1.0);  // needs all 17 digits
  ASSERT_TRUE(w.write(f));
  const std::string s = read_file(dir_ / "txt_spheres_000000.vtp");
  EXPECT_EQ(s.find("AppendedData"), std::string::npos);
  const std::size_t at = s.find("Name=\"radius\"");
  ASSERT_NE(at, std::string::npos);
  std::istringstream in(s.substr(s.find('>', at) + 1));
  double r0 = 0, r1 = 0;
  in >> r0 >> r1;
  EXPECT_EQ(r0, std::nextafter(0.1, 1.0));
  EXPECT_EQ(r1, 0.2);
}

TEST_F(OutputDir, BadInputIsAnErrorAndWritesNothing) {
  VtkSeriesWriter w(dir_, "run");
  ASSERT_TRUE(w.write(scene(1)));
  auto same_time = w.write(scene(1));
  ASSERT_FALSE(same_time);
  EXPECT_NE(same_time.error().message.find("not after"), std::string::npos)
      << same_time.error().message;
  auto earlier = w.write(scene(0));
  EXPECT_FALSE(earlier);
  Frame nan = scene(2);
  nan.time = NAN;
  EXPECT_FALSE(w.write(nan));

  Frame bad = scene(2);
  bad.meshes[1].triangles[3][1] = 8;  // the cube has 8 vertices
  auto r = w.write(bad);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("body 2"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("vertex index 8"), std::string::npos) << r.error().message;
  EXPECT_FALSE(fs::exists(dir_ / "run_particles_000001.vtp"));
  Frame big = scene(2);
  big.spheres[1].body = 0x80000000u;
  EXPECT_FALSE(w.write(big));
  EXPECT_EQ(w.snapshot_count(), 1u);
  EXPECT_EQ(pvd_entries(w.pvd_path()).size(), 3u);
  // After the errors the series goes on.
  EXPECT_TRUE(w.write(scene(2)));
  EXPECT_EQ(pvd_entries(w.pvd_path()).size(), 6u);

  VtkSeriesWriter no_name(dir_, "a/b");
  EXPECT_FALSE(no_name.write(scene(0)));
}

TEST_F(OutputDir, UnwritableFolderNamesThePath) {
  std::ofstream(dir_ / "plain_file") << "x";
  const fs::path bad = dir_ / "plain_file" / "sub";  // a folder inside a file: never writable
  VtkSeriesWriter w(bad, "run");
  auto r = w.write(scene(0));
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(bad.string()), std::string::npos) << r.error().message;
  auto m = write_vtp_mesh(dir_ / "plain_file" / "m.vtp", scene(0).meshes[0].vertices,
                          scene(0).meshes[0].triangles);
  ASSERT_FALSE(m);
  EXPECT_NE(m.error().message.find("m.vtp"), std::string::npos) << m.error().message;
}

TEST_F(OutputDir, ResumeDropsTheSnapshotsAfterTheCheckpoint) {
  {
    VtkSeriesWriter w(dir_, "run");
    for (int k = 0; k < 4; ++k) ASSERT_TRUE(w.write(scene(k)));
  }
  VtkSeriesWriter w(dir_, "run");
  ASSERT_TRUE(w.resume_after(times[1]));
  EXPECT_EQ(w.snapshot_count(), 2u);
  EXPECT_EQ(pvd_entries(w.pvd_path()).size(), 6u);
  EXPECT_FALSE(fs::exists(dir_ / "run_particles_000002.vtp"));
  EXPECT_FALSE(fs::exists(dir_ / "run_spheres_000003.vtp"));
  EXPECT_FALSE(fs::exists(dir_ / "run_obstacles_000002.vtp"));
  EXPECT_TRUE(fs::exists(dir_ / "run_obstacles_000000.vtp"));  // still named by snapshot 1
  Frame next = scene(3);
  ASSERT_TRUE(w.write(next));
  const auto e = pvd_entries(w.pvd_path());
  ASSERT_EQ(e.size(), 9u);
  EXPECT_EQ(e[6].timestep, times[3]);
  EXPECT_EQ(e[6].file, "run_particles_000002.vtp");
  EXPECT_EQ(e[8].file, "run_obstacles_000002.vtp");  // written anew after a resume
  EXPECT_EQ(pvd_entries(dir_ / "run_spheres.pvd").size(), 3u);

  // No collection yet: an empty series. A foreign .pvd: an error, and nothing is touched.
  VtkSeriesWriter fresh(dir_, "other");
  ASSERT_TRUE(fresh.resume_after(1.0));
  EXPECT_EQ(fresh.snapshot_count(), 0u);
  std::ofstream(dir_ / "foreign.pvd") << "<VTKFile type=\"Collection\">\n<Collection>\n"
                                         "<DataSet timestep=\"0\" file=\"x.vtu\"/>\n"
                                         "</Collection>\n</VTKFile>\n";
  VtkSeriesWriter foreign(dir_, "foreign");
  auto r = foreign.resume_after(1.0);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("foreign.pvd:3"), std::string::npos) << r.error().message;
}

TEST_F(OutputDir, WriteVtpMesh) {
  const Frame f = scene(0);
  ASSERT_TRUE(write_vtp_mesh(dir_ / "cube.vtp", f.meshes[1].vertices, f.meshes[1].triangles));
  const std::string s = read_file(dir_ / "cube.vtp");
  EXPECT_EQ(attr(s, "Piece", "NumberOfPoints"), "8");
  EXPECT_EQ(attr(s, "Piece", "NumberOfPolys"), "12");
  EXPECT_EQ(appended_array<std::int64_t>(s, "offsets").back(), 36);
  auto bad_tris = f.meshes[1].triangles;
  bad_tris[0][0] = 99;
  auto r = write_vtp_mesh(dir_ / "bad.vtp", f.meshes[1].vertices, bad_tris);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("bad.vtp"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "bad.vtp"));
}

// --- TraceWriter -------------------------------------------------------------------------------

std::vector<TraceRow> rows(double shift) {
  return {{3, {0.1, 0.2, 0.3 + shift}, {1, 2, 3}, {4, 5, 6}, {1, 0, 0, 0}},
          {7, {-1, 0, 1e-300}, {0, 0, -9.81}, {0, 0, 0}, {0.5, 0.5, 0.5, 0.5}}};
}

std::vector<std::string> lines(const fs::path& p) {
  std::vector<std::string> out;
  std::istringstream in(read_file(p));
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

TEST_F(OutputDir, TraceHeaderAndRows) {
  TraceWriter t(dir_ / "trace.csv");
  ASSERT_TRUE(t.write(0.1, rows(0)));
  // Flushed when write() returns: another reader sees the rows now.
  auto l = lines(dir_ / "trace.csv");
  ASSERT_EQ(l.size(), 3u);
  EXPECT_EQ(l[0], "time,body,x,y,z,vx,vy,vz,wx,wy,wz,qw,qx,qy,qz");
  EXPECT_EQ(l[1],
            "0.10000000000000001,3,0.10000000000000001,0.20000000000000001,0.29999999999999999,"
            "1,2,3,4,5,6,1,0,0,0");
  EXPECT_EQ(l[2],
            "0.10000000000000001,7,-1,0,1e-300,0,0,-9.8100000000000005,0,"
            "0,0,0.5,0.5,0.5,0.5");
  ASSERT_TRUE(t.write(0.2, rows(1)));
  l = lines(dir_ / "trace.csv");
  ASSERT_EQ(l.size(), 5u);
  EXPECT_EQ(l[3].substr(0, 22), "0.20000000000000001,3,");
  // Every row has the 15 fields of the header.
  for (const auto& line : l) EXPECT_EQ(std::count(line.begin(), line.end(), ','), 14) << line;
  // A new writer on the same path starts afresh.
  TraceWriter again(dir_ / "trace.csv");
  ASSERT_TRUE(again.write(5.0, {}));
  EXPECT_EQ(lines(dir_ / "trace.csv").size(), 1u);
}

TEST_F(OutputDir, TraceTruncateAfterDropsLaterRowsAndAPartialLine) {
  const fs::path p = dir_ / "trace.csv";
  {
    TraceWriter t(p);
    for (int k = 0; k < 3; ++k) ASSERT_TRUE(t.write(k, rows(k)));
  }
  std::ofstream(p, std::ios::app) << "3,3,0.1,0.2";  // a run killed mid-line
  TraceWriter t(p);
  ASSERT_TRUE(t.truncate_after(1.0));
  ASSERT_TRUE(t.write(1.5, rows(0)));
  const auto l = lines(p);
  ASSERT_EQ(l.size(), 7u);  // header, 2 x t=0, 2 x t=1, 2 x t=1.5
  EXPECT_EQ(l[3].substr(0, 2), "1,");
  EXPECT_EQ(l[5].substr(0, 4), "1.5,");
  EXPECT_EQ(l[6].substr(0, 6), "1.5,7,");
  // Missing file: started afresh with the header.
  TraceWriter fresh(dir_ / "new.csv");
  ASSERT_TRUE(fresh.truncate_after(1.0));
  EXPECT_EQ(lines(dir_ / "new.csv"), std::vector<std::string>{TraceWriter::header});
  // Someone else's file is left alone.
  std::ofstream(dir_ / "other.csv") << "a,b,c\n1,2,3\n";
  TraceWriter other(dir_ / "other.csv");
  auto r = other.truncate_after(0.0);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("other.csv"), std::string::npos);
  EXPECT_EQ(read_file(dir_ / "other.csv"), "a,b,c\n1,2,3\n");
}

TEST_F(OutputDir, TraceUnwritablePathNamesIt) {
  std::ofstream(dir_ / "plain_file") << "x";
  TraceWriter t(dir_ / "plain_file" / "trace.csv");
  auto r = t.write(0.0, rows(0));
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("plain_file/trace.csv"), std::string::npos);
}

// --- Modes for read_vtk.py ---------------------------------------------------------------------

int fail(const Result<void>& r) {
  std::fprintf(stderr, "vtk_writer_test: %s\n", r.error().message.c_str());
  return 1;
}

int write_series(const fs::path& dir) {
  fs::remove_all(dir);
  // "run" (binary) and "ascii": snapshots 0..2 of the scene.
  for (auto [name, enc] : {std::pair{"run", VtkEncoding::binary}, {"ascii", VtkEncoding::ascii}}) {
    VtkSeriesWriter w(dir, name, enc);
    for (int k = 0; k < 3; ++k)
      if (auto r = w.write(scene(k)); !r) return fail(r);
  }
  // "empty": two snapshots of nothing.
  VtkSeriesWriter empty(dir, "empty");
  for (int k = 0; k < 2; ++k) {
    Frame f;
    f.time = times[k];
    if (auto r = empty.write(f); !r) return fail(r);
  }
  // "resumed": 4 snapshots, resumed after snapshot 1, then one more at time 3 ms.
  {
    VtkSeriesWriter w(dir, "resumed");
    for (int k = 0; k < 4; ++k)
      if (auto r = w.write(scene(k)); !r) return fail(r);
  }
  VtkSeriesWriter resumed(dir, "resumed");
  if (auto r = resumed.resume_after(times[1]); !r) return fail(r);
  Frame late = scene(3);
  late.time = 3e-3;
  if (auto r = resumed.write(late); !r) return fail(r);
  // A crash in the middle of snapshot 3 of "run": its particle file was renamed into place, its
  // spheres file and the new collection were still temporary files.
  std::ofstream(dir / "run_particles_000003.vtp") << read_file(dir / "run_particles_000002.vtp");
  std::ofstream(dir / ".run_spheres_000003.vtp.tmp-99999-7") << "<?xml version=\"1.0\"?>\n<VTK";
  std::ofstream(dir / ".run.pvd.tmp-99999-8") << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Co";
  // A trace: two calls of two rows.
  TraceWriter trace(dir / "trace.csv");
  for (int k = 0; k < 2; ++k)
    if (auto r = trace.write(times[k], rows(k)); !r) return fail(r);
  if (auto r = write_vtp_mesh(dir / "cube.vtp", scene(0).meshes[1].vertices,
                              scene(0).meshes[1].triangles);
      !r)
    return fail(r);
  return 0;
}

// Snapshots of a frame big enough that writing takes a while, until killed or N are written.
int write_many(const fs::path& dir, int n) {
  fs::create_directories(dir);
  Frame f = scene(0);
  for (int i = 0; i < 2000; ++i)
    f.spheres.push_back({static_cast<std::uint32_t>(100 + i), {i * 0.01, 0, 0}, 0.005, {}, {}});
  VtkSeriesWriter w(dir, "many");
  for (int k = 0; k < n; ++k) {
    f.time = 1e-3 * k;
    f.step = static_cast<std::uint64_t>(k);
    if (auto r = w.write(f); !r) return fail(r);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::strcmp(argv[1], "--write-series") == 0) return write_series(argv[2]);
  if (argc == 4 && std::strcmp(argv[1], "--write-many") == 0)
    return write_many(argv[2], std::atoi(argv[3]));
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
