// Mesh files: STL (ASCII and binary) and Wavefront OBJ. Every loader refuses malformed,
// truncated or absurd input with a message naming the file (and the line, for text formats);
// allocation is bounded by the file's size, never by a count the file claims.
#pragma once

#include <filesystem>
#include <string_view>

#include "tridem/core/result.hpp"
#include "tridem/geometry/triangle_mesh.hpp"

namespace tridem {

// Parses an STL or OBJ held in memory; `name` is used in messages. Coordinates are multiplied by
// `scale` (> 0). STL corners are welded by exact coordinates (weld()).
Result<TriangleMesh> parse_stl(std::string_view bytes, std::string_view name, double scale = 1.0);
Result<TriangleMesh> parse_obj(std::string_view text, std::string_view name, double scale = 1.0);

// Loads by extension (.stl or .obj, case-insensitive). Does not validate the mesh as a solid:
// call validate_solid for that.
Result<TriangleMesh> load_mesh(const std::filesystem::path& path, double scale = 1.0);

// Writers. The file is written to a temporary name and renamed, so it is never half-written.
enum class StlFormat { binary, ascii };
Result<void> write_stl(const TriangleMesh& mesh, const std::filesystem::path& path,
                       StlFormat format = StlFormat::binary);
Result<void> write_obj(const TriangleMesh& mesh, const std::filesystem::path& path);
// By extension: .stl (binary) or .obj.
Result<void> write_mesh(const TriangleMesh& mesh, const std::filesystem::path& path);

}  // namespace tridem
