#pragma once
/// @file
/// `urcam solve`: the joint-path solver. Reads a trajectory CSV of TCP poses, chooses one IK
/// branch per waypoint for the whole path at once (stage 1, urcam/core/branch_choice.hpp), then
/// solves one NLP over the whole path (stage 2, urcam/solvers/path_problem.hpp) and writes the
/// CSV back with the joint and diagnostics columns filled. See docs/solve.md.

#include <CLI/CLI.hpp>

#include "commands.hpp"

namespace urcam::cli {

/// Registers `urcam solve PATH.csv -o TRAJ.csv --robot ur5 [--tcp x,y,z,rx,ry,rz]
/// [--free-z ANGLE] [--free-z-samples N] [--speed V] [--slack S] [--start q1,..,q6]
/// [--solver ipopt|nlopt-slsqp|nlopt-auglag|none] [--position-tol L] [--tilt-tol A]
/// [--max-iter N] [--hessian exact|lbfgs] [--allow-partial] [--report R.json]`. Prints a
/// one-line summary. Exit codes: 0 written, 2 bad flags, CSV or pose (rows without a pose are
/// named), 3 no joint path (the first failing waypoint and the reason; with --allow-partial the
/// feasible prefix is written and the message says so), 1 unexpected failure. The report (JSON)
/// is written on success and on exit 3.
CommandRunner add_solve_command(CLI::App& app);

}  // namespace urcam::cli
