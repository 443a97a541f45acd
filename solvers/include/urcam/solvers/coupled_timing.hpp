#pragma once
/// @file
/// Time inside the path NLP ("coupled" retiming, `urcam solve --retime coupled`): the step
/// durations dt_k of the joint path become variables of the same Ipopt problem as the joints,
///
///     minimise   time_weight * sum_k dt_k + (the stage-2 objective of PathProblem)
///     over       q_0 .. q_{N-1} (6N, rad) and dt_0 .. dt_{N-2} (N-1, s)
///     subject to every pose row of PathProblem (position / tilt / free-Z tolerances, joint
///                limits, clearance when set)
///                |q_{k+1,j} - q_{k,j}| <= v_j dt_k                          (joint speed)
///                |2 (d_k dt_{k-1} - d_{k-1} dt_k)| <= a_j dt_{k-1} dt_k (dt_{k-1} + dt_k)
///                    with d_k = q_{k+1,j} - q_{k,j}                         (joint acceleration,
///                    central finite difference of the segment speeds, multiplied out so the
///                    row is a polynomial)
///                2 |d_0| <= a_j dt_0^2, 2 |d_{N-2}| <= a_j dt_{N-2}^2       (rest to rest)
///                dt_k >= |phat_{k+1} - phat_k| / V_k                        (TCP speed cap)
///
/// so the tolerances can buy speed. The finite-difference limits hold at the solution (checked
/// and reported); the trajectory that is output is then timed by `urcam::retime` along the
/// spline through the solved joints, which proves the limits at 1 kHz (see docs/retime.md): its
/// duration is the one to compare with the two-stage result. Frames: B = Base, F = flange,
/// T = TCP. SI units.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "urcam/core/retime.hpp"
#include "urcam/core/robot_model.hpp"
#include "urcam/core/trajectory.hpp"
#include "urcam/core/types.hpp"
#include "urcam/solvers/path_problem.hpp"

namespace urcam::solvers {

/// The coupled NLP itself (see the file comment), built on a PathProblem whose step times are
/// made so large that its own step rows never bind. x = [q_0 .. q_{N-1} (6N, rad); dt_0 ..
/// dt_{N-2} (s)]. Rows: the PathProblem's, then per step k and joint j the speed pair
/// (dq - v dt <= 0, dq + v dt >= 0), then per waypoint k and joint j the acceleration pair
/// (h - c <= 0, h + c >= 0); each coupled row is scaled by its limit term at the warm-start step
/// times so a violation of 1e-6 is 1e-6 of the limit. Exact Hessian: the PathProblem's plus, per
/// interior waypoint, 3 dt-dt and 24 q-dt entries and one dt-dt entry per end. Public for the
/// derivative tests; `solve_path_coupled` is the entry point.
class CoupledPathProblem final : public NonlinearProgram {
 public:
  /// `inner` (not owned, outlives this) holds N >= 2 waypoints; `dt0` (N - 1, s, > 0) are the
  /// starting step times, `dt_min` their lower bounds (s, > 0), `v_max`, `a_max` the joint
  /// limits (rad/s, rad/s^2), `time_weight` the weight of sum dt (1/s).
  CoupledPathProblem(PathProblem& inner, std::vector<double> dt0, std::vector<double> dt_min,
                     const JointVector& v_max, const JointVector& a_max, double time_weight);

  [[nodiscard]] int num_variables() const override { return nq_ + n_ - 1; }
  [[nodiscard]] int num_constraints() const override { return m_in_ + 12 * (n_ - 1) + 12 * n_; }
  [[nodiscard]] Bounds variable_bounds() const override;
  [[nodiscard]] Bounds constraint_bounds() const override;
  [[nodiscard]] Eigen::VectorXd starting_point() const override;
  [[nodiscard]] SparsityPattern jacobian_sparsity() const override;
  [[nodiscard]] bool has_hessian() const override { return true; }
  [[nodiscard]] SparsityPattern hessian_sparsity() const override;

  bool objective(ConstVectorRef x, bool new_x, double& f) noexcept override;
  bool objective_gradient(ConstVectorRef x, bool new_x, VectorRef gradient) noexcept override;
  bool constraints(ConstVectorRef x, bool new_x, VectorRef g) noexcept override;
  bool jacobian_values(ConstVectorRef x, bool new_x, VectorRef values) noexcept override;
  bool hessian_values(ConstVectorRef x, bool new_x, double objective_factor, ConstVectorRef lambda,
                      bool new_lambda, VectorRef values) noexcept override;

  /// Largest finite-difference joint speed / limit (`velocity`) and acceleration / limit
  /// (`acceleration`) at x. O(N).
  void limit_ratios(const Eigen::VectorXd& x, double& velocity, double& acceleration) const;

 private:
  [[nodiscard]] std::size_t idx(int k, int j) const { return static_cast<std::size_t>(6 * k + j); }
  [[nodiscard]] int qi(int k, int j) const { return 6 * k + j; }
  [[nodiscard]] int ti(int k) const { return nq_ + k; }

  PathProblem& in_;
  int n_;
  int nq_;
  int m_in_;
  int j_in_ = 0;
  int h_in_ = 0;
  std::vector<double> dt0_, dt_min_;
  JointVector v_, a_;
  double w_t_;
  std::vector<double> sv_, sa_;  // row scales
};

/// Options of the coupled solve. Every field is validated; bad values throw
/// std::invalid_argument ("expected X, got Y").
struct CoupledTimingOptions {
  /// The limits and the certifying retiming. The NLP uses `max_velocity`, `max_acceleration` and
  /// the TCP caps (`segment_tcp_speed`, else `max_tcp_speed`, else no cap); `retime` is then run
  /// with these options on the warm-start joints (the two-stage result) and on the solved joints
  /// (the output). `robot` is set to the model when null; `tcp` must match the stage-1 X_FT.
  RetimeOptions retime;
  /// Weight of the total duration (1/s) against the stage-2 objective (whose terms are
  /// dimensionless). > 0, default 1: the smoothness terms only decide between equally fast paths.
  double time_weight = 1.0;
  /// Iteration limit of the coupled NLP (>= 1). Default 300.
  int max_iterations = 300;
  /// Ipopt convergence tolerance (> 0). Default 1e-7.
  double tolerance = 1e-7;
};

/// Figures of a coupled solve.
struct CoupledTimingStatistics {
  double warm_start_seconds = 0.0;  ///< solve_path (stage 1 + 2) + retime of its joints
  double nlp_seconds = 0.0;         ///< the coupled NLP
  double retime_seconds = 0.0;      ///< the certifying retime of the solved joints
  int iterations = 0;               ///< Ipopt iterations of the coupled NLP
  std::string solver_status;        ///< to_string(SolveStatus) of the coupled NLP
  int variables = 0;
  int constraints = 0;
  /// Largest finite-difference joint speed / limit and acceleration / limit at the solution
  /// (the quantities the NLP constrains; <= 1 + 1e-6 when solved).
  double max_velocity_ratio = 0.0;
  double max_acceleration_ratio = 0.0;
};

/// The joint path q (rad, one per waypoint) with the target poses X_BT as a Trajectory, what
/// urcam::retime times (no `t` yet). Throws std::invalid_argument when the sizes differ. O(N).
[[nodiscard]] Trajectory joint_trajectory(const std::vector<JointVector>& q,
                                          const std::vector<Isometry3>& targets);

/// Result of `solve_path_coupled`.
struct [[nodiscard]] CoupledTimingResult {
  PathSolveStatus status = PathSolveStatus::kSolverFailure;
  /// "solved" or "waypoint K: reason" / the stage that failed and why.
  std::string message;
  std::optional<std::size_t> failed_index;
  /// Joints per waypoint (rad): all N on success, else empty.
  std::vector<JointVector> q;
  /// Step durations dt_k (s, size N - 1) chosen by the NLP.
  std::vector<double> step_times;
  /// sum_k dt_k (s): the NLP's own duration (finite-difference limits).
  double nlp_duration = 0.0;
  /// Per-waypoint margins of `q` against the targets.
  std::vector<WaypointMargins> margins;
  /// The two-stage solve used as warm start, and its retiming (its duration is the two-stage
  /// answer to compare with).
  PathSolveResult warm_start;
  RetimeResult two_stage_timing;
  /// The output: `retime` of the solved joints (t on every waypoint; limits proven at 1 kHz).
  RetimeResult timing;
  CoupledTimingStatistics statistics;
  [[nodiscard]] bool ok() const { return status == PathSolveStatus::kSolved; }
};

/// Solves the joint path and its step times in one NLP (see the file comment): warm start =
/// `solve_path(model, targets, options)` timed by `retime`; then the coupled NLP (Ipopt, exact
/// Hessian; the NLopt back-ends are not offered here); then `retime` of the solved joints.
/// Deterministic; never prints. Throws std::invalid_argument for bad options; everything that
/// depends on the numbers is a status.
[[nodiscard]] CoupledTimingResult solve_path_coupled(const RobotModel& model,
                                                     const std::vector<Isometry3>& targets,
                                                     const PathSolveOptions& options,
                                                     const CoupledTimingOptions& timing);

}  // namespace urcam::solvers
