// What two threads can give on this machine, measured: a virtual machine's vCPUs may be two
// cores far apart (separate caches: compute scales, but a cache line the other core has read is
// slow to write) or two hyperthreads of one core (shared caches: lines are cheap, compute
// hardly scales), and the host may move them between runs. Run it beside a two-thread
// benchmark to read its figures.
//
//   build/bench/cores_probe
//
// Prints three figures:
//   compute   the speed-up of 2 threads over 1 on independent arithmetic (sin/cos, as the
//             integration): ~2 on two cores, ~1.2 on one core's two hyperthreads;
//   ping-pong the round trip of one cache line between the two threads [ns]: tens of ns
//             within a shared cache, hundreds across dies;
//   rewrite   how much longer thread 1 takes to rewrite 1 MiB that thread 0 has just read than
//             1 MiB only it touches: ~1 with a shared cache, several times across dies.
#include <omp.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Wall time of `reps` passes of independent sin/cos work over n items on `threads` threads.
double compute_time(int threads, int reps) {
  const int n = 10800;
  std::vector<double> a(static_cast<std::size_t>(n), 1.0), out(static_cast<std::size_t>(n));
  const auto t0 = Clock::now();
  for (int rep = 0; rep < reps; ++rep) {
#pragma omp parallel for schedule(static) num_threads(threads)
    for (int i = 0; i < n; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const double x = a[k] * rep * 1e-3;
      out[k] = std::sin(x) * std::cos(x) + a[k];
      a[k] += out[k] * 1e-12;
    }
  }
  return seconds_since(t0);
}

// Round trip of one cache line between two threads [s], over 0.3 s (so that a machine whose
// other core is busy elsewhere gives a slow figure, not a hang).
double ping_pong() {
  alignas(64) std::atomic<int> flag{0};
  std::atomic<bool> stop{false};
  std::thread other([&] {
    while (!stop.load(std::memory_order_relaxed)) {
      if (flag.load(std::memory_order_acquire) == 1) flag.store(0, std::memory_order_release);
    }
  });
  long trips = 0;
  const auto t0 = Clock::now();
  double s = 0.0;
  while (s < 0.3) {
    flag.store(1, std::memory_order_release);
    while (flag.load(std::memory_order_acquire) != 0) {
    }
    if (++trips % 1024 == 0) s = seconds_since(t0);
  }
  stop = true;
  other.join();
  return s / static_cast<double>(trips);
}

// Thread 1's time to rewrite 1 MiB, with or without thread 0 reading it between passes [s].
double rewrite_time(bool shared, int reps) {
  std::vector<double> a(1 << 17, 1.0);
  double worker = 0.0, sink = 0.0;
  for (int rep = 0; rep < reps; ++rep) {
#pragma omp parallel num_threads(2)
    {
      if (omp_get_thread_num() == 1) {
        const double t0 = omp_get_wtime();
        for (double& x : a) x = x * 1.0000001 + 1e-9;
        worker += omp_get_wtime() - t0;
      }
    }
    if (shared)
      for (const double x : a) sink += x;
  }
  if (sink == 42.0) std::printf(" ");  // keeps the reads
  return worker / reps;
}

}  // namespace

int main() {
  if (std::thread::hardware_concurrency() < 2) {
    std::printf("cores_probe: one core, nothing to compare\n");
    return 0;
  }
  compute_time(2, 50);  // wake the threads
  const double one = compute_time(1, 500), two = compute_time(2, 500);
  const double trip = ping_pong();
  const double own = rewrite_time(false, 200), read = rewrite_time(true, 200);
  std::printf("cores_probe: compute %.2fx on 2 threads, ping-pong %.0f ns, rewrite %.2fx\n",
              one / two, 1e9 * trip, read / own);
  return 0;
}
