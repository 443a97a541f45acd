#pragma once
// Checks shared by the path solvers (path_solve.cpp, coupled_timing.cpp); not installed.
#include <string>
#include <vector>

#include "urcam/solvers/path_problem.hpp"
#include "urcam/solvers/solve.hpp"

namespace urcam::solvers::detail {

/// First waypoint of `m` that misses a pose tolerance of `po` (by more than `slack`), a joint
/// limit, the joint-step speed limit (ratio > 1 + 1e-6) or the clearance, with the reason
/// ("waypoint K: ..." with the numbers) in `why`; -1 when all pass.
int first_violation(const std::vector<WaypointMargins>& m, const PathProblemOptions& po,
                    double slack, std::string& why);

/// Ipopt settings for a warm start that is feasible and near the optimum (stage 2, the coupled
/// solve): bounds kept exact and the start kept where it is (no 1 % push into the interior), an
/// adaptive barrier from `mu_init` capped at `mu_max`, MUMPS with approximate minimum degree
/// (2.8x faster than the default ordering on the banded KKT systems at N = 1000) and a 100 %
/// workspace margin instead of 1000 % (MUMPS grows it itself when short).
void set_warm_start_ipopt_options(SolverOptions& so, double mu_init, double mu_max);

}  // namespace urcam::solvers::detail
