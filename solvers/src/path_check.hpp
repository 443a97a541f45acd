#pragma once
// Checks shared by the path solvers (path_solve.cpp, coupled_timing.cpp); not installed.
#include <string>
#include <vector>

#include "urcam/solvers/path_problem.hpp"

namespace urcam::solvers::detail {

/// First waypoint of `m` that misses a pose tolerance of `po` (by more than `slack`), a joint
/// limit, the joint-step speed limit (ratio > 1 + 1e-6) or the clearance, with the reason
/// ("waypoint K: ..." with the numbers) in `why`; -1 when all pass.
int first_violation(const std::vector<WaypointMargins>& m, const PathProblemOptions& po,
                    double slack, std::string& why);

}  // namespace urcam::solvers::detail
