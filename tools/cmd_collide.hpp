#pragma once
/// @file
/// `urcam collide`: the clearance of a joint trajectory in a cell (urcam/solvers/collision.hpp).

#include <CLI/CLI.hpp>

#include "commands.hpp"

namespace urcam::cli {

/// Registers `urcam collide TRAJ.csv --robot ur5 [--tcp POSE] [--tool SPEC].. [--tip-allowance L]
/// [--part PART.stl --part-units mm --part-pose x,y,z,rx,ry,rz] [--obstacle SPEC].. [--table Z]
/// [--allow A:B].. [--margin L] [--no-segments] [--json]`: per waypoint the smallest clearance
/// minus the required margin and the pair attaining it, then each joint-linear segment between
/// consecutive waypoints checked without tunnelling. Exit codes: 0 clear, 4 a waypoint or segment
/// collides or violates the margin (each named with index, pair and distance), 2 bad input (flag
/// and value, file, waypoint without joints), 1 unexpected failure (e.g. an unsupported pair).
CommandRunner add_collide_command(CLI::App& app);

}  // namespace urcam::cli
