// Wavefront OBJ: the polygonal subset (v and f); see mesh_io.hpp for what is read, ignored and
// refused. Lines are read one at a time; a '#' starts a comment anywhere on a line.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "atomic_file.hpp"
#include "io_detail.hpp"
#include "tridem/io/mesh_io.hpp"
#include "tridem/version.hpp"

namespace tridem {

using io_detail::format_short;
using io_detail::quote;
using io_detail::where;

namespace {

// Whitespace-separated tokens of one line.
class Tokens {
 public:
  explicit Tokens(std::string_view line) : s_(line) {}
  std::string_view next() {
    while (pos_ < s_.size() && io_detail::is_space(s_[pos_])) ++pos_;
    const std::size_t start = pos_;
    while (pos_ < s_.size() && !io_detail::is_space(s_[pos_])) ++pos_;
    return s_.substr(start, pos_ - start);
  }

 private:
  std::string_view s_;
  std::size_t pos_ = 0;
};

// Statements that cannot change the polygonal shape: texture/normal data, grouping, smoothing,
// materials, polylines and points (not surfaces), and display/render attributes.
bool is_ignored(std::string_view kw) {
  static constexpr std::string_view ignored[] = {
      "vt",     "vn",     "vp",         "g",         "o",     "s",        "usemtl",
      "mtllib", "l",      "p",          "lod",       "bevel", "c_interp", "d_interp",
      "usemap", "maplib", "shadow_obj", "trace_obj", "mg"};
  for (std::string_view s : ignored)
    if (kw == s) return true;
  return false;
}

// Free-form geometry: refused rather than skipped, since skipping it would load another shape.
bool is_free_form(std::string_view kw) {
  static constexpr std::string_view free_form[] = {
      "cstype", "deg",  "bmat", "step", "curv", "curv2", "surf",  "parm",
      "trim",   "hole", "scrv", "sp",   "end",  "con",   "ctech", "stech"};
  for (std::string_view s : free_form)
    if (kw == s) return true;
  return false;
}

constexpr std::string_view corner_forms = "i, i/j, i//k or i/j/k with nonzero integers";

}  // namespace

Result<TriangleMesh> parse_obj(std::string_view text, std::string_view name, double scale) {
  if (auto e = io_detail::check_scale(scale, name)) return *e;
  if (text.empty()) return Error{where(name) + "empty file (no triangles)"};
  text = io_detail::skip_bom(text);

  TriangleMesh mesh;
  std::vector<std::uint32_t> polygon;  // corners of the face being read
  // Positive indices may refer forward (the format does not forbid it), so they are checked
  // against the final vertex count; the largest one is remembered with its line.
  std::uint64_t max_index = 0;
  std::size_t max_index_line = 0;

  std::size_t line_no = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    ++line_no;
    std::size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    std::string_view line = text.substr(pos, eol - pos);
    pos = eol + 1;
    if (const std::size_t hash = line.find('#'); hash != std::string_view::npos)
      line = line.substr(0, hash);

    Tokens tokens(line);
    const std::string_view kw = tokens.next();
    if (kw.empty()) continue;

    if (kw == "v") {
      static constexpr const char* value_names[] = {"x", "y", "z", "w or r", "g", "b"};
      double values[6];
      int n = 0;
      for (std::string_view tok = tokens.next(); !tok.empty(); tok = tokens.next()) {
        if (n == 6)
          return Error{where(name, line_no) +
                       "'v' takes x y z, optionally w or r g b; found more than 6 values"};
        const io_detail::NumberStatus st = io_detail::parse_double(tok, values[n]);
        if (st == io_detail::NumberStatus::overflow)
          return Error{where(name, line_no) + "vertex " + value_names[n] + " " + quote(tok) +
                       " is out of range"};
        if (st != io_detail::NumberStatus::ok)
          return Error{where(name, line_no) + "expected a number (vertex " + value_names[n] +
                       "), found " + quote(tok)};
        ++n;
      }
      if (n != 3 && n != 4 && n != 6)
        return Error{where(name, line_no) + "'v' takes x y z, optionally w or r g b; found " +
                     std::to_string(n) + " value" + (n == 1 ? "" : "s")};
      Vec3 p;
      for (int a = 0; a < 3; ++a) {
        if (!std::isfinite(values[a]))
          return Error{where(name, line_no) + "vertex " + value_names[a] + " " +
                       format_short(values[a]) + " is not finite"};
        p[a] = values[a] * scale;
        if (!std::isfinite(p[a]))
          return Error{where(name, line_no) + "vertex " + value_names[a] + " " +
                       format_short(values[a]) + " times scale " + format_short(scale) +
                       " is not finite"};
      }
      if (mesh.vertices.size() >= UINT32_MAX)
        return Error{where(name, line_no) + "more than 2^32 - 1 vertices are not supported"};
      mesh.vertices.push_back(p);
    } else if (kw == "f" || kw == "fo") {  // "fo" is the obsolete spelling of "f"
      polygon.clear();
      const std::uint64_t defined = mesh.vertices.size();
      for (std::string_view tok = tokens.next(); !tok.empty(); tok = tokens.next()) {
        // Split "i/j/k"; only i (the position) is used, j and k are checked for syntax.
        const std::size_t s1 = tok.find('/');
        const std::string_view vi = tok.substr(0, s1);
        bool ok = true;
        if (s1 != std::string_view::npos) {
          const std::string_view rest = tok.substr(s1 + 1);
          const std::size_t s2 = rest.find('/');
          const std::string_view vt = rest.substr(0, s2);
          const bool has_vn = s2 != std::string_view::npos;
          const std::string_view vn = has_vn ? rest.substr(s2 + 1) : std::string_view();
          std::int64_t unused = 0;
          if (!has_vn && vt.empty()) ok = false;  // "i/"
          if (has_vn && vn.empty()) ok = false;   // "i/j/" or "i//"
          if (!vt.empty() && (!io_detail::parse_int64(vt, unused) || unused == 0)) ok = false;
          if (!vn.empty() && (!io_detail::parse_int64(vn, unused) || unused == 0)) ok = false;
        }
        std::int64_t index = 0;
        if (!ok || !io_detail::parse_int64(vi, index))
          return Error{where(name, line_no) + "bad face corner " + quote(tok) + " (expected " +
                       std::string(corner_forms) + ")"};
        if (index == 0)
          return Error{where(name, line_no) + "vertex index 0 in " + quote(tok) +
                       " is invalid (OBJ counts from 1, negative indices count back)"};
        std::uint32_t resolved;
        if (index > 0) {
          const auto u = static_cast<std::uint64_t>(index);
          if (u > UINT32_MAX)
            return Error{where(name, line_no) + "vertex index " + std::to_string(index) +
                         " out of range (at most 2^32 - 1 vertices are supported)"};
          if (u > max_index) {
            max_index = u;
            max_index_line = line_no;
          }
          resolved = static_cast<std::uint32_t>(u - 1);
        } else {
          const std::uint64_t back = 0 - static_cast<std::uint64_t>(index);  // no overflow
          if (back > defined)
            return Error{where(name, line_no) + "relative vertex index " + std::to_string(index) +
                         " out of range: only " + std::to_string(defined) +
                         " vertices are defined before this line"};
          resolved = static_cast<std::uint32_t>(defined - back);
        }
        polygon.push_back(resolved);
      }
      if (polygon.size() < 3)
        return Error{where(name, line_no) + "a face needs at least 3 vertices, found " +
                     std::to_string(polygon.size())};
      // Fan triangulation keeps the polygon's winding; it is exact for convex polygons, which
      // is what exporters write for planar faces.
      for (std::size_t i = 1; i + 1 < polygon.size(); ++i)
        mesh.triangles.push_back({polygon[0], polygon[i], polygon[i + 1]});
    } else if (is_ignored(kw)) {
      continue;
    } else if (is_free_form(kw)) {
      return Error{where(name, line_no) + "free-form geometry (" + quote(kw) +
                   ") is not supported; only polygonal faces ('f') are read"};
    } else {
      return Error{where(name, line_no) + "unknown OBJ statement " + quote(kw) +
                   " (a statement not understood might carry geometry, so it is refused)"};
    }
  }
  if (max_index > mesh.vertices.size())
    return Error{where(name, max_index_line) + "vertex index " + std::to_string(max_index) +
                 " out of range: the file has " + std::to_string(mesh.vertices.size()) +
                 " vertices"};
  if (mesh.triangles.empty())
    return Error{where(name) + "no triangles (" + std::to_string(mesh.vertices.size()) +
                 " vertices, no faces)"};
  return mesh;
}

Result<void> write_obj(const TriangleMesh& mesh, const std::filesystem::path& path) {
  const std::string p = path.string();
  if (auto e = io_detail::check_writable(mesh, p)) return *e;
  std::string out;
  out.reserve(64 * mesh.vertices.size() + 32 * mesh.triangles.size() + 128);
  out += std::string("# written by tridem ") + tridem::version + "\n# " +
         std::to_string(mesh.vertices.size()) + " vertices, " +
         std::to_string(mesh.triangles.size()) + " triangles\n";
  // 17 significant digits: reading the file back gives the same doubles.
  for (const Vec3& v : mesh.vertices) {
    out += "v ";
    io_detail::append_exact(out, v.x);
    out += ' ';
    io_detail::append_exact(out, v.y);
    out += ' ';
    io_detail::append_exact(out, v.z);
    out += '\n';
  }
  for (const auto& t : mesh.triangles) {
    out += "f ";
    out += std::to_string(std::uint64_t{t[0]} + 1);
    out += ' ';
    out += std::to_string(std::uint64_t{t[1]} + 1);
    out += ' ';
    out += std::to_string(std::uint64_t{t[2]} + 1);
    out += '\n';
  }
  return io_detail::write_file_atomic(path, out);
}

}  // namespace tridem
