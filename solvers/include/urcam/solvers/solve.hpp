#pragma once
/// @file
/// Solving a NonlinearProgram with a named back-end:
///
///     auto solver = urcam::solvers::make_solver("ipopt");
///     SolveResult r = solver->solve(problem, SolverOptions{});
///     if (succeeded(r.status)) use(r.x);
///
/// Error policy: misuse (a problem whose sizes or sparsity indices are inconsistent, an option
/// out of range, an unknown back-end option, an exact Hessian requested from a problem without
/// one) throws std::invalid_argument with "expected X, got Y". Everything that depends on the
/// numbers (infeasible, not converged, evaluation failed, inconsistent bounds) is a SolveStatus.
/// The library never prints unless SolverOptions::print_level > 0.

#include <limits>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "urcam/solvers/nonlinear_program.hpp"

namespace urcam::solvers {

/// Where second derivatives come from.
enum class HessianMode {
  kAuto,           ///< exact when NonlinearProgram::has_hessian(), else limited-memory
  kExact,          ///< NonlinearProgram::hessian_values (throws if !has_hessian())
  kLimitedMemory,  ///< limited-memory quasi-Newton (L-BFGS), Hessian callbacks never called
};

/// Options common to every back-end. Defaults suit a well-scaled problem of a few thousand
/// variables.
struct SolverOptions {
  /// Convergence tolerance (> 0, dimensionless). Ipopt: `tol` (scaled KKT error). NLopt:
  /// relative tolerance on f and on x (`ftol_rel`, `xtol_rel`). Smaller = more iterations.
  double tolerance = 1e-8;
  /// Largest constraint or bound violation (> 0, in the constraints' own units) a point may
  /// have to count as solved. Ipopt: `constr_viol_tol`; note that Ipopt also relaxes every
  /// bound by its `bound_relax_factor` (1e-8 relative by default; set number_options
  /// "bound_relax_factor" = 0 for exact bounds). NLopt: the per-constraint tolerance, and a
  /// point returned with a larger violation is reported kInfeasible.
  double constraint_tolerance = 1e-6;
  /// Iteration limit (>= 0). Ipopt: `max_iter` (iterations). NLopt, which has no iteration
  /// counter: `maxeval` (objective evaluations). Reaching it gives kMaxIterations.
  int max_iterations = 3000;
  /// Time limit in seconds (> 0; kInfinity = none). Ipopt: `max_cpu_time` (CPU time). NLopt:
  /// `maxtime` (wall-clock time). Reaching it gives kMaxTime.
  double max_cpu_time = kInfinity;
  /// Back-end output on stdout: 0 (default) = silent; Ipopt accepts 1..12 (5 = its usual
  /// iteration table). NLopt never prints and ignores it.
  int print_level = 0;
  /// Source of second derivatives. NLopt's algorithms are first-order/quasi-Newton and never
  /// use the Hessian; kExact with NLopt still requires has_hessian() for consistency.
  HessianMode hessian = HessianMode::kAuto;
  /// Back-end specific options, applied after (and so overriding) the ones above. Ipopt: any
  /// Ipopt option by its name (e.g. "mu_strategy" = "adaptive", "acceptable_tol" = 1e-6).
  /// NLopt numbers: "ftol_rel", "ftol_abs", "xtol_rel", "xtol_abs", "stopval",
  /// "initial_step"; ints: "vector_storage" (L-BFGS memory); strings: "local_algorithm" of
  /// nlopt-auglag ("lbfgs", "mma", "slsqp"). Unknown names or invalid values throw
  /// std::invalid_argument.
  std::map<std::string, std::string> string_options;
  std::map<std::string, double> number_options;  ///< see string_options
  std::map<std::string, int> int_options;        ///< see string_options
};

/// How a solve ended.
enum class SolveStatus {
  kSolved,                   ///< converged to the requested tolerances
  kSolvedToAcceptableLevel,  ///< converged to looser tolerances only (Ipopt's "acceptable"
                             ///< level; NLopt stopped by round-off at a feasible point)
  kInfeasible,               ///< converged to a (locally) infeasible point
  kMaxIterations,            ///< iteration/evaluation limit reached; x is the last iterate
  kMaxTime,                  ///< time limit reached; x is the last iterate
  kDiverging,                ///< iterates grow without bound (problem likely unbounded)
  kNumericalFailure,         ///< restoration failed, error in the step computation, ...
  /// The search direction became too small to make progress (Ipopt's
  /// Search_Direction_Becomes_Too_Small): x is the last iterate, often converged to within a
  /// looser tolerance (a kink of a non-smooth row, e.g. a clearance minimum switching between
  /// witnesses, keeps the dual infeasibility from settling). Not `succeeded`; a caller that can
  /// verify x independently may use it.
  kStalled,
  kEvaluationError,  ///< a callback returned false or threw and the solver gave up
  kInvalidProblem,   ///< bad data (lower > upper bound, non-finite start, constraint
                     ///< kinds the algorithm cannot handle, too few degrees of freedom)
  kFailed,           ///< any other back-end failure; see SolveResult::message
};

/// Short name of a status, e.g. "solved", "max-iterations". O(1).
[[nodiscard]] std::string_view to_string(SolveStatus status);

/// True for kSolved and kSolvedToAcceptableLevel.
[[nodiscard]] constexpr bool succeeded(SolveStatus status) {
  return status == SolveStatus::kSolved || status == SolveStatus::kSolvedToAcceptableLevel;
}

/// Outcome of one solve.
struct [[nodiscard]] SolveResult {
  SolveStatus status = SolveStatus::kFailed;
  /// Human-readable reason: the back-end's status name and, for evaluation errors, which
  /// callback failed and the exception text.
  std::string message;
  /// Final iterate (size n); the starting point if the back-end never produced one.
  Eigen::VectorXd x;
  /// f(x) at the final iterate; NaN when unknown.
  double objective = std::numeric_limits<double>::quiet_NaN();
  /// Largest violation of a constraint bound or variable bound at x (max abs, >= 0, in the
  /// constraints' units); NaN when g(x) could not be evaluated.
  double constraint_violation = std::numeric_limits<double>::quiet_NaN();
  /// Ipopt: iterations. NLopt: objective evaluations (it has no iteration count).
  int iterations = 0;
  int objective_evaluations = 0;   ///< calls of NonlinearProgram::objective
  int gradient_evaluations = 0;    ///< calls of NonlinearProgram::objective_gradient
  int constraint_evaluations = 0;  ///< calls of NonlinearProgram::constraints
  int jacobian_evaluations = 0;    ///< calls of NonlinearProgram::jacobian_values
  int hessian_evaluations = 0;     ///< calls of NonlinearProgram::hessian_values
  /// Wall-clock duration of the whole solve() call, seconds.
  double solve_time_seconds = 0.0;
};

/// A solver back-end. Each solve() is independent (no state carried between solves). Not
/// thread-safe: do not run two solves of one back-end concurrently (Ipopt's sequential MUMPS
/// keeps global state).
class NlpSolver {
 public:
  virtual ~NlpSolver() = default;
  /// Name as accepted by make_solver, e.g. "ipopt".
  [[nodiscard]] virtual std::string_view name() const = 0;
  /// Minimises `problem` from its starting point. Throws std::invalid_argument on misuse (see
  /// file comment); never lets an exception of a problem callback escape.
  virtual SolveResult solve(NonlinearProgram& problem, const SolverOptions& options) = 0;
  /// solve() with default options.
  SolveResult solve(NonlinearProgram& problem) { return solve(problem, SolverOptions{}); }
};

/// Names accepted by make_solver:
///  * "ipopt"        — interior point, sparse, exact or L-BFGS Hessian; backtracks when a
///                     callback fails; the default choice;
///  * "nlopt-slsqp"  — SQP with dense BFGS; equality and inequality constraints; O(n^2) memory,
///                     O(n^3) per iteration: small problems only;
///  * "nlopt-mma"    — method of moving asymptotes; inequality constraints only; needs finite
///                     variable bounds to progress well;
///  * "nlopt-auglag" — augmented Lagrangian around a local optimiser (L-BFGS by default);
///                     equality and inequality constraints;
///  * "nlopt-lbfgs"  — L-BFGS; bound constraints only.
/// The NLopt back-ends need dense constraint gradients (O(m n) memory and time per Jacobian,
/// built from the sparse one), stop at the first failed callback, and return kInvalidProblem
/// for constraint kinds their algorithm does not handle.
[[nodiscard]] const std::vector<std::string>& solver_names();

/// Creates a back-end by name (see solver_names). Throws std::invalid_argument "expected one of
/// ipopt, nlopt-slsqp, ..., got X" for an unknown name.
[[nodiscard]] std::unique_ptr<NlpSolver> make_solver(std::string_view name);

}  // namespace urcam::solvers
