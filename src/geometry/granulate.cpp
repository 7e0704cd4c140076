// Granulates (SPEC §1): convex hulls of random points around a sphere, grown to an exact
// triangle count, by Qhull (Barber, Dobkin & Huhdanpaa, ACM TOMS 22(4), 1996), reentrant C API.
#include "tridem/geometry/generators.hpp"

#include <libqhull_r/qhull_ra.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "tridem/geometry/mass_properties.hpp"
#include "tridem/math/random.hpp"

namespace tridem {

namespace {

// The growth (make_granulate_hull): each round adds the missing number of points to the current
// hull vertices and takes the hull again; points that fall inside are dropped. That converges in
// a few rounds for the triangle counts of SPEC §6 (measured over 2000 seeds: at most 4 rounds for
// 20 triangles, 15 for 60, 17 for 100). For large counts it crawls: the hull of N points near a
// sphere has only ~5 sqrt(N) vertices (measured; Renyi-Sulanke: ~N^((d-1)/(d+1)) in a ball), so
// ~(V/5)^2 points must be drawn in all. Past kPlainRounds rounds each round therefore draws at
// least a quarter of all points drawn so far (geometric growth, ~log N more rounds), and an
// overshoot is cut back to the oldest `target` hull vertices (a subset of points in convex
// position is in convex position).
constexpr int kPlainRounds = 16;
// Bounds a pathological run only (measured: 20 rounds for 1000 triangles, 31 for 20000).
constexpr int kMaxRounds = 64;
// At most this many new points in one round (memory: Qhull needs ~60 bytes a point).
constexpr std::size_t kMaxDrawsPerRound = std::size_t{1} << 22;
// The largest triangle count accepted: 20000 triangles take ~2 s (4e6 points drawn).
constexpr int kMaxTriangles = 20000;

// Qhull writes its messages to a FILE: a temporary file keeps them off stdout/stderr, and
// its first line goes into the error message should every round fail.
class MessageFile {
 public:
  MessageFile() : file_(std::tmpfile()) {
    if (!file_) file_ = std::fopen("/dev/null", "w");
  }
  ~MessageFile() {
    if (file_) std::fclose(file_);
  }
  MessageFile(const MessageFile&) = delete;
  MessageFile& operator=(const MessageFile&) = delete;
  FILE* get() const { return file_; }
  // Qhull's error line ("QH6154 qhull precision error: ..."), or empty.
  std::string error_line() const {
    if (!file_ || std::fflush(file_) != 0) return {};
    std::rewind(file_);
    std::string found;
    char buf[512];
    while (found.empty() && std::fgets(buf, sizeof buf, file_)) {
      if (std::string_view(buf).starts_with("QH")) found = buf;
    }
    std::fseek(file_, 0, SEEK_END);
    while (!found.empty() && (found.back() == '\n' || found.back() == '\r')) found.pop_back();
    return found;
  }

 private:
  FILE* file_;
};

struct Hull {
  std::vector<int> vertices;                  // indices into the input points
  std::vector<std::array<int, 3>> triangles;  // indices into the input points
};

// The convex hull of pts, or false when Qhull fails (a flat set) or the hull is not a
// triangulated polyhedron with F = 2V - 4 (Qhull merged nearly coplanar facets into a polygon):
// the caller then draws other points rather than triangulating a flat facet into slivers.
bool convex_hull(const std::vector<Vec3>& pts, FILE* messages, Hull& out) {
  std::vector<coordT> coords;
  coords.reserve(3 * pts.size());
  for (const Vec3& p : pts) coords.insert(coords.end(), {p.x, p.y, p.z});
  qhT qh_qh;
  qhT* qh = &qh_qh;
  QHULL_LIB_CHECK
  qh_zero(qh, messages);
  char command[] = "qhull";  // default options: 3-d hull, precision merging of coplanar facets
  const int exitcode = qh_new_qhull(qh, 3, static_cast<int>(pts.size()), coords.data(), False,
                                    command, nullptr, messages);
  bool ok = exitcode == 0;
  out.vertices.clear();
  out.triangles.clear();
  if (ok) {
    vertexT* vertex;
    vertexT** vertexp;
    facetT* facet;
    FORALLvertices { out.vertices.push_back(qh_pointid(qh, vertex->point)); }
    FORALLfacets {
      if (qh_setsize(qh, facet->vertices) != 3) {
        ok = false;
        break;
      }
      std::array<int, 3> t{};
      int k = 0;
      FOREACHvertex_(facet->vertices) {
        t[static_cast<std::size_t>(k++)] = qh_pointid(qh, vertex->point);
      }
      out.triangles.push_back(t);
    }
    ok = ok && out.vertices.size() >= 4 && out.triangles.size() == 2 * out.vertices.size() - 4;
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong = 0, totlong = 0;
  qh_memfreeshort(qh, &curlong, &totlong);
  return ok;
}

Result<void> check_params(const GranulateParams& p) {
  if (!(std::isfinite(p.radius) && p.radius > 0.0))
    return Error{"granulate: radius must be finite and > 0, not " + std::to_string(p.radius)};
  if (p.triangles < 4)
    return Error{"granulate: triangles must be at least 4 (a tetrahedron), not " +
                 std::to_string(p.triangles)};
  if (p.triangles > kMaxTriangles)
    return Error{"granulate: triangles must be at most " + std::to_string(kMaxTriangles) +
                 ", not " + std::to_string(p.triangles)};
  if (p.triangles % 2 != 0)
    return Error{
        "granulate: triangles must be even: a triangulated convex polyhedron with V "
        "vertices has 2V - 4 triangles, so " +
        std::to_string(p.triangles) + " is impossible"};
  if (p.volume && !(std::isfinite(*p.volume) && *p.volume > 0.0))
    return Error{"granulate: volume must be finite and > 0, not " + std::to_string(*p.volume)};
  return {};
}

}  // namespace

Result<TriangleMesh> make_granulate_hull(const GranulateParams& params) {
  if (Result<void> ok = check_params(params); !ok) return ok.error();
  const std::size_t target = static_cast<std::size_t>(params.triangles) / 2 + 2;  // V = (T+4)/2

  Random rng(params.seed);
  MessageFile messages;
  if (!messages.get()) return Error{"granulate: cannot open a temporary file for Qhull's messages"};
  std::vector<Vec3> kept;  // the vertices of the last hull (fewer than target)
  std::vector<Vec3> pts, verts;
  Hull hull;
  std::size_t drawn = 0;
  for (int round = 0; round < kMaxRounds; ++round) {
    pts = kept;
    const std::size_t deficit = target - kept.size();
    const std::size_t draws =
        round < kPlainRounds ? deficit : std::min(std::max(deficit, drawn / 4), kMaxDrawsPerRound);
    drawn += draws;
    for (std::size_t i = 0; i < draws; ++i) {
      const Vec3 u = rng.unit_vector();
      pts.push_back(rng.uniform(0.75, 1.0) * params.radius * u);
    }
    if (!convex_hull(pts, messages.get(), hull)) continue;  // a degenerate draw: draw again
    // The hull vertices, in the order the points were drawn.
    std::sort(hull.vertices.begin(), hull.vertices.end());
    verts.clear();
    for (int v : hull.vertices) verts.push_back(pts[static_cast<std::size_t>(v)]);
    if (verts.size() > target) verts.resize(target);  // the oldest: still in convex position
    if (verts.size() < target) {
      kept = verts;
      continue;
    }
    if (pts.size() != target) {
      // Points were dropped or cut: triangulate the target points alone.
      pts = verts;
      if (!convex_hull(pts, messages.get(), hull) || hull.vertices.size() != target) {
        // Round-off made Qhull see a cut-back point as coplanar: keep the rest and go on.
        kept.assign(verts.begin(), verts.end() - 1);
        continue;
      }
    }

    // Now pts holds target points, every one a vertex of `hull`. A canonical mesh: vertices in
    // the order the points were drawn, each triangle starting at its smallest index, triangles
    // sorted, so the result depends on the points only and not on Qhull's facet order.
    TriangleMesh mesh;
    mesh.vertices = pts;
    Vec3 inside{0, 0, 0};  // the vertex mean lies strictly inside a convex polyhedron
    for (const Vec3& p : pts) inside += p;
    inside /= static_cast<double>(pts.size());
    for (const auto& t : hull.triangles) {
      std::array<std::uint32_t, 3> tri{static_cast<std::uint32_t>(t[0]),
                                       static_cast<std::uint32_t>(t[1]),
                                       static_cast<std::uint32_t>(t[2])};
      const Vec3 &a = pts[tri[0]], &b = pts[tri[1]], &c = pts[tri[2]];
      // Outward: the area normal points away from the interior point (convexity makes the
      // sign of this one dot product decisive for every face).
      if (dot(cross(b - a, c - a), a - inside) < 0.0) std::swap(tri[1], tri[2]);
      std::rotate(tri.begin(), std::min_element(tri.begin(), tri.end()), tri.end());
      mesh.triangles.push_back(tri);
    }
    std::sort(mesh.triangles.begin(), mesh.triangles.end());
    return mesh;
  }
  const std::string why = messages.error_line();
  return Error{"granulate: no hull with " + std::to_string(params.triangles) + " triangles after " +
               std::to_string(kMaxRounds) + " rounds (seed " + std::to_string(params.seed) + ")" +
               (why.empty() ? "" : "; Qhull: " + why)};
}

Result<TriangleMesh> make_granulate(const GranulateParams& params) {
  Result<TriangleMesh> hull = make_granulate_hull(params);
  if (!hull) return hull;
  TriangleMesh mesh = std::move(hull).value();
  const MassProperties mp = mass_properties(mesh);
  // Scale about the centre of mass: x -> s (x - c), s = (V / V0)^(1/3), which also puts the
  // centre of mass at the origin.
  const double s = params.volume ? std::cbrt(*params.volume / mp.volume) : 1.0;
  for (Vec3& p : mesh.vertices) p = s * (p - mp.center_of_mass);
  return mesh;
}

}  // namespace tridem
