// The mesh subcommands of the tridem tool: mesh-info and mesh-gen.
#pragma once

#include <CLI/CLI.hpp>

namespace tridem::cli {

// Registers `mesh-info` and `mesh-gen` on the app. Each subcommand sets `exit_code` when run.
void add_mesh_commands(CLI::App& app, int& exit_code);

}  // namespace tridem::cli
