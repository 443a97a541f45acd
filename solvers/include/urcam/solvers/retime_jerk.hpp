#pragma once
/// @file
/// Jerk-limited retiming of a fixed joint path through Ipopt (issue 6). The path speed is a
/// smooth profile b(s) = sdot(s)^2 (urcam::SpeedSpline, a clamped cubic B-spline with M control
/// points), so the time law has continuous sddot and the joint jerks are bounded and smooth
/// between the path's knots; Ipopt finds the shortest such profile under the joint velocity,
/// acceleration and jerk limits (JerkSplineProblem below), warm started from and bounded above by
/// urcam::retime's time-optimal profile b* (which also carries the TCP speed cap). The result is
/// timed and checked by urcam::retime_with_speed_spline (velocity and acceleration sampled
/// densely, everything at 1 kHz incl. the jerk as the change of acceleration between samples);
/// the rows hold at check points only, so a profile that exceeds a limit between them is scaled
/// (b *= k for the inner control points: accelerations go like k, jerks like k^1.5) until the
/// output holds every limit. See docs/retime.md ("Jerk limits").

#include <Eigen/Core>
#include <string>
#include <vector>

#include "urcam/core/retime.hpp"
#include "urcam/solvers/nonlinear_program.hpp"
#include "urcam/solvers/solve.hpp"

namespace urcam::solvers {

/// Settings of `retime_with_jerk` beyond RetimeOptions (which must carry `max_jerk`).
struct JerkRetimeOptions {
  /// Relative margin below the jerk limits that the check-point rows aim at, so that the jerk
  /// between check points (and at 1 kHz) stays within the limits without scaling the profile
  /// down. Dimensionless, default 0.02, range [0, 0.5).
  double jerk_margin = 0.02;
  /// Ipopt iteration limit. Default 300.
  int max_iterations = 300;
  /// Ipopt convergence tolerance (dimensionless, scaled constraints are O(1)); the acceptable
  /// level is 10x it. Default 1e-4: the output is checked and scaled to the limits afterwards;
  /// on the anchor 1e-5 costs 2 more iterations for a 0.008 % shorter trajectory.
  double tolerance = 1e-4;
  /// Control points M of the smooth profile b(s) (a clamped cubic B-spline; SpeedSpline). More
  /// resolve faster speed changes and cost more per Ipopt iteration (up to 13 rows per check
  /// point). 0 (default): spans at the path's knots (default_breaks; 20 control points for
  /// the 10-waypoint anchor path); M > 0: M - 3 uniform spans. Range 0 or >= 8.
  int control_points = 0;
  /// Check points of the constraints per knot span (plus s = 1 and both sides of every inner
  /// path knot). Default 4, range >= 1; between check points the output is checked (1 kHz).
  int points_per_span = 4;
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
  /// Rows Ipopt solved with (the candidate rows that can bind: those near their bound at the
  /// start, and any that Ipopt's answer broke), of `candidate_rows`.
  int constraint_rows = 0;
  int candidate_rows = 0;
  /// Ipopt solves (1 unless a row left out bound at the answer).
  int rounds = 0;
  int control_points = 0;      ///< M of the profile
  double solve_seconds = 0.0;  ///< wall-clock time of the Ipopt solves
  /// Times the Ipopt profile was scaled down afterwards because the output exceeded a limit
  /// between the check points; 0 when it held as solved. If 8 scalings do not make it hold,
  /// `timing` is kInfeasible (the output never breaks a limit).
  int scaled_passes = 0;
  /// The total scale k applied to the inner control points (1 when none was needed).
  double profile_scale = 1.0;
  /// The output profile's control points (empty unless ok): SpeedSpline(profile) times it.
  std::vector<double> profile;

  [[nodiscard]] bool ok() const { return timing.ok(); }
};

/// The jerk NLP on a smooth profile: b(s) = sdot^2 is a SpeedSpline (clamped cubic B-spline with
/// M control points c), so the time law has continuous sddot and bounded sdddot, and the joint
/// jerk q''' sdot^3 + 3 q'' sdot sddot + q' sdddot = sqrt(b) (q''' b + 3/2 q'' b' + 1/2 q' b'') is
/// a smooth function of c:
///
///   minimise  T(c) = integral of ds / sqrt(b(s))      (Gauss-Legendre, 4 nodes per span; the
///                                                      end spans in u with s = h u^2)
///   subject to c_0, c_(M-1) = the squared boundary speeds, c_i >= eps inside,
///              b(s_k) <= b*(s_k)                      (b* = urcam::retime's time-optimal profile:
///                                                      velocity and TCP-speed caps)
///              |q''(s_k) b + q'(s_k) b' / 2| <= amax   per joint
///              |sqrt(b) (q''' b + 3/2 q'' b' + 1/2 q' b'')| <= (1 - margin) jmax   per joint
///
/// at the check points s_k: `points_per_span` per knot span (from its start), s = 1, and both
/// sides of every inner knot of the path (where q''' jumps); points where b is fixed at 0 (a
/// rest end) are left out (every row is 0 there). About 13 rows per point, each on the 4
/// control points of its span, so the KKT system is small and banded whatever N is. Exact
/// first and second derivatives (Hessian band of width 4). Not thread-safe (holds buffers).
class JerkSplineProblem final : public NonlinearProgram {
 public:
  /// `spline` is urcam::retime_path_spline of the path; `upper` the time-optimal profile b*
  /// on the uniform grid s_i = i / N (size N + 1 >= 2), whose ends are the boundary speeds
  /// squared; `control_points` M >= 8; `breaks` the M - 2 span boundaries of the profile
  /// (SpeedSpline; empty: uniform); limits from `options` (max_jerk required). Throws
  /// std::invalid_argument ("expected X, got Y") on misuse.
  JerkSplineProblem(const JointSpline& spline, const RetimeOptions& options,
                    const std::vector<double>& upper, int control_points, int points_per_span,
                    double jerk_margin, const std::vector<double>& breaks = {});

  [[nodiscard]] int num_variables() const override { return m_; }
  [[nodiscard]] int num_constraints() const override { return static_cast<int>(active_.size()); }
  [[nodiscard]] Bounds variable_bounds() const override;
  [[nodiscard]] Bounds constraint_bounds() const override;
  /// The Greville-abscissa samples of b*, scaled so that every row holds (to 0.9 of its bound).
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

  /// The variables are the control points divided by this (the largest value of b*, 1/s^2):
  /// c = control_scale() x.
  [[nodiscard]] double control_scale() const { return scale_; }
  /// The Greville-abscissa start (ignores set_start).
  [[nodiscard]] Eigen::VectorXd initial_point() const;
  /// x with its inner control points scaled uniformly so that every candidate row is at most
  /// `fraction` of its bound (unchanged if it is already). O(rows).
  [[nodiscard]] Eigen::VectorXd scaled_inside(ConstVectorRef x, double fraction) const;
  /// Starts the next solve at x instead (size M).
  void set_start(ConstVectorRef x);
  /// Largest scaled row value at x over the candidate rows, active or not (each must be <= 1):
  /// the check-point rows, or with `lazy` the grid points' velocity rows.
  [[nodiscard]] double max_row_value(ConstVectorRef x, bool lazy = false) const;
  /// Activates every inactive candidate row whose scaled value at x is >= threshold; returns how
  /// many. Construction activates all rows.
  int activate_rows(ConstVectorRef x, double threshold);
  /// Keeps only these rows active: at each check point, the acceleration and jerk rows whose
  /// value at x is >= relative x the largest of their kind there (the joints that lead), and
  /// every row whose value is >= absolute.
  void screen_rows(ConstVectorRef x, double relative, double absolute);
  /// Candidate rows (active or not).
  [[nodiscard]] int candidate_rows() const { return static_cast<int>(rows_.size()); }
  /// Rows of each kind: velocity (b / b*), acceleration, jerk.
  [[nodiscard]] int velocity_rows() const { return counts_[0]; }
  [[nodiscard]] int acceleration_rows() const { return counts_[1]; }
  [[nodiscard]] int jerk_rows() const { return counts_[2]; }
  /// Lazy velocity rows at the grid points of b* (candidates only; see activate_rows).
  [[nodiscard]] int grid_rows() const { return counts_[3]; }

 private:
  enum class Kind { kVelocity, kAcceleration, kJerk };
  /// A row on control points f..f+3: linear rows are sum lin[k] c_(f+k); a jerk row is
  /// sqrt(sum val[k] c_(f+k)) * sum lin[k] c_(f+k). Scaled so that the bound is 1.
  struct Row {
    Kind kind = Kind::kVelocity;
    int f = 0;
    int point = 0;      // check point index
    bool lazy = false;  // left out by screen_rows (velocity rows at the grid points of b*)
    double val[4] = {0.0, 0.0, 0.0, 0.0};
    double lin[4] = {0.0, 0.0, 0.0, 0.0};
  };
  /// A quadrature node of the objective: weight / sqrt(sum val[k] c_(f+k)).
  struct Node {
    int f = 0;
    double weight = 0.0;
    double val[4] = {0.0, 0.0, 0.0, 0.0};
  };
  [[nodiscard]] int hessian_index(int r, int c) const;  // lower triangle, r >= c >= r - 3
  [[nodiscard]] static double row_value(const Row& r, ConstVectorRef x);
  std::vector<std::size_t> active_;  // rows passed to the solver
  Eigen::VectorXd start_;

  int m_ = 0;
  std::vector<double> fixed_ends_;    // c_0, c_(M-1)
  std::vector<double> greville_cap_;  // b* at each control point's Greville abscissa
  double lower_ = 0.0;
  double scale_ = 1.0;
  std::vector<Row> rows_;
  std::vector<Node> nodes_;
  int counts_[4] = {0, 0, 0, 0};
};

/// The span boundaries of the profile when JerkRetimeOptions::control_points is 0: the path
/// spline's knots (none closer than a tenth of the mean piece), every k-th of them beyond 1 997
/// spans, the longest halved until there are 17; M = spans + 3. So the profile can change as
/// fast as the path does where its waypoints are dense (a weld bead between long approach moves,
/// with chord-length knots). O(n).
[[nodiscard]] std::vector<double> default_breaks(const JointSpline& spline);

/// Jerk-limited retiming: urcam::retime (the warm start and upper bound), then Ipopt on the
/// problem above, then urcam::retime_with_speed_spline. `options.max_jerk` must be set (else
/// kInvalidInput). Rest-to-rest or given boundary speeds as in RetimeOptions. Never prints.
JerkRetimeResult retime_with_jerk(const Trajectory& path, const RetimeOptions& options,
                                  const JerkRetimeOptions& jerk = {});

}  // namespace urcam::solvers
