// `tridem study symmetry`: the source study's Tables 3.1 and 3.2 (SPEC §6) reproduced by one
// command. Runs the six hopper variants — Sphere, Triangle, *Sphere, *Triangle (non-uniform
// mass), Triangle 10 and Triangle 60 — over several seeds and writes, into the output folder:
//   symmetry.csv, symmetry.md   one row per variant (mean and spread over the seeds), with the
//                               study's published values beside ours
//   piles.png                   the final piles side by side (first seed of each variant)
//   histograms.png              the particles' final x positions per variant (seeds pooled)
//   <variant>/scenario.toml     the scenario each variant ran, and per seed a folder with the
//   <variant>/seed<k>/          run's own outputs (summary.json, hopper.csv, the ParaView series,
//                               final.png, final_x.csv)
// A study that is interrupted (SIGINT, SIGTERM) continues where it stopped when run again with
// the same options: finished runs are reused, an interrupted one resumes from its checkpoint.
#pragma once

#include <CLI/CLI.hpp>

namespace tridem::cli {

// Registers `study` (with its subcommand `symmetry`) on the app; sets `exit_code` when run.
void add_study_commands(CLI::App& app, int& exit_code);

}  // namespace tridem::cli
