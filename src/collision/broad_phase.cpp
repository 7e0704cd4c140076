// BroadPhase: Verlet list over a multilevel hashed grid (see broad_phase.hpp for the method).
#include "tridem/collision/broad_phase.hpp"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cmath>
#include <iterator>
#include <limits>
#include <string>

#include <omp.h>

namespace tridem {

namespace {

// Cell coordinates are clamped to +-2^52 so that the conversion to an integer is defined for any
// finite centre; clamped particles share edge cells, which only costs distance tests.
constexpr double kMaxCell = 4503599627370496.0;  // 2^52
// Levels beyond this are merged into it (a 1 : 2^60 size spread); correctness does not depend
// on the level, only the cell count per search does.
constexpr int kMaxLevel = 60;
// Relative pad on a search's half-width, so that the cells searched cover every pair that the
// rounded test d^2 < reach^2 accepts (its rounding is a few ulps; this is 10^4 times more).
constexpr double kSearchPad = 1.0 + 1e-12;
// Particles from which the displacement check and the pair search run in threads (when asked
// for more than one): below, the threads' start-up costs more than they share. The same count
// as the world's per-body loops, so that the check reads each centre on the core that wrote it.
constexpr std::size_t kParallelParticles = 512;

std::int64_t cell_coordinate(double x, double inv_cell_size) {
  double v = std::floor(x * inv_cell_size);
  v = v > -kMaxCell ? v : -kMaxCell;  // written so that NaN (0 * inf) maps to an edge cell too
  v = v < kMaxCell ? v : kMaxCell;
  return static_cast<std::int64_t>(v);
}

// Bucket of a cell: a well-mixed hash of its row (y, z, level) plus x. Cells along a row fall in
// consecutive buckets, so a search's 2-3 cells along x are one stretch of the table (one read,
// see scan_row); rows themselves land at random, so clustered or far-flung particles still
// spread evenly over the table.
std::uint64_t hash_row(std::int64_t y, std::int64_t z, std::int32_t level) {
  // Large odd multipliers, then the MurmurHash3 finaliser so that the low bits (the bucket)
  // depend on every input bit.
  std::uint64_t h = static_cast<std::uint64_t>(y) * 0x9E3779B97F4A7C15ULL;
  h ^= static_cast<std::uint64_t>(z) * 0xC2B2AE3D27D4EB4FULL;
  h ^= static_cast<std::uint64_t>(static_cast<std::uint32_t>(level)) * 0x27D4EB2F165667C5ULL;
  h ^= h >> 33;
  h *= 0xFF51AFD7ED558CCDULL;
  h ^= h >> 33;
  return h;
}

std::uint64_t hash_cell(std::int64_t x, std::int64_t y, std::int64_t z, std::int32_t level) {
  return hash_row(y, z, level) + static_cast<std::uint64_t>(x);
}

// Spreads the low 10 bits of v to every third bit (Morton code, one axis).
std::uint32_t spread_bits(std::uint32_t v) {
  v &= 0x3ffu;
  v = (v | (v << 16)) & 0x030000ffu;
  v = (v | (v << 8)) & 0x0300f00fu;
  v = (v | (v << 4)) & 0x030c30c3u;
  v = (v | (v << 2)) & 0x09249249u;
  return v;
}

[[maybe_unused]] bool valid_input(double skin, double range) {
  return std::isfinite(skin) && skin > 0.0 && std::isfinite(range) && range >= 0.0;
}

}  // namespace

BroadPhase::BroadPhase(double skin, double range) : skin_(skin), range_(range) {
  assert(valid_input(skin, range));
}

Result<BroadPhase> BroadPhase::create(double skin, double range) {
  if (!(std::isfinite(skin) && skin > 0.0)) {
    return Error{"broad phase: skin must be finite and > 0, got " + std::to_string(skin)};
  }
  if (!(std::isfinite(range) && range >= 0.0)) {
    return Error{"broad phase: contact range must be finite and >= 0, got " +
                 std::to_string(range)};
  }
  return BroadPhase(skin, range);
}

void BroadPhase::set_threads(int threads) {
  assert(threads >= 1);
  threads_ = std::max(threads, 1);
  if (thread_pairs_.size() < static_cast<std::size_t>(threads_)) {
    thread_pairs_.resize(static_cast<std::size_t>(threads_));
  }
}

bool BroadPhase::threaded(std::size_t n) const { return threads_ > 1 && n >= kParallelParticles; }

void BroadPhase::set_range(double range) {
  assert(std::isfinite(range) && range >= 0.0);
  if (range != range_) valid_ = false;
  range_ = range;
}

bool BroadPhase::update(std::span<const Vec3> centres, std::span<const double> radii) {
  ++update_count_;
  assert(centres.size() == radii.size());
  const std::size_t n = centres.size();
  bool stale = !holds_count(n);
  const auto moved = [&](std::size_t i) { return this->moved(i, centres[i], radii[i]); };
  if (!stale && threaded(n)) {
    // The static shares of the caller's per-body loops over the same n: each thread reads the
    // centres it wrote. Every particle is checked (no early exit): the usual answer is "none".
    const auto count = static_cast<std::int64_t>(n);
#pragma omp parallel for schedule(static) num_threads(threads_) reduction(|| : stale)
    for (std::int64_t i = 0; i < count; ++i) stale = stale || moved(static_cast<std::size_t>(i));
  } else {
    for (std::size_t i = 0; i < n && !stale; ++i) stale = moved(i);
  }
  if (!stale) return false;
  rebuild(centres, radii);
  return true;
}

bool BroadPhase::update(std::span<const Vec3> centres, std::span<const double> radii,
                        bool all_held) {
  if (!all_held || !holds_count(centres.size())) return update(centres, radii);
  ++update_count_;
  return false;
}

void BroadPhase::rebuild(std::span<const Vec3> centres, std::span<const double> radii) {
  assert(centres.size() == radii.size());
  assert(centres.size() < std::size_t{0xffffffffu});
  ++rebuild_count_;
  // The inputs may be reference_centres() / reference_radii() themselves (assign() from a
  // vector's own elements is not allowed).
  if (centres.data() != ref_centres_.data()) ref_centres_.assign(centres.begin(), centres.end());
  if (radii.data() != ref_radii_.data()) ref_radii_.assign(radii.begin(), radii.end());
  build_grid(centres, radii);
  order_visits();
  find_pairs();
  sort_pairs(centres.size());
  valid_ = true;
}

BroadPhase::Cell BroadPhase::cell_of(const Vec3& c, int level) const {
  const double inv = levels_[static_cast<std::size_t>(level)].inv_cell_size;
  return {cell_coordinate(c.x, inv), cell_coordinate(c.y, inv), cell_coordinate(c.z, inv), level};
}

void BroadPhase::build_grid(std::span<const Vec3> centres, std::span<const double> radii) {
  const std::size_t n = centres.size();
  const double margin = range_ + skin_;
  level_of_.resize(n);
  skipped_ = 0;

  // Levels: q = 2r + margin is the cell edge a particle needs; levels double in q from the
  // smallest, so no level's cells are more than twice what its particles need.
  double q_min = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const double r = radii[i];
    const double q = 2.0 * r + margin;
    const bool ok = is_finite(centres[i]) && std::isfinite(r) && r >= 0.0 && std::isfinite(q);
    level_of_[i] = ok ? 0 : -1;
    if (ok) {
      q_min = std::min(q_min, q);
    } else {
      ++skipped_;
    }
  }
  levels_.clear();
  const std::size_t n_valid = n - skipped_;
  for (std::size_t i = 0; i < n; ++i) {
    if (level_of_[i] < 0) continue;
    const double r = radii[i];
    const double q = 2.0 * r + margin;
    // q >= q_min, so the ratio is >= 1 exactly (rounding is monotone) and ilogb >= 0.
    const int level = std::min(std::ilogb(q / q_min), kMaxLevel);
    level_of_[i] = level;
    if (static_cast<std::size_t>(level) >= levels_.size()) {
      levels_.resize(static_cast<std::size_t>(level) + 1);
    }
    Level& lv = levels_[static_cast<std::size_t>(level)];
    if (lv.count == 0) lv.lo = lv.hi = centres[i];
    lv.cell_size = std::max(lv.cell_size, q);
    lv.max_radius = std::max(lv.max_radius, r);
    lv.lo = cwise_min(lv.lo, centres[i]);
    lv.hi = cwise_max(lv.hi, centres[i]);
    ++lv.count;
  }
  level_count_ = 0;
  for (Level& lv : levels_) {
    if (lv.count == 0) continue;
    lv.inv_cell_size = 1.0 / lv.cell_size;
    ++level_count_;
  }

  // Table of 2^k >= 2 n buckets. Particles are counting-sorted by bucket (stable, so by id
  // inside a bucket); a bucket that holds several cells (a hash collision) is then sorted by
  // (cell, id), so that each cell's particles are one run.
  std::size_t table = 16;
  while (table < 2 * n_valid) table *= 2;
  bucket_mask_ = table - 1;
  cell_by_id_.resize(n);
  bucket_of_.resize(n);
  bucket_start_.assign(table + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (level_of_[i] < 0) continue;
    const Cell c = cell_of(centres[i], level_of_[i]);
    const std::uint64_t b = hash_cell(c.x, c.y, c.z, c.level) & bucket_mask_;
    cell_by_id_[i] = c;
    bucket_of_[i] = b;
    ++bucket_start_[b + 1];
  }
  for (std::size_t b = 0; b < table; ++b) bucket_start_[b + 1] += bucket_start_[b];
  order_.resize(n_valid);
  for (std::size_t i = 0; i < n; ++i) {
    if (level_of_[i] < 0) continue;
    order_[bucket_start_[bucket_of_[i]]++] = static_cast<std::uint32_t>(i);
  }
  // The scatter advanced each start to the next bucket's start: shift back.
  for (std::size_t b = table; b > 0; --b) bucket_start_[b] = bucket_start_[b - 1];
  bucket_start_[0] = 0;

  const auto cell_less = [this](std::uint32_t a, std::uint32_t b) {
    const Cell& ca = cell_by_id_[a];
    const Cell& cb = cell_by_id_[b];
    if (ca.level != cb.level) return ca.level < cb.level;
    if (ca.z != cb.z) return ca.z < cb.z;
    if (ca.y != cb.y) return ca.y < cb.y;
    if (ca.x != cb.x) return ca.x < cb.x;
    return a < b;
  };
  cells_.clear();
  bucket_cell_start_.resize(table + 1);
  for (std::size_t b = 0; b < table; ++b) {
    bucket_cell_start_[b] = static_cast<std::uint32_t>(cells_.size());
    const std::uint32_t begin = bucket_start_[b], end = bucket_start_[b + 1];
    if (begin == end) continue;
    bool one_cell = true;
    for (std::uint32_t k = begin + 1; k < end && one_cell; ++k) {
      one_cell = cell_by_id_[order_[k]] == cell_by_id_[order_[begin]];
    }
    if (!one_cell) std::sort(order_.begin() + begin, order_.begin() + end, cell_less);
    for (std::uint32_t k = begin; k < end; ++k) {
      const Cell& c = cell_by_id_[order_[k]];
      if (k == begin || !(c == cells_.back().key)) cells_.push_back({c, k, k});
      cells_.back().end = k + 1;
    }
  }
  bucket_cell_start_[table] = static_cast<std::uint32_t>(cells_.size());

  sorted_id_.resize(n_valid);
  sorted_centre_.resize(n_valid);
  sorted_radius_.resize(n_valid);
  slot_cell_.resize(n_valid);
  for (std::size_t c = 0; c < cells_.size(); ++c) {
    for (std::uint32_t k = cells_[c].begin; k < cells_[c].end; ++k) {
      slot_cell_[k] = static_cast<std::uint32_t>(c);
    }
  }
  for (std::size_t k = 0; k < n_valid; ++k) {
    const std::uint32_t i = order_[k];
    sorted_id_[k] = i;
    sorted_centre_[k] = centres[i];
    sorted_radius_[k] = radii[i];
  }
}

// Calls visit(slot) for each particle in the cells (x_lo..x_hi, y, z) of `level`. Those cells'
// buckets are consecutive (modulo the table), so their cells are one stretch of cells_ (two if
// it wraps around the table's end), read in one pass.
template <class F>
void BroadPhase::scan_row(std::int64_t y, std::int64_t z, std::int32_t level, std::int64_t x_lo,
                          std::int64_t x_hi, F&& visit) const {
  if (x_lo > x_hi) return;
  const std::uint64_t table = bucket_mask_ + 1;
  const std::uint64_t span = static_cast<std::uint64_t>(x_hi - x_lo) + 1;
  const auto scan = [&](std::uint32_t c_begin, std::uint32_t c_end) {
    for (std::uint32_t c = c_begin; c < c_end; ++c) {
      const CellRange& cell = cells_[c];
      if (cell.key.y != y || cell.key.z != z || cell.key.level != level || cell.key.x < x_lo ||
          cell.key.x > x_hi) {
        continue;  // another row hashed here
      }
      for (std::uint32_t k = cell.begin; k < cell.end; ++k) visit(k);
    }
  };
  if (span >= table) {  // wider than the table (never with cells sized by level): scan it all
    scan(0, static_cast<std::uint32_t>(cells_.size()));
    return;
  }
  const std::uint64_t b0 =
      (hash_row(y, z, level) + static_cast<std::uint64_t>(x_lo)) & bucket_mask_;
  const std::uint64_t b1 = b0 + span;  // one past the last bucket, unwrapped
  if (b1 <= table) {
    scan(bucket_cell_start_[b0], bucket_cell_start_[b1]);
  } else {
    scan(bucket_cell_start_[b0], bucket_cell_start_[table]);
    scan(bucket_cell_start_[0], bucket_cell_start_[b1 - table]);
  }
}

// The search visits particles in Morton (Z-curve) order of their centres on a 1024^3 grid over
// the scene, so consecutive particles are close at every scale: the cells they read, on every
// level, are mostly the ones just read, and stay in cache. (In table order, rows come in hash
// order and a fine particle's coarse-level cells are rarely reused.) LSD radix sort, 3 passes
// of 10 bits: O(N), stable, no allocation after warm-up. Only speed depends on this order.
void BroadPhase::order_visits() {
  const std::size_t n = sorted_id_.size();
  visit_order_.resize(n);
  visit_scratch_.resize(n);
  morton_.resize(n);
  morton_scratch_.resize(n);
  Vec3 lo{0, 0, 0}, hi{0, 0, 0};
  bool first = true;
  for (const Level& lv : levels_) {
    if (lv.count == 0) continue;
    lo = first ? lv.lo : cwise_min(lo, lv.lo);
    hi = first ? lv.hi : cwise_max(hi, lv.hi);
    first = false;
  }
  Vec3 scale{};
  for (int a = 0; a < 3; ++a) {
    const double extent = hi[a] - lo[a];
    scale[a] = extent > 0.0 && std::isfinite(extent) ? 1023.0 / extent : 0.0;
  }
  for (std::size_t k = 0; k < n; ++k) {
    std::uint32_t code = 0;
    for (int a = 0; a < 3; ++a) {
      if (scale[a] == 0.0) continue;
      const double q = std::clamp((sorted_centre_[k][a] - lo[a]) * scale[a], 0.0, 1023.0);
      code |= spread_bits(static_cast<std::uint32_t>(q)) << a;
    }
    morton_[k] = code;
    visit_order_[k] = static_cast<std::uint32_t>(k);
  }
  std::uint32_t count[1025];
  for (int shift = 0; shift < 30; shift += 10) {
    std::fill(std::begin(count), std::end(count), 0u);
    for (std::size_t k = 0; k < n; ++k) ++count[((morton_[k] >> shift) & 1023u) + 1];
    for (int d = 0; d < 1024; ++d) count[d + 1] += count[d];
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint32_t dst = count[(morton_[k] >> shift) & 1023u]++;
      visit_scratch_[dst] = visit_order_[k];
      morton_scratch_[dst] = morton_[k];
    }
    visit_order_.swap(visit_scratch_);
    morton_.swap(morton_scratch_);
  }
}

void BroadPhase::find_pairs() {
  // Visited in Morton order (order_visits()); the order of discovery does not matter, since
  // sort_pairs() puts the list in canonical order. In threads, each takes one contiguous stretch
  // of that order (a compact region of the scene) and lists its pairs apart.
  const std::size_t n = visit_order_.size();
  const std::span<const std::uint32_t> visits(visit_order_);
  distance_tests_ = 0;
  if (!threaded(n)) {
    for (std::size_t t = 1; t < thread_pairs_.size(); ++t) thread_pairs_[t].clear();
    distance_tests_ = find_pairs_of(visits, thread_pairs_[0]);
    return;
  }
  std::uint64_t tests = 0;
#pragma omp parallel num_threads(threads_) reduction(+ : tests)
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const auto nt = static_cast<std::size_t>(omp_get_num_threads());
    const std::size_t lo = n * t / nt, hi = n * (t + 1) / nt;
    tests += find_pairs_of(visits.subspan(lo, hi - lo), thread_pairs_[t]);
    // A team smaller than asked leaves the last lists unused: empty, for sort_pairs().
    if (t == 0) {
      for (std::size_t u = nt; u < thread_pairs_.size(); ++u) thread_pairs_[u].clear();
    }
  }
  distance_tests_ = tests;
}

std::uint64_t BroadPhase::find_pairs_of(std::span<const std::uint32_t> visits,
                                        std::vector<Pair>& out) const {
  out.clear();
  std::uint64_t tests = 0;
  const double margin = range_ + skin_;
  const auto n_levels = static_cast<int>(levels_.size());
  for (const std::uint32_t s : visits) {
    const CellRange& home = cells_[slot_cell_[s]];
    const Cell& key = home.key;
    const int own = key.level;
    const std::uint32_t id = sorted_id_[s];
    const Vec3 c = sorted_centre_[s];
    const double r = sorted_radius_[s];
    const auto test = [&](std::uint32_t k) {
      ++tests;
      const double reach = r + sorted_radius_[k] + margin;
      if (norm2(c - sorted_centre_[k]) < reach * reach) {
        const std::uint32_t j = sorted_id_[k];
        out.emplace_back(std::min(id, j), std::max(id, j));
      }
    };
    // Own level, half shell: the later particles of the home cell (higher ids), then the cells
    // after it in (z, y, x) order. A same-level pair is thus found once, from the particle
    // whose cell comes first (or, in one cell, from the lower id).
    for (std::uint32_t k = s + 1; k < home.end; ++k) test(k);
    {
      const Level& lv = levels_[static_cast<std::size_t>(own)];
      const double h = (r + lv.max_radius + margin) * kSearchPad;
      // Rounding is monotone, so a partner's own cell (same formula) lies in [lo, hi].
      const Cell lo = cell_of({c.x - h, c.y - h, c.z - h}, own);
      const Cell hi = cell_of({c.x + h, c.y + h, c.z + h}, own);
      scan_row(key.y, key.z, own, key.x + 1, hi.x, test);
      for (std::int64_t y = key.y + 1; y <= hi.y; ++y) scan_row(y, key.z, own, lo.x, hi.x, test);
      for (std::int64_t z = key.z + 1; z <= hi.z; ++z) {
        for (std::int64_t y = lo.y; y <= hi.y; ++y) scan_row(y, z, own, lo.x, hi.x, test);
      }
    }
    // Every coarser level, all partners: a pair across levels is found once, from its member
    // on the finer level, whose search there spans 2-3 cells per axis.
    for (int l = own + 1; l < n_levels; ++l) {
      const Level& lv = levels_[static_cast<std::size_t>(l)];
      if (lv.count == 0) continue;
      const double h = (r + lv.max_radius + margin) * kSearchPad;
      const Vec3 lo_pt{c.x - h, c.y - h, c.z - h};
      const Vec3 hi_pt{c.x + h, c.y + h, c.z + h};
      if (lo_pt.x > lv.hi.x || lo_pt.y > lv.hi.y || lo_pt.z > lv.hi.z || hi_pt.x < lv.lo.x ||
          hi_pt.y < lv.lo.y || hi_pt.z < lv.lo.z) {
        continue;  // the level's particles are all out of reach
      }
      const Cell lo = cell_of(lo_pt, l);
      const Cell hi = cell_of(hi_pt, l);
      for (std::int64_t z = lo.z; z <= hi.z; ++z) {
        for (std::int64_t y = lo.y; y <= hi.y; ++y) scan_row(y, z, l, lo.x, hi.x, test);
      }
    }
  }
  return tests;
}

void BroadPhase::sort_pairs(std::size_t n) {
  // Counting sort on the first id (O(N + pairs)), then each first id's few partners sorted:
  // the order is lexicographic, independent of the grid and the hash.
  // The threads' lists are read one after the other; the order within a first id's group is
  // then set by the sort, so it does not depend on which thread found which pair.
  first_count_.assign(n + 1, 0);
  std::size_t total = 0;
  for (const std::vector<Pair>& found : thread_pairs_) {
    for (const Pair& p : found) ++first_count_[p.first + 1];
    total += found.size();
  }
  for (std::size_t i = 0; i < n; ++i) first_count_[i + 1] += first_count_[i];
  pairs_.resize(total);
  for (const std::vector<Pair>& found : thread_pairs_) {
    for (const Pair& p : found) pairs_[first_count_[p.first]++] = p;
  }
  // first_count_[i] is now the end of group i, which is the start of group i + 1.
  std::size_t begin = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t end = first_count_[i];
    if (end - begin > 1) {
      std::sort(pairs_.begin() + static_cast<std::ptrdiff_t>(begin),
                pairs_.begin() + static_cast<std::ptrdiff_t>(end),
                [](const Pair& a, const Pair& b) { return a.second < b.second; });
    }
    begin = end;
  }
}

}  // namespace tridem
