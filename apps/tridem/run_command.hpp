// The simulation subcommands of the tridem tool: `check` (load and validate a scenario) and
// `run` (simulate it, writing summary, traces, VTK series, pictures and checkpoints).
#pragma once

#include <CLI/CLI.hpp>

namespace tridem::cli {

// Registers `check` and `run` on the app. Each subcommand sets `exit_code` when run.
void add_run_commands(CLI::App& app, int& exit_code);

}  // namespace tridem::cli
