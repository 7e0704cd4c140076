#include "study_command.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "../../src/io/atomic_file.hpp"
#include "run_command.hpp"
#include "runner.hpp"
#include "study_scenarios.hpp"
#include "tridem/output/figures.hpp"

namespace tridem::cli {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// The variants of the study's Tables 3.1 and 3.2.

constexpr int kMetrics = 6;
constexpr const char* kMetricNames[kMetrics] = {"IEx", "IEm", "Mx", "Mm", "Varx", "Varm"};

struct Variant {
  const char* name;  // as in the study's tables
  const char* slug;  // its folder
  int table;         // 1: Table 3.1, 2: Table 3.2
  std::string_view scenario;
  const char* scenario_file;
  std::vector<std::string> overrides;
  bool random;      // the seed changes the input (sizes or shapes); else one run stands for all
  int seed_offset;  // added to the seed: Triangle 10 gets other shapes than Triangle
  double published[kMetrics];  // the study's values
};

std::vector<Variant> all_variants() {
  namespace e = study_scenarios;
  return {
      {"Sphere",
       "sphere",
       1,
       e::hopper_spheres,
       "hopper_spheres.toml",
       {},
       false,
       0,
       {-0.000000, -0.000000, 0.064117, 0.000032, 0.001059, 0.000000}},
      {"Triangle",
       "triangle",
       1,
       e::hopper_granulates,
       "hopper_granulates.toml",
       {},
       true,
       0,
       {-0.000277, -0.000734, 0.079463, 0.000772, 0.000489, 0.000001}},
      {"*Sphere",
       "sphere_nonuniform",
       1,
       e::hopper_spheres_nonuniform,
       "hopper_spheres_nonuniform.toml",
       {},
       true,
       0,
       {0.002276, 0.004271, 0.070529, 0.004289, 0.000799, 0.000018}},
      {"*Triangle",
       "triangle_nonuniform",
       1,
       e::hopper_granulates_nonuniform,
       "hopper_granulates_nonuniform.toml",
       {},
       true,
       0,
       {-0.002392, -0.006890, 0.126990, 0.006944, 0.001674, 0.000047}},
      {"Triangle 10",
       "triangle10",
       2,
       e::hopper_granulates,
       "hopper_granulates.toml",
       {"lattice.triangles=10"},
       true,
       100,
       {0.000120, -0.000159, 0.075062, 0.000193, 0.000339, 0.000000}},
      {"Triangle 60",
       "triangle60",
       2,
       e::hopper_granulates,
       "hopper_granulates.toml",
       {"lattice.triangles=60"},
       true,
       200,
       {-0.000029, -0.000004, 0.037941, 0.000023, 0.000272, 0.000001}},
  };
}

// ---------------------------------------------------------------------------------------------
// Options

struct StudyOptions {
  std::string out = "output/study_symmetry";
  bool quick = false;
  int particles = -1;  // -1: 1000, or kQuickParticles with --quick
  int seeds = 3;
  int threads = -1;
  double end_time = -1;           // -1: the scenarios' (8 s), or kQuickEndTime with --quick
  std::vector<std::string> only;  // variant names or folders; empty: all six
  bool report = false;            // tables from the finished runs only; nothing is run
  // > 0: run only this seed of each variant (a variant without random input has its one run as
  // seed 1); the other seeds' finished runs are reused, the rest left out as with --report. Two
  // processes (or machines sharing the folder) may so run a study's seeds side by side.
  int seed = 0;
  double checkpoint_wall = kDefaultCheckpointWall;  // s of wall time between checkpoints

  // The tables show the finished runs, not only this command's (--report or --seed).
  bool partial() const { return report || seed > 0; }
  // The option that makes them partial, as the user wrote it.
  std::string partial_option() const {
    return report ? std::string("--report") : fmt::format("--seed {}", seed);
  }
};

// --quick: fewer particles of the same size, and a shorter time limit.
constexpr int kQuickParticles = 27;
constexpr double kQuickEndTime = 3.0;

// ---------------------------------------------------------------------------------------------
// One run of one variant, as its folder records it.

struct Record {
  std::string status;  // the run's (at_rest, end_time, step_error, ...)
  bool finished = false;
  double metric[kMetrics] = {};
  double discharged_fraction = 0, spilled_fraction = 0, outlet_over_extent = 0;
  double pile_height = 0, pile_width = 0;
  double simulated_time = 0, wall_time = 0;
  std::size_t particles = 0, removed = 0;
  std::vector<double> x;
  std::string png;
  fs::path dir;
};

// A file's bytes, or nothing when it is missing or unreadable (the run then counts as not
// finished and is run again).
std::string read_file(const fs::path& p) {
  Result<std::string> bytes = io_detail::read_file(p);
  return bytes ? std::move(bytes).value() : std::string();
}

// The study's own record of a run: the overrides it ran with, and whether it finished.
nlohmann::json read_json(const fs::path& p) {
  std::error_code ec;
  if (!fs::exists(p, ec)) return nlohmann::json();
  try {
    return nlohmann::json::parse(read_file(p));
  } catch (const nlohmann::json::exception&) {
    return nlohmann::json();
  }
}

bool final_status(const std::string& s) { return s == "at_rest" || s == "end_time"; }

Record read_record(const fs::path& dir) {
  Record r;
  r.dir = dir;
  const nlohmann::json j = read_json(dir / "summary.json");
  if (j.is_null()) return r;
  r.status = j.value("status", "");
  r.finished = final_status(r.status);
  r.simulated_time = j.value("simulated_time", 0.0);
  r.wall_time = j.value("wall_time", 0.0);
  r.particles = j.value("particles", std::size_t{0});
  if (j.contains("hopper")) {
    const nlohmann::json& h = j["hopper"];
    for (int k = 0; k < kMetrics; ++k) r.metric[k] = h["symmetry"].value(kMetricNames[k], 0.0);
    r.discharged_fraction = h.value("discharged_fraction", 0.0);
    const double n =
        static_cast<double>(std::max<std::size_t>(1, h.value("particles", std::size_t{1})));
    r.spilled_fraction = static_cast<double>(h.value("spilled", std::size_t{0})) / n;
    r.outlet_over_extent = h.value("outlet_over_max_extent", 0.0);
    r.pile_height = h.value("pile_height", 0.0);
    r.pile_width = h.value("pile_width", 0.0);
    r.removed = h.value("removed", std::size_t{0});
  }
  std::istringstream xs(read_file(dir / "final_x.csv"));
  std::string line;
  std::getline(xs, line);  // header
  while (std::getline(xs, line)) {
    const std::size_t comma = line.find(',');
    r.x.push_back(std::strtod(line.substr(0, comma).c_str(), nullptr));
  }
  r.png = read_file(dir / "final.png");
  return r;
}

std::string g17(double v) { return fmt::format("{:.17g}", v); }

// ---------------------------------------------------------------------------------------------
// Statistics over the seeds: mean and sample standard deviation (0 for one run).

struct Stat {
  double mean = 0, spread = 0;
};

Stat stat(const std::vector<double>& v) {
  Stat s;
  if (v.empty()) return s;
  double sum = 0;
  for (const double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  if (v.size() > 1) {
    double q = 0;
    for (const double x : v) q += (x - s.mean) * (x - s.mean);
    s.spread = std::sqrt(q / static_cast<double>(v.size() - 1));
  }
  return s;
}

struct Row {
  const Variant* variant = nullptr;
  std::vector<Record> runs;    // finished ones
  std::size_t failed = 0;      // runs that stopped with trouble
  std::size_t jammed = 0;      // at rest with particles left in the hopper
  std::size_t unfinished = 0;  // hit the time limit still discharging
  std::size_t pending = 0;     // with --report: runs not finished yet, left out
  Stat metric[kMetrics], discharged, spilled, removed, outlet, height, width, sim_time, wall_time;
};

Row summarise(const Variant& v, std::vector<Record> runs, std::size_t failed) {
  Row row;
  row.variant = &v;
  row.failed = failed;
  row.runs = std::move(runs);
  auto column = [&](auto field) {
    std::vector<double> out;
    for (const Record& r : row.runs) out.push_back(field(r));
    return stat(out);
  };
  for (int k = 0; k < kMetrics; ++k)
    row.metric[k] = column([k](const Record& r) { return r.metric[k]; });
  row.discharged = column([](const Record& r) { return r.discharged_fraction; });
  row.spilled = column([](const Record& r) { return r.spilled_fraction; });
  row.removed = column([](const Record& r) {
    return r.particles > 0 ? static_cast<double>(r.removed) / static_cast<double>(r.particles)
                           : 0.0;
  });
  row.outlet = column([](const Record& r) { return r.outlet_over_extent; });
  row.height = column([](const Record& r) { return r.pile_height; });
  row.width = column([](const Record& r) { return r.pile_width; });
  row.sim_time = column([](const Record& r) { return r.simulated_time; });
  row.wall_time = column([](const Record& r) { return r.wall_time; });
  for (const Record& r : row.runs) {
    // Particles neither through the outlet nor spilled are still in the hopper.
    const bool retained = r.discharged_fraction + r.spilled_fraction < 1.0 - 1e-12;
    if (retained && r.status == "at_rest") ++row.jammed;
    if (retained && r.status == "end_time") ++row.unfinished;
  }
  return row;
}

// ---------------------------------------------------------------------------------------------
// Tables

const char* kCsvHeader =
    "variant,table,runs,failed,jammed,unfinished,particles,"
    "IEx,IEx_spread,IEm,IEm_spread,Mx,Mx_spread,Mm,Mm_spread,Varx,Varx_spread,Varm,Varm_spread,"
    "discharged_fraction,discharged_fraction_spread,spilled_fraction,spilled_fraction_spread,"
    "removed_fraction,removed_fraction_spread,"
    "outlet_over_longest_extent,"
    "pile_height,pile_height_spread,pile_width,pile_width_spread,simulated_time,"
    "simulated_time_spread,study_IEx,study_IEm,study_Mx,study_Mm,study_Varx,study_Varm,"
    "wall_time,wall_time_spread";

std::string csv_table(const std::vector<Row>& rows) {
  std::string out = std::string(kCsvHeader) + "\n";
  for (const Row& r : rows) {
    const Variant& v = *r.variant;
    out += fmt::format("{},{},{},{},{},{},{}", v.name, v.table, r.runs.size(), r.failed, r.jammed,
                       r.unfinished, r.runs.empty() ? 0 : r.runs.front().particles);
    auto both = [&](const Stat& st) { out += fmt::format(",{:.17g},{:.17g}", st.mean, st.spread); };
    for (int k = 0; k < kMetrics; ++k) both(r.metric[k]);
    both(r.discharged);
    both(r.spilled);
    both(r.removed);
    out += fmt::format(",{:.17g}", r.outlet.mean);
    both(r.height);
    both(r.width);
    both(r.sim_time);
    for (int k = 0; k < kMetrics; ++k) out += fmt::format(",{:.17g}", v.published[k]);
    both(r.wall_time);
    out += "\n";
  }
  return out;
}

std::string pm(const Stat& s, int precision = 6) {
  if (s.spread == 0) return fmt::format("{:.{}f}", s.mean, precision);
  return fmt::format("{:.{}f} ± {:.{}f}", s.mean, precision, s.spread, precision);
}

std::string md_table(const std::vector<Row>& rows, int table, bool ours) {
  std::string out =
      "| Type | IEx | IEm | Mx | Mm | Varx | Varm |\n| --- | --- | --- | --- | --- | --- | --- |\n";
  for (const Row& r : rows) {
    if (r.variant->table != table) continue;
    out += "| " + std::string(r.variant->name);
    for (int k = 0; k < kMetrics; ++k)
      out += " | " + (ours ? pm(r.metric[k]) : fmt::format("{:.6f}", r.variant->published[k]));
    out += " |\n";
  }
  return out;
}

std::string md_report(const std::vector<Row>& rows, const StudyOptions& o, int particles,
                      double end_time, double total_wall,
                      const std::vector<std::string>& not_finished) {
  std::string out = "# Hopper study: symmetry of the pile (the study's Tables 3.1 and 3.2)\n\n";
  if (o.partial()) {
    std::string pending;
    for (const Row& r : rows)
      if (r.pending > 0)
        pending += fmt::format("{}{} ({} of its runs)", pending.empty() ? "" : ", ",
                               r.variant->name, r.pending);
    for (const std::string& name : not_finished)
      pending += fmt::format("{}{} (all)", pending.empty() ? "" : ", ", name);
    out += fmt::format(
        "**A report of the runs finished so far** ({}). Up to {} seed{} per variant; the runs "
        "column below says how many finished. Not finished yet, left out: {}. Wall time of the "
        "runs shown: {:.0f} s.\n\n",
        o.report ? std::string("`--report`: nothing was run")
                 : fmt::format("`{}`: this command ran seed {} of each variant", o.partial_option(),
                               o.seed),
        o.seeds, o.seeds == 1 ? "" : "s", pending.empty() ? std::string("none") : pending,
        total_wall);
  }
  out += fmt::format(
      "{} particles per run ({}), time limit {:g} s{}, {} seed{} per variant (one run for a "
      "variant without random input), threads {}. {}Written by `tridem study symmetry{}{}`.\n\n",
      particles,
      particles == 1000 ? "as in the study" : "fewer than the study's 1000, of the same size",
      end_time, o.quick ? " (--quick)" : "", o.seeds, o.seeds == 1 ? "" : "s",
      o.threads < 0 ? std::string("of the scenarios (all cores)") : std::to_string(o.threads),
      o.partial() ? std::string() : fmt::format("Total wall time {:.0f} s. ", total_wall),
      o.quick ? " --quick" : "", o.partial() ? " " + o.partial_option() : std::string());
  out +=
      "Metrics on the final x positions of the particles in the domain (SPEC §6, formulas as "
      "written there: M_m and Var_m measure x_n from IE_m; the study's Table 3.1 evidently "
      "computed them from mass-weighted positions, so its Mm and Varm are not comparable to "
      "ours). Mean ± sample standard deviation over the seeds.\n\n";
  out += "## Table 3.1 — tridem\n\n" + md_table(rows, 1, true) + "\n";
  out += "## Table 3.1 — the study\n\n" + md_table(rows, 1, false) + "\n";
  out += "## Table 3.2 — tridem\n\n" + md_table(rows, 2, true) + "\n";
  out += "## Table 3.2 — the study\n\n" + md_table(rows, 2, false) + "\n";
  out +=
      "## Discharge and piles\n\n| Type | runs | discharged | spilled | left the domain | jammed | "
      "outlet / "
      "longest extent | pile height [m] | pile width [m] | simulated time [s] | wall time [s] "
      "|\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const Row& r : rows) {
    out += fmt::format(
        "| {} | {}{} | {} | {} | {} | {} | {:.2f} | {} | {} | {} | {} |\n", r.variant->name,
        r.runs.size(), r.failed ? fmt::format(" (+{} failed)", r.failed) : "", pm(r.discharged, 3),
        pm(r.spilled, 3), pm(r.removed, 3),
        r.jammed + r.unfinished == 0
            ? std::string("0")
            : fmt::format("{} at rest, {} at the time limit", r.jammed, r.unfinished),
        r.outlet.mean, pm(r.height, 4), pm(r.width, 4), pm(r.sim_time, 2), pm(r.wall_time, 0));
  }
  out +=
      "\n\"jammed\": at rest with particles left in the hopper (an arch over the outlet: a result, "
      "SPEC §6). \"discharged\": the fraction of particles whose centre has passed the outlet "
      "plane through the outlet; \"spilled\": past the funnel, outside the outlet (a lattice wider "
      "than the funnel's top drops its outer columns beside it). \"left the domain\": the fraction "
      "removed after rolling or bouncing off the 0.32 m "
      "floor. Outlet / longest extent: the 50 mm outlet over the largest particle's longest "
      "extent (its diameter, or the longest distance between two of its vertices). Pile: the "
      "extent of the centres below the outlet.\n\n"
      "Pictures: `piles.png` (the final piles, first seed of each variant) and `histograms.png` "
      "(final x positions, seeds pooled). Every run's folder holds its ParaView series "
      "(`snapshot.pvd`), `hopper.csv` (discharge curve and energy budget) and `summary.json`.\n\n"
      "Why our numbers differ from the study's: our particles have friction (μ = 0.5, rolling "
      "friction 0.05 for spheres) where the study's hopper runs had none, so arches and jams are "
      "possible (1000 uniform spheres jam the 4.5-diameter outlet), and spheres that bounce onto "
      "the 0.32 m floor mostly roll off it (\"left the domain\"), so the sphere rows describe "
      "the few that stay on it, while granulates stay where they land; gravity is 9.81 m/s² (the "
      "study's code ran at about 10 "
      "g); our granulates have exactly the volumes of their spheres (the study's code gave them "
      "about 35 % of it); Mm and Varm follow the formulas as written (see above); and the "
      "granulates start upright on a compact lattice so that 10 × 10 of them fit the funnel's "
      "top. See SPEC.md §9.\n";
  return out;
}

// ---------------------------------------------------------------------------------------------
// Running

int run_study(const StudyOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  if (o.seeds < 1) {
    fmt::print(stderr, "tridem study: --seeds must be >= 1, got {}\n", o.seeds);
    return 1;
  }
  if (o.seed > o.seeds) {
    fmt::print(stderr, "tridem study: --seed {} is beyond --seeds {} (seeds are 1 to {})\n", o.seed,
               o.seeds, o.seeds);
    return 1;
  }
  const int wanted = o.particles > 0 ? o.particles : (o.quick ? kQuickParticles : 1000);
  const int n = std::max(1, static_cast<int>(std::lround(std::cbrt(static_cast<double>(wanted)))));
  const int particles = n * n * n;
  const double end_time = o.end_time > 0 ? o.end_time : (o.quick ? kQuickEndTime : 8.0);
  if (particles != wanted)
    fmt::print(stderr, "tridem study: {} particles as a {}x{}x{} lattice: {} particles\n", wanted,
               n, n, n, particles);

  std::vector<Variant> variants = all_variants();
  if (!o.only.empty()) {
    std::vector<Variant> chosen;
    for (const std::string& name : o.only) {
      auto it = std::find_if(variants.begin(), variants.end(),
                             [&](const Variant& v) { return name == v.name || name == v.slug; });
      if (it == variants.end()) {
        std::string known;
        for (const Variant& v : variants)
          known += fmt::format("{}'{}' ({})", known.empty() ? "" : ", ", v.slug, v.name);
        fmt::print(stderr, "tridem study: --variants: unknown variant '{}' (known: {})\n", name,
                   known);
        return 1;
      }
      chosen.push_back(*it);
    }
    variants = std::move(chosen);
  }
  const fs::path out = o.out;
  std::error_code ec;
  if (o.report && !fs::is_directory(out, ec)) {
    fmt::print(stderr, "tridem study: --report: no study in {} (no such folder)\n", out.string());
    return 1;
  }
  fs::create_directories(out, ec);
  if (ec) {
    fmt::print(stderr, "tridem study: cannot create {}: {}\n", out.string(), ec.message());
    return 1;
  }
  fmt::print(
      stderr,
      "tridem study symmetry: {} variants x {} seeds, {} particles each, time limit {:g} s{}; "
      "output in {}\n",
      variants.size(), o.seeds, particles, end_time,
      o.quick ? " (--quick: fewer particles of the same size, a shorter time limit)" : "",
      out.string());

  std::vector<Row> rows;
  std::vector<std::string> not_finished;  // with --report: variants without a finished run
  for (const Variant& v : variants) {
    const fs::path vdir = out / v.slug;
    const fs::path scenario = vdir / "scenario.toml";
    if (!o.report) {
      fs::create_directories(vdir, ec);
      if (auto w = io_detail::write_file_atomic(scenario, std::string(v.scenario)); !w) {
        fmt::print(stderr, "tridem study: {}\n", w.error().message);
        return 1;
      }
    }
    std::vector<Record> records;
    std::size_t failed = 0, pending = 0;
    const int runs = v.random ? o.seeds : 1;
    for (int seed = 1; seed <= runs; ++seed) {
      RunOptions ro;
      ro.file = scenario.string();
      ro.overrides = v.overrides;
      ro.overrides.push_back(fmt::format("lattice.count=[{},{},{}]", n, n, n));
      if (v.random) ro.overrides.push_back(fmt::format("lattice.seed={}", seed + v.seed_offset));
      ro.end_time = end_time;
      ro.threads = o.threads;
      ro.checkpoint_wall = o.checkpoint_wall;  // not an input: a resumed run may change it
      ro.quiet = false;
      ro.label = v.random ? fmt::format("{} seed {}/{}", v.name, seed, runs) : v.name;
      const fs::path dir = vdir / (v.random ? fmt::format("seed{}", seed) : std::string("run"));
      ro.out = dir.string();
      // Reuse a finished run of the same inputs; resume an interrupted one.
      const nlohmann::json before = read_json(dir / "study_run.json");
      const nlohmann::json inputs = {{"overrides", ro.overrides},
                                     {"end_time", end_time},
                                     {"scenario", std::string(v.scenario)}};
      const bool same = !before.is_null() && before.value("inputs", nlohmann::json()) == inputs;
      if (same && before.value("finished", false)) {
        Record r = read_record(dir);
        if (r.finished) {
          fmt::print(stderr, "{}: reused the finished run in {}\n", ro.label, dir.string());
          records.push_back(std::move(r));
          continue;
        }
      }
      if (o.report || (o.seed > 0 && seed != o.seed)) {
        ++pending;  // not finished (running, interrupted, never started or another's): left out
        continue;
      }
      if (same && fs::exists(dir / "checkpoint.bin", ec))
        ro.resume = (dir / "checkpoint.bin").string();
      fs::create_directories(dir, ec);
      (void)io_detail::write_file_atomic(
          dir / "study_run.json", nlohmann::json{{"inputs", inputs}, {"finished", false}}.dump(2));
      RunResult res = run_scenario(ro);
      if (res.code >= 128 || interrupted()) {
        fmt::print(stderr,
                   "tridem study: interrupted during {}; run the same command again to continue "
                   "from its checkpoint\n",
                   ro.label);
        return res.code >= 128 ? res.code : 130;
      }
      if (res.code == 1 && res.status == "input_error") return 1;
      std::string xs = "x,mass\n";
      if (res.hopper)
        for (std::size_t i = 0; i < res.hopper->x.size(); ++i)
          xs += g17(res.hopper->x[i]) + "," + g17(res.hopper->mass[i]) + "\n";
      if (auto w = io_detail::write_file_atomic(dir / "final_x.csv", xs); !w) {
        fmt::print(stderr, "tridem study: {}\n", w.error().message);
        return 1;
      }
      const bool finished = res.code == 0 && final_status(res.status);
      (void)io_detail::write_file_atomic(
          dir / "study_run.json",
          nlohmann::json{{"inputs", inputs}, {"finished", finished}}.dump(2));
      Record r = read_record(dir);
      if (!finished || !r.finished) {
        ++failed;
        fmt::print(stderr, "{}: {} ({}); left out of the table\n", ro.label, res.status,
                   res.message);
        continue;
      }
      fmt::print(stderr,
                 "{}: {} at t = {:.3f} s, discharged {:.1f} %, IEx = {:.3e} m, wall {:.1f} s\n",
                 ro.label, r.status, r.simulated_time, 100 * r.discharged_fraction, r.metric[0],
                 r.wall_time);
      records.push_back(std::move(r));
    }
    if (o.partial() && records.empty() && failed == 0) {
      not_finished.push_back(v.name);
      continue;
    }
    rows.push_back(summarise(v, std::move(records), failed));
    rows.back().pending = pending;
  }

  if (o.partial() && rows.empty()) {
    fmt::print(stderr,
               "tridem study: {}: no finished run in {} for these options (particles, time limit, "
               "variants: a run counts only with the inputs it ran with){}\n",
               o.partial_option(), out.string(),
               o.report ? "" : "; a variant without random input runs only as seed 1");
    return 1;
  }
  const double total_wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (auto w = io_detail::write_file_atomic(out / "symmetry.csv", csv_table(rows)); !w) {
    fmt::print(stderr, "tridem study: {}\n", w.error().message);
    return 1;
  }
  double wall = total_wall;
  if (o.partial()) {  // what the runs shown took, not this command
    wall = 0;
    for (const Row& r : rows)
      for (const Record& rec : r.runs) wall += rec.wall_time;
  }
  const std::string md = md_report(rows, o, particles, end_time, wall, not_finished);
  if (auto w = io_detail::write_file_atomic(out / "symmetry.md", md); !w) {
    fmt::print(stderr, "tridem study: {}\n", w.error().message);
    return 1;
  }
  // Pictures: the first run's final pile per variant, and the x positions of all its runs.
  std::vector<ImagePanel> piles;
  std::vector<HistogramPanel> hist;
  for (const Row& r : rows) {
    if (r.runs.empty()) continue;
    piles.push_back(
        {fmt::format("{} ({})", r.variant->name, r.runs.front().dir.filename().string()),
         r.runs.front().png});
    HistogramPanel h;
    h.label =
        fmt::format("{}: {} run{}", r.variant->name, r.runs.size(), r.runs.size() == 1 ? "" : "s");
    for (const Record& rec : r.runs) h.values.insert(h.values.end(), rec.x.begin(), rec.x.end());
    hist.push_back(std::move(h));
  }
  if (!piles.empty()) {
    const std::string title = fmt::format("Final piles, {} particles", particles);
    if (auto w = write_image_grid(piles, 3, 480, 360, title, out / "piles.png"); !w)
      fmt::print(stderr, "tridem study: {}\n", w.error().message);
    HistogramOptions ho;
    ho.title = "Final x positions of the particles in the domain";
    if (auto w = write_histograms(hist, ho, out / "histograms.png"); !w)
      fmt::print(stderr, "tridem study: {}\n", w.error().message);
  }
  fmt::print("{}", md);
  fmt::print(stderr, "tridem study: wrote {}, {}, piles.png and histograms.png in {:.0f} s\n",
             (out / "symmetry.csv").string(), (out / "symmetry.md").string(), total_wall);
  for (const Row& r : rows)
    if (r.failed) return 2;
  return 0;
}

}  // namespace

void add_study_commands(CLI::App& app, int& exit_code) {
  CLI::App* study = app.add_subcommand("study", "Studies made of many runs");
  study->require_subcommand(1);
  auto o = std::make_shared<StudyOptions>();
  CLI::App* s = study->add_subcommand(
      "symmetry",
      "The source study's Tables 3.1 and 3.2: six hopper variants (Sphere, Triangle, *Sphere, "
      "*Triangle, Triangle 10, Triangle 60) over several seeds; writes symmetry.csv, symmetry.md, "
      "piles.png, histograms.png and every run's outputs. Run it again with the same options to "
      "continue an interrupted study. Exit 2 when a run had trouble.");
  s->add_option("--out", o->out, "Output folder")->capture_default_str();
  s->add_flag("--quick", o->quick,
              fmt::format("A few minutes on 2 cores: {} particles of the same size, time limit "
                          "{:g} s (each may be overridden)",
                          kQuickParticles, kQuickEndTime));
  s->add_option("--particles", o->particles,
                "Particles per run (a cubic lattice n x n x n; default 1000, the study's)")
      ->check(CLI::Range(1, 10'000'000));
  s->add_option("--seeds", o->seeds, "Seeds per variant (sizes and shapes)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  s->add_option("--threads", o->threads, "Threads per run (0 = all cores; default: the scenarios')")
      ->check(CLI::Range(0, 4096));
  s->add_option("--end-time", o->end_time, "Time limit of every run [s] (default 8)")
      ->check(seconds_check(false));
  s->add_option("--variants", o->only,
                "Only these variants (names or folders: sphere, triangle, sphere_nonuniform, "
                "triangle_nonuniform, triangle10, triangle60)")
      ->delimiter(',');
  s->add_option("--checkpoint-wall", o->checkpoint_wall,
                "Also checkpoint every run after every this many seconds of wall time (0: off; "
                "changes no result: a study resumed with another value reuses its runs)")
      ->check(seconds_check(true))
      ->capture_default_str();
  s->add_option("--seed", o->seed,
                "Run only this seed of each variant (1 to --seeds; a variant without random "
                "input runs as seed 1), reusing the others' finished runs: several processes or "
                "machines sharing --out may run a study's seeds side by side")
      ->check(CLI::Range(1, 1000));
  s->add_flag("--report", o->report,
              "Run nothing: write the tables and pictures from the runs that have finished (of a "
              "study still running, or left unfinished), naming those that have not");
  s->callback([o, &exit_code] { exit_code = run_study(*o); });
}

}  // namespace tridem::cli
