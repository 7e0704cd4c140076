// Running one scenario to its end: what `tridem run` does, and what `tridem study` does for
// every variant. Loads the file (with --set overrides), builds the World, steps it and writes
// the outputs into the output folder:
//   summary.json    the run's figures (status, steps, times, energies, hopper metrics, profile)
//   traces.csv      the traced bodies over time
//   hopper.csv      with a hopper: discharge curve and energy budget over time
//   snapshot.pvd    the VTK series (ParaView), with its .vtp files
//   final.png       a picture of the final state
//   checkpoint.bin  a checkpoint to resume from (always after trouble or an interruption)
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tridem/output/frame.hpp"
#include "tridem/scene/hopper_metrics.hpp"
#include "tridem/world/world.hpp"

namespace tridem::cli {

// --checkpoint-wall's default, s: ten minutes of work at most lost by a run that is killed.
inline constexpr double kDefaultCheckpointWall = 600.0;

struct RunOptions {
  std::string file;                    // the scenario file
  std::vector<std::string> overrides;  // --set KEY=VALUE, in order
  std::string out;                     // output folder (default: the scenario's output.dir)
  int threads = -1;                    // -1: the scenario's
  double end_time = -1.0;              // -1: the scenario's
  std::string resume;                  // checkpoint to continue from
  // Also write a checkpoint whenever this much wall time (s) has passed since the last one
  // (0: only the scenario's checkpoint_every): a run killed without warning (SIGKILL, a node
  // lost, a batch system's hard limit) loses at most this much work. Not part of the scenario:
  // it changes no result, so a run may be resumed with another value.
  double checkpoint_wall = kDefaultCheckpointWall;
  bool quiet = false;  // no progress output
  std::string label;   // prefix of progress lines (the study's variant)
};

struct RunResult {
  int code = 1;        // 0 ok, 1 input or output error, 2 step trouble, 128 + n signal n
  std::string status;  // "at_rest", "end_time", "step_error", "interrupted", ...
  std::string message;
  std::filesystem::path dir;
  double simulated_time = 0, wall_time = 0;  // s
  std::uint64_t steps = 0;
  std::size_t particles = 0;
  // The final state's, when the scenario has a hopper (with the particles' x and masses).
  std::optional<HopperMetrics> hopper;
  std::optional<OutletRatios> outlet;
  Frame final_frame;  // for pictures
  std::uint64_t state_hash = 0;
};

// Loads, builds, runs and writes; messages go to stderr. Never throws.
RunResult run_scenario(const RunOptions& options);

// True once SIGINT or SIGTERM arrived during a run (the run then stops with a checkpoint).
bool interrupted();

Frame make_frame(const World& world);

}  // namespace tridem::cli
