#pragma once
/// @file
/// `urcam plan JOB.yaml -o OUTDIR`: the whole pipeline from one job file (urcam/core/job_file.hpp,
/// urcam/solvers/plan.hpp). Writes OUTDIR/trajectory.csv, program.script, report.json and the
/// previews only when every stage succeeded (report.json also on failure). See docs/job-file.md.

#include <CLI/CLI.hpp>

#include "commands.hpp"

namespace urcam::cli {

/// Exit codes of `urcam plan` (documented in docs/job-file.md; the other commands use
/// cli_parse.hpp's): 0 planned, 1 usage, 2 bad input, 3 infeasible, 4 internal error.
inline constexpr int kPlanExitUsage = 1;
inline constexpr int kPlanExitBadInput = 2;
inline constexpr int kPlanExitInfeasible = 3;
inline constexpr int kPlanExitInternal = 4;

/// Registers `urcam plan JOB.yaml -o OUTDIR [--set key=value ...] [--speed V] [--solver S]
/// [--max-iter N] [--tolerance L] [--move M] [--frame F] [--blend B] [--dump-config] [--quiet]
/// [--json] [--timings] [--html] [--print-reference]`.
CommandRunner add_plan_command(CLI::App& app);

}  // namespace urcam::cli
