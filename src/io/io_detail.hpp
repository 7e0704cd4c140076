// Private helpers shared by the STL and OBJ readers and writers: number parsing and printing,
// messages, text scanning.
// Everything here works on std::string_view and never reads outside it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "tridem/core/result.hpp"
#include "tridem/geometry/triangle_mesh.hpp"

namespace tridem::io_detail {

// Whitespace of the text formats. '\r' is whitespace, which is how CRLF files are accepted.
constexpr bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}

// ASCII case-insensitive equality (keywords of ASCII STL are case-insensitive in practice).
constexpr bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

// A UTF-8 byte-order mark, written by some Windows tools in front of text files.
inline std::string_view skip_bom(std::string_view s) {
  if (s.size() >= 3 && s.substr(0, 3) == "\xEF\xBB\xBF") s.remove_prefix(3);
  return s;
}

// The token in quotes for a message: at most 40 bytes, bytes that are not printable ASCII shown
// as \xNN, so a binary file fed to a text parser cannot garble a terminal.
std::string quote(std::string_view token);

// Appends `d` with 17 significant digits, as printf("%.17g") gives in the C locale (round-trip
// exact); for the writers. std::to_chars is used because printf would write a decimal comma under
// some locales.
void append_exact(std::string& out, double d);
// The shortest text that reads back as `d` ("0.1", "1e+300"); for messages.
std::string format_short(double d);

enum class NumberStatus { ok, bad_syntax, overflow };
// Parses the whole token as a decimal floating-point number (std::from_chars, locale-free; a
// leading '+' is accepted too). "inf" and "nan" parse as such: callers check finiteness, so the
// message can say "not finite" rather than "not a number". Magnitudes below the smallest
// subnormal round to a signed zero, like strtod; magnitudes above DBL_MAX are `overflow`.
NumberStatus parse_double(std::string_view token, double& out);

// Parses the whole token as a decimal integer (optional '-'). False on syntax error or when the
// value does not fit in int64.
bool parse_int64(std::string_view token, std::int64_t& out);

// The error for a bad scale factor, or nothing when the scale is finite and > 0.
std::optional<Error> check_scale(double scale, std::string_view name);

// Prefix "name: " or "name:line: " for messages.
std::string where(std::string_view name);
std::string where(std::string_view name, std::size_t line);

// Refuses a mesh the loaders would refuse (no triangles, non-finite vertex, index out of range),
// so that every file a writer produces can be read back. `path` starts the message.
std::optional<Error> check_writable(const TriangleMesh& mesh, const std::string& path);

}  // namespace tridem::io_detail
