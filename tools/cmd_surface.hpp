#pragma once
/// @file
/// `urcam surface`: a path on an STL part between picked points, with tool poses, written as
/// Table 2 CSV (urcam/core/path_poses.hpp and urcam/solvers/mesh_query.hpp on the command line).

#include <CLI/CLI.hpp>

#include "commands.hpp"

namespace urcam::cli {

/// Registers `urcam surface PART.stl (--pick x,y,z ... | --pick-node ID ... | --picks FILE)
/// -o PATH.csv [--units mm|cm|m|in] [--up z|y] [--feature-angle A] [--part-pose x,y,z,rx,ry,rz]
/// [--method geodesic|plane|paper] [--step 2mm] [--lead-angle A] [--work-angle A] [--standoff L]
/// [--pick-tolerance 1mm]`. Picks are in the part frame P (m, after --units and --up). Prints a
/// summary (length, waypoints, mesh defects, largest normal change). Exit codes: 0 written, 2 bad
/// flags, file or pick (a pick off the part names its index and distance), 3 picks not joined
/// (unconnected parts, plane section leaving the part), 1 unexpected failure.
CommandRunner add_surface_command(CLI::App& app);

}  // namespace urcam::cli
