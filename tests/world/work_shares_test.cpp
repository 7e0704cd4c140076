// The narrow phase's hand-out of pairs to threads (src/world/work_shares.hpp, white box): every
// item is handed out exactly once, whatever the thread count, chunk and interleaving; a thread
// starts at the front of its own share; a thread left alone takes everyone's items.
#include "../../src/world/work_shares.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <atomic>
#include <cstdint>
#include <vector>

namespace tridem {
namespace {

// How often each item of [0, n) was handed out when `threads` threads take chunks until none is
// left (the threads really run at once: the chunks are contended).
std::vector<int> hand_out(std::uint32_t n, int threads, std::uint32_t chunk) {
  WorkShares shares;
  shares.reset(n, threads, chunk);
  std::vector<std::atomic<int>> seen(n);
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
    std::uint32_t begin = 0, end = 0;
    while (shares.next(t, begin, end)) {
      EXPECT_LT(begin, end);
      EXPECT_LE(end - begin, chunk);
      for (std::uint32_t k = begin; k < end; ++k) seen[k].fetch_add(1);
    }
  }
  std::vector<int> out(n);
  for (std::uint32_t k = 0; k < n; ++k) out[k] = seen[k].load();
  return out;
}

TEST(WorkShares, EveryItemIsHandedOutOnce) {
  for (const std::uint32_t n : {0u, 1u, 2u, 17u, 1000u, 100003u})
    for (const int threads : {1, 2, 3, 4})
      for (const std::uint32_t chunk : {1u, 16u, 1000u}) {
        const std::vector<int> seen = hand_out(n, threads, chunk);
        int wrong = 0;
        for (const int s : seen) wrong += s != 1;
        EXPECT_EQ(wrong, 0) << "n " << n << ", threads " << threads << ", chunk " << chunk;
      }
}

TEST(WorkShares, AThreadStartsOnItsOwnShareAndALoneThreadTakesTheRest) {
  // 100 items, 2 threads, chunks of 10: thread 1 owns [50, 100) and starts at 50; thread 0
  // owns [0, 50). Thread 1 alone then finishes its share in order and takes thread 0's from
  // its back: [40, 50), [30, 40), ...
  WorkShares shares;
  shares.reset(100, 2, 10);
  std::uint32_t begin = 0, end = 0;
  std::vector<std::uint32_t> starts;
  while (shares.next(1, begin, end)) {
    EXPECT_EQ(end - begin, 10u);
    starts.push_back(begin);
  }
  EXPECT_EQ(starts, (std::vector<std::uint32_t>{50, 60, 70, 80, 90, 40, 30, 20, 10, 0}));
  EXPECT_FALSE(shares.next(0, begin, end));
  // A reset starts over, with the last chunk of a share cut to what is left.
  shares.reset(25, 2, 10);
  ASSERT_TRUE(shares.next(0, begin, end));
  EXPECT_EQ(begin, 0u);
  EXPECT_EQ(end, 10u);
  ASSERT_TRUE(shares.next(0, begin, end));
  EXPECT_EQ(begin, 10u);
  EXPECT_EQ(end, 12u);  // thread 0's share is [0, 12)
}

}  // namespace
}  // namespace tridem
