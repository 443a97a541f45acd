#pragma once
/// @file
/// Retiming a fixed joint path: the time-optimal s(t) along the C2 clamped cubic spline q(s)
/// through the waypoints' joints, within joint velocity and acceleration limits (and optionally a
/// TCP speed limit), rest to rest by default. An O(N) forward-backward reachability pass on a
/// grid in b = sdot^2 and a = sddot (as TOPP-RA), whose constraints hold on the whole output
/// trajectory, not only at the grid points: the time law has constant sddot per grid interval, the
/// joint velocity and acceleration over each interval are bounded exactly (closed form) and the
/// grid-point constraints are tightened until every interval is within the limits. At a rest end
/// the end interval uses b(s) = b_1 (s/ds)^(1/2) instead (also bounded in closed form), which
/// starts the joints at full acceleration. See docs/retime.md.

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "urcam/core/robot_model.hpp"
#include "urcam/core/trajectory.hpp"
#include "urcam/core/types.hpp"

namespace urcam {

/// How the spline parameter s in [0, 1] is spread over the waypoints (the knots).
enum class KnotSpacing {
  /// s_k = k / (n - 1): equal steps, as in the shared TOPP-RA reference path.
  kUniform,
  /// s_k proportional to the accumulated joint-space distance |q_k - q_{k-1}| (2-norm): keeps the
  /// spline close to the polyline when waypoints are unevenly spaced.
  kChordLength,
};

/// Options of `retime`. SI units. Every limit must be finite and > 0.
struct RetimeOptions {
  /// Joint speed limits (rad/s), joint 1 first. Default pi rad/s (the UR5 URDF's limit for the
  /// big joints; use the robot model's `limits().velocity`).
  JointVector max_velocity = JointVector::Constant(3.14159265358979323846);
  /// Joint acceleration limits (rad/s^2). Default kDefaultJointAcceleration (15 rad/s^2).
  JointVector max_acceleration = JointVector::Constant(kDefaultJointAcceleration);
  /// Optional process speed V (m/s); needs `robot`. The TCP is `tcp` (URScript pose x, y, z,
  /// rx, ry, rz, in the flange frame). The linear TCP speed |v_TCP(q'(s))| sdot is kept <= V
  /// everywhere (a velocity-type cap on b = sdot^2), and because the time law is time-optimal it
  /// equals V wherever the joint limits allow. On process segments (see `process_speed_tolerance`)
  /// every place where it falls below V is reported in `RetimeResult::speed_shortfalls`. The cap
  /// is enforced at the grid's sample points, checked per interval by sampling plus golden
  /// section, and sampled at 1 kHz on the output (not proven in closed form).
  std::optional<double> max_tcp_speed;
  /// Optional per-segment TCP speed caps (m/s, finite, > 0), one per segment k → k + 1 (size =
  /// waypoints − 1), used instead of `max_tcp_speed` on each segment (which must be set): e.g.
  /// the process speed on the bead and a faster travel speed on approach, retract and travel
  /// moves. Empty (default): `max_tcp_speed` everywhere. Shortfalls are reported against the
  /// segment's own cap.
  std::vector<double> segment_tcp_speed;
  /// Robot used for the TCP speed (forward kinematics, Jacobian). Not owned; must outlive the call.
  const RobotModel* robot = nullptr;
  /// TCP in the flange frame (URScript pose), for `max_tcp_speed`.
  Vector6 tcp = Vector6::Zero();
  /// Number of grid intervals N (uniform in s). Work and memory are O(N). Default 2400.
  std::size_t grid_intervals = 2400;
  /// Path speed sdot (1/s) at s = 0 and at s = 1. Default 0, 0 (rest to rest). With clamped ends
  /// (q'(0) = q'(1) = 0) a non-zero value still starts with zero joint speed.
  double start_path_speed = 0.0;
  double end_path_speed = 0.0;
  /// Knot spacing of the spline. Default kUniform.
  KnotSpacing knots = KnotSpacing::kUniform;
  /// Consecutive waypoints whose joints all differ by at most this (rad) are a repeated point: the
  /// path is invalid input ("waypoints 3 and 4 are the same point ..."), because a path
  /// parameter that does not move the robot has no time law. Default 1e-12, range >= 0.
  double duplicate_tolerance = 1e-12;
  /// With `max_tcp_speed`: a process segment (the segment into a waypoint whose `process` flag is
  /// true; every segment when no waypoint has the flag) is short of the process speed where the
  /// TCP speed sampled at 1 kHz is below V (1 - this). Dimensionless, default 1e-6, range [0, 1).
  double process_speed_tolerance = 1e-6;
  /// Optional joint jerk limits (rad/s^3). `retime` does not enforce them (its time law has
  /// piecewise-constant sddot) but reports `max_jerk_ratio_1khz`; the jerk-limited retiming is
  /// urcam::solvers::retime_with_jerk (Ipopt). Each > 0 when given.
  std::optional<JointVector> max_jerk;
  /// When > 0, also fill `RetimeResult::samples` with the trajectory sampled every this many
  /// seconds (servoj rows with q and t, all on the period grid; the last row at the first multiple
  /// of the period at or after the end, at the final joints). Default 0 (none).
  double sample_period = 0.0;
};

/// Outcome of `retime`.
enum class RetimeStatus {
  kOk,            ///< timed; every limit holds on the output (see RetimeStats)
  kInfeasible,    ///< the limits cannot be met (see grid_index): e.g. a boundary speed too high
  kInvalidInput,  ///< bad options or path: message says which
};

/// Name of a status ("ok", "infeasible", "invalid input").
[[nodiscard]] const char* to_string(RetimeStatus status);

/// Figures of a retiming.
struct RetimeStats {
  double duration = 0.0;           ///< s, t of the last waypoint
  std::size_t grid_intervals = 0;  ///< N actually used
  std::size_t waypoints = 0;       ///< input waypoints
  int tightening_passes = 0;       ///< forward-backward passes run (1 = no tightening needed)
  /// Largest |qdot_j| / vmax_j, |qddot_j| / amax_j over all joints, in closed form over every grid
  /// interval (the guarantee) and sampled at 1 kHz (t = 0, 1 ms, ..., and the end).
  double max_velocity_ratio = 0.0;
  double max_acceleration_ratio = 0.0;
  double max_velocity_ratio_1khz = 0.0;
  double max_acceleration_ratio_1khz = 0.0;
  /// Largest TCP speed / max_tcp_speed sampled at 1 kHz (0 without a TCP speed limit).
  double max_tcp_speed_ratio_1khz = 0.0;
  /// With `max_jerk`: largest |qddot_j(t_k+1) - qddot_j(t_k)| / (t_k+1 - t_k) / jmax_j over the
  /// 1 kHz samples (the jerk a 1 kHz servo loop sees), else 0.
  double max_jerk_ratio_1khz = 0.0;
};

/// A run of consecutive process segments where the TCP speed is below the process speed (beyond
/// `process_speed_tolerance`): at rest ends (the TCP must accelerate) and where the joint limits
/// bind, e.g. around a sharp corner.
struct SpeedShortfall {
  std::size_t first_waypoint = 0;  ///< 0-based index of the waypoint that starts the range
  std::size_t last_waypoint = 0;   ///< 0-based index of the waypoint that ends the range
  double start_time = 0.0;         ///< s, first 1 kHz sample below the process speed
  double end_time = 0.0;           ///< s, last such sample
  double min_speed = 0.0;          ///< m/s, the lowest TCP speed sampled in the range
};

/// Result of `retime`.
struct [[nodiscard]] RetimeResult {
  RetimeStatus status = RetimeStatus::kInvalidInput;
  /// Why it failed (empty when ok), e.g. "max_velocity: joint 2 is -1, expected > 0".
  std::string message;
  /// For kInfeasible: the grid index (0..N) where it fails, if known.
  std::optional<std::size_t> grid_index;
  RetimeStats stats;
  /// The input trajectory with `t` set on every waypoint (s from 0). Empty unless ok.
  Trajectory trajectory;
  /// The timed path sampled every `sample_period` s (servoj rows), when asked for.
  Trajectory samples;
  /// With `max_tcp_speed`: where the process speed is not held, in path order (empty when it is
  /// held on every process segment).
  std::vector<SpeedShortfall> speed_shortfalls;
  /// The grid: s_i (i = 0..N) and b_i = sdot(s_i)^2 (1/s^2), for inspection and tests.
  std::vector<double> grid_s;
  std::vector<double> grid_b;

  [[nodiscard]] bool ok() const { return status == RetimeStatus::kOk; }
};

/// Retimes the joint path through `path`'s waypoints (every waypoint needs joints `q`). O(N + n)
/// time and memory per forward-backward pass, a few passes (see docs/retime.md); never prints,
/// never throws on bad numbers (status kInvalidInput instead).
RetimeResult retime(const Trajectory& path, const RetimeOptions& options = {});

/// Times the same path with a given profile b_i = sdot(s_i)^2 on the uniform grid s_i = i / N
/// (size N + 1, > 0 inside, >= 0 at the ends) instead of computing one: constant sddot on every
/// interval, the closed-form and 1 kHz figures, waypoint times and samples as `retime`. The
/// profile is checked, not corrected: the stats say whether it holds the limits. For solvers
/// that compute b on the grid themselves. O(N + n).
RetimeResult retime_with_profile(const Trajectory& path, const RetimeOptions& options,
                                 const std::vector<double>& grid_b);

/// A path-speed profile b(s) = sdot(s)^2 on s in [0, 1] as a clamped cubic B-spline: control
/// points c_0..c_(M-1) on L = M - 3 knot spans with boundaries 0 = x_0 < x_1 < ... < x_L = 1
/// (knots x_0 and x_L four times, the inner ones once; uniform by default), so b(0) = c_0,
/// b(1) = c_(M-1), and b >= 0 wherever the control points are (convex hull). b is
/// C2, so the time law it gives has continuous sddot = b'(s) / 2 and bounded
/// sdddot = b''(s) sdot / 2: along the C2 joint path the joint accelerations are continuous and
/// the joint jerks bounded (jerk-limited retiming, urcam::solvers::retime_with_jerk).
class SpeedSpline {
 public:
  /// `control`: at least 4 finite values, >= 0, and > 0 except the first and last (so that the
  /// path speed is positive inside the path). `breaks`: the span boundaries, M - 2 increasing
  /// values from 0 to 1; empty (default): uniform. Throws std::invalid_argument ("expected ...,
  /// got ...") otherwise. O(M).
  explicit SpeedSpline(std::vector<double> control, std::vector<double> breaks = {});

  /// L, the number of knot spans.
  [[nodiscard]] std::size_t spans() const { return poly_.size(); }
  [[nodiscard]] const std::vector<double>& control() const { return control_; }
  /// The span boundaries x_0 = 0 .. x_L = 1.
  [[nodiscard]] const std::vector<double>& breaks() const { return breaks_; }
  /// Index of the span containing s (clamped to [0, 1]; s = 1 is in the last span). O(log L).
  [[nodiscard]] std::size_t span(double s) const;
  /// b(s) (1/s^2), b'(s) = db/ds and b''(s) at s (clamped to [0, 1]). O(1), no allocation.
  void evaluate(double s, double& b, double& db, double& ddb) const;
  /// The four basis functions that are non-zero on s's span and their first two derivatives:
  /// returns f such that b^(d)(s) = sum_k basis[d][k] c_(f + k) (d = 0, 1, 2). O(1); allocates
  /// (for problem set-up, not for inner loops).
  std::size_t basis(double s, double (&basis)[3][4]) const;

 private:
  std::vector<double> control_;
  std::vector<double> breaks_;
  // Per span l: b = p0 + p1 u + p2 u^2 + p3 u^3 with u = s - x_l.
  std::vector<std::array<double, 4>> poly_;
};

/// Times the same path with a smooth profile b(s) instead of computing one: t(s) = integral of
/// ds / sqrt(b) (Gauss-Legendre on quarter spans; the end quarters in u = sqrt(distance from the
/// end), so that a rest end is integrated without a singularity), waypoint times, the 1 kHz
/// figures (velocity, acceleration, TCP speed, jerk as the change of acceleration between
/// samples) and samples as `retime`. `RetimeStats::max_velocity_ratio` and
/// `max_acceleration_ratio` are sampled densely here (10 points per quarter span, and the
/// 1 kHz samples), not bounded in closed form. The profile is checked, not corrected. Its end
/// values must be the squared boundary speeds of `options` (kInvalidInput otherwise). `grid_s`
/// and `grid_b` are b sampled at s_i = i / N. O(N + L + n + 1 kHz samples).
RetimeResult retime_with_speed_spline(const Trajectory& path, const RetimeOptions& options,
                                      const SpeedSpline& profile);

/// The C2 cubic spline q(s) through waypoints q_k at knots s_k with clamped ends q'(s_0) =
/// q'(s_end) = 0, per joint (as scipy CubicSpline(bc_type="clamped")). Exposed for tests and for
/// later stages that need the path's derivatives.
class JointSpline {
 public:
  /// Builds the spline. `s` strictly increasing, same size as `q`, at least 2 points; throws
  /// std::invalid_argument otherwise. O(n).
  JointSpline(std::vector<double> s, const std::vector<JointVector>& q);

  /// q(s), q'(s) = dq/ds, q''(s) at s (clamped to the knot range). O(log n), no allocation.
  void evaluate(double s, JointVector& q, JointVector& dq, JointVector& ddq) const;
  /// Index k of the piece [s_k, s_k+1] containing s. O(log n).
  [[nodiscard]] std::size_t piece(double s) const;
  /// Same with a starting guess (the previous piece), O(1) amortised for increasing s.
  [[nodiscard]] std::size_t piece(double s, std::size_t hint) const;
  /// Evaluates on a known piece. O(1).
  void evaluate_on(std::size_t piece, double s, JointVector& q, JointVector& dq,
                   JointVector& ddq) const;
  /// d3q/ds3 on a piece (constant on each piece: the path's jerk jumps at the knots). O(1).
  [[nodiscard]] JointVector third_derivative(std::size_t piece) const { return 6.0 * d_[piece]; }
  /// Number of pieces (knots - 1).
  [[nodiscard]] std::size_t pieces() const { return a_.size(); }

  [[nodiscard]] const std::vector<double>& knots() const { return s_; }

 private:
  std::vector<double> s_;
  // Per piece k: q(s) = a + b u + c u^2 + d u^3, u = s - s_k.
  std::vector<JointVector> a_, b_, c_, d_;
};

/// The spline q(s) that `retime` times for `path` (every waypoint with joints, >= 2 waypoints,
/// no repeated points; throws std::invalid_argument "expected X, got Y" otherwise). O(n).
[[nodiscard]] JointSpline retime_path_spline(const Trajectory& path, KnotSpacing knots);

}  // namespace urcam
