// The simulation subcommands of the tridem tool: `check` (load and validate a scenario) and
// `run` (simulate it, writing summary, traces, VTK series, pictures and checkpoints).
#pragma once

#include <CLI/CLI.hpp>

#include <cmath>
#include <string>

namespace tridem::cli {

// A duration option: a finite number of seconds, > 0 (or >= 0 with allow_zero), refused with a
// message that says so (CLI11's own range checks print the double's largest value as a bound).
inline CLI::Validator seconds_check(bool allow_zero) {
  return CLI::Validator(
      [allow_zero](std::string& v) -> std::string {
        double x = 0.0;
        std::size_t used = 0;
        try {
          x = std::stod(v, &used);
        } catch (...) {
          used = 0;
        }
        if (used == 0 || used != v.size() || !std::isfinite(x) || x < 0.0 ||
            (!allow_zero && x == 0.0))
          return std::string("must be a finite number of seconds ") +
                 (allow_zero ? ">= 0" : "> 0") + ", not '" + v + "'";
        return {};
      },
      allow_zero ? "SECONDS>=0" : "SECONDS>0");
}

// Registers `check` and `run` on the app. Each subcommand sets `exit_code` when run.
void add_run_commands(CLI::App& app, int& exit_code);

}  // namespace tridem::cli
