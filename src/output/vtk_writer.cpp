// VTK XML PolyData snapshots, their .pvd collections, and CSV traces (trace_writer.hpp). The
// formats are described in the headers; this file only explains how they are produced.
#include "tridem/output/vtk_writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <bit>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <set>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <utility>

#include "../io/atomic_file.hpp"
#include "tridem/output/trace_writer.hpp"

namespace tridem {

namespace {

using io_detail::write_file_atomic;

// Numbers go through std::to_chars: exact (shortest round trip) and free of the C locale, which
// could otherwise turn a decimal point into a comma in every file.
void put(std::string& out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

// printf's "%.17g", without the locale.
void put_g17(std::string& out, double v) {
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 17);
  out.append(buf, r.ptr);
}

template <class Int>
void put_int(std::string& out, Int v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

std::string reason(int err) { return std::generic_category().message(err); }

// File names go into XML attributes; a base name may hold any character but '/'.
std::string xml_escape(std::string_view s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string xml_unescape(std::string_view s) {
  static constexpr std::pair<std::string_view, char> entities[] = {
      {"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}};
  std::string out;
  for (std::size_t i = 0; i < s.size();) {
    bool replaced = false;
    if (s[i] == '&') {
      for (const auto& [entity, c] : entities) {
        if (s.substr(i, entity.size()) == entity) {
          out += c, i += entity.size(), replaced = true;
          break;
        }
      }
    }
    if (!replaced) out += s[i++];
  }
  return out;
}

template <class T>
constexpr const char* vtk_type_name();
template <>
constexpr const char* vtk_type_name<double>() {
  return "Float64";
}
template <>
constexpr const char* vtk_type_name<std::int32_t>() {
  return "Int32";
}
template <>
constexpr const char* vtk_type_name<std::int64_t>() {
  return "Int64";
}

// Builds one .vtp file: the XML header as text and, for the binary encoding, the appended block
// that the header's `offset` attributes point into.
class VtpBuilder {
 public:
  explicit VtpBuilder(VtkEncoding encoding) : encoding_(encoding) {
    xml_ = "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"";
    // The raw bytes are this machine's; the reader swaps them if its own order differs.
    xml_ += std::endian::native == std::endian::little ? "LittleEndian" : "BigEndian";
    xml_ += "\" header_type=\"UInt64\">\n  <PolyData>\n";
  }

  void line(std::string_view text) { xml_ += text, xml_ += '\n'; }
  std::string& text() { return xml_; }

  // A DataArray of `values.size() / components` tuples. `field` arrays (FieldData) must state
  // their tuple count; piece arrays take it from the piece.
  template <class T>
  void array(std::string_view name, int components, const std::vector<T>& values, int indent,
             bool field = false) {
    xml_.append(static_cast<std::size_t>(indent), ' ');
    xml_ += "<DataArray type=\"";
    xml_ += vtk_type_name<T>();
    xml_ += "\" Name=\"";
    xml_ += name;
    xml_ += "\" NumberOfComponents=\"";
    put_int(xml_, components);
    xml_ += '"';
    if (field) {
      xml_ += " NumberOfTuples=\"";
      put_int(xml_, values.size() / static_cast<std::size_t>(components));
      xml_ += '"';
    }
    if (encoding_ == VtkEncoding::binary) {
      xml_ += " format=\"appended\" offset=\"";
      put_int(xml_, appended_.size());
      xml_ += "\"/>\n";
      const std::uint64_t bytes = values.size() * sizeof(T);
      appended_.append(reinterpret_cast<const char*>(&bytes), sizeof bytes);
      appended_.append(reinterpret_cast<const char*>(values.data()), bytes);
      return;
    }
    xml_ += " format=\"ascii\">\n";
    const auto per_line = static_cast<std::size_t>(components);
    for (std::size_t i = 0; i < values.size(); ++i) {
      if (i % per_line == 0) {
        if (i > 0) xml_ += '\n';
        xml_.append(static_cast<std::size_t>(indent + 2), ' ');
      } else {
        xml_ += ' ';
      }
      if constexpr (std::is_floating_point_v<T>) {
        put(xml_, values[i]);
      } else {
        put_int(xml_, values[i]);
      }
    }
    if (!values.empty()) xml_ += '\n';
    xml_.append(static_cast<std::size_t>(indent), ' ');
    xml_ += "</DataArray>\n";
  }

  std::string finish() && {
    xml_ += "  </PolyData>\n";
    if (encoding_ == VtkEncoding::binary) {
      // The underscore marks the start of the data; offsets count from the byte after it.
      xml_ += "  <AppendedData encoding=\"raw\">\n   _";
      xml_ += appended_;
      xml_ += "\n  </AppendedData>\n";
    }
    xml_ += "</VTKFile>\n";
    return std::move(xml_);
  }

 private:
  VtkEncoding encoding_;
  std::string xml_;
  std::string appended_;
};

void open_piece(VtpBuilder& b, std::size_t points, std::size_t verts, std::size_t polys) {
  std::string& x = b.text();
  x += "    <Piece NumberOfPoints=\"";
  put_int(x, points);
  x += "\" NumberOfVerts=\"";
  put_int(x, verts);
  x += "\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"";
  put_int(x, polys);
  x += "\">\n";
}

void time_fields(VtpBuilder& b, const Frame& frame) {
  b.line("    <FieldData>");
  b.array("TimeValue", 1, std::vector<double>{frame.time}, 6, true);
  b.array("step", 1, std::vector<std::int64_t>{static_cast<std::int64_t>(frame.step)}, 6, true);
  b.line("    </FieldData>");
}

std::vector<double> flatten(const std::vector<Vec3>& v) {
  std::vector<double> out;
  out.reserve(3 * v.size());
  for (const Vec3& p : v) out.insert(out.end(), {p.x, p.y, p.z});
  return out;
}

// Triangles (and their vertices) of one set of meshes, merged into one data set.
struct MeshSet {
  std::vector<Vec3> points;
  std::vector<Vec3> velocity;  // per point
  std::vector<std::int64_t> connectivity, offsets;
  std::vector<std::int32_t> body;  // per triangle
};

Result<std::int32_t> body_id(std::uint32_t body) {
  if (body > static_cast<std::uint32_t>(std::numeric_limits<std::int32_t>::max()))
    return Error{"body id " + std::to_string(body) + " does not fit body_id (Int32)"};
  return static_cast<std::int32_t>(body);
}

Result<void> add_mesh(MeshSet& set, std::span<const Vec3> vertices,
                      std::span<const std::array<std::uint32_t, 3>> triangles, std::int32_t body,
                      const Vec3& velocity, const Vec3& angular_velocity, const Vec3& centre) {
  const auto base = static_cast<std::int64_t>(set.points.size());
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    for (const std::uint32_t i : triangles[t]) {
      if (i >= vertices.size())
        return Error{"triangle " + std::to_string(t) + " has vertex index " + std::to_string(i) +
                     " but the mesh has " + std::to_string(vertices.size()) + " vertices"};
      set.connectivity.push_back(base + i);
    }
    set.offsets.push_back(static_cast<std::int64_t>(set.connectivity.size()));
    set.body.push_back(body);
  }
  for (const Vec3& p : vertices) {
    set.points.push_back(p);
    set.velocity.push_back(velocity + cross(angular_velocity, p - centre));
  }
  return {};
}

std::string mesh_vtp(const MeshSet& set, VtkEncoding encoding, const Frame* frame, bool with_data) {
  VtpBuilder b(encoding);
  if (frame) time_fields(b, *frame);
  open_piece(b, set.points.size(), 0, set.body.size());
  if (with_data) {
    b.line("      <PointData>");
    b.array("velocity", 3, flatten(set.velocity), 8);
    b.line("      </PointData>");
    b.line("      <CellData>");
    b.array("body_id", 1, set.body, 8);
    b.line("      </CellData>");
  }
  b.line("      <Points>");
  b.array("Points", 3, flatten(set.points), 8);
  b.line("      </Points>");
  b.line("      <Polys>");
  b.array("connectivity", 1, set.connectivity, 8);
  b.array("offsets", 1, set.offsets, 8);
  b.line("      </Polys>");
  b.line("    </Piece>");
  return std::move(b).finish();
}

Result<std::string> spheres_vtp(const Frame& frame, VtkEncoding encoding) {
  const std::size_t n = frame.spheres.size();
  std::vector<Vec3> centre, velocity, angular_velocity;
  std::vector<double> radius, diameter;
  std::vector<std::int32_t> body;
  std::vector<std::int64_t> connectivity, offsets;
  for (std::size_t i = 0; i < n; ++i) {
    const FrameSphere& s = frame.spheres[i];
    auto id = body_id(s.body);
    if (!id) return Error{"sphere " + std::to_string(i) + ": " + id.error().message};
    centre.push_back(s.centre);
    velocity.push_back(s.velocity);
    angular_velocity.push_back(s.angular_velocity);
    radius.push_back(s.radius);
    diameter.push_back(2.0 * s.radius);
    body.push_back(*id);
    // One vertex cell per point, so that ParaView draws the points before any Glyph filter.
    connectivity.push_back(static_cast<std::int64_t>(i));
    offsets.push_back(static_cast<std::int64_t>(i + 1));
  }
  VtpBuilder b(encoding);
  time_fields(b, frame);
  open_piece(b, n, n, 0);
  b.line("      <PointData>");
  b.array("radius", 1, radius, 8);
  b.array("diameter", 1, diameter, 8);
  b.array("velocity", 3, flatten(velocity), 8);
  b.array("angular_velocity", 3, flatten(angular_velocity), 8);
  b.array("body_id", 1, body, 8);
  b.line("      </PointData>");
  b.line("      <Points>");
  b.array("Points", 3, flatten(centre), 8);
  b.line("      </Points>");
  b.line("      <Verts>");
  b.array("connectivity", 1, connectivity, 8);
  b.array("offsets", 1, offsets, 8);
  b.line("      </Verts>");
  b.line("    </Piece>");
  return std::move(b).finish();
}

Result<std::string> meshes_vtp(const Frame& frame, bool obstacles, VtkEncoding encoding) {
  MeshSet set;
  for (std::size_t m = 0; m < frame.meshes.size(); ++m) {
    const FrameMesh& mesh = frame.meshes[m];
    if (mesh.obstacle != obstacles) continue;
    const std::string what =
        "mesh " + std::to_string(m) + " (body " + std::to_string(mesh.body) + ")";
    auto id = body_id(mesh.body);
    if (!id) return Error{what + ": " + id.error().message};
    auto added = add_mesh(set, mesh.vertices, mesh.triangles, *id, mesh.velocity,
                          mesh.angular_velocity, mesh.centre);
    if (!added) return Error{what + ": " + added.error().message};
  }
  // Obstacles carry no time: one file may stand for many snapshots.
  return mesh_vtp(set, encoding, obstacles ? nullptr : &frame, true);
}

std::string snapshot_name(const std::string& base, const char* kind, std::size_t n) {
  char digits[24];
  std::snprintf(digits, sizeof digits, "%06zu", n);
  return base + "_" + kind + "_" + digits + ".vtp";
}

constexpr const char* part_names[3] = {"particles", "spheres", "obstacles"};

// The value of attribute `name` in one XML element line, or nothing.
bool attribute(std::string_view line, std::string_view name, std::string& value) {
  const std::string key = " " + std::string(name) + "=\"";
  const std::size_t start = line.find(key);
  if (start == std::string_view::npos) return false;
  const std::size_t from = start + key.size();
  const std::size_t end = line.find('"', from);
  if (end == std::string_view::npos) return false;
  value = xml_unescape(line.substr(from, end - from));
  return true;
}

bool parse_double(std::string_view s, double& v) {
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

}  // namespace

// --- VtkSeriesWriter ------------------------------------------------------------------------

VtkSeriesWriter::VtkSeriesWriter(std::filesystem::path dir, std::string basename,
                                 VtkEncoding encoding)
    : dir_(std::move(dir)), basename_(std::move(basename)), encoding_(encoding) {}

Result<void> VtkSeriesWriter::check_basename() const {
  if (basename_.empty() || basename_.find('/') != std::string::npos)
    return Error{(dir_ / basename_).string() +
                 ": VTK series base name must be non-empty and hold no '/'"};
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec) return Error{dir_.string() + ": cannot create the output folder: " + ec.message()};
  return {};
}

Result<void> VtkSeriesWriter::write(const Frame& frame) {
  if (auto ok = check_basename(); !ok) return ok;
  const std::string where = pvd_path().string() + ": snapshot " +
                            std::to_string(snapshots_.size()) + " (step " +
                            std::to_string(frame.step) + ")";
  if (!std::isfinite(frame.time)) return Error{where + ": time is not finite"};
  if (!snapshots_.empty() && !(frame.time > snapshots_.back().time)) {
    std::string msg = where + ": time ";
    put(msg, frame.time);
    msg += " s is not after the previous snapshot's ";
    put(msg, snapshots_.back().time);
    return Error{msg + " s"};
  }

  // Everything is built before anything is written, so that bad input leaves no file behind.
  auto particles = meshes_vtp(frame, false, encoding_);
  if (!particles) return Error{where + ": " + particles.error().message};
  auto spheres = spheres_vtp(frame, encoding_);
  if (!spheres) return Error{where + ": " + spheres.error().message};
  auto obstacles = meshes_vtp(frame, true, encoding_);
  if (!obstacles) return Error{where + ": " + obstacles.error().message};

  const std::size_t n = snapshots_.size();
  Snapshot snap{frame.time, snapshot_name(basename_, "particles", n),
                snapshot_name(basename_, "spheres", n), last_obstacles_file_};
  if (auto ok = write_file_atomic(dir_ / snap.particles, *particles); !ok) return ok;
  if (auto ok = write_file_atomic(dir_ / snap.spheres, *spheres); !ok) return ok;
  const bool new_obstacles = last_obstacles_file_.empty() || *obstacles != last_obstacles_xml_;
  if (new_obstacles) {
    snap.obstacles = snapshot_name(basename_, "obstacles", n);
    if (auto ok = write_file_atomic(dir_ / snap.obstacles, *obstacles); !ok) return ok;
  }

  snapshots_.push_back(std::move(snap));
  if (auto ok = write_collections(); !ok) {
    snapshots_.pop_back();
    return ok;
  }
  if (new_obstacles) {
    last_obstacles_file_ = snapshots_.back().obstacles;
    last_obstacles_xml_ = std::move(*obstacles);
  }
  return {};
}

Result<void> VtkSeriesWriter::write_collections() const {
  const auto head = [] {
    return std::string(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" "
        "byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <Collection>\n");
  };
  const std::string tail = "  </Collection>\n</VTKFile>\n";
  std::string all = head();
  std::string kinds[3] = {head(), head(), head()};
  for (const Snapshot& s : snapshots_) {
    const std::string* files[3] = {&s.particles, &s.spheres, &s.obstacles};
    std::string t;
    put(t, s.time);
    for (int k = 0; k < 3; ++k) {
      const std::string file = xml_escape(*files[k]);
      all += "    <DataSet timestep=\"" + t + "\" group=\"\" part=\"" + std::to_string(k) +
             "\" name=\"" + part_names[k] + "\" file=\"" + file + "\"/>\n";
      kinds[k] +=
          "    <DataSet timestep=\"" + t + "\" group=\"\" part=\"0\" file=\"" + file + "\"/>\n";
    }
  }
  // The per-kind collections first: <base>.pvd, the one users open, is then never ahead of them.
  for (int k = 0; k < 3; ++k) {
    const auto path = dir_ / (basename_ + "_" + part_names[k] + ".pvd");
    if (auto ok = write_file_atomic(path, kinds[k] + tail); !ok) return ok;
  }
  return write_file_atomic(pvd_path(), all + tail);
}

Result<void> VtkSeriesWriter::resume_after(double time) {
  if (auto ok = check_basename(); !ok) return ok;
  const std::filesystem::path pvd = pvd_path();
  std::vector<Snapshot> read;
  std::error_code ec;
  if (std::filesystem::exists(pvd, ec)) {
    auto bytes = io_detail::read_file(pvd);
    if (!bytes) return bytes.error();
    const std::string& text = *bytes;
    const auto bad = [&](std::size_t line, const std::string& what) {
      return Error{pvd.string() + ":" + std::to_string(line) +
                   ": not a collection written by VtkSeriesWriter: " + what};
    };
    if (text.find("<VTKFile type=\"Collection\"") == std::string::npos ||
        text.find("</VTKFile>") == std::string::npos)
      return bad(1, "no complete VTKFile of type Collection");
    std::size_t line_no = 0, expect_part = 0;
    for (std::size_t pos = 0; pos < text.size();) {
      std::size_t end = text.find('\n', pos);
      if (end == std::string::npos) end = text.size();
      const std::string_view line(text.data() + pos, end - pos);
      pos = end + 1, ++line_no;
      if (line.find("<DataSet") == std::string_view::npos) continue;
      std::string ts, part, file;
      double t = 0.0;
      if (!attribute(line, "timestep", ts) || !attribute(line, "part", part) ||
          !attribute(line, "file", file) || !parse_double(ts, t))
        return bad(line_no, "a DataSet without timestep, part or file");
      if (part != std::to_string(expect_part))
        return bad(line_no,
                   "part " + part + " where part " + std::to_string(expect_part) + " was expected");
      if (expect_part == 0) {
        read.push_back(Snapshot{t, file, {}, {}});
      } else if (t != read.back().time) {
        return bad(line_no, "the parts of one snapshot have different timesteps");
      } else {
        (expect_part == 1 ? read.back().spheres : read.back().obstacles) = file;
      }
      expect_part = (expect_part + 1) % 3;
    }
    if (expect_part != 0) return bad(line_no, "the last snapshot lacks parts");
  }

  std::set<std::string> kept_files, dropped_files;
  std::vector<Snapshot> kept;
  for (Snapshot& s : read) {
    auto& files = s.time <= time ? kept_files : dropped_files;
    files.insert({s.particles, s.spheres, s.obstacles});
    if (s.time <= time) kept.push_back(std::move(s));
  }
  std::vector<Snapshot> previous = std::move(snapshots_);
  snapshots_ = std::move(kept);
  if (auto ok = write_collections(); !ok) {
    snapshots_ = std::move(previous);
    return ok;
  }
  // Deleted only once no collection names them. Best effort: a file that cannot be removed is
  // named by no collection and will be overwritten when its number comes round again.
  for (const std::string& f : dropped_files)
    if (!kept_files.contains(f)) std::filesystem::remove(dir_ / f, ec);
  // What the kept obstacles file holds is not known here: the next snapshot writes a new one.
  last_obstacles_file_.clear();
  last_obstacles_xml_.clear();
  return {};
}

Result<void> write_vtp_mesh(const std::filesystem::path& path, std::span<const Vec3> vertices,
                            std::span<const std::array<std::uint32_t, 3>> triangles,
                            VtkEncoding encoding) {
  MeshSet set;
  if (auto ok = add_mesh(set, vertices, triangles, 0, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}); !ok)
    return Error{path.string() + ": " + ok.error().message};
  return write_file_atomic(path, mesh_vtp(set, encoding, nullptr, false));
}

// --- CsvSeriesWriter and TraceWriter ------------------------------------------------------

using io_detail::write_all;

CsvSeriesWriter::CsvSeriesWriter(std::filesystem::path path, std::string header)
    : path_(std::move(path)), header_(std::move(header)) {}

CsvSeriesWriter::~CsvSeriesWriter() {
  if (fd_ >= 0) ::close(fd_);
}

CsvSeriesWriter::CsvSeriesWriter(CsvSeriesWriter&& other) noexcept
    : path_(std::move(other.path_)),
      header_(std::move(other.header_)),
      fd_(std::exchange(other.fd_, -1)) {}

CsvSeriesWriter& CsvSeriesWriter::operator=(CsvSeriesWriter&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    path_ = std::move(other.path_);
    header_ = std::move(other.header_);
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

Result<void> CsvSeriesWriter::open_append() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0) return Error{path_.string() + ": cannot open for appending: " + reason(errno)};
  return {};
}

Result<void> CsvSeriesWriter::write_rows(std::span<const double> values, std::size_t columns) {
  std::string out;
  if (fd_ < 0) {
    fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_APPEND | O_CLOEXEC, 0666);
    if (fd_ < 0) return Error{path_.string() + ": cannot create: " + reason(errno)};
    out = header_ + "\n";
  }
  out.reserve(out.size() + values.size() * 24);
  for (std::size_t i = 0; i < values.size(); ++i) {
    put_g17(out, values[i]);
    out += (i + 1) % columns == 0 ? '\n' : ',';
  }
  // One write(2) of whole lines, no stdio buffer: what was handed over survives a killed process.
  int err = 0;
  if (!write_all(fd_, out, err)) return Error{path_.string() + ": cannot write: " + reason(err)};
  return {};
}

Result<void> CsvSeriesWriter::truncate_after(double time) {
  std::error_code ec;
  if (!std::filesystem::exists(path_, ec)) {
    if (auto ok = write_file_atomic(path_, header_ + "\n"); !ok) return ok;
    return open_append();
  }
  auto bytes = io_detail::read_file(path_);
  if (!bytes) return bytes.error();
  const std::string& text = *bytes;
  if (text.compare(0, header_.size() + 1, header_ + "\n") != 0)
    return Error{path_.string() + ": not a series this run writes (its first line is not '" +
                 header_ + "'); left as it is"};
  std::string kept(text, 0, header_.size() + 1);
  std::size_t line_no = 1;
  for (std::size_t pos = header_.size() + 1; pos < text.size();) {
    const std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) break;  // a partial last line: the run was killed mid-write
    ++line_no;
    const std::string_view line(text.data() + pos, end - pos);
    const std::size_t comma = line.find(',');
    double t = 0.0;
    if (!parse_double(line.substr(0, comma), t))
      return Error{path_.string() + ":" + std::to_string(line_no) +
                   ": not a row of the series (no time in the first field); left as it is"};
    if (t <= time) kept.append(text, pos, end + 1 - pos);
    pos = end + 1;
  }
  if (fd_ >= 0) ::close(fd_), fd_ = -1;
  if (auto ok = write_file_atomic(path_, kept); !ok) return ok;
  return open_append();
}

TraceWriter::TraceWriter(std::filesystem::path path) : csv_(std::move(path), header) {}

Result<void> TraceWriter::write(double time, std::span<const TraceRow> rows) {
  values_.clear();
  for (const TraceRow& r : rows) {
    const double row[15] = {time,
                            static_cast<double>(r.body),
                            r.position.x,
                            r.position.y,
                            r.position.z,
                            r.velocity.x,
                            r.velocity.y,
                            r.velocity.z,
                            r.angular_velocity.x,
                            r.angular_velocity.y,
                            r.angular_velocity.z,
                            r.orientation.w,
                            r.orientation.x,
                            r.orientation.y,
                            r.orientation.z};
    values_.insert(values_.end(), row, row + 15);
  }
  return csv_.write_rows(values_, 15);
}

}  // namespace tridem
