// Mesh validation: passes over the triangles and a bucket sort of the directed edges (O(n)).
#include "tridem/geometry/mesh_validation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <locale>
#include <sstream>
#include <vector>

namespace tridem {

namespace {

// A triangle is degenerate when twice its area, |(b - a) x (c - a)|, is below this fraction of
// d^2, d being the diagonal of the bounding box of the referenced vertices. Why this value: the
// floating-point cross product of two edges no longer than d carries an absolute error of about
// 2 eps d^2 = 4.4e-16 d^2 (each product and difference rounds once, Higham 2002 §3.1), so a
// triangle at 1e-12 d^2 (~2000 times that error) has a normal whose direction is uncertain by
// ~4e-4 rad, and below that the normal is increasingly noise. Contact normals come from these
// triangles, so such a triangle is refused. Real meshes are far above it: a 10^6-triangle sphere
// has triangles of ~3e-6 d^2, and a CAD sliver a million times thinner still passes.
constexpr double kDegenerateAreaFactor = 1e-12;

// The signed volume is zero when |V| <= kZeroVolumeFactor * S * d (S the surface area). Why:
// with the reference point inside the bounding box each term a.(b x c)/6 is rounded to about
// 3 eps d |b x c| / 6, and summing |b x c| / 2 over the triangles gives S, so the whole sum is
// uncertain by a few eps * S * d ~ 1e-15 S d. A flat mesh (true volume 0) therefore lands below
// 1e-12 S d, while a real plate of thickness t has V / (S d) ~ t / (3 d), so only a solid thinner
// than ~3e-12 of its own size is called flat.
constexpr double kZeroVolumeFactor = 1e-12;

// One directed edge of one triangle, filed under its smaller vertex.
struct EdgeUse {
  std::uint32_t hi;     // the larger vertex index
  std::uint32_t tri;    // the triangle
  std::uint32_t along;  // 1 when the edge runs from the smaller to the larger vertex index
};

std::string plural(std::size_t n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

}  // namespace

MeshCheck check_mesh(const TriangleMesh& mesh) {
  MeshCheck check;
  const std::size_t nv = mesh.vertices.size();
  const std::size_t nt = mesh.triangles.size();

  // --- Vertices: non-finite coordinates. ---
  std::size_t first_non_finite = 0;
  for (std::size_t i = 0; i < nv; ++i) {
    if (!is_finite(mesh.vertices[i])) {
      if (check.non_finite_vertices++ == 0) first_non_finite = i;
    }
  }

  // --- Indices: past the vertex array. A triangle with a bad index is left out of every
  // geometric and topological test below (there is nothing to measure). ---
  std::vector<unsigned char> usable(nt, 1);
  std::size_t bad_tri = 0, bad_corner = 0;
  std::uint32_t bad_value = 0;
  for (std::size_t t = 0; t < nt; ++t) {
    for (std::size_t k = 0; k < 3; ++k) {
      const std::uint32_t v = mesh.triangles[t][k];
      if (v >= nv) {
        if (check.bad_indices++ == 0) bad_tri = t, bad_corner = k, bad_value = v;
        usable[t] = 0;
      }
    }
  }

  // --- Bounding box of the finite referenced vertices: the length scale of the thresholds. ---
  Vec3 lo{0, 0, 0}, hi{0, 0, 0};
  bool any = false;
  for (std::size_t t = 0; t < nt; ++t) {
    if (!usable[t]) continue;
    for (std::uint32_t v : mesh.triangles[t]) {
      const Vec3& p = mesh.vertices[v];
      if (!is_finite(p)) continue;
      lo = any ? cwise_min(lo, p) : p;
      hi = any ? cwise_max(hi, p) : p;
      any = true;
    }
  }
  const double diag2 = norm2(hi - lo);
  const double diag = std::sqrt(diag2);
  // The reference point for the signed volume: the box centre keeps every lever arm below d
  // (the error estimate of kZeroVolumeFactor relies on it) and avoids cancellation for a mesh
  // far from the origin.
  const Vec3 ref = 0.5 * (lo + hi);

  // --- Triangles: degeneracy, signed volume (divergence theorem: V = sum a.(b x c) / 6 over
  // the triangles, about any reference point), surface area. ---
  std::size_t degenerate_tri = 0;
  bool degenerate_repeated = false;
  double degenerate_area = 0.0;
  double six_volume = 0.0, twice_area = 0.0;
  for (std::size_t t = 0; t < nt; ++t) {
    if (!usable[t]) continue;
    const auto& tri = mesh.triangles[t];
    const Vec3& a = mesh.vertices[tri[0]];
    const Vec3& b = mesh.vertices[tri[1]];
    const Vec3& c = mesh.vertices[tri[2]];
    const bool repeated = tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0];
    if (!is_finite(a) || !is_finite(b) || !is_finite(c)) {
      if (repeated && check.degenerate_triangles++ == 0) {
        degenerate_tri = t, degenerate_repeated = true;
      }
      continue;
    }
    const Vec3 n = cross(b - a, c - a);
    const double n_len = norm(n);
    twice_area += n_len;
    six_volume += dot(a - ref, cross(b - ref, c - ref));
    if (repeated || !(n_len > kDegenerateAreaFactor * diag2)) {
      if (check.degenerate_triangles++ == 0) {
        degenerate_tri = t, degenerate_repeated = repeated, degenerate_area = 0.5 * n_len;
      }
    }
  }
  check.signed_volume = six_volume / 6.0;
  const double surface = 0.5 * twice_area;

  // --- Edges: every directed edge, gathered by its undirected pair (lo, hi): a counting sort on
  // lo (O(n + V)), then a sort of each bucket, ~6 edges a vertex, on (hi, triangle), which
  // also makes "first" below the same on every platform. ---
  auto for_each_edge = [&](auto&& f) {
    for (std::size_t t = 0; t < nt; ++t) {
      if (!usable[t]) continue;
      const auto& tri = mesh.triangles[t];
      for (std::size_t k = 0; k < 3; ++k) {
        const std::uint32_t u = tri[k], v = tri[(k + 1) % 3];
        if (u == v) continue;  // a repeated index: no edge (already counted as degenerate)
        f(std::min(u, v), EdgeUse{std::max(u, v), static_cast<std::uint32_t>(t),
                                  static_cast<std::uint32_t>(u < v)});
      }
    }
  };
  std::vector<std::size_t> start(nv + 1, 0);
  for_each_edge([&](std::uint32_t lo_v, const EdgeUse&) { ++start[lo_v + 1]; });
  for (std::size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<EdgeUse> edges(start[nv]);
  {
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for_each_edge([&](std::uint32_t lo_v, const EdgeUse& e) { edges[fill[lo_v]++] = e; });
  }
  std::uint32_t boundary_lo = 0, boundary_hi = 0, non_manifold_lo = 0, non_manifold_hi = 0;
  std::uint32_t misoriented_lo = 0, misoriented_hi = 0;
  std::size_t boundary_tri = 0, non_manifold_uses = 0, misoriented_t0 = 0, misoriented_t1 = 0;
  for (std::size_t v = 0; v < nv; ++v) {
    const auto first = edges.begin() + static_cast<std::ptrdiff_t>(start[v]);
    const auto last = edges.begin() + static_cast<std::ptrdiff_t>(start[v + 1]);
    std::sort(first, last, [](const EdgeUse& x, const EdgeUse& y) {
      return x.hi != y.hi ? x.hi < y.hi : (x.tri != y.tri ? x.tri < y.tri : x.along < y.along);
    });
    const auto lo_v = static_cast<std::uint32_t>(v);
    for (std::size_t i = start[v]; i < start[v + 1];) {
      std::size_t j = i;
      std::size_t along = 0;
      while (j < start[v + 1] && edges[j].hi == edges[i].hi) along += edges[j++].along;
      const std::size_t uses = j - i;
      const std::uint32_t hi_v = edges[i].hi;
      if (uses == 1) {
        if (check.boundary_edges++ == 0)
          boundary_lo = lo_v, boundary_hi = hi_v, boundary_tri = edges[i].tri;
      } else if (uses > 2) {
        if (check.non_manifold_edges++ == 0)
          non_manifold_lo = lo_v, non_manifold_hi = hi_v, non_manifold_uses = uses;
      } else if (along != 1) {
        if (check.misoriented_edges++ == 0) {
          misoriented_lo = lo_v, misoriented_hi = hi_v;
          misoriented_t0 = edges[i].tri, misoriented_t1 = edges[i + 1].tri;
        }
      }
      i = j;
    }
  }
  check.closed = nt > 0 && check.bad_indices == 0 && check.boundary_edges == 0 &&
                 check.non_manifold_edges == 0 && check.misoriented_edges == 0;

  // --- The first defect, in a fixed priority: each later test presumes the earlier ones pass.
  std::ostringstream msg;
  msg.imbue(std::locale::classic());  // "1234.5", whatever the global locale
  msg.precision(6);
  const double zero_volume = kZeroVolumeFactor * surface * diag;
  if (nt == 0 || nv == 0) {
    msg << "empty: " << (nt == 0 ? "no triangles" : "no vertices");
  } else if (check.bad_indices > 0) {
    msg << "bad index: " << plural(check.bad_indices, "index", "indices") << " past the "
        << plural(nv, "vertex", "vertices") << " (first: triangle " << bad_tri << ", corner "
        << bad_corner << ", index " << bad_value << ")";
  } else if (check.non_finite_vertices > 0) {
    msg << "non-finite: " << plural(check.non_finite_vertices, "vertex", "vertices")
        << " with NaN or infinite coordinates (first: vertex " << first_non_finite << ")";
  } else if (check.degenerate_triangles > 0) {
    msg << "degenerate: " << plural(check.degenerate_triangles, "triangle", "triangles")
        << " (first: triangle " << degenerate_tri;
    if (degenerate_repeated) {
      msg << ", a repeated vertex index)";
    } else {
      msg << ", area " << degenerate_area << " below " << 0.5 * kDegenerateAreaFactor
          << " * bounding-box diagonal^2)";
    }
  } else if (check.non_manifold_edges > 0) {
    msg << "non-manifold: " << plural(check.non_manifold_edges, "edge", "edges")
        << " shared by more than two triangles (first between vertices " << non_manifold_lo
        << " and " << non_manifold_hi << ", used " << non_manifold_uses << " times)";
  } else if (check.boundary_edges > 0) {
    msg << "open: " << plural(check.boundary_edges, "boundary edge", "boundary edges")
        << " (first between vertices " << boundary_lo << " and " << boundary_hi << ", in triangle "
        << boundary_tri << ")";
  } else if (check.misoriented_edges > 0) {
    msg << "misoriented: " << plural(check.misoriented_edges, "edge", "edges")
        << " used twice in the same direction (first between vertices " << misoriented_lo << " and "
        << misoriented_hi << ", by triangles " << misoriented_t0 << " and " << misoriented_t1
        << ")";
  } else if (check.signed_volume < -zero_volume) {
    msg << "inverted: normals point inward (signed volume " << check.signed_volume << ")";
  } else if (!(std::abs(check.signed_volume) > zero_volume)) {
    msg << "zero volume: signed volume " << check.signed_volume << " is negligible (below "
        << kZeroVolumeFactor << " * surface area * bounding-box diagonal)";
  }
  check.defect = msg.str();
  return check;
}

Result<void> validate_solid(const TriangleMesh& mesh, std::string_view source) {
  MeshCheck check = check_mesh(mesh);
  if (check.defect.empty()) return {};
  return Error{std::string(source) + ": " + check.defect};
}

}  // namespace tridem
