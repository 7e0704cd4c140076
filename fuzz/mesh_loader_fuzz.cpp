// libFuzzer entry point for the mesh parsers (built with -DTRIDEM_FUZZ=ON and clang). Every input
// goes through both parsers; besides crashes and sanitizer reports, a result that breaks the
// parsers' contract aborts: a mesh must have triangles, indices in range and finite
// coordinates; an error must have a message starting with the name given.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "tridem/io/mesh_io.hpp"

namespace {

void check(const tridem::Result<tridem::TriangleMesh>& r, std::string_view name) {
  if (!r) {
    const std::string& m = r.error().message;
    if (m.size() <= name.size() || m.compare(0, name.size(), name) != 0) {
      std::fprintf(stderr, "bad error message: %s\n", m.c_str());
      std::abort();
    }
    return;
  }
  if (r->triangles.empty()) {
    std::fprintf(stderr, "mesh without triangles\n");
    std::abort();
  }
  for (const auto& t : r->triangles)
    for (std::uint32_t v : t)
      if (v >= r->vertices.size()) {
        std::fprintf(stderr, "index %u out of range (%zu vertices)\n", v, r->vertices.size());
        std::abort();
      }
  for (const tridem::Vec3& v : r->vertices)
    if (!tridem::is_finite(v)) {
      std::fprintf(stderr, "non-finite vertex\n");
      std::abort();
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  // The last byte picks a scale, so the overflow-after-scaling paths are reached as well.
  constexpr double scales[] = {1.0, 1.0, 1.0, 1.0, 2.5, 1e-300, 1e300, 1e-30};
  const double scale = size > 0 ? scales[data[size - 1] % 8] : 1.0;
  check(tridem::parse_stl(bytes, "fuzz.stl", scale), "fuzz.stl");
  check(tridem::parse_obj(bytes, "fuzz.obj", scale), "fuzz.obj");
  return 0;
}
