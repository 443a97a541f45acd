#pragma once
/// @file
/// Jerk-limited retiming of a fixed joint path through Ipopt (issue 6). The problem is the one of
/// urcam::retime (core/retime.hpp) on the same grid s_i = i / N with b_i = sdot(s_i)^2 and
/// constant sddot per interval, plus joint jerk limits, which make it non-convex:
///
///   minimise  T(b) = sum_i 2 ds / (sqrt(b_i) + sqrt(b_i+1))
///   subject to 0 < b_i <= b*_i                    (b* = urcam::retime's time-optimal profile:
///                                                  velocity and TCP-speed caps, warm start)
///              |q'(s) a_i + q''(s) b(s)| <= amax  at s_i and s_i+1 of interval i (and at the
///                                                  midpoint of the two end intervals)
///              |A_i - A_i-1| sqrt(b_i) / ds <= (1 - margin) jmax   at the inner grid points,
///              sqrt(2) |A_0| sqrt(b_1) / ds <= (1 - margin) jmax   (and the same at the end),
///
/// where A_i is the joint acceleration at the midpoint of interval i and ds / sqrt(b_i) the time
/// between two midpoints: the jerk as a change of acceleration between consecutive samples.
/// Exact first and second derivatives (tridiagonal Hessian). The result is timed and checked
/// by urcam::retime_with_profile: closed-form velocity and acceleration, and the jerk sampled at
/// 1 kHz (RetimeStats::max_jerk_ratio_1khz). The grid's jerk model is approximate (the 1 kHz
/// samples see the steps of sddot at grid points: 1.35x to 2.3x the grid jerk on the anchor path,
/// depending on how far Ipopt converges), so a profile that exceeds a limit on the output is
/// scaled down uniformly (b *= c) until it holds: correct, not time-optimal. See docs/retime.md.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "urcam/core/retime.hpp"
#include "urcam/solvers/nonlinear_program.hpp"
#include "urcam/solvers/solve.hpp"

namespace urcam::solvers {

/// Settings of `retime_with_jerk` beyond RetimeOptions (which must carry `max_jerk`).
struct JerkRetimeOptions {
  /// Relative margin below the jerk limits that the grid constraints aim at, so that the 1 kHz
  /// samples of the output (which see the acceleration change across two grid intervals) stay
  /// within the limits. Dimensionless, default 0.02, range [0, 0.5).
  double jerk_margin = 0.02;
  /// Ipopt iteration limit. Default 300.
  int max_iterations = 300;
  /// Ipopt convergence tolerance (dimensionless, scaled constraints are O(1)); the acceptable
  /// level is 10x it. Default 1e-5: the output is checked and scaled to the 1 kHz limits
  /// afterwards, and tighter tolerances only cost iterations (see docs/retime.md).
  double tolerance = 1e-5;
};

/// Outcome of `retime_with_jerk`.
struct [[nodiscard]] JerkRetimeResult {
  /// The timing (status, message, stats incl. max_jerk_ratio_1khz, trajectory, samples, grid).
  /// kInfeasible when Ipopt does not reach a solution (message says why).
  RetimeResult timing;
  /// Duration of the warm start (urcam::retime without jerk limits), s: a lower bound.
  double warm_start_duration = 0.0;
  SolveStatus solve_status = SolveStatus::kFailed;
  int iterations = 0;
  /// Constraint rows of the NLP (acceleration rows that can bind below b*, then jerk rows).
  int constraint_rows = 0;
  double solve_seconds = 0.0;  ///< wall-clock time of the Ipopt solve
  /// Times the Ipopt profile was scaled down uniformly afterwards because the output (closed
  /// form, or the jerk at 1 kHz) exceeded a limit; 0 when it held as solved. If 8 scalings do
  /// not make it hold, `timing` is kInfeasible (the output never breaks a limit).
  int scaled_passes = 0;

  [[nodiscard]] bool ok() const { return timing.ok(); }
};

/// The NLP above for a given spline and warm-start profile; exposed for the derivative check.
/// Variables b_0..b_N (N = warm_start.size() - 1 >= 2). Not thread-safe (holds buffers).
class JerkRetimeProblem final : public NonlinearProgram {
 public:
  /// `spline` is urcam::retime_path_spline of the path; `warm_start` the upper bound and start
  /// point (b_0 and b_N are fixed at their values); limits from `options` (max_jerk required).
  JerkRetimeProblem(const JointSpline& spline, const RetimeOptions& options,
                    std::vector<double> warm_start, double jerk_margin);

  [[nodiscard]] int num_variables() const override;
  [[nodiscard]] int num_constraints() const override;
  [[nodiscard]] Bounds variable_bounds() const override;
  [[nodiscard]] Bounds constraint_bounds() const override;
  [[nodiscard]] Eigen::VectorXd starting_point() const override;
  [[nodiscard]] SparsityPattern jacobian_sparsity() const override;
  [[nodiscard]] bool has_hessian() const override { return true; }
  [[nodiscard]] SparsityPattern hessian_sparsity() const override;
  bool objective(ConstVectorRef x, bool new_x, double& f) override;
  bool objective_gradient(ConstVectorRef x, bool new_x, VectorRef gradient) override;
  bool constraints(ConstVectorRef x, bool new_x, VectorRef g) override;
  bool jacobian_values(ConstVectorRef x, bool new_x, VectorRef values) override;
  bool hessian_values(ConstVectorRef x, bool new_x, double objective_factor, ConstVectorRef lambda,
                      bool new_lambda, VectorRef values) override;

 private:
  int n_ = 0;      // intervals
  double ds_ = 0;  // 1 / n
  std::vector<double> start_;
  /// An acceleration row alpha b_i + beta b_i+1 (scaled by 1 / amax_j) at lambda 0 or 1 of
  /// interval i (and 1/2 on the two end intervals); only rows that can reach 1 for some
  /// 0 < b <= b* are kept.
  struct AccRow {
    int i = 0;
    double alpha = 0.0;
    double beta = 0.0;
  };
  std::vector<AccRow> acc_rows_;
  /// A jerk row (c0 x[i0] + c1 x[i0 + 1] + c2 x[i0 + 2]) sqrt(x[i0 + r]), scaled to |row| <= 1.
  struct JerkRow {
    int i0 = 0;
    int r = 1;
    double c[3] = {0.0, 0.0, 0.0};
  };
  /// Inner grid points i = 1..N-1 (i0 = i - 1, r = 1): the change of midpoint acceleration;
  /// then the two end intervals from rest (acceleration ~ t^2 up to the midpoint).
  std::vector<JerkRow> jerk_rows_;
  void add_jerk_row(const JerkRow& row);
};

/// Jerk-limited retiming: urcam::retime (the warm start and upper bound), then Ipopt on the
/// problem above, then urcam::retime_with_profile. `options.max_jerk` must be set (else
/// kInvalidInput). Rest-to-rest or given boundary speeds as in RetimeOptions. Never prints.
JerkRetimeResult retime_with_jerk(const Trajectory& path, const RetimeOptions& options,
                                  const JerkRetimeOptions& jerk = {});

}  // namespace urcam::solvers
