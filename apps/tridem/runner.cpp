#include "runner.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "../../src/io/atomic_file.hpp"
#include "tridem/output/frame.hpp"
#include "tridem/output/png_renderer.hpp"
#include "tridem/output/trace_writer.hpp"
#include "tridem/output/vtk_writer.hpp"
#include "tridem/scene/build_world.hpp"
#include "tridem/scene/hopper_metrics.hpp"
#include "tridem/scene/scenario.hpp"
#include "tridem/tridem.hpp"
#include "tridem/version.hpp"

namespace tridem::cli {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// Signals: the handler only sets a flag; the step loop polls it, writes a checkpoint and the
// summary and exits with 128 + the signal number.

volatile std::sig_atomic_t g_signal = 0;

extern "C" void on_signal(int sig) { g_signal = sig; }

void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;  // a write(2) of the outputs is not cut short by the signal
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

// ---------------------------------------------------------------------------------------------
// Small helpers.

std::uint64_t fnv1a(const unsigned char* data, std::size_t size,
                    std::uint64_t h = 0xcbf29ce484222325ull) {
  for (std::size_t i = 0; i < size; ++i) {
    h ^= data[i];
    h *= 0x100000001b3ull;
  }
  return h;
}

std::uint64_t hash_string(const std::string& s) {
  return fnv1a(reinterpret_cast<const unsigned char*>(s.data()), s.size());
}

std::string hex64(std::uint64_t v) { return fmt::format("{:016x}", v); }

// Native byte order, fixed-size fields (a checkpoint is resumed on the machine that wrote it).
template <class T>
void put(std::vector<unsigned char>& out, const T& v) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.insert(out.end(), b, b + sizeof(T));
}

struct Reader {
  const unsigned char* p;
  std::size_t left;
  template <class T>
  bool get(T& v) {
    if (left < sizeof(T)) return false;
    std::memcpy(&v, p, sizeof(T));
    p += sizeof(T);
    left -= sizeof(T);
    return true;
  }
};

// ---------------------------------------------------------------------------------------------
// The runner's own state, saved in the checkpoint next to the World's blob.

struct RunnerState {
  std::uint64_t next_trace = 0;  // index k of the next trace time k * trace_every
  std::uint64_t next_vtk = 0;
  std::uint64_t next_png = 0;
  std::uint64_t next_hopper = 0;
  std::uint64_t next_checkpoint = 1;  // the first checkpoint is at 1 * checkpoint_every
  std::uint64_t png_count = 0;        // pictures written during the run (png_every)
  std::uint64_t punch_through_total = 0;
  std::uint64_t removed_total = 0;
  double max_penetration = 0.0;
  double wall_time = 0.0;  // of the earlier sessions (before the resume), s
  std::uint8_t was_moving = 0;
  double rest_since = -1.0;  // simulated time since which the particles are at rest; < 0: not
};

constexpr char kMagic[8] = {'T', 'R', 'I', 'D', 'C', 'K', 'P', 'T'};
constexpr std::uint32_t kFormatVersion = 2;
// The at-rest test must hold for this long (simulated s) before the run stops: a single
// bouncing particle is momentarily at rest at the top of every bounce.
constexpr double kRestWindow = 0.05;

void put_runner(std::vector<unsigned char>& out, const RunnerState& r) {
  put(out, r.next_trace);
  put(out, r.next_vtk);
  put(out, r.next_png);
  put(out, r.next_hopper);
  put(out, r.next_checkpoint);
  put(out, r.png_count);
  put(out, r.punch_through_total);
  put(out, r.removed_total);
  put(out, r.max_penetration);
  put(out, r.wall_time);
  put(out, r.was_moving);
  put(out, r.rest_since);
}

// The discharge tracker's flags: u64 count, then one byte per body.
void put_flags(std::vector<unsigned char>& out, const std::vector<std::uint8_t>& flags) {
  put(out, static_cast<std::uint64_t>(flags.size()));
  out.insert(out.end(), flags.begin(), flags.end());
}

bool get_flags(Reader& in, std::vector<std::uint8_t>& flags) {
  std::uint64_t n = 0;
  if (!in.get(n) || n > in.left) return false;
  flags.assign(in.p, in.p + n);
  in.p += n;
  in.left -= n;
  return true;
}

bool get_runner(Reader& in, RunnerState& r) {
  return in.get(r.next_trace) && in.get(r.next_vtk) && in.get(r.next_png) &&
         in.get(r.next_hopper) && in.get(r.next_checkpoint) && in.get(r.png_count) &&
         in.get(r.punch_through_total) && in.get(r.removed_total) && in.get(r.max_penetration) &&
         in.get(r.wall_time) && in.get(r.was_moving) && in.get(r.rest_since);
}

// Layout: magic[8], u32 format version, u32 length + tridem version string, u64 hash of the
// scenario file's bytes, u64 payload size, u64 FNV-1a hash of the payload, payload (runner
// state, then World::save_state's blob).
std::string encode_checkpoint(std::uint64_t scenario_hash, const RunnerState& r,
                              const DischargeTracker& tracker, const World& world) {
  std::vector<unsigned char> payload;
  put_runner(payload, r);
  put_flags(payload, tracker.passed());
  // World::save_state's checksum covers the whole vector it appends to (not only its own blob),
  // so it gets an empty one and the blob is appended here.
  std::vector<unsigned char> blob;
  world.save_state(blob);
  payload.insert(payload.end(), blob.begin(), blob.end());
  std::vector<unsigned char> out;
  out.insert(out.end(), kMagic, kMagic + sizeof(kMagic));
  put(out, kFormatVersion);
  const std::string ver = tridem::version;
  put(out, static_cast<std::uint32_t>(ver.size()));
  out.insert(out.end(), ver.begin(), ver.end());
  put(out, scenario_hash);
  put(out, static_cast<std::uint64_t>(payload.size()));
  put(out, fnv1a(payload.data(), payload.size()));
  out.insert(out.end(), payload.begin(), payload.end());
  return std::string(out.begin(), out.end());
}

// Checks the header and restores the world; returns the runner state.
Result<RunnerState> decode_checkpoint(const fs::path& path, std::uint64_t scenario_hash,
                                      const std::string& scenario_name, DischargeTracker& tracker,
                                      World& world) {
  Result<std::string> bytes = io_detail::read_file(path);
  if (!bytes) return bytes.error();
  const std::string& b = *bytes;
  const std::string where = path.string();
  Reader in{reinterpret_cast<const unsigned char*>(b.data()), b.size()};
  char magic[8];
  for (char& c : magic)
    if (!in.get(c)) return Error{fmt::format("{}: not a tridem checkpoint (too short)", where)};
  if (std::memcmp(magic, kMagic, sizeof(kMagic)) != 0)
    return Error{fmt::format("{}: not a tridem checkpoint (bad magic)", where)};
  std::uint32_t format = 0, ver_len = 0;
  if (!in.get(format) || !in.get(ver_len))
    return Error{fmt::format("{}: truncated checkpoint header", where)};
  if (format != kFormatVersion)
    return Error{fmt::format("{}: checkpoint format version {}, this tridem reads version {}",
                             where, format, kFormatVersion)};
  if (ver_len > 256 || in.left < ver_len)
    return Error{fmt::format("{}: truncated or corrupted checkpoint header", where)};
  const std::string ver(reinterpret_cast<const char*>(in.p), ver_len);
  in.p += ver_len;
  in.left -= ver_len;
  if (ver != tridem::version)
    return Error{fmt::format("{}: checkpoint written by tridem {}, this is tridem {}", where, ver,
                             tridem::version)};
  std::uint64_t shash = 0, size = 0, phash = 0;
  if (!in.get(shash) || !in.get(size) || !in.get(phash))
    return Error{fmt::format("{}: truncated checkpoint header", where)};
  if (shash != scenario_hash)
    return Error{fmt::format(
        "{}: checkpoint of another scenario (the file {} differs from the one the checkpoint was "
        "written for)",
        where, scenario_name)};
  if (in.left != size)
    return Error{
        fmt::format("{}: truncated or corrupted checkpoint ({} payload bytes, expected {})", where,
                    in.left, size)};
  if (fnv1a(in.p, in.left) != phash)
    return Error{fmt::format("{}: corrupted checkpoint (payload checksum mismatch)", where)};
  RunnerState r;
  if (!get_runner(in, r) || !get_flags(in, tracker.passed()))
    return Error{fmt::format("{}: truncated checkpoint", where)};
  Result<void> ok = world.restore_state(in.p, in.left);
  if (!ok) return Error{fmt::format("{}: {}", where, ok.error().message)};
  return r;
}

// ---------------------------------------------------------------------------------------------
// Frames and traces from the World.

std::vector<TraceRow> trace_rows(const World& world, const std::vector<BodyId>& ids) {
  std::vector<TraceRow> rows;
  rows.reserve(ids.size());
  for (BodyId id : ids) {
    if (!world.active(id)) continue;
    const BodyState& s = world.state(id);
    rows.push_back({id, s.position, s.velocity, s.angular_velocity, s.orientation});
  }
  return rows;
}

// Translational kinetic energy of the active free bodies [J] (the at-rest test: a sphere may
// spin about the vertical forever, there is no twisting resistance).
double translational_energy(const World& world) {
  double e = 0.0;
  for (BodyId id = 0; id < world.body_count(); ++id) {
    if (!world.active(id) || world.motion(id) != Motion::free) continue;
    e += 0.5 * world.inertia(id).mass * norm2(world.state(id).velocity);
  }
  return e;
}

std::size_t inactive_count(const World& world) {
  std::size_t n = 0;
  for (BodyId id = 0; id < world.body_count(); ++id) n += world.active(id) ? 0 : 1;
  return n;
}

std::string format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const auto total = static_cast<long long>(s + 0.5);
  if (total >= 3600) return fmt::format("{}h{:02}m", total / 3600, (total / 60) % 60);
  if (total >= 60) return fmt::format("{}m{:02}s", total / 60, total % 60);
  return fmt::format("{}s", total);
}

// ---------------------------------------------------------------------------------------------
// run

class Runner {
 public:
  Runner(const RunOptions& o, Scenario s, World w, std::uint64_t scenario_hash, fs::path dir)
      : o_(o),
        s_(std::move(s)),
        world_(std::move(w)),
        scenario_hash_(scenario_hash),
        dir_(std::move(dir)),
        traced_(s_.traced_bodies()),
        traces_(dir_ / "traces.csv"),
        hopper_series_(dir_ / "hopper.csv", kHopperSeriesHeader),
        vtk_(dir_, "snapshot") {}

  int run();
  // After run(): the figures of the final state.
  RunResult result() const;

 private:
  bool due(double every, std::uint64_t k) const {
    return every > 0 && static_cast<double>(k) * every <= world_.time() + 0.5 * world_.time_step();
  }
  std::uint64_t next_index(double every) const {
    // The first k with k * every after the current time (more than half a step ahead).
    std::uint64_t k =
        static_cast<std::uint64_t>(std::floor((world_.time() + 0.5 * world_.time_step()) / every));
    while (static_cast<double>(k) * every <= world_.time() + 0.5 * world_.time_step()) ++k;
    return k;
  }
  Result<void> write_outputs();
  Result<void> write_checkpoint();
  Result<void> write_summary(const std::string& status, const std::string& message);
  void progress(bool force);
  double session_wall() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

  const RunOptions& o_;
  Scenario s_;
  World world_;
  std::uint64_t scenario_hash_;
  fs::path dir_;
  std::vector<BodyId> traced_;
  TraceWriter traces_;
  CsvSeriesWriter hopper_series_;
  DischargeTracker discharge_;  // which particles have passed the outlet (in the checkpoint)
  std::vector<double> hopper_values_;
  VtkSeriesWriter vtk_;
  std::string status_ = "output_error";  // until run() decides
  std::string message_;
  int code_ = 1;
  RunnerState r_;
  double end_time_ = 0;
  std::uint64_t start_steps_ = 0;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_progress_ = start_;
  bool tty_ = false;
  bool progress_line_open_ = false;
};

Result<void> Runner::write_outputs() {
  const OutputSpec& out = s_.output;
  if (due(out.trace_every, r_.next_trace)) {
    if (!traced_.empty()) {
      const std::vector<TraceRow> rows = trace_rows(world_, traced_);
      Result<void> w = traces_.write(world_.time(), rows);
      if (!w) return w;
    }
    r_.next_trace = next_index(out.trace_every);
  }
  if (s_.hopper && due(out.hopper_every, r_.next_hopper)) {
    hopper_values_.clear();
    hopper_row(hopper_metrics(s_, world_, &discharge_), hopper_values_);
    Result<void> w = hopper_series_.write_rows(hopper_values_, kHopperSeriesColumns);
    if (!w) return w;
    r_.next_hopper = next_index(out.hopper_every);
  }
  const bool vtk_due = due(out.vtk_every, r_.next_vtk);
  const bool png_due = due(out.png_every, r_.next_png);
  if (vtk_due || png_due) {
    const Frame frame = make_frame(world_);
    if (vtk_due) {
      Result<void> w = vtk_.write(frame);
      if (!w) return w;
      r_.next_vtk = next_index(out.vtk_every);
    }
    if (png_due) {
      Result<void> w =
          render_png(frame, RenderOptions{}, dir_ / fmt::format("frame_{:06}.png", r_.png_count));
      if (!w) return w;
      ++r_.png_count;
      r_.next_png = next_index(out.png_every);
    }
  }
  return {};
}

Result<void> Runner::write_checkpoint() {
  RunnerState saved = r_;
  saved.wall_time = r_.wall_time + session_wall();
  return io_detail::write_file_atomic(dir_ / "checkpoint.bin",
                                      encode_checkpoint(scenario_hash_, saved, discharge_, world_));
}

Result<void> Runner::write_summary(const std::string& status, const std::string& message) {
  const double wall = session_wall();
  const double steps_here = static_cast<double>(world_.step_count() - start_steps_);
  nlohmann::json j;
  j["scenario"] = o_.file;
  j["tridem_version"] = tridem::version;
  j["status"] = status;
  if (!message.empty()) j["message"] = message;
  j["steps"] = world_.step_count();
  j["simulated_time"] = world_.time();
  j["end_time"] = end_time_;
  j["time_step"] = world_.time_step();
  j["wall_time"] = r_.wall_time + wall;
  j["session_wall_time"] = wall;
  j["particles"] = s_.particle_count();
  j["particle_steps_per_second"] =
      wall > 0 ? static_cast<double>(s_.particle_count()) * steps_here / wall : 0.0;
  j["max_penetration"] = r_.max_penetration;
  j["final_kinetic_energy"] = world_.kinetic_energy();
  j["final_translational_kinetic_energy"] = translational_energy(world_);
  j["dissipated_energy"] = world_.dissipated_energy();
  j["removed_bodies"] = inactive_count(world_);
  j["punch_through_total"] = r_.punch_through_total;
  j["vtk_snapshots"] = vtk_.snapshot_count();
  j["state_hash"] = hex64(world_.state_hash());
  if (s_.hopper) {
    const HopperMetrics h = hopper_metrics(s_, world_, &discharge_);
    const OutletRatios o = outlet_ratios(s_);
    const SymmetryMetrics& y = h.symmetry;
    j["hopper"] = {{"particles", h.particles},
                   {"discharged", h.discharged},
                   {"discharged_fraction", h.discharged_fraction},
                   {"below_outlet", h.below_outlet},
                   {"spilled", h.spilled},
                   {"in_domain", h.in_domain},
                   {"removed", h.removed},
                   {"symmetry",
                    {{"IEx", y.ie_x},
                     {"IEm", y.ie_m},
                     {"Mx", y.m_x},
                     {"Mm", y.m_m},
                     {"Varx", y.var_x},
                     {"Varm", y.var_m}}},
                   {"pile_particles", h.pile_particles},
                   {"pile_height", h.pile_height},
                   {"pile_width", h.pile_width},
                   {"outlet_width", s_.hopper->outlet_width},
                   {"max_extent", o.max_extent},
                   {"mean_extent", o.mean_extent},
                   {"outlet_over_max_extent", o.over_max_extent},
                   {"outlet_over_mean_extent", o.over_mean_extent},
                   {"potential_energy", h.potential_energy},
                   {"series", s_.output.hopper_every > 0 ? "hopper.csv" : ""}};
  }
  const StepProfile& p = world_.total_profile();
  j["profile"] = {{"broad_phase", p.broad_phase},       {"narrow_phase", p.narrow_phase},
                  {"contact_update", p.contact_update}, {"forces", p.forces},
                  {"integration", p.integration},       {"total", p.total()}};
  return io_detail::write_file_atomic(dir_ / "summary.json", j.dump(2) + "\n");
}

void Runner::progress(bool force) {
  if (o_.quiet) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_progress_).count();
  if (!force && since < (tty_ ? 0.2 : 5.0)) return;
  last_progress_ = now;
  const double wall = session_wall();
  const double steps = static_cast<double>(world_.step_count() - start_steps_);
  const double rate = wall > 0 ? steps / wall : 0.0;
  const double t = world_.time();
  const double dt = world_.time_step();
  const double left_steps = dt > 0 ? std::max(0.0, (end_time_ - t) / dt) : 0.0;
  const double eta = rate > 0 ? left_steps / rate : NAN;
  const double pct = end_time_ > 0 ? std::min(100.0, 100.0 * t / end_time_) : 100.0;
  const std::string line =
      fmt::format("{}t = {:.6f} s / {:g} s ({:5.1f} %), step {}, {:.0f} steps/s, ETA {}",
                  o_.label.empty() ? "" : o_.label + ": ", t, end_time_, pct, world_.step_count(),
                  rate, format_duration(eta));
  if (tty_) {
    fmt::print(stderr, "\r{}\033[K", line);
    progress_line_open_ = true;
  } else {
    fmt::print(stderr, "{}\n", line);
  }
  std::fflush(stderr);
}

int Runner::run() {
  tty_ = isatty(STDERR_FILENO) != 0;
  end_time_ = o_.end_time > 0 ? o_.end_time : s_.end_time;
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) {
    fmt::print(stderr, "tridem run: cannot create {}: {}\n", dir_.string(), ec.message());
    return 1;
  }

  if (!o_.resume.empty()) {
    Result<RunnerState> r =
        decode_checkpoint(o_.resume, scenario_hash_, o_.file, discharge_, world_);
    if (!r) {
      fmt::print(stderr, "tridem run: cannot resume: {}\n", r.error().message);
      return 1;
    }
    r_ = *r;
    const double t = world_.time();
    if (s_.output.trace_every > 0 && !traced_.empty()) {
      Result<void> w = traces_.truncate_after(t);
      if (!w) {
        fmt::print(stderr, "tridem run: {}\n", w.error().message);
        return 1;
      }
    }
    if (s_.hopper && s_.output.hopper_every > 0) {
      Result<void> w = hopper_series_.truncate_after(t);
      if (!w) {
        fmt::print(stderr, "tridem run: {}\n", w.error().message);
        return 1;
      }
    }
    if (s_.output.vtk_every > 0) {
      Result<void> w = vtk_.resume_after(t);
      if (!w) {
        fmt::print(stderr, "tridem run: {}\n", w.error().message);
        return 1;
      }
    }
    if (!o_.quiet)
      fmt::print(stderr, "tridem run: resumed from {} at t = {:.9g} s, step {}\n", o_.resume, t,
                 world_.step_count());
  } else {
    Result<void> w = write_outputs();  // the initial state (time 0)
    if (!w) {
      fmt::print(stderr, "tridem run: {}\n", w.error().message);
      return 1;
    }
  }
  start_steps_ = world_.step_count();
  install_signal_handlers();

  std::string status = "end_time";
  std::string message;
  int code = 0;
  bool checkpoint_written = false;
  const double ckpt_every = s_.output.checkpoint_every;
  auto last_checkpoint = std::chrono::steady_clock::now();
  bool wall_checkpoints = false;  // one was written for the wall time: the run is a long one
  while (world_.time() + 0.5 * world_.time_step() < end_time_) {
    const StepStatus st = world_.step();
    if (s_.hopper) discharge_.update(s_, world_);
    checkpoint_written = false;
    const StepStats& stats = world_.stats();
    r_.punch_through_total += stats.punch_through;
    r_.removed_total += stats.removed.size();
    r_.max_penetration = std::max(r_.max_penetration, stats.max_penetration);
    Result<void> w = write_outputs();
    if (!w) {
      status = "output_error";
      message = w.error().message;
      code = 1;
      break;
    }
    if (!st.ok()) {
      status = "step_error";
      message = st.message;
      code = 2;
      break;
    }
    const bool ckpt_due = due(ckpt_every, r_.next_checkpoint);
    if (ckpt_due) r_.next_checkpoint = next_index(ckpt_every);
    // The wall clock is read every 64 steps only (a step of a small scene takes microseconds).
    const bool wall_due =
        o_.checkpoint_wall > 0 && world_.step_count() % 64 == 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - last_checkpoint).count() >=
            o_.checkpoint_wall;
    if (ckpt_due || wall_due) {
      last_checkpoint = std::chrono::steady_clock::now();
      wall_checkpoints = wall_checkpoints || wall_due;
      Result<void> c = write_checkpoint();
      if (!c) {
        status = "output_error";
        message = c.error().message;
        code = 1;
        break;
      }
      checkpoint_written = true;
    }
    if (s_.stop_when_at_rest) {
      const double e = translational_energy(world_);
      if (e >= *s_.stop_when_at_rest) {
        r_.was_moving = 1;
        r_.rest_since = -1.0;
      } else if (r_.was_moving) {
        if (r_.rest_since < 0) r_.rest_since = world_.time();
        if (world_.time() - r_.rest_since >= kRestWindow) {
          status = "at_rest";
          break;
        }
      }
    }
    if (g_signal != 0) {
      status = "interrupted";
      message = fmt::format("interrupted by signal {} at t = {:.9g} s", static_cast<int>(g_signal),
                            world_.time());
      code = 128 + g_signal;
      break;
    }
    progress(false);
  }
  progress(true);
  if (progress_line_open_) fmt::print(stderr, "\n");

  // A checkpoint at the end: always after trouble or an interruption, and at the end of a run
  // that writes checkpoints (so that it can be extended with a later --end-time).
  if (code != 0 || ckpt_every > 0 || wall_checkpoints) {
    if (!checkpoint_written) {
      Result<void> c = write_checkpoint();
      if (!c) {
        fmt::print(stderr, "tridem run: {}\n", c.error().message);
        if (code == 0) code = 1;
      }
    }
  }
  if (code == 0 && s_.output.png) {
    Result<void> p = render_png(make_frame(world_), RenderOptions{}, dir_ / "final.png");
    if (!p) {
      fmt::print(stderr, "tridem run: {}\n", p.error().message);
      status = "output_error";
      message = p.error().message;
      code = 1;
    }
  }
  Result<void> sj = write_summary(status, message);
  if (!sj) {
    fmt::print(stderr, "tridem run: {}\n", sj.error().message);
    if (code == 0) code = 1;
  }
  status_ = status;
  message_ = message;
  code_ = code;
  if (!message.empty()) fmt::print(stderr, "tridem run: {}: {}\n", status, message);
  if (!o_.quiet)
    fmt::print(stderr, "tridem run: {} at t = {:.9g} s after {} steps; state hash {}; see {}\n",
               status, world_.time(), world_.step_count(), hex64(world_.state_hash()),
               (dir_ / "summary.json").string());
  return code;
}

RunResult Runner::result() const {
  RunResult r;
  r.code = code_;
  r.status = status_;
  r.message = message_;
  r.dir = dir_;
  r.simulated_time = world_.time();
  r.wall_time = r_.wall_time + session_wall();
  r.steps = world_.step_count();
  r.particles = s_.particle_count();
  r.final_frame = make_frame(world_);
  r.state_hash = world_.state_hash();
  if (s_.hopper) {
    r.hopper = hopper_metrics(s_, world_, &discharge_);
    r.outlet = outlet_ratios(s_);
  }
  return r;
}

RunResult failed(std::string message) {
  fmt::print(stderr, "{}\n", message);
  RunResult r;
  r.code = 1;
  r.status = "input_error";
  r.message = std::move(message);
  return r;
}

}  // namespace

RunResult run_scenario(const RunOptions& o) {
  if (o.end_time != -1.0 && !(o.end_time > 0 && std::isfinite(o.end_time)))
    return failed(
        fmt::format("tridem run: --end-time must be a finite number > 0, got {}", o.end_time));
  if (!(o.checkpoint_wall >= 0 && std::isfinite(o.checkpoint_wall)))
    return failed(
        fmt::format("tridem run: --checkpoint-wall must be a finite number of seconds >= 0, got {}",
                    o.checkpoint_wall));
  Result<std::string> bytes = io_detail::read_file(o.file);
  if (!bytes) return failed(fmt::format("tridem run: {}", bytes.error().message));
  Result<Scenario> sc = load_scenario(o.file, o.overrides);
  if (!sc) return failed(sc.error().message);
  if (o.threads >= 0) sc->world.threads = o.threads;
  Result<World> world = build_world(*sc);
  if (!world) return failed(world.error().message);
  fs::path dir;
  if (!o.out.empty())
    dir = o.out;
  else if (!o.resume.empty())
    dir = fs::path(o.resume).parent_path();
  else
    dir = sc->output.dir;
  if (dir.empty()) dir = ".";
  // A checkpoint belongs to the file's bytes and the overrides given with it.
  std::string identity = *bytes;
  for (const std::string& ov : o.overrides) identity += '\0' + ov;
  Runner runner(o, std::move(*sc), std::move(*world), hash_string(identity), dir);
  runner.run();
  return runner.result();
}

Frame make_frame(const World& world) {
  Frame f;
  f.time = world.time();
  f.step = world.step_count();
  for (BodyId id = 0; id < world.body_count(); ++id) {
    if (!world.active(id)) continue;
    const BodyState& s = world.state(id);
    if (world.kind(id) == BodyKind::sphere) {
      f.spheres.push_back({id, s.position, world.radius(id), s.velocity, s.angular_velocity});
    } else {
      FrameMesh m;
      m.body = id;
      m.obstacle = world.motion(id) != Motion::free;
      m.vertices = world.world_vertices(id);
      m.triangles = world.shape_mesh(world.shape(id)).triangles;
      m.velocity = s.velocity;
      m.angular_velocity = s.angular_velocity;
      m.centre = s.position;
      f.meshes.push_back(std::move(m));
    }
  }
  return f;
}

bool interrupted() { return g_signal != 0; }

}  // namespace tridem::cli
