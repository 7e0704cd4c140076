// BroadPhase: candidate particle pairs from bounding spheres, as a Verlet list over a
// multilevel hashed grid (SPEC §2: linear in N, robust to polydisperse sizes).
//
// What it returns. Each particle i is a bounding sphere: centre c_i and radius r_i about it (a
// sphere's radius; a mesh's largest vertex distance from its centre of mass). At a rebuild the
// list holds every pair i < j with
//     |c_i - c_j| < r_i + r_j + range + skin          (evaluated as d^2 < reach^2)
// and no other, sorted lexicographically, so its order depends on the input alone (SPEC §5).
//
// The guarantee (Verlet 1967; Allen & Tildesley, Computer Simulation of Liquids §5.1). update()
// rebuilds only when some particle has moved more than skin/2 from where it was at the last
// rebuild (or the particle count, a radius or the range changed). Until then each centre is
// within skin/2 of its reference, so a pair can have closed in by at most skin, and the stored
// list contains every pair with |c_i - c_j| < r_i + r_j + range at the current positions. The
// list may also hold pairs that are now far apart; the narrow phase rejects those.
// `range` is one number for all pairs: pass the largest contact range of any material pair.
//
// How (Ogarko & Luding, "A fast multilevel algorithm for contact detection of arbitrarily
// polydisperse objects", Comput. Phys. Commun. 183, 2012). A particle's level is
// floor(log2(q_i / q_min)) with q_i = 2 r_i + range + skin, so levels double in cell size and a
// level's cells (edge: the largest q in it) hold its particles at about one per cell whatever
// the size spread. Each particle sits in one cell of its own level and searches
//  - its own level over a half shell: the later (higher-id) particles of its cell, then the
//    cells after its own in (z, y, x) order within its reach, so a same-level pair is found
//    once, from the particle whose cell comes first;
//  - every coarser level, all partners, over the 2-3 cells per axis its reach there touches.
//    A cross-level pair is thus found once, from its smaller member, whose search into a coarse
//    grid is a few cells, never from the big one, whose search into a fine grid would be
//    thousands.
// A search's cells are those between the cells of c - h and c + h (h: the largest reach into
// that level, padded by 1e-12 relative); rounding is monotone, so this holds in floating point
// for any coordinates, not only in exact arithmetic.
// Cells are hashed, so memory is O(N) however far apart the particles are: a table of 2^k >= 2N
// buckets filled by a counting sort, each bucket listing its occupied cells. The hash of cell
// (x, y, z) is a mixed hash of the row (y, z, level) plus x, so a row's cells sit in consecutive
// buckets and one search row is one contiguous read. Particles are visited in Morton order, so
// the cells they read stay in cache. The found pairs are put in order by a counting sort on the
// first id. Everything is O(N + pairs); buffers are kept between rebuilds, so after warm-up a
// rebuild allocates only if N or the pair count grows. With set_threads(T > 1) and from 512
// particles, the displacement check and the pair search run on T OpenMP threads (each searches
// from one stretch of the Morton order into its own list); the grid and the sort stay serial.
// The list is the same for any T: only who found a pair differs, and the sort erases that.
// (A scene where all particles overlap has N^2 pairs; then the list, not the search, is N^2.)
//
// A particle with a non-finite centre, or a radius that is negative or non-finite, is left out
// (it gets no pairs) and counted in skipped_count(); the world reports such particles itself.
#pragma once

#include <bit>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "tridem/core/result.hpp"
#include "tridem/math/vec3.hpp"

namespace tridem {

class BroadPhase {
 public:
  using Pair = std::pair<std::uint32_t, std::uint32_t>;

  // skin > 0 and range >= 0, both finite (asserted; create() checks them for user input).
  explicit BroadPhase(double skin, double range = 0.0);
  static Result<BroadPhase> create(double skin, double range = 0.0);

  // Sets the contact range ε (>= 0, asserted). A changed range forces a rebuild on the next
  // update().
  void set_range(double range);
  double range() const { return range_; }
  // Threads for update() and rebuild() (>= 1, asserted; default 1). Speed only: the list does not
  // depend on it.
  void set_threads(int threads);
  int threads() const { return threads_; }
  double skin() const { return skin_; }

  // Rebuilds the list if some particle moved more than skin/2 since the last rebuild, or the
  // count or a radius (bitwise) or the range changed, or on the first call; returns whether it
  // rebuilt. centres and radii have one entry per particle (fewer than 2^32).
  bool update(std::span<const Vec3> centres, std::span<const double> radii);
  // The same check one particle at a time, for a caller that reads the centres anyway (the
  // world, as it gathers them): whether particle i at `centre`, of `radius`, keeps the list
  // (update() would not rebuild for it). Only while holds_count(n) for the caller's n.
  bool holds_count(std::size_t n) const { return valid_ && n == ref_centres_.size(); }
  bool holds(std::size_t i, const Vec3& centre, double radius) const {
    return !moved(i, centre, radius);
  }
  // update() when the caller found every particle held (holds, for all i < n, with
  // holds_count(n)): no second pass over them. Otherwise as update().
  bool update(std::span<const Vec3> centres, std::span<const double> radii, bool all_held);

  // Rebuilds now, with these positions as the new references. Also the way to resume from a
  // checkpoint (SPEC §5): rebuild(saved reference_centres(), saved reference_radii()) gives
  // back the same list, and the next update() measures displacements from the same points.
  void rebuild(std::span<const Vec3> centres, std::span<const double> radii);
  // Forces a rebuild on the next update().
  void invalidate() { valid_ = false; }

  // The candidate pairs (i < j), sorted lexicographically.
  const std::vector<Pair>& pairs() const { return pairs_; }

  // Positions and radii at the last rebuild (for checkpoints).
  std::span<const Vec3> reference_centres() const { return ref_centres_; }
  std::span<const double> reference_radii() const { return ref_radii_; }

  // Counters for profiling.
  std::uint64_t update_count() const { return update_count_; }
  std::uint64_t rebuild_count() const { return rebuild_count_; }
  std::size_t pair_count() const { return pairs_.size(); }
  // At the last rebuild: the non-empty levels, the sphere-sphere distance tests made, and the
  // particles left out.
  int level_count() const { return level_count_; }
  std::uint64_t distance_test_count() const { return distance_tests_; }
  std::size_t skipped_count() const { return skipped_; }

 private:
  struct Cell {
    std::int64_t x, y, z;
    std::int32_t level;
    friend bool operator==(const Cell&, const Cell&) = default;
  };
  // An occupied cell: its key and its particles' slots [begin, end) in the sorted arrays.
  struct CellRange {
    Cell key;
    std::uint32_t begin, end;
  };
  struct Level {
    double cell_size = 0.0, inv_cell_size = 0.0;
    double max_radius = 0.0;
    Vec3 lo{}, hi{};  // box of the level's centres: a search that misses it skips the level
    std::size_t count = 0;
  };

  void build_grid(std::span<const Vec3> centres, std::span<const double> radii);
  void order_visits();
  void find_pairs();
  // Appends to `out` (cleared first) the pairs found from the slots `visits`; returns the
  // distance tests made.
  std::uint64_t find_pairs_of(std::span<const std::uint32_t> visits, std::vector<Pair>& out) const;
  bool threaded(std::size_t n) const;
  void sort_pairs(std::size_t n);
  Cell cell_of(const Vec3& c, int level) const;
  template <class F>
  void scan_row(std::int64_t y, std::int64_t z, std::int32_t level, std::int64_t x_lo,
                std::int64_t x_hi, F&& visit) const;

  double skin_ = 0.0, range_ = 0.0;
  int threads_ = 1;
  // Verlet criterion: the list holds while every particle is within skin/2 of its reference.
  // Bitwise on the radius, so that a NaN radius left out at the rebuild does not force one every
  // step; !(<=) also catches a NaN centre, except for a particle that was left out and is still
  // not finite.
  bool moved(std::size_t i, const Vec3& centre, double radius) const {
    if (std::bit_cast<std::uint64_t>(radius) != std::bit_cast<std::uint64_t>(ref_radii_[i]))
      return true;
    const double half_skin = 0.5 * skin_;
    const double d2 = norm2(centre - ref_centres_[i]);
    return !(d2 <= half_skin * half_skin) && (level_of_[i] >= 0 || is_finite(centre));
  }
  bool valid_ = false;

  std::vector<Vec3> ref_centres_;
  std::vector<double> ref_radii_;
  std::vector<Pair> pairs_;

  // Grid, rebuilt in place. A table of 2^k buckets; bucket b holds the occupied cells
  // cells_[bucket_cell_start_[b], bucket_cell_start_[b + 1]), and each cell its particles.
  std::vector<Level> levels_;
  std::vector<std::int32_t> level_of_;            // by particle; -1 when left out
  std::vector<Cell> cell_by_id_;                  // by particle
  std::vector<std::uint64_t> bucket_of_;          // by particle
  std::vector<std::uint32_t> bucket_start_;       // particle counting-sort offsets, buckets + 1
  std::vector<std::uint32_t> order_;              // particle ids sorted by (bucket, cell, id)
  std::vector<std::uint32_t> bucket_cell_start_;  // buckets + 1
  std::vector<CellRange> cells_;
  std::uint64_t bucket_mask_ = 0;
  // Particles in cell order, with copies of what the search reads, contiguous for the cache.
  std::vector<std::uint32_t> sorted_id_;
  std::vector<Vec3> sorted_centre_;
  std::vector<double> sorted_radius_;
  std::vector<std::uint32_t> slot_cell_;  // by slot: its cell in cells_
  // Slots in the order the search visits them (Morton order), and radix-sort scratch.
  std::vector<std::uint32_t> visit_order_, visit_scratch_, morton_, morton_scratch_;
  // As found by each thread, before sorting (one list per thread asked for).
  std::vector<std::vector<Pair>> thread_pairs_ = std::vector<std::vector<Pair>>(1);
  std::vector<std::size_t> first_count_;  // counting-sort offsets by first id

  std::uint64_t update_count_ = 0, rebuild_count_ = 0, distance_tests_ = 0;
  int level_count_ = 0;
  std::size_t skipped_ = 0;
};

}  // namespace tridem
