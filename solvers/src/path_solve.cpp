// solve_path: stage 1 (choose_branches) then stage 2 (PathProblem through a back-end), the
// independent check of the result and the statuses.

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "urcam/solvers/path_problem.hpp"

#include "path_check.hpp"

namespace urcam::solvers {
namespace {

/// Back-end outcomes whose x the independent check decides on: converged, or stalled (see
/// SolveStatus::kStalled).
bool usable(SolveStatus s) { return succeeded(s) || s == SolveStatus::kStalled; }

constexpr double kPi = 3.14159265358979323846;

std::string num(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 3);
  return std::string(buf, r.ptr);
}

double seconds_between(std::chrono::steady_clock::time_point a,
                       std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

[[noreturn]] void misuse(const std::string& what, const std::string& got) {
  std::string m = "solve_path: expected ";
  m.append(what).append(", got ").append(got);
  throw std::invalid_argument(m);
}

PathSolveStatus from_stage1(BranchChoiceStatus s) {
  switch (s) {
    case BranchChoiceStatus::kOk:
      return PathSolveStatus::kSolved;
    case BranchChoiceStatus::kInvalidPose:
      return PathSolveStatus::kInvalidPose;
    case BranchChoiceStatus::kOutsideJointLimits:
      return PathSolveStatus::kJointLimits;
    case BranchChoiceStatus::kUnreachable:
    case BranchChoiceStatus::kNoContinuousPath:
    case BranchChoiceStatus::kNoClearance:
      return PathSolveStatus::kInfeasibleWaypoint;
  }
  return PathSolveStatus::kSolverFailure;
}

/// Pulls an unreachable target towards the shoulder (a point on axis 1 at the height of axis 2)
/// by up to `tolerance`, for stage 1 only: a target just outside the reach sphere becomes
/// reachable, and stage 2 then meets the original target within the tolerance. Returns false if
/// no pulled position is reachable.
bool relax_target(const RobotModel& model, const Isometry3& X_FT, double tolerance, Isometry3& X) {
  ChainWorkspace ws;
  model.chain().forward(JointVector::Zero(), ws);
  const Vector3 o1 = ws.X_BL[0].translation();
  const Vector3 z1 = ws.X_BL[0].linear().col(2);
  const Vector3 o2 = ws.X_BL[1].translation();
  const Vector3 c = o1 + z1 * z1.dot(o2 - o1);
  const Vector3 d = X.translation() - c;
  if (!(d.norm() > 0.0)) return false;
  const Vector3 u = d.normalized();
  for (double f : {0.25, 0.5, 0.75, 0.95}) {
    Isometry3 Y = X;
    Y.translation() -= f * tolerance * u;
    if (model.inverse_tcp(Y, X_FT).ok()) {
      X = Y;
      return true;
    }
  }
  return false;
}

int first_singular(const std::vector<WaypointMargins>& m, const std::vector<JointVector>& q,
                   double threshold, std::string& why) {
  if (!(threshold > 0.0)) return -1;
  for (std::size_t k = 0; k < m.size(); ++k) {
    const WaypointMargins& w = m[k];
    // Between two waypoints on either side of a singularity the controller's straight-line
    // motion passes through it (joints 4 and 6, or the elbow, would have to turn without bound),
    // however far both waypoints are from it: a sign change of sin q5 / sin q3 is a crossing.
    if (k > 0 && k < q.size()) {
      for (const int j : {4, 2}) {
        const double a = std::sin(q[k - 1][j]);
        const double b = std::sin(q[k][j]);
        if (a * b < 0.0) {
          why = "waypoints ";
          why.append(std::to_string(k - 1)).append("-").append(std::to_string(k)).append(": ");
          why.append(j == 4 ? "the wrist passes through its singularity between them (sin q5 "
                            : "the elbow passes through its singularity between them (sin q3 ");
          why.append("from ").append(num(a)).append(" to ").append(num(b)).append(")");
          return static_cast<int>(k);
        }
      }
    }
    const char* which = nullptr;
    double v = 0.0;
    if (w.wrist < threshold) {
      which = "wrist singularity: |sin q5| = ";
      v = w.wrist;
    } else if (w.elbow < threshold) {
      which = "elbow singularity: |sin q3| = ";
      v = w.elbow;
    } else if (w.shoulder < threshold) {
      which = "shoulder singularity: wrist point distance from the plane of axes 1-2 = ";
      v = w.shoulder;
    }
    if (which != nullptr) {
      why = "waypoint " + std::to_string(k) + ": " + which + num(v) + " < " + num(threshold);
      return static_cast<int>(k);
    }
  }
  return -1;
}

struct Stage2 {
  PathSolveStatus status = PathSolveStatus::kSolved;
  std::string message;
  int failed = -1;
  std::vector<JointVector> q;
  std::vector<WaypointMargins> margins;
};

Stage2 run_stage2(const RobotModel& model, const std::vector<Isometry3>& targets,
                  const std::vector<JointVector>& q_warm, const PathSolveOptions& o,
                  const PathProblemOptions& po, PathSolveStatistics& stats) {
  Stage2 out;
  const std::size_t n = targets.size();
  std::vector<double> dt;
  for (std::size_t k = 0; k + 1 < n; ++k)
    dt.push_back(step_time(targets[k], targets[k + 1], o.stage1));
  if (n < 2 || !o.run_stage2) {
    // Nothing to optimise: a single waypoint (or stage 1 only) keeps the stage-1 joints. A
    // single-waypoint problem still gets measured.
    out.q = q_warm;
    std::vector<Isometry3> t2 = targets;
    std::vector<JointVector> q2 = q_warm;
    if (n < 2) {
      t2.push_back(targets[0]);
      q2.push_back(q_warm[0]);
      dt.push_back(1.0);
    }
    PathProblem measure(model, t2, q2, dt, po, false);
    out.margins = measure.margins(q_warm);
    return out;
  }
  // Exact position, tilt and Z rotation: 6 equalities on the 6 joints of every waypoint, so each
  // stage-1 solution is an isolated feasible point and the NLP cannot move it (Ipopt returns it
  // after 0 iterations). Skip the back-end and only measure (the check below still runs).
  const bool isolated =
      po.position_tolerance == 0.0 && po.tilt_tolerance == 0.0 && po.free_z_range == 0.0;
  const bool exact = o.hessian != HessianMode::kLimitedMemory;
  const std::size_t steps = 6 * (n - 1);
  if (isolated) {
    PathProblem measure(model, targets, q_warm, dt, po, false);
    stats.variables = measure.num_variables();
    stats.constraints = measure.num_constraints();
    stats.jacobian_nonzeros =
        6 * static_cast<int>(n) * measure.rows_per_waypoint() + 2 * measure.step_rows();
    stats.hessian_nonzeros = exact ? 33 * static_cast<int>(n) - 18 : 0;
    stats.step_rows = measure.step_rows();
    stats.objective = 0.0;
    stats.constraint_violation = 0.0;
    stats.solver_status = "not needed";
    stats.solver_message =
        "exact position, tilt and Z rotation: the stage-1 joints are the "
        "only solution near them";
    out.q = q_warm;
    out.margins = measure.margins(out.q);
  }

  SolverOptions so;
  so.tolerance = o.tolerance;
  so.constraint_tolerance = o.constraint_tolerance;
  so.max_iterations = o.max_iterations;
  so.print_level = o.print_level;
  so.hessian = exact ? HessianMode::kExact : HessianMode::kLimitedMemory;
  if (o.solver == "ipopt") {
    detail::set_warm_start_ipopt_options(so, 1e-6, 1e-5);
    so.number_options["acceptable_tol"] = 1e-6;
    // mu_max 1e-5: the adaptive oracle may raise the barrier from mu_init to 1e-3 on a path
    // without step rows, which costs 60 instead of 18 iterations on the helix benchmark at
    // N = 2400 (with inertia corrections); the warm start never needs a large barrier.
    // ... and may drop it to 1e-11 after a few iterations, before the iterates settle: a long
    // step then leaves the feasible region and the recovery takes 30+ iterations (49 instead of
    // 20 on the 10 000-waypoint helix). A floor a hundredth of the tolerance is enough to
    // converge (at the tolerance itself Ipopt cannot finish: 94-111 iterations; at a tenth the
    // wall-seam clearance case stops with a too small search direction).
    so.number_options["mu_min"] = 0.01 * o.tolerance;
    // One back-solve per KKT solve unless its residual asks for refinement (the default
    // always refines once): 10 % of stage 2 at N = 2400.
    so.int_options["min_refinement_steps"] = 0;
    // No scaling of the KKT matrix: the pose rows are already in metres and radians, and
    // computing the scaling costs ~5 % of each factorisation (bench_path_nlp). Not for the
    // coupled-timing problem, whose rows are not (1.8x slower there without it), nor for
    // the jerk retiming (1.4x).
    so.int_options["mumps_scaling"] = 0;
    so.int_options["mumps_permuting_scaling"] = 0;
  }

  // Step rows: leave out those the warm start is far from; add them back when the result
  // comes near them (see PathSolveOptions::step_row_activation).
  const JointVector v_max = po.max_velocity ? *po.max_velocity : model.limits().velocity;
  const auto step_ratio = [&](const std::vector<JointVector>& q, std::size_t i) {
    const std::size_t k = i / 6;
    const auto j = static_cast<Eigen::Index>(i % 6);
    return std::abs(q[k + 1][j] - q[k][j]) / (v_max[j] * dt[k] * po.speed_slack);
  };
  PathProblemOptions pr = po;
  pr.step_rows.assign(steps, 1);
  if (o.step_row_activation > 0.0) {
    for (std::size_t i = 0; i < steps; ++i) {
      pr.step_rows[i] = step_ratio(q_warm, i) >= o.step_row_activation ? 1 : 0;
    }
  }
  // Joint bounds likewise: left out where the warm start is far from both limits, added back
  // where the result came within half that distance. (Rechecking at the full distance re-solved
  // whenever a joint that started just outside it drifted in: two rounds on the benchmark
  // helix at N = 2400 with 1.5 rad. A result inside every left-out bound is a KKT point of the
  // fully bounded NLP as well, with zero multipliers on those bounds.)
  const JointPositionLimits& limits = model.limits().position;
  const auto near_limit = [&](const std::vector<JointVector>& q, std::size_t i, double within) {
    const std::size_t k = i / 6;
    const auto j = static_cast<Eigen::Index>(i % 6);
    return std::min(q[k][j] - limits.lower[j], limits.upper[j] - q[k][j]) < within;
  };
  // L-BFGS holds every bound: without them its Hessian model drifted into restoration failure
  // on the benchmark drawing at N = 100 (1 165 iterations; all bounds: solved in 1 658).
  const double bound_activation =
      exact ? o.joint_limit_activation : std::numeric_limits<double>::infinity();
  const double bound_recheck = 0.5 * bound_activation;
  const std::size_t joints = 6 * n;
  pr.joint_bounds.assign(joints, 1);
  for (std::size_t i = 0; i < joints; ++i) {
    pr.joint_bounds[i] = near_limit(q_warm, i, bound_activation) ? 1 : 0;
  }
  const auto all_held = [](const std::vector<std::uint8_t>& flags) {
    return std::all_of(flags.begin(), flags.end(), [](std::uint8_t f) { return f != 0; });
  };
  constexpr int kMaxRounds = 3;
  SolveResult r;
  for (int round = 1; !isolated && round <= kMaxRounds; ++round) {
    PathProblem problem(model, targets, q_warm, dt, pr, exact);
    stats.variables = problem.num_variables();
    stats.constraints = problem.num_constraints();
    stats.jacobian_nonzeros =
        6 * static_cast<int>(n) * problem.rows_per_waypoint() + 2 * problem.step_rows();
    stats.hessian_nonzeros = exact ? 33 * static_cast<int>(n) - 18 : 0;
    stats.step_rows = problem.step_rows();
    stats.nlp_rounds = round;

    const std::unique_ptr<NlpSolver> solver = make_solver(o.solver);
    r = solver->solve(problem, so);
    stats.iterations += r.iterations;
    stats.objective = r.objective;
    stats.constraint_violation = r.constraint_violation;
    stats.solver_status = std::string(to_string(r.status));
    stats.solver_message = r.message;

    out.q.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      out.q[k] = r.x.segment<6>(6 * static_cast<Eigen::Index>(k));
    }
    out.margins = problem.margins(out.q);
    if (!usable(r.status) ||
        (problem.step_rows() == static_cast<int>(steps) && all_held(pr.joint_bounds))) {
      break;
    }
    // Left-out rows or bounds the result came near: hold them (in the last round, all of them)
    // and solve again from the stage-1 joints, which meet every row and bound.
    bool near = false;
    for (std::size_t i = 0; i < steps && !near; ++i) {
      near = pr.step_rows[i] == 0 && step_ratio(out.q, i) >= o.step_row_activation;
    }
    for (std::size_t i = 0; i < joints && !near; ++i) {
      near = pr.joint_bounds[i] == 0 && near_limit(out.q, i, bound_recheck);
    }
    if (!near) break;
    const bool last = round + 1 == kMaxRounds;
    for (std::size_t i = 0; i < steps; ++i) {
      if (last || step_ratio(out.q, i) >= o.step_row_activation) pr.step_rows[i] = 1;
    }
    for (std::size_t i = 0; i < joints; ++i) {
      if (last || near_limit(out.q, i, bound_activation)) pr.joint_bounds[i] = 1;
    }
  }
  if (isolated) {
    r.status = SolveStatus::kSolved;
    r.message = stats.solver_message;
  }
  std::string why;
  const int bad = detail::first_violation(out.margins, po, o.check_slack, why);
  // A stalled back-end (no progress possible, typically at a kink of the clearance row) stands
  // when its last iterate passes the independent check below; statistics keep "stalled".
  if (!usable(r.status) || (r.status == SolveStatus::kStalled && bad >= 0)) {
    out.status = (r.status == SolveStatus::kMaxIterations || r.status == SolveStatus::kMaxTime)
                     ? PathSolveStatus::kIterationLimit
                     : PathSolveStatus::kSolverFailure;
    out.failed = bad;
    out.message =
        bad >= 0 ? why + " (" + r.message + ")" : "stage 2 did not converge: " + r.message;
    return out;
  }
  if (bad >= 0) {
    out.status = PathSolveStatus::kSolverFailure;
    out.failed = bad;
    out.message = why + " after the solver reported success (" + r.message + ")";
    return out;
  }
  const int sing = first_singular(out.margins, out.q, o.singular_threshold, why);
  if (sing >= 0) {
    out.status = PathSolveStatus::kSingular;
    out.failed = sing;
    out.message = why;
  }
  return out;
}

}  // namespace

int detail::first_violation(const std::vector<WaypointMargins>& m, const PathProblemOptions& po,
                            double slack, std::string& why) {
  for (std::size_t k = 0; k < m.size(); ++k) {
    const WaypointMargins& w = m[k];
    std::string r;
    if (!(w.position_error <= po.position_tolerance + slack)) {
      r = "position error " + num(w.position_error) + " m > tolerance " +
          num(po.position_tolerance) + " m";
    } else if (!(w.tilt <= po.tilt_tolerance + slack)) {
      r = "tool-axis tilt " + num(w.tilt) + " rad > tolerance " + num(po.tilt_tolerance) + " rad";
    } else if (po.free_z_range < kPi && !(std::abs(w.z_rotation) <= po.free_z_range + slack)) {
      r = "rotation about tool Z " + num(w.z_rotation) + " rad > range " + num(po.free_z_range) +
          " rad";
    } else if (!(w.joint_limit >= -slack)) {
      r = "joint limit exceeded by " + num(-w.joint_limit) + " rad";
    } else if (!(w.speed_ratio <= 1.0 + 1e-6)) {
      r = "joint step " + num(w.speed_ratio) + " x the speed limit";
    } else if (po.clearance != nullptr && !(w.clearance >= -slack)) {
      r = "clearance margin missed by " + num(-w.clearance) + " m";
    }
    if (!r.empty()) {
      why = "waypoint " + std::to_string(k) + ": " + r;
      return static_cast<int>(k);
    }
  }
  return -1;
}

void detail::set_warm_start_ipopt_options(SolverOptions& so, double mu_init, double mu_max) {
  so.number_options["bound_push"] = 1e-8;
  so.number_options["bound_frac"] = 1e-8;
  so.number_options["slack_bound_push"] = 1e-8;
  so.number_options["slack_bound_frac"] = 1e-8;
  so.number_options["mu_init"] = mu_init;
  so.number_options["mu_max"] = mu_max;
  // Exact bounds: the default relaxation (1e-8 relative) lets a tilt cone cos(tol) be missed
  // by 1e-8 / sin(tol) rad, beyond what the checks accept.
  so.number_options["bound_relax_factor"] = 0.0;
  so.string_options["mu_strategy"] = "adaptive";
  so.int_options["mumps_pivot_order"] = 0;
  // MUMPS's workspace estimate plus 20 % (Ipopt's default adds 1000 %, MUMPS touches what it
  // gets): 110 instead of 126 MiB peak at N = 10 000 on the benchmark drawing.
  so.int_options["mumps_mem_percent"] = 20;
}

const char* to_string(PathSolveStatus status) {
  switch (status) {
    case PathSolveStatus::kSolved:
      return "solved";
    case PathSolveStatus::kInfeasibleWaypoint:
      return "infeasible waypoint";
    case PathSolveStatus::kInvalidPose:
      return "invalid pose";
    case PathSolveStatus::kJointLimits:
      return "joint limits";
    case PathSolveStatus::kSingular:
      return "singular";
    case PathSolveStatus::kSolverFailure:
      return "solver failure";
    case PathSolveStatus::kIterationLimit:
      return "iteration limit";
  }
  return "unknown";
}

PathSolveResult solve_path(const RobotModel& model, const std::vector<Isometry3>& targets,
                           const PathSolveOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  if (targets.empty()) misuse("at least one target", "0");
  const std::vector<std::string>& names = solver_names();
  if (std::find(names.begin(), names.end(), options.solver) == names.end()) {
    misuse("a solver name of solver_names()", "'" + options.solver + "'");
  }
  if (options.max_iterations < 1)
    misuse("max_iterations >= 1", std::to_string(options.max_iterations));
  if (!(options.check_slack > 0.0)) misuse("check_slack > 0", num(options.check_slack));
  if (!(options.step_row_activation >= 0.0 && options.step_row_activation <= 1.0)) {
    misuse("step_row_activation in [0, 1]", num(options.step_row_activation));
  }
  if (!(options.joint_limit_activation >= 0.0)) {
    misuse("joint_limit_activation >= 0 rad", num(options.joint_limit_activation));
  }
  if (!(options.singular_threshold >= 0.0)) {
    misuse("singular_threshold >= 0", num(options.singular_threshold));
  }

  BranchChoiceOptions s1 = options.stage1;
  PathProblemOptions po = options.problem;
  po.free_z_range = s1.free_z_range;
  po.speed_slack = s1.speed_slack;
  po.max_velocity = s1.max_velocity;
  po.X_FT = s1.X_FT;
  if (s1.clearance == nullptr) s1.clearance = po.clearance;

  PathSolveResult result;
  // Stage-1 targets: with a position tolerance, a target just out of reach is pulled in. The
  // copy is only made when one is (a target list is 1.3 MB at N = 10 000).
  std::vector<Isometry3> relaxed;
  if (po.position_tolerance > 0.0) {
    for (std::size_t k = 0; k < targets.size(); ++k) {
      Isometry3 X = targets[k];
      if (!X.matrix().allFinite()) continue;
      const IkSolutions ik = model.inverse_tcp(X, s1.X_FT);
      if (ik.status == IkStatus::kUnreachable &&
          relax_target(model, s1.X_FT, po.position_tolerance, X)) {
        if (relaxed.empty()) relaxed = targets;
        relaxed[k] = X;
        ++result.statistics.relaxed_targets;
      }
    }
  }
  std::vector<Isometry3> s1_prefix;  // allow_partial: the feasible prefix of the above
  const std::vector<Isometry3>* s1_targets = relaxed.empty() ? &targets : &relaxed;

  BranchChoiceResult b = choose_branches(model, *s1_targets, s1);
  result.stage1_candidate_counts = b.candidate_counts;
  const auto t1 = std::chrono::steady_clock::now();
  result.statistics.stage1_seconds = seconds_between(t0, t1);
  std::size_t n = targets.size();
  if (!b.ok()) {
    result.status = from_stage1(b.status);
    result.message = b.message;
    result.failed_index = b.failed_index;
    const std::size_t k = b.failed_index.value_or(0);
    if (!options.allow_partial || k == 0) {
      result.statistics.total_seconds = seconds_between(t0, std::chrono::steady_clock::now());
      return result;
    }
    // The prefix before the failing waypoint has a continuous path: solve it on its own.
    n = k;
    s1_prefix.assign(s1_targets->begin(), s1_targets->begin() + static_cast<long>(n));
    b = choose_branches(model, s1_prefix, s1);
    if (!b.ok()) {
      result.statistics.total_seconds = seconds_between(t0, std::chrono::steady_clock::now());
      return result;
    }
    result.partial = true;
  }
  result.statistics.stage1_cost = b.cost;
  relaxed = {};
  s1_prefix = {};
  std::vector<Isometry3> prefix;  // stage 2 of a partial path
  if (n < targets.size()) prefix.assign(targets.begin(), targets.begin() + static_cast<long>(n));
  Stage2 s2 =
      run_stage2(model, n < targets.size() ? prefix : targets, b.q, options, po, result.statistics);
  const auto t2 = std::chrono::steady_clock::now();
  result.statistics.stage2_seconds = seconds_between(t1, t2);
  result.statistics.total_seconds = seconds_between(t0, t2);

  if (result.partial) {
    // Stage 1 already failed; stage 2 can only shorten the prefix further.
    if (s2.status != PathSolveStatus::kSolved && s2.failed >= 0)
      n = static_cast<std::size_t>(s2.failed);
    if (s2.status != PathSolveStatus::kSolved && s2.failed < 0) n = 0;
  } else if (s2.status != PathSolveStatus::kSolved) {
    result.status = s2.status;
    result.message = s2.message;
    if (s2.failed >= 0) result.failed_index = static_cast<std::size_t>(s2.failed);
    if (!options.allow_partial) return result;
    n = s2.failed >= 0 ? static_cast<std::size_t>(s2.failed) : 0;
    result.partial = true;
  } else {
    result.status = PathSolveStatus::kSolved;
    result.message = "solved";
  }
  s2.q.resize(std::min(n, s2.q.size()));
  s2.margins.resize(s2.q.size());
  result.q = std::move(s2.q);
  result.margins = std::move(s2.margins);
  result.stage1_free_z.assign(b.free_z.begin(),
                              b.free_z.begin() + static_cast<long>(result.q.size()));
  return result;
}

}  // namespace urcam::solvers
