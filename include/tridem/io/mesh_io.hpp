// Mesh files: STL (ASCII and binary) and Wavefront OBJ. Every loader refuses malformed,
// truncated or absurd input with a message naming the file (and the line, for text formats);
// allocation is bounded by the file's size, never by a count the file claims.
//
// Every error message starts with the `name` (parse_*) or the path (load/write). Coordinates
// must be finite as read and after scaling; otherwise the line (text) or the triangle index
// counted from 0 (binary STL) is named.
//
// STL
//   Binary is recognised by its size, 84 + 50 * count bytes with count the uint32 at offset 80,
//   not by the "solid" prefix (many binary files begin with "solid"). A file that does not match
//   and holds only text bytes is read as ASCII; otherwise it is refused as a truncated binary or
//   one with trailing bytes, with the numbers. ASCII keywords (solid, facet normal, outer loop,
//   vertex, endloop, endfacet, endsolid) are case-insensitive, separated by any whitespace
//   (CRLF works); the name after solid/endsolid is the rest of its line; several solids in one
//   file are merged. The file's normals are ignored (orientation comes from the winding), so a
//   normal may even be "nan"; it must still be three numbers. Corners are welded by exact
//   (scaled) coordinates with weld().
//
// OBJ
//   Read: "v x y z" with an optional w (ignored) or "r g b" vertex colours (ignored); "f" (or
//   the obsolete "fo") with corners i, i/j, i//k or i/j/k, negative indices counting back from
//   the last vertex defined before the line; polygons of more than 3 corners are fan-
//   triangulated around their first corner. Positive indices are checked against the file's
//   final vertex count (forward references are legal). '#' starts a comment anywhere on a line.
//   Ignored, since they cannot change the polygonal shape: vt vn vp g o s usemtl mtllib l p and
//   the display attributes lod bevel c_interp d_interp usemap maplib shadow_obj trace_obj mg.
//   Refused with file:line: free-form geometry (curv, surf, ...) and any other statement, since a
//   statement not understood might carry geometry and skipping it would load another shape.
//   The file's vertex list and indexing are kept as they are: no welding, and unreferenced
//   vertices stay, so mesh -> OBJ -> mesh is exact.
#pragma once

#include <filesystem>
#include <string_view>

#include "tridem/core/result.hpp"
#include "tridem/geometry/triangle_mesh.hpp"

namespace tridem {

// Parses an STL or OBJ held in memory; `name` is used in messages. Coordinates are multiplied by
// `scale` (finite and > 0, else an error). STL corners are welded by exact coordinates (weld()).
// Never reads outside `bytes`; no triangles (including an empty input) is an error.
Result<TriangleMesh> parse_stl(std::string_view bytes, std::string_view name, double scale = 1.0);
Result<TriangleMesh> parse_obj(std::string_view text, std::string_view name, double scale = 1.0);

// Loads by extension (.stl or .obj, case-insensitive). Files larger than 2 GiB are refused.
// Does not validate the mesh as a solid: call validate_solid for that.
Result<TriangleMesh> load_mesh(const std::filesystem::path& path, double scale = 1.0);

// Writers. The file is written to a temporary name in the same folder, flushed (fsync) and
// renamed, so it is never half-written; on failure the temporary file is removed. A mesh the
// loaders would refuse (no triangles, non-finite vertex, index out of range) is refused.
// ASCII STL and OBJ write 17 significant digits, so doubles read back exactly. Binary STL is
// float32 by format: coordinates are rounded to the nearest float (and a coordinate beyond the
// float range is refused); its header reads "binary STL written by tridem <version>".
enum class StlFormat { binary, ascii };
Result<void> write_stl(const TriangleMesh& mesh, const std::filesystem::path& path,
                       StlFormat format = StlFormat::binary);
Result<void> write_obj(const TriangleMesh& mesh, const std::filesystem::path& path);
// By extension: .stl (binary) or .obj, case-insensitive.
Result<void> write_mesh(const TriangleMesh& mesh, const std::filesystem::path& path);

}  // namespace tridem
