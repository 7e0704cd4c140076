// STL, binary and ASCII.
//
// Detection does not trust the "solid" prefix: many binary exporters begin the 80-byte header
// with "solid". A binary file satisfies size == 84 + 50 * count exactly, with count the
// little-endian uint32 at offset 80, so that identity is tried first. Otherwise a file made of
// text bytes only is parsed as ASCII, and anything else is reported as a binary file whose size
// does not match its count (truncated or with trailing bytes), with the numbers.
//
// Normals in the file are ignored on reading: orientation comes from the winding of the corners,
// which is what every other part of tridem uses, and exporters often write zero or stale normals.
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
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

constexpr std::uint64_t header_bytes = 84;  // 80-byte header + uint32 triangle count
constexpr std::uint64_t record_bytes = 50;  // normal, 3 corners (12 float32), uint16 attribute
// weld() numbers vertices with uint32; three new vertices per triangle at most.
constexpr std::uint64_t max_triangles = UINT32_MAX / 3;

std::uint32_t read_u32_le(const char* p) {
  const auto* u = reinterpret_cast<const unsigned char*>(p);
  return static_cast<std::uint32_t>(u[0]) | static_cast<std::uint32_t>(u[1]) << 8 |
         static_cast<std::uint32_t>(u[2]) << 16 | static_cast<std::uint32_t>(u[3]) << 24;
}
void write_u32_le(char* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<char>((v >> (8 * i)) & 0xFFu);
}

// True when every byte could belong to a text file (UTF-8 is allowed in a solid's name); binary
// STL always has a NUL or control byte in its count or float data.
bool looks_like_text(std::string_view s) {
  for (char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c < 0x20 && !io_detail::is_space(ch)) return false;
    if (c == 0x7F) return false;
  }
  return true;
}

Result<TriangleMesh> parse_binary(std::string_view bytes, std::string_view name, double scale,
                                  std::uint64_t count) {
  if (count == 0) return Error{where(name) + "no triangles (binary STL with a count of 0)"};
  if (count > max_triangles)
    return Error{where(name) + "binary STL has " + std::to_string(count) + " triangles; at most " +
                 std::to_string(max_triangles) + " are supported"};
  std::vector<Triangle> soup;
  soup.reserve(count);  // bounded: the caller checked 84 + 50 * count == file size
  for (std::uint64_t i = 0; i < count; ++i) {
    const char* rec = bytes.data() + header_bytes + record_bytes * i + 12;  // skip the normal
    Vec3 corner[3];
    for (int k = 0; k < 3; ++k) {
      for (int a = 0; a < 3; ++a) {
        const float f = std::bit_cast<float>(read_u32_le(rec + 12 * k + 4 * a));
        if (!std::isfinite(f))
          return Error{where(name) + "triangle " + std::to_string(i) +
                       " (counting from 0) has a non-finite coordinate (" +
                       format_short(static_cast<double>(f)) + ")"};
        const double v = static_cast<double>(f) * scale;
        if (!std::isfinite(v))
          return Error{where(name) + "triangle " + std::to_string(i) + " (counting from 0): " +
                       "coordinate " + format_short(static_cast<double>(f)) + " times scale " +
                       format_short(scale) + " is not finite"};
        corner[k][a] = v;
      }
    }
    soup.push_back({corner[0], corner[1], corner[2]});
  }
  return weld(soup);
}

// Tokens of an ASCII STL, each with the line it starts on.
class Lexer {
 public:
  explicit Lexer(std::string_view text) : s_(text) {}

  // The next token, or an empty view at end of input.
  std::string_view next() {
    while (pos_ < s_.size() && io_detail::is_space(s_[pos_])) {
      if (s_[pos_] == '\n') ++line_;
      ++pos_;
    }
    token_line_ = line_;
    const std::size_t start = pos_;
    while (pos_ < s_.size() && !io_detail::is_space(s_[pos_])) ++pos_;
    return s_.substr(start, pos_ - start);
  }
  // Skips to the start of the next line (the name after "solid" / "endsolid").
  void skip_line() {
    while (pos_ < s_.size() && s_[pos_] != '\n') ++pos_;
  }
  std::size_t line() const { return token_line_; }

 private:
  std::string_view s_;
  std::size_t pos_ = 0;
  std::size_t line_ = 1;
  std::size_t token_line_ = 1;
};

std::string found(std::string_view token) {
  return token.empty() ? std::string("end of file") : quote(token);
}

Result<TriangleMesh> parse_ascii(std::string_view text, std::string_view name, double scale) {
  Lexer lex(io_detail::skip_bom(text));
  std::vector<Triangle> soup;
  auto expected = [&](std::string_view what, std::string_view tok) {
    return Error{where(name, lex.line()) + "expected " + std::string(what) + ", found " +
                 found(tok)};
  };
  // A number after "facet normal" (`coordinate` false: parsed, may be non-finite, unused) or
  // after "vertex" (`coordinate` true: must be finite, before and after scaling).
  auto number = [&](std::string_view what, bool coordinate, double& out) -> std::optional<Error> {
    const std::string_view tok = lex.next();
    const io_detail::NumberStatus st = io_detail::parse_double(tok, out);
    if (st == io_detail::NumberStatus::overflow)
      return Error{where(name, lex.line()) + std::string(what) + " " + quote(tok) +
                   " is out of range"};
    if (st != io_detail::NumberStatus::ok) {
      std::string w = "a number (";
      w += what;
      w += ')';
      return expected(w, tok);
    }
    if (!coordinate) return std::nullopt;
    if (!std::isfinite(out))
      return Error{where(name, lex.line()) + std::string(what) + " " + quote(tok) +
                   " is not finite"};
    const double raw = out;
    out *= scale;
    if (!std::isfinite(out))
      return Error{where(name, lex.line()) + std::string(what) + " " + format_short(raw) +
                   " times scale " + format_short(scale) + " is not finite"};
    return std::nullopt;
  };
  auto keyword = [&](std::string_view kw) -> std::optional<Error> {
    const std::string_view tok = lex.next();
    if (io_detail::iequals(tok, kw)) return std::nullopt;
    std::string w = "'";
    w += kw;
    w += '\'';
    return expected(w, tok);
  };

  if (auto e = keyword("solid")) return *e;
  lex.skip_line();
  static constexpr const char* axis_names[3] = {"x", "y", "z"};
  for (;;) {
    std::string_view tok = lex.next();
    if (io_detail::iequals(tok, "endsolid")) {
      lex.skip_line();
      // Some exporters write several solids into one file; their facets are merged.
      tok = lex.next();
      if (tok.empty()) break;
      if (!io_detail::iequals(tok, "solid"))
        return expected("'solid' or end of file after 'endsolid'", tok);
      lex.skip_line();
      continue;
    }
    if (!io_detail::iequals(tok, "facet")) return expected("'facet' or 'endsolid'", tok);
    if (soup.size() >= max_triangles)
      return Error{where(name, lex.line()) + "more than " + std::to_string(max_triangles) +
                   " triangles are not supported"};
    if (auto e = keyword("normal")) return *e;
    double ignored;
    for (int a = 0; a < 3; ++a)
      if (auto e = number(std::string("normal ") + axis_names[a], false, ignored)) return *e;
    if (auto e = keyword("outer")) return *e;
    if (auto e = keyword("loop")) return *e;
    Vec3 corner[3];
    for (int k = 0; k < 3; ++k) {
      tok = lex.next();
      if (!io_detail::iequals(tok, "vertex"))
        return expected("'vertex' (a facet has 3; this one has " + std::to_string(k) + ")", tok);
      for (int a = 0; a < 3; ++a)
        if (auto e = number(std::string("vertex ") + axis_names[a], true, corner[k][a])) return *e;
    }
    tok = lex.next();
    if (!io_detail::iequals(tok, "endloop"))
      return expected(io_detail::iequals(tok, "vertex")
                          ? std::string("'endloop' (a facet has exactly 3 vertices)")
                          : std::string("'endloop'"),
                      tok);
    if (auto e = keyword("endfacet")) return *e;
    soup.push_back({corner[0], corner[1], corner[2]});
  }
  if (soup.empty()) return Error{where(name) + "no triangles (ASCII STL without facets)"};
  return weld(soup);
}

void append_float_le(std::string& out, double v) {
  char b[4];
  write_u32_le(b, std::bit_cast<std::uint32_t>(static_cast<float>(v)));
  out.append(b, 4);
}

}  // namespace

Result<TriangleMesh> parse_stl(std::string_view bytes, std::string_view name, double scale) {
  if (auto e = io_detail::check_scale(scale, name)) return *e;
  if (bytes.empty()) return Error{where(name) + "empty file (no triangles)"};
  const std::uint64_t size = bytes.size();
  if (size >= header_bytes) {
    const std::uint64_t count = read_u32_le(bytes.data() + 80);
    const std::uint64_t expected_size = header_bytes + record_bytes * count;  // < 2^38: no wrap
    if (expected_size == size) return parse_binary(bytes, name, scale, count);
    if (!looks_like_text(bytes)) {
      const std::string claim = "header claims " + std::to_string(count) + " triangles (" +
                                std::to_string(expected_size) + " bytes) but the file has " +
                                std::to_string(size) + " bytes";
      if (size < expected_size) return Error{where(name) + "truncated binary STL: " + claim};
      return Error{where(name) + "binary STL with trailing bytes: " + claim + " (" +
                   std::to_string(size - expected_size) + " trailing bytes)"};
    }
  } else if (!looks_like_text(bytes)) {
    return Error{where(name) + "not an STL file: " + std::to_string(size) +
                 " bytes of binary data, shorter than the 84-byte binary STL header"};
  }
  return parse_ascii(bytes, name, scale);
}

Result<void> write_stl(const TriangleMesh& mesh, const std::filesystem::path& path,
                       StlFormat format) {
  const std::string p = path.string();
  if (auto e = io_detail::check_writable(mesh, p)) return *e;
  std::string out;
  if (format == StlFormat::binary) {
    if (mesh.triangles.size() > UINT32_MAX)
      return Error{p + ": " + std::to_string(mesh.triangles.size()) +
                   " triangles do not fit in a binary STL (at most 2^32 - 1)"};
    // Binary STL stores float32: coordinates are rounded to nearest. Values beyond the float
    // range would become infinite, which the loader refuses, so they are refused here.
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
      for (int a = 0; a < 3; ++a)
        if (!std::isfinite(static_cast<float>(mesh.vertices[i][a])))
          return Error{p + ": vertex " + std::to_string(i) + " coordinate " +
                       format_short(mesh.vertices[i][a]) +
                       " does not fit in the float32 of a binary STL"};
    // The header must not begin with "solid", which naive readers take for ASCII.
    std::string header = std::string("binary STL written by tridem ") + tridem::version;
    header.resize(80, ' ');
    out.reserve(header_bytes + record_bytes * mesh.triangles.size());
    out += header;
    char count[4];
    write_u32_le(count, static_cast<std::uint32_t>(mesh.triangles.size()));
    out.append(count, 4);
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
      const Triangle tri = mesh.triangle(t);
      const Vec3 n = normalized(area_normal(tri));
      for (const Vec3& v : {n, tri.a, tri.b, tri.c})
        for (int a = 0; a < 3; ++a) append_float_le(out, v[a]);
      out.append(2, '\0');  // attribute byte count
    }
  } else {
    // ASCII keeps full double precision (17 significant digits round-trip exactly).
    out.reserve(260 * mesh.triangles.size() + 32);
    out += "solid tridem\n";
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
      const Triangle tri = mesh.triangle(t);
      const Vec3 n = normalized(area_normal(tri));
      out += "  facet normal ";
      for (int a = 0; a < 3; ++a) {
        if (a) out += ' ';
        io_detail::append_exact(out, n[a]);
      }
      out += "\n    outer loop\n";
      for (const Vec3& v : {tri.a, tri.b, tri.c}) {
        out += "      vertex ";
        for (int a = 0; a < 3; ++a) {
          if (a) out += ' ';
          io_detail::append_exact(out, v[a]);
        }
        out += '\n';
      }
      out += "    endloop\n  endfacet\n";
    }
    out += "endsolid tridem\n";
  }
  return io_detail::write_file_atomic(path, out);
}

}  // namespace tridem
