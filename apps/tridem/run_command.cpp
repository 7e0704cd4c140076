#include "run_command.hpp"

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "runner.hpp"
#include "tridem/scene/build_world.hpp"
#include "tridem/scene/scenario.hpp"

namespace tridem::cli {
namespace {

// ---------------------------------------------------------------------------------------------
// check

struct CheckOptions {
  std::string file;
  std::vector<std::string> overrides;
};

int run_check(const CheckOptions& o) {
  Result<Scenario> sc = load_scenario(o.file, o.overrides);
  if (!sc) {
    fmt::print(stderr, "{}\n", sc.error().message);
    return 1;
  }
  Result<World> world = build_world(*sc);
  if (!world) {
    fmt::print(stderr, "{}\n", world.error().message);
    return 1;
  }
  const Scenario& s = *sc;
  std::size_t spheres = 0, meshes = 0, obstacles = 0;
  for (const ScenarioBody& b : s.bodies) {
    if (b.motion != Motion::free)
      ++obstacles;
    else if (b.shape_kind == ShapeKind::sphere)
      ++spheres;
    else
      ++meshes;
  }
  const double dt = world->auto_time_step();
  fmt::print(
      "{}: OK. {} bodies: {} particles ({} spheres, {} meshes, {:.6g} kg) and {} obstacles; {} "
      "materials, {} shapes, {} traced bodies; dt {:.6g} s ({}), end time {:.6g} s (about {} "
      "steps){}; output to {}.\n",
      o.file, s.bodies.size(), s.particle_count(), spheres, meshes, s.particle_mass(), obstacles,
      s.materials.size(), s.shapes.size(), s.traced_bodies().size(), dt,
      s.world.dt > 0 ? "given" : "automatic", s.end_time,
      static_cast<long long>(std::ceil(s.end_time / dt)),
      s.stop_when_at_rest ? fmt::format(", or at rest below {:g} J", *s.stop_when_at_rest) : "",
      s.output.dir.string());
  return 0;
}

constexpr const char* kSetHelp =
    "Change a key of the scenario file before it is checked, as if the file said so (repeatable): "
    "a dotted path with indices for arrays of tables and a TOML value, e.g. "
    "--set lattice[0].count=[30,30,12] --set simulation.end_time=2 --set lattice.shape=granulate";

}  // namespace

void add_run_commands(CLI::App& app, int& exit_code) {
  auto check = std::make_shared<CheckOptions>();
  CLI::App* c = app.add_subcommand(
      "check", "Load and validate a scenario file, print a summary (exit 1 on an error)");
  c->add_option("file", check->file, "Scenario file (TOML)")->required();
  c->add_option("--set", check->overrides, kSetHelp)->type_name("KEY=VALUE");
  c->callback([check, &exit_code] { exit_code = run_check(*check); });

  auto run = std::make_shared<RunOptions>();
  CLI::App* r = app.add_subcommand(
      "run",
      "Simulate a scenario to its end time. Writes summary.json, traces.csv, a VTK series "
      "(snapshot.pvd), final.png and checkpoint.bin into the output folder. With "
      "simulation.stop_when_at_rest the run stops once the particles' *translational* kinetic "
      "energy stays below the threshold for 0.05 s of simulated time, after it has first been "
      "above it (spheres may spin about the vertical forever, so rotation is not counted). "
      "SIGINT/SIGTERM write a checkpoint and exit with 130/143. Exit 2 when a step reports "
      "trouble.");
  r->add_option("file", run->file, "Scenario file (TOML)")->required();
  r->add_option("--set", run->overrides, kSetHelp)->type_name("KEY=VALUE");
  r->add_option("--out", run->out,
                "Output folder (default: the scenario's output.dir; with --resume, the "
                "checkpoint's folder)");
  r->add_option("--threads", run->threads, "Threads (0 = all cores; default: the scenario's)")
      ->check(CLI::Range(0, 4096));
  r->add_option("--end-time", run->end_time, "Simulated end time [s] instead of the scenario's");
  r->add_option("--resume", run->resume,
                "Continue from this checkpoint (written by a run of the same scenario file)");
  r->add_option("--checkpoint-wall", run->checkpoint_wall,
                "Also write a checkpoint after every this many seconds of wall time, so that a "
                "run killed without warning loses at most that much work (0: off; changes no "
                "result)")
      ->check(seconds_check(true))
      ->capture_default_str();
  r->add_flag("--quiet", run->quiet, "No progress output");
  r->callback([run, &exit_code] { exit_code = run_scenario(*run).code; });
}

}  // namespace tridem::cli