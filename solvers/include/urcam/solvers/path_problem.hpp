#pragma once
/// @file
/// Stage 2 of the joint-path solver: one nonlinear program over the whole path, warm-started
/// from the stage-1 branch choice (urcam/core/branch_choice.hpp), solved by a back-end of
/// urcam/solvers/solve.hpp (Ipopt by default, NLopt as second back-end). See docs/solve.md for
/// the formulation.
///
///     minimise   sum_k sum_j w1_j (q_{k+1,j} - q_{k,j})^2 + w2_j (q_{k-1,j} - 2 q_{k,j} +
///     q_{k+1,j})^2
///              + sum_k [ singularity terms (wrist |sin q5|, elbow |sin q3|, shoulder distance)
///                        + orientation terms w_tilt (1 - z_k . zhat_k) + w_rot (1 - x_k . xhat_k)
///                        ]
///     over       q_0 .. q_{N-1} (6N variables, rad)
///     subject to TCP position p(q_k) = phat_k (or |p(q_k) - phat_k| <= position_tolerance)
///                tool axis z(q_k) . zhat_k >= cos(tilt_tolerance)      (two equalities if 0)
///                rotation about Z: x(q_k) . xhat_k >= cos(free_z_range) (equality x . yhat = 0 if
///                0, nothing for the full circle)
///                joint limits as variable bounds
///                |q_{k+1,j} - q_{k,j}| <= v_max_j dt_k slack            (linear)
///                clearance_k(q_k) >= 0 when a ClearanceEvaluator is given
///
/// Frames: B = robot Base, F = flange (chain tip), T = TCP (X_FT). Units SI (m, rad, s).

#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "urcam/core/branch_choice.hpp"
#include "urcam/core/clearance.hpp"
#include "urcam/core/kinematic_chain.hpp"
#include "urcam/core/robot_model.hpp"
#include "urcam/core/types.hpp"
#include "urcam/solvers/nonlinear_program.hpp"
#include "urcam/solvers/solve.hpp"

namespace urcam::solvers {

/// Objective weights of the path NLP. All >= 0 and finite.
struct PathObjectiveWeights {
  /// Weight per joint of the squared first difference (q_{k+1,j} - q_{k,j})^2 (1/rad^2): joint
  /// motion. Default 1.
  JointVector first_difference = JointVector::Ones();
  /// Weight per joint of the squared second difference (1/rad^2): joint "acceleration" per
  /// waypoint, what makes the path smooth. Default 10.
  JointVector second_difference = JointVector::Constant(10.0);
  /// Singularity terms: weight * scale^2 / (s^2 + scale^2) per waypoint, equal to `weight` on
  /// the singular set and falling off as scale^2 / s^2 away from it. Wrist: s = sin q5; elbow:
  /// s = sin q3; shoulder: s = distance (m) of the wrist point (the intersection of axes 5 and 6)
  /// from the plane through axes 1 and 2. Weights dimensionless, default 1e-4; scales default
  /// 0.1 (sin), 0.1 (sin), 0.05 m.
  double wrist = 1e-4;
  double wrist_scale = 0.1;
  double elbow = 1e-4;
  double elbow_scale = 0.1;
  double shoulder = 1e-4;
  double shoulder_scale = 0.05;
  /// Pull towards the target orientation: tilt * (1 - z.zhat) + rotation * (1 - x.xhat) per
  /// waypoint (dimensionless). Small: it only decides where the tolerances leave a choice.
  /// Default 1e-4 each.
  double tilt = 1e-4;
  double rotation = 1e-4;
};

/// The constraint set and weights of one path NLP. Every field is validated; bad values throw
/// std::invalid_argument ("expected X, got Y").
struct PathProblemOptions {
  /// Allowed TCP position error (m, >= 0). 0: three equalities p = phat; > 0: one inequality
  /// |p - phat|^2 / (2 tol) <= tol / 2 (scaled so its violation is in metres at the boundary).
  double position_tolerance = 0.0;
  /// Allowed angle between the tool Z axis and the target's (rad, in [0, pi/2)). 0: two
  /// equalities z.xhat = z.yhat = 0; > 0: z.zhat >= cos(tilt_tolerance).
  double tilt_tolerance = 0.0;
  /// Allowed rotation about the tool Z axis (rad, [0, pi]). 0: x.yhat = 0 (equality); in
  /// (0, pi): x.xhat >= cos(range); pi: no constraint (round tool).
  double free_z_range = 0.0;
  PathObjectiveWeights weights;
  /// Joint speed limits (rad/s, > 0). Empty: the model's `limits().velocity`.
  std::optional<JointVector> max_velocity;
  /// Factor >= 1 on the allowed step v_max dt (as BranchChoiceOptions::speed_slack).
  double speed_slack = 1.0;
  /// TCP in the flange frame.
  Isometry3 X_FT = Isometry3::Identity();
  /// Optional clearance hook (not owned; one per thread). When set, one constraint per
  /// waypoint: min over the witnesses closer than `clearance_activation` of (distance -
  /// required) >= 0, gradient from the witness attaining the minimum, no Hessian contribution.
  /// The witnesses (the active set) are re-queried at every new x the back-end evaluates
  /// (iterates and line-search trial points): a pair enters as soon as it comes closer than the
  /// activation distance. With no witness the constraint value is `clearance_activation`. A
  /// witness reported only below a smaller activation a of its own
  /// (ClearanceWitness::activation) counts as (distance - required) * clearance_activation /
  /// (a - required): continuous where it enters, 0 at its margin.
  ClearanceEvaluator* clearance = nullptr;
  /// Distance (m, > 0) under which a pair is part of the active set. Must exceed every pair's
  /// `required` margin. Default 0.05 m.
  double clearance_activation = 0.05;
  /// Threads (≥ 1, ≤ 64) that evaluate the clearance rows at each new x and the final margins:
  /// thread t takes the t-th of as many contiguous blocks of waypoints, with
  /// `clearance->worker(t)` (its own state and caches) for t ≥ 1. 1, or an evaluator without
  /// workers: the calling thread alone. The row values are the same for every count (each
  /// worker's are exact); where a pair's nearest points are not unique (parallel faces) which
  /// one is kept, so the row's subgradient, depends on the query's history, and the iterates
  /// may differ (docs/collision.md "Threads"). For a given count the result is deterministic.
  /// Default 2 (the clearance rows are most of a collision-aware solve's evaluation time).
  int clearance_threads = 2;
  /// Which joint-step rows |q_{k+1,j} - q_{k,j}| <= v_max_j dt_k slack the NLP holds: 6 (N - 1)
  /// flags, step k joint j at 6 k + j, non-zero = held. Empty (default): all of them.
  /// `solve_path` leaves out the rows its warm start is far from (see
  /// PathSolveOptions::step_row_activation) and checks every step of the result.
  std::vector<std::uint8_t> step_rows;
  /// Which joint-position bounds (the model's limits) the NLP holds: 6 N flags, waypoint k joint
  /// j at 6 k + j, non-zero = held, zero = the variable is unbounded in the NLP. Empty
  /// (default): all of them. `solve_path` leaves out the bounds its warm start is far from (see
  /// PathSolveOptions::joint_limit_activation) and checks every joint of the result.
  std::vector<std::uint8_t> joint_bounds;
};

/// Per-waypoint measurements of a joint path against its targets (independent of the solver).
struct WaypointMargins {
  double position_error = 0.0;  ///< |p(q) - phat| (m)
  double tilt = 0.0;            ///< angle between z(q) and zhat (rad)
  double z_rotation = 0.0;      ///< signed rotation about the tool Z from xhat to x (rad)
  double wrist = 0.0;           ///< |sin q5|
  double elbow = 0.0;           ///< |sin q3|
  double shoulder = 0.0;        ///< wrist point distance from the plane of axes 1, 2 (m)
  double joint_limit = 0.0;     ///< min_j distance to the nearer position limit (rad)
  double manipulability = 0.0;  ///< |det J| of the flange Jacobian (m^3)
  double speed_ratio = 0.0;     ///< max_j |q_k - q_{k-1}| / (v_max dt) (0 at k = 0)
  /// min (distance - required) over the checked pairs (m); NaN without a clearance evaluator.
  double clearance = std::numeric_limits<double>::quiet_NaN();
};

/// The whole-path NLP as a NonlinearProgram. Build once per solve; the object is its own
/// per-thread workspace (kinematics of every waypoint cached per new x, all buffers sized in the
/// constructor, no allocation in callbacks except inside the clearance evaluator).
///
/// Variables x = [q_0; ...; q_{N-1}]. Constraint rows: for every waypoint the pose rows (3 or 1
/// position, 2 or 1 tilt, 1 or 0 rotation, 1 clearance if any), waypoint after waypoint, then
/// the held step rows (6 per step unless `PathProblemOptions::step_rows` leaves some out), in
/// the order 6 k + j. Jacobian: 6 entries per pose row, 2 per step row. Hessian (lower
/// triangle): the 21 entries of each 6x6 diagonal block plus the joint-diagonal entries of the
/// blocks (k+1, k) and (k+2, k): banded, nnz = 33 N - 18.
class PathProblem final : public NonlinearProgram {
 public:
  /// `targets` are TCP poses X_BT in Base (N >= 2), `q_start` the warm start (N configurations),
  /// `step_times` the N - 1 step durations (s, > 0). Throws std::invalid_argument on misuse.
  PathProblem(const RobotModel& model, const std::vector<Isometry3>& targets,
              const std::vector<JointVector>& q_start, const std::vector<double>& step_times,
              const PathProblemOptions& options, bool exact_hessian = true);

  [[nodiscard]] int num_variables() const override { return 6 * n_; }
  [[nodiscard]] int num_constraints() const override { return m_; }
  [[nodiscard]] Bounds variable_bounds() const override;
  [[nodiscard]] Bounds constraint_bounds() const override;
  [[nodiscard]] Eigen::VectorXd starting_point() const override;
  [[nodiscard]] SparsityPattern jacobian_sparsity() const override;
  [[nodiscard]] bool has_hessian() const override { return exact_hessian_; }
  [[nodiscard]] SparsityPattern hessian_sparsity() const override;

  bool objective(ConstVectorRef x, bool new_x, double& f) noexcept override;
  bool objective_gradient(ConstVectorRef x, bool new_x, VectorRef gradient) noexcept override;
  bool constraints(ConstVectorRef x, bool new_x, VectorRef g) noexcept override;
  bool jacobian_values(ConstVectorRef x, bool new_x, VectorRef values) noexcept override;
  bool hessian_values(ConstVectorRef x, bool new_x, double objective_factor, ConstVectorRef lambda,
                      bool new_lambda, VectorRef values) noexcept override;

  /// Number of pose rows per waypoint (position, tilt, rotation, clearance).
  [[nodiscard]] int rows_per_waypoint() const { return static_cast<int>(kinds_.size()); }

  /// Number of joint-step rows held (6 (N - 1) unless `step_rows` leaves some out).
  [[nodiscard]] int step_rows() const { return static_cast<int>(step_rows_.size()); }

  /// Measures the path q (N configurations) against the targets. Allocates the result; not a
  /// callback. Uses the clearance evaluator when set.
  [[nodiscard]] std::vector<WaypointMargins> margins(const std::vector<JointVector>& q) const;

  /// Kinds of pose rows (public for the tests' messages).
  enum class Row : std::uint8_t {
    kPosX,
    kPosY,
    kPosZ,
    kPosBall,
    kTiltX,
    kTiltY,
    kTiltCone,
    kRotY,
    kRotCone,
    kClearance
  };

  /// Kinematics of one waypoint at the cached x (what the values need; 128 bytes).
  struct Kin {
    Vector3 p, z, x, w, n;  // TCP point, tool axes, wrist point, shoulder-plane normal
    double shoulder = 0.0;  // n . (w - o_1)
  };
  /// Joint axes z_j and the Jacobian columns z_j x (.) of one waypoint, computed where the
  /// derivatives use them (FK again from the waypoint's joints) rather than cached: 5 instead
  /// of 17 vectors cached per waypoint, 2.9 MB less at N = 10 000.
  struct KinColumns {
    std::array<Vector3, 6> zj, cp, cz, cx, cw;
  };

 private:
  void update(const double* x, bool new_x);
  bool update_clearance(const double* x);
  void kinematics(const JointVector& q, Kin& k) const;
  void columns(const double* q, const Kin& k, KinColumns& c) const;

  const RobotModel& model_;
  PathProblemOptions o_;
  bool exact_hessian_;
  int n_;  // waypoints
  int m_;  // constraints
  std::vector<Row> kinds_;
  std::vector<Vector3> p_hat_, x_hat_, y_hat_, z_hat_;
  std::vector<JointVector> q0_;
  std::vector<JointVector> step_max_;
  std::vector<int> step_rows_;  // held step rows, 6 k + j, increasing
  Vector3 t_FT_, z_FT_, x_FT_;
  Vector3 w_L5_;                              // wrist point in link frame 5
  Vector3 n_L1_;                              // shoulder-plane normal in link frame 1
  Eigen::VectorXd h_diag_, h_off1_, h_off2_;  // constant smoothness Hessian (per joint)
  // cache
  mutable ChainWorkspace ws_;
  std::vector<Kin> kin_;
  bool kin_valid_ = false;
  std::vector<double> clr_value_;
  std::vector<JointVector> clr_grad_;
  bool clr_valid_ = false;
  bool clr_ok_ = true;
  std::vector<ClearanceEvaluator*> clr_eval_;  // per thread: clearance, then its workers
};

/// How `solve_path` ended.
enum class PathSolveStatus : std::uint8_t {
  kSolved = 0,
  /// A waypoint has no joint path through it (out of reach, no continuous transition within the
  /// speed limits, no clearance): `failed_index` and the reason in `message`.
  kInfeasibleWaypoint,
  /// A pose contains NaN/Inf or a rotation that is not one.
  kInvalidPose,
  /// A waypoint has IK solutions, none inside the joint limits.
  kJointLimits,
  /// The solved path passes within `singular_threshold` of a singularity at `failed_index`.
  kSingular,
  /// The NLP back-end failed (numerical failure, infeasible, evaluation error) or returned a
  /// point that violates the tolerances at `failed_index`.
  kSolverFailure,
  /// The iteration or time limit was reached before convergence.
  kIterationLimit,
};

/// "solved", "infeasible waypoint", "invalid pose", "joint limits", "singular",
/// "solver failure", "iteration limit".
[[nodiscard]] const char* to_string(PathSolveStatus status);

/// Options of `solve_path`.
struct PathSolveOptions {
  /// Stage 1 (branch choice): free_z_range, samples, speed, slack, X_FT, weights, q_start,
  /// max_velocity. `free_z_range`, `speed_slack`, `max_velocity` and `X_FT` are also used by
  /// stage 2 (the copies in `problem` are overwritten from here).
  BranchChoiceOptions stage1;
  /// Stage 2 constraint tolerances and weights (see PathProblemOptions).
  PathProblemOptions problem;
  /// false: stage 1 only (the joints are the exact IK solutions it chose).
  bool run_stage2 = true;
  /// Back-end name for make_solver: "ipopt" (default), "nlopt-slsqp", "nlopt-auglag".
  std::string solver = "ipopt";
  /// kExact (default; analytic Hessian of the Lagrangian) or kLimitedMemory (L-BFGS).
  HessianMode hessian = HessianMode::kExact;
  /// Iteration limit of the back-end (>= 1; NLopt: evaluations). Default 200.
  int max_iterations = 200;
  /// Convergence tolerance of the back-end (> 0). Default 1e-7: 2 Ipopt iterations fewer than
  /// 1e-8 on the benchmark paths, objective within 1e-4 relative, the regression jobs' durations
  /// unchanged to 1e-9 s. (Ipopt's `tol` is absolute on the scaled optimality error; the
  /// smoothness objective is small, so at 1e-6 some paths stop at the warm start without
  /// improving it: the tumbler example takes 0 iterations.)
  double tolerance = 1e-7;
  /// Constraint violation accepted by the back-end (> 0, m / rad). Default 1e-9.
  double constraint_tolerance = 1e-9;
  /// A solved waypoint is accepted when it meets every tolerance within this slack (> 0, m /
  /// rad). Default 1e-7.
  double check_slack = 1e-7;
  /// |sin q5|, |sin q3| or the shoulder distance (m) below this makes the result kSingular.
  /// Default 1e-3; 0 disables the check.
  double singular_threshold = 1e-3;
  /// Joint-step rows of the NLP (|dq_j| <= v_max_j dt slack) whose stage-1 step is below this
  /// fraction of its limit are left out of the NLP ([0, 1]; 0 holds every row). They are
  /// checked on the result: if the NLP moved a left-out step past the fraction, the rows of every
  /// step above it are added and the NLP is solved again from the stage-1 joints (at most 3
  /// rounds, the last one with all rows). Default 0.5: a path far from the speed limits (the
  /// usual case) gets an NLP with 40-50 % fewer rows and slacks, which is 1.5-2x faster.
  double step_row_activation = 0.5;
  /// Joint-position bounds whose stage-1 joint is farther than this from both limits (rad,
  /// >= 0) are left out of the NLP and checked on the result: a left-out joint that ended
  /// closer than half this distance to a limit gets its bound (and every joint then within the
  /// full distance its own) in the next round, as for the step rows; every joint of the result
  /// is checked against the limits either way. Default 1 rad: on the benchmark paths at
  /// N = 10 000 peak memory 110 -> 97 MiB (two multipliers less per joint in every Ipopt
  /// iterate) and 14 instead of 16 / 20 iterations (see docs/solve.md). Infinity holds every
  /// bound; so does HessianMode::kLimitedMemory whatever this says (L-BFGS failed without them).
  double joint_limit_activation = 1.0;
  /// On failure, return the feasible prefix (waypoints before `failed_index`, solved) in `q`
  /// with `partial` set. Default false: nothing is returned on failure.
  bool allow_partial = false;
  /// Back-end output level (0 silent).
  int print_level = 0;
};

/// Statistics of `solve_path`.
struct PathSolveStatistics {
  double stage1_seconds = 0.0;
  double stage2_seconds = 0.0;
  double total_seconds = 0.0;
  int iterations = 0;  ///< back-end iterations, summed over NLP rounds (NLopt: evaluations)
  /// NLP solves: 0 when stage 2 was not needed (stage 1 only, or nothing to optimise: exact
  /// position, tilt and Z rotation leave each waypoint isolated), 1 normally, more when
  /// left-out step rows had to be added (see PathSolveOptions::step_row_activation).
  int nlp_rounds = 0;
  /// Joint-step rows held by the last NLP (of 6 (N - 1)).
  int step_rows = 0;
  double objective = std::numeric_limits<double>::quiet_NaN();
  double constraint_violation = std::numeric_limits<double>::quiet_NaN();
  double stage1_cost = 0.0;
  std::string solver_status;  ///< to_string(SolveStatus) of the back-end, "" if not run
  std::string solver_message;
  int variables = 0;
  int constraints = 0;
  int jacobian_nonzeros = 0;
  int hessian_nonzeros = 0;
  /// Waypoints whose stage-1 target was pulled inside the arm's reach by the position
  /// tolerance (see docs/solve.md).
  int relaxed_targets = 0;
};

/// Result of `solve_path`.
struct [[nodiscard]] PathSolveResult {
  PathSolveStatus status = PathSolveStatus::kSolverFailure;
  /// "solved" or "waypoint K: reason with numbers".
  std::string message;
  std::optional<std::size_t> failed_index;
  /// True when `q` holds only the feasible prefix (allow_partial).
  bool partial = false;
  /// Joint configuration per waypoint (rad): all N on success, the prefix when partial, else
  /// empty.
  std::vector<JointVector> q;
  /// Stage-1 rotation about tool Z per returned waypoint (rad).
  std::vector<double> stage1_free_z;
  /// Stage-1 IK candidates per waypoint examined (up to the failing one on failure).
  std::vector<int> stage1_candidate_counts;
  /// Per returned waypoint margins.
  std::vector<WaypointMargins> margins;
  PathSolveStatistics statistics;
  [[nodiscard]] bool ok() const { return status == PathSolveStatus::kSolved; }
};

/// Stage 1 then stage 2 for the TCP targets X_BT. Deterministic. Throws std::invalid_argument
/// for bad options or an empty target list; everything that depends on the numbers is a status.
/// Never prints (unless print_level > 0). Not thread-safe across back-ends (Ipopt's MUMPS).
[[nodiscard]] PathSolveResult solve_path(const RobotModel& model,
                                         const std::vector<Isometry3>& targets,
                                         const PathSolveOptions& options = {});

}  // namespace urcam::solvers
