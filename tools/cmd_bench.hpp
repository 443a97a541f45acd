#pragma once
/// @file
/// `urcam bench`: the example jobs through the whole pipeline at several waypoint counts and
/// solvers; prints a table of stage times and solve quality, writes JSON / Markdown, compares
/// against or rewrites a regression baseline (urcam/solvers/bench.hpp, docs/benchmarks.md).

#include <CLI/CLI.hpp>

#include "commands.hpp"

namespace urcam::cli {

/// Registers `urcam bench [--waypoints N,..] [--jobs NAME,..] [--solver S,..] [--repeat N]
/// [--quick] [--examples DIR] [--json OUT] [--markdown OUT] [--baseline FILE]
/// [--update-baseline FILE]`. Exit 0; 2 bad input; 4 regression against --baseline.
CommandRunner add_bench_command(CLI::App& app);

}  // namespace urcam::cli
