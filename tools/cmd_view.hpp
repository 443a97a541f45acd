#pragma once
/// @file
/// `urcam view`: the HTML report of a plan (urcam/core/html_report.hpp on the command line). See
/// docs/viewer.md.

#include <CLI/CLI.hpp>

#include "commands.hpp"

namespace urcam::cli {

/// Registers `urcam view OUTDIR|TRAJ.csv [--robot ur5] [--tcp x,y,z,rx,ry,rz] [--part PART.stl
/// [--part-pose x,y,z,rx,ry,rz] [--units mm|cm|m|in] [--up z|y]] [--report R.json]
/// [--title T] [-o report.html]`. OUTDIR is a plan folder: its `trajectory.csv` (or its only
/// .csv) and, when present, its `report.json` (which also supplies the robot when --robot is
/// not given); the page goes to OUTDIR/report.html by default, next to TRAJ.csv as TRAJ.html
/// otherwise. Prints one summary line and the notes. Exit codes: 0
/// written, 2 bad flags or input (CSV, part, report; named with the place), 1 unexpected failure
/// or a urcam built without the page's JavaScript (the message says what to run).
CommandRunner add_view_command(CLI::App& app);

}  // namespace urcam::cli
