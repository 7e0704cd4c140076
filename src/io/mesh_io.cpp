// Loading and writing by file extension, the bounded file reader, and the helpers shared by the
// STL and OBJ code (io_detail.hpp).
#include "tridem/io/mesh_io.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>
#include <system_error>

#include "io_detail.hpp"

namespace tridem {

namespace io_detail {

std::string quote(std::string_view token) {
  constexpr std::size_t limit = 40;
  std::string r = "'";
  for (std::size_t i = 0; i < token.size() && i < limit; ++i) {
    const auto c = static_cast<unsigned char>(token[i]);
    if (c >= 0x20 && c < 0x7F) {
      r += static_cast<char>(c);
    } else {
      static constexpr char hex[] = "0123456789ABCDEF";
      r += "\\x";
      r += hex[c >> 4];
      r += hex[c & 0xF];
    }
  }
  if (token.size() > limit) r += "...";
  r += "'";
  return r;
}

void append_exact(std::string& out, double d) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, d, std::chars_format::general, 17);
  out.append(buf, res.ptr);
}

std::string format_short(double d) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, d);
  return std::string(buf, res.ptr);
}

namespace {
constexpr bool is_digit(char c) { return c >= '0' && c <= '9'; }

// For a token from_chars matched completely but reported out of range: true when the magnitude
// is tiny (underflow) rather than huge. Estimates the decimal exponent of the leading nonzero
// digit; out-of-range values lie below 1e-323 or above 1e308, so the sign of the estimate
// decides without ambiguity.
bool is_underflow(std::string_view t) {
  std::size_t i = (!t.empty() && t[0] == '-') ? 1 : 0;
  std::int64_t lead = 0;  // decimal exponent of the first nonzero mantissa digit
  bool found = false;
  std::int64_t int_digits = 0;
  for (; i < t.size() && is_digit(t[i]); ++i) {
    if (found) {
      ++int_digits;
    } else if (t[i] != '0') {
      found = true;
      int_digits = 1;
    }
  }
  if (found) lead = int_digits - 1;
  if (i < t.size() && t[i] == '.') {
    ++i;
    std::int64_t frac_pos = 0;
    for (; i < t.size() && is_digit(t[i]); ++i) {
      ++frac_pos;
      if (!found && t[i] != '0') {
        found = true;
        lead = -frac_pos;
      }
    }
  }
  std::int64_t exponent = 0;
  if (i < t.size() && (t[i] == 'e' || t[i] == 'E')) {
    ++i;
    bool neg = false;
    if (i < t.size() && (t[i] == '+' || t[i] == '-')) neg = t[i++] == '-';
    for (; i < t.size() && is_digit(t[i]); ++i)
      if (exponent < 1'000'000'000'000) exponent = exponent * 10 + (t[i] - '0');  // saturates
    if (neg) exponent = -exponent;
  }
  return lead + exponent < 0;
}
}  // namespace

NumberStatus parse_double(std::string_view t, double& out) {
  if (!t.empty() && t[0] == '+') {
    t.remove_prefix(1);
    if (!t.empty() && t[0] == '-') return NumberStatus::bad_syntax;
  }
  if (t.empty()) return NumberStatus::bad_syntax;
  const char* end = t.data() + t.size();
  const auto [ptr, ec] = std::from_chars(t.data(), end, out, std::chars_format::general);
  if (ptr != end) return NumberStatus::bad_syntax;  // trailing characters, or no number at all
  if (ec == std::errc()) return NumberStatus::ok;
  if (ec == std::errc::result_out_of_range) {
    if (is_underflow(t)) {
      out = t[0] == '-' ? -0.0 : 0.0;
      return NumberStatus::ok;
    }
    return NumberStatus::overflow;
  }
  return NumberStatus::bad_syntax;
}

bool parse_int64(std::string_view t, std::int64_t& out) {
  if (t.empty()) return false;
  const char* end = t.data() + t.size();
  const auto [ptr, ec] = std::from_chars(t.data(), end, out);
  return ec == std::errc() && ptr == end;
}

std::optional<Error> check_scale(double scale, std::string_view name) {
  if (std::isfinite(scale) && scale > 0.0) return std::nullopt;
  return Error{where(name) + "scale must be a finite number > 0, got " + format_short(scale)};
}

std::string where(std::string_view name) { return std::string(name) + ": "; }
std::string where(std::string_view name, std::size_t line) {
  return std::string(name) + ":" + std::to_string(line) + ": ";
}

std::optional<Error> check_writable(const TriangleMesh& mesh, const std::string& path) {
  if (mesh.triangles.empty()) return Error{path + ": mesh has no triangles; nothing to write"};
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    if (!is_finite(mesh.vertices[i]))
      return Error{path + ": vertex " + std::to_string(i) + " has a non-finite coordinate"};
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (std::uint32_t v : mesh.triangles[t])
      if (v >= mesh.vertices.size())
        return Error{path + ": triangle " + std::to_string(t) + " refers to vertex " +
                     std::to_string(v) + " but the mesh has " +
                     std::to_string(mesh.vertices.size()) + " vertices"};
  return std::nullopt;
}

}  // namespace io_detail

namespace {

enum class MeshFormat { stl, obj, unknown };

MeshFormat format_of(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  if (ext == ".stl") return MeshFormat::stl;
  if (ext == ".obj") return MeshFormat::obj;
  return MeshFormat::unknown;
}

Error unknown_extension(const std::filesystem::path& path) {
  const std::string ext = path.extension().string();
  return Error{path.string() + ": unknown mesh file extension " +
               (ext.empty() ? std::string("(none)") : io_detail::quote(ext)) +
               "; expected .stl or .obj"};
}

constexpr std::uint64_t max_file_bytes = std::uint64_t{1} << 31;  // 2 GiB

// Reads the whole file, refusing more than max_file_bytes: the size is checked before reading
// (regular files) and while reading (pipes, or a file that grows meanwhile).
Result<std::string> read_file(const std::filesystem::path& path) {
  const std::string p = path.string();
  auto fail = [&](const std::string& what, int err) {
    return Error{p + ": " + what + ": " + std::generic_category().message(err)};
  };
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return fail("cannot open", errno);
  struct FdCloser {
    int fd;
    ~FdCloser() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) return fail("cannot stat", errno);
  if (S_ISDIR(st.st_mode)) return Error{p + ": is a directory, not a mesh file"};
  const auto too_big = [&](std::uint64_t bytes) {
    return Error{p + ": file is " + std::to_string(bytes) +
                 " bytes; files larger than 2 GiB are refused"};
  };
  if (S_ISREG(st.st_mode) && static_cast<std::uint64_t>(st.st_size) > max_file_bytes)
    return too_big(static_cast<std::uint64_t>(st.st_size));

  std::string data;
  if (S_ISREG(st.st_mode)) data.reserve(static_cast<std::size_t>(st.st_size));
  char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      return fail("cannot read", errno);
    }
    if (n == 0) break;
    if (data.size() + static_cast<std::size_t>(n) > max_file_bytes)
      return too_big(data.size() + static_cast<std::size_t>(n));
    data.append(buf, static_cast<std::size_t>(n));
  }
  return data;
}

}  // namespace

Result<TriangleMesh> load_mesh(const std::filesystem::path& path, double scale) {
  const MeshFormat format = format_of(path);
  if (format == MeshFormat::unknown) return unknown_extension(path);
  const std::string name = path.string();
  if (auto e = io_detail::check_scale(scale, name)) return *e;
  Result<std::string> data = read_file(path);
  if (!data) return data.error();
  return format == MeshFormat::stl ? parse_stl(*data, name, scale) : parse_obj(*data, name, scale);
}

Result<void> write_mesh(const TriangleMesh& mesh, const std::filesystem::path& path) {
  switch (format_of(path)) {
    case MeshFormat::stl:
      return write_stl(mesh, path, StlFormat::binary);
    case MeshFormat::obj:
      return write_obj(mesh, path);
    case MeshFormat::unknown:
      break;
  }
  return unknown_extension(path);
}

}  // namespace tridem
