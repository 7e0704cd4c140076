// Whole-step benchmark on a scenario file (the SPEC §6 hopper by default): the scenario is run
// to `from` seconds once, its state saved, and then the same `steps` steps are timed from that
// state on each thread count, so every thread count does exactly the same work (the state hashes
// printed must agree). Prints one line per thread count and appends it to a CSV file.
//
//   build/bench/hopper_bench [--from S] [--steps N] [--warmup N] [--threads 1,2] [--rounds R]
//                            [--csv FILE] [--label L] [--state FILE] [--set KEY=VALUE ...]
//                            scenario.toml
//
// --warmup N steps (default 0) are run untimed after the state is restored, on every thread
// count: the first step after a restore sizes every buffer of the step (the contact lists, the
// caches by candidate pair), and with 100 000 bodies its page faults took most of a 20-step
// timing. The steps timed and the hash printed are those after the warm-up.
//
// --rounds R (default 1) times every thread count R times, in turn (1, 2, 1, 2, ...), and keeps
// each one's fastest round (the CSV gets that one): on a shared host the steal of the second
// core changes within minutes, and alternating spreads it over the thread counts alike. With
// more than one thread count the speed-up over the first is printed. A state hash that differs
// between rounds or thread counts stops the benchmark with an error (the run is not
// deterministic).
//
// --state FILE keeps the state at `from` between runs (written when missing, read otherwise:
// for timing a change without simulating to `from` again; the world refuses a state of
// another scenario).
//
// Columns: label, particles, triangles per particle (0: spheres), threads, from [s], steps, dt
// [s], ms per step, particle-steps per second, patches per step, triangle pairs tested per step,
// the state hash after the steps, the world's heap in use after the steps [MiB] and the
// process's peak resident set [MiB]. Particles are the free bodies still in the domain at `from`.
#include <malloc.h>
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "tridem/scene/build_world.hpp"
#include "tridem/scene/scenario.hpp"
#include "tridem/tridem.hpp"

using namespace tridem;

namespace {

[[noreturn]] void fail(const std::string& msg) {
  std::fprintf(stderr, "hopper_bench: %s\n", msg.c_str());
  std::exit(1);
}

double heap_mib() {
  const struct mallinfo2 m = mallinfo2();
  return (static_cast<double>(m.uordblks) + static_cast<double>(m.hblkhd)) / (1024.0 * 1024.0);
}
double peak_rss_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

double number(const std::string& option, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(v))
    fail(option + ": '" + text + "' is not a number");
  return v;
}

std::vector<int> parse_list(const std::string& s) {
  std::vector<int> out;
  std::size_t pos = 0;
  while (pos <= s.size()) {
    const std::size_t comma = s.find(',', pos);
    const std::string item =
        s.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    char* end = nullptr;
    const long v = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || *end != '\0' || v < 1 || v > 4096) fail("--threads: bad list '" + s + "'");
    out.push_back(static_cast<int>(v));
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return out;
}

World build(const std::string& file, const std::vector<std::string>& overrides, int threads) {
  Result<Scenario> sc = load_scenario(file, overrides);
  if (!sc) fail(sc.error().message);
  sc->world.threads = threads;
  Result<World> w = build_world(*sc);
  if (!w) fail(w.error().message);
  return std::move(*w);
}

}  // namespace

int main(int argc, char** argv) {
  double from = 0.2;
  long steps = 1000;
  long warmup = 0;
  long rounds = 1;
  std::vector<int> threads{1, 2};
  std::string csv, label, file, state_file;
  std::vector<std::string> overrides;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) fail(a + " needs a value");
      return argv[++i];
    };
    if (a == "--from") {
      from = number(a, next());
    } else if (a == "--steps") {
      const double v = number(a, next());
      if (v != std::floor(v) || v < 1 || v > 1e12) fail("--steps: a whole number >= 1 expected");
      steps = static_cast<long>(v);
    } else if (a == "--warmup") {
      const double v = number(a, next());
      if (v != std::floor(v) || v < 0 || v > 1e9) fail("--warmup: a whole number >= 0 expected");
      warmup = static_cast<long>(v);
    } else if (a == "--rounds") {
      const double v = number(a, next());
      if (v != std::floor(v) || v < 1 || v > 1000) fail("--rounds: a whole number >= 1 expected");
      rounds = static_cast<long>(v);
    } else if (a == "--threads") {
      threads = parse_list(next());
    } else if (a == "--csv") {
      csv = next();
    } else if (a == "--label") {
      label = next();
    } else if (a == "--state") {
      state_file = next();
    } else if (a == "--set") {
      overrides.push_back(next());
    } else if (!a.empty() && a[0] == '-') {
      fail("unknown option " + a);
    } else {
      file = a;
    }
  }
  if (file.empty()) fail("no scenario file (usage: hopper_bench [options] scenario.toml)");
  if (!(from >= 0.0) || steps < 1) fail("--from must be >= 0 and --steps >= 1");
  if (label.empty()) label = file;

  // The state at `from`, computed once (on the largest thread count: the result does not
  // depend on it).
  std::vector<unsigned char> blob;
  std::size_t particles = 0;
  int triangles = 0;
  {
    World w = build(file, overrides, threads.back());
    std::ifstream cached(state_file, std::ios::binary);
    if (!state_file.empty() && cached) {
      blob.assign(std::istreambuf_iterator<char>(cached), std::istreambuf_iterator<char>());
      Result<void> r = w.restore_state(blob.data(), blob.size());
      if (!r) fail(state_file + ": " + r.error().message);
      if (std::abs(w.time() - from) > w.time_step())
        fail(fmt::format("{}: a state at t = {:g} s, not --from {:g}", state_file, w.time(), from));
      std::fprintf(stderr, "%s: the state at %.3g s read from %s\n", label.c_str(), w.time(),
                   state_file.c_str());
    } else {
      const auto t0 = std::chrono::steady_clock::now();
      const StepStatus st = w.run_until(from);
      if (!st.ok()) fail("before the timed steps: " + st.message);
      std::fprintf(stderr, "%s: %.3g s simulated in %.1f s of wall time; timing %ld steps\n",
                   label.c_str(), w.time(),
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                   steps);
      w.save_state(blob);
      if (!state_file.empty()) {
        std::ofstream o(state_file, std::ios::binary);
        o.write(reinterpret_cast<const char*>(blob.data()),
                static_cast<std::streamsize>(blob.size()));
        if (!o) fail("cannot write " + state_file);
      }
    }
    for (BodyId id = 0; id < w.body_count(); ++id) {
      if (w.motion(id) != Motion::free || !w.active(id)) continue;
      ++particles;
      if (w.kind(id) == BodyKind::mesh)
        triangles = static_cast<int>(w.shape_mesh(w.shape(id)).triangle_count());
    }
  }

  std::FILE* out = nullptr;
  if (!csv.empty()) {
    const bool fresh = !std::ifstream(csv).good();
    out = std::fopen(csv.c_str(), "a");
    if (!out) fail("cannot open " + csv);
    if (fresh)
      std::fprintf(out,
                   "label,particles,triangles,threads,from_s,steps,dt_s,ms_per_step,"
                   "particle_steps_per_s,patches_per_step,triangle_pairs_per_step,state_hash,"
                   "heap_mib,peak_rss_mib\n");
  }
  std::printf("%-28s %9s %4s %3s %10s %12s %10s %10s %16s\n", "case", "particles", "tri", "thr",
              "ms/step", "p-steps/s", "patches", "tri pairs", "hash");
  // One timing: a world on nt threads, restored to the state, warmed up, `steps` steps timed.
  struct Timing {
    double wall = 0, patches = 0, pairs = 0, candidates = 0, cached = 0, placed = 0, dt = 0,
           heap = 0, rss = 0;
    std::string hash;
    StepProfile profile;
  };
  auto time_once = [&](int nt) {
    World w = build(file, overrides, nt);
    Result<void> r = w.restore_state(blob.data(), blob.size());
    if (!r) fail(r.error().message);
    for (long i = 0; i < warmup; ++i) {
      const StepStatus st = w.step();
      if (!st.ok()) fail(fmt::format("warm-up step {}: {}", i, st.message));
    }
    Timing t;
    const StepProfile before = w.total_profile();
    const auto t0 = std::chrono::steady_clock::now();
    for (long i = 0; i < steps; ++i) {
      const StepStatus st = w.step();
      if (!st.ok()) fail(fmt::format("step {}: {}", i, st.message));
      t.patches += static_cast<double>(w.stats().patches);
      t.pairs += static_cast<double>(w.stats().triangle_pairs_tested);
      t.candidates += static_cast<double>(w.stats().candidate_pairs);
      t.cached += static_cast<double>(w.stats().cached_pairs);
      t.placed += static_cast<double>(w.stats().placed_meshes);
    }
    t.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    t.profile = w.total_profile() - before;
    t.hash = fmt::format("{:016x}", w.state_hash());
    t.dt = w.time_step();
    t.heap = heap_mib();
    t.rss = peak_rss_mib();
    return t;
  };
  // A timing's per-step figures, as printed and as written to the CSV.
  const double n = static_cast<double>(steps);
  auto ms_per_step = [&](const Timing& t) { return 1e3 * t.wall / n; };
  auto particle_steps_per_s = [&](const Timing& t) {
    return static_cast<double>(particles) * n / t.wall;
  };
  auto print = [&](int nt, const Timing& t, const char* note) {
    std::printf("%-28s %9zu %4d %3d %10.3f %12.4g %10.1f %10.4g %16s%s\n", label.c_str(), particles,
                triangles, nt, ms_per_step(t), particle_steps_per_s(t), t.patches / n, t.pairs / n,
                t.hash.c_str(), note);
    const StepProfile& prof = t.profile;
    const double per = 1e3 / n;
    std::printf(
        "%-28s   stages [ms/step]: broad %.3f  narrow %.3f  update %.3f  forces %.3f  "
        "integrate %.3f  (candidate pairs %.0f, mesh pairs from the pair cache %.0f, meshes "
        "placed %.0f)\n",
        "", prof.broad_phase * per, prof.narrow_phase * per, prof.contact_update * per,
        prof.forces * per, prof.integration * per, t.candidates / n, t.cached / n, t.placed / n);
    std::fflush(stdout);
  };
  // Round after round, each thread count in turn, and each one's fastest round kept: on a shared
  // host the second core's speed changes within minutes, and alternating spreads that over all
  // thread counts alike.
  std::vector<Timing> best(threads.size());
  for (long round = 0; round < rounds; ++round) {
    for (std::size_t k = 0; k < threads.size(); ++k) {
      const Timing t = time_once(threads[k]);
      print(threads[k], t, rounds > 1 ? fmt::format("  (round {})", round + 1).c_str() : "");
      if (!best[k].hash.empty() && t.hash != best[k].hash)
        fail(
            fmt::format("round {} on {} threads ended in state {}, another round in {}: the run "
                        "is not deterministic",
                        round + 1, threads[k], t.hash, best[k].hash));
      if (best[k].hash.empty() || t.wall < best[k].wall) best[k] = t;
    }
  }
  for (std::size_t k = 0; k < threads.size(); ++k) {
    if (rounds > 1) print(threads[k], best[k], fmt::format("  fastest of {}", rounds).c_str());
    if (k > 0)
      std::printf("%-28s   %d threads: %.2fx the speed of %d\n", "", threads[k],
                  best[0].wall / best[k].wall, threads[0]);
    if (out)
      std::fprintf(out, "%s,%zu,%d,%d,%g,%ld,%.6g,%.4f,%.6g,%.1f,%.1f,%s,%.1f,%.1f\n",
                   label.c_str(), particles, triangles, threads[k], from, steps, best[k].dt,
                   ms_per_step(best[k]), particle_steps_per_s(best[k]), best[k].patches / n,
                   best[k].pairs / n, best[k].hash.c_str(), best[k].heap, best[k].rss);
  }
  for (std::size_t k = 1; k < threads.size(); ++k)
    if (best[k].hash != best[0].hash)
      fail(fmt::format("{} threads ended in state {}, {} in {}: the run is not deterministic",
                       threads[k], best[k].hash, threads[0], best[0].hash));
  if (out) std::fclose(out);
  return 0;
}
