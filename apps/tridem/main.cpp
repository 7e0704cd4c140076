// tridem: the command-line tool. Subcommands live in files named after what they do.
#include <exception>

#include <fmt/core.h>
#include <CLI/CLI.hpp>

#include "mesh_commands.hpp"
#include "run_command.hpp"
#include "study_command.hpp"
#include "tridem/version.hpp"

int main(int argc, char** argv) {
  CLI::App app{"tridem: DEM with triangle-mesh particles"};
  app.set_version_flag("--version", std::string("tridem ") + tridem::version);
  app.require_subcommand(1);
  int exit_code = 0;
  tridem::cli::add_mesh_commands(app, exit_code);
  tridem::cli::add_run_commands(app, exit_code);
  tridem::cli::add_study_commands(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    fmt::print(stderr, "tridem: error: {}\n", e.what());
    return 1;
  }
  return exit_code;
}
