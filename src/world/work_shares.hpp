// Handing out a loop's items to threads: each thread owns one contiguous share of the items,
// takes chunks from the front of its own share, and only when that share is empty takes chunks
// from the back of another's (work stealing over index ranges).
//
// Why not OpenMP's schedule(dynamic): that hands out the chunks of the whole range in arrival
// order, so neighbouring chunks, and the bodies they read, alternate between the cores. In the
// narrow phase the candidate pairs are sorted by body, and each step the integration, on
// schedule(static), rewrites every body's state and world mesh on the core that owns the body's
// half of the ids; a line the other core read in the narrow phase costs a cross-core
// invalidation when its owner rewrites it (bench/cores_probe's "rewrite", up to 7× a local
// write on this project's machine). Here a thread works through its own share in order, so the
// pairs of the bodies it integrates stay with it, and the load still balances: a thread that
// finishes early takes the far end of the slowest share.
//
// Which thread did an item changes nothing but the timing: the narrow phase writes every pair's
// result to the pair's own place.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>

namespace tridem {

// Thread t's share [begin, end) of items [0, n) among `team` threads as libgomp's
// schedule(static) without a chunk splits them: contiguous shares in thread order, the first
// n mod team of them one item longer. For a loop written with omp parallel that must give each
// thread the items a schedule(static) loop over the same n gave it (only locality depends on it).
struct StaticShare {
  std::size_t begin, end;
};
inline StaticShare static_share(std::size_t n, std::size_t t, std::size_t team) {
  const std::size_t q = n / team, extra = n % team;
  const std::size_t begin = t * q + std::min(t, extra);
  return {begin, begin + q + (t < extra ? 1 : 0)};
}

class WorkShares {
 public:
  // Items [0, n) in `threads` equal shares, handed out `chunk` items at a time (chunk >= 1).
  // Allocates only when the thread count grows. Not thread-safe; call outside the loop.
  void reset(std::uint32_t n, int threads, std::uint32_t chunk) {
    if (threads > capacity_) {
      shares_ = std::make_unique<Share[]>(static_cast<std::size_t>(threads));
      capacity_ = threads;
    }
    threads_ = threads;
    chunk_ = chunk > 0 ? chunk : 1;
    for (int t = 0; t < threads; ++t) {
      const auto lo = static_cast<std::uint32_t>(std::uint64_t{n} * t / threads);
      const auto hi = static_cast<std::uint32_t>(std::uint64_t{n} * (t + 1) / threads);
      shares_[t].range.store(pack(lo, hi), std::memory_order_relaxed);
    }
  }

  // The next chunk [begin, end) for thread t: from the front of its own share, else from the
  // back of the next non-empty share after it. False once every share is empty.
  bool next(int t, std::uint32_t& begin, std::uint32_t& end) {
    for (int k = 0; k < threads_; ++k) {
      std::atomic<std::uint64_t>& range = shares_[(t + k) % threads_].range;
      std::uint64_t r = range.load(std::memory_order_relaxed);
      for (;;) {
        const auto front = static_cast<std::uint32_t>(r),
                   back = static_cast<std::uint32_t>(r >> 32);
        if (front >= back) break;
        const std::uint32_t take = back - front < chunk_ ? back - front : chunk_;
        const std::uint64_t taken = k == 0 ? pack(front + take, back) : pack(front, back - take);
        if (range.compare_exchange_weak(r, taken, std::memory_order_relaxed)) {
          begin = k == 0 ? front : back - take;
          end = k == 0 ? front + take : back;
          return true;
        }
      }
    }
    return false;
  }

 private:
  // One cache line per share: a thread's own share is written only by it until another steals.
  struct alignas(64) Share {
    std::atomic<std::uint64_t> range{0};  // front in the low 32 bits, back in the high 32
  };
  static std::uint64_t pack(std::uint32_t front, std::uint32_t back) {
    return (std::uint64_t{back} << 32) | front;
  }
  std::unique_ptr<Share[]> shares_;
  int capacity_ = 0;
  int threads_ = 0;
  std::uint32_t chunk_ = 1;
};

}  // namespace tridem
