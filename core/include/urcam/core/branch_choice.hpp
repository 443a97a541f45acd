#pragma once
/// @file
/// Stage 1 of the joint-path solver: a globally consistent choice of IK branch along a whole
/// path of TCP poses. Every waypoint gets a "rung" of candidates (all analytic IK solutions of
/// the pose, for samples of the tool rotation about its own Z axis, each expanded into the joint
/// limits with its +-2pi variants); dynamic programming picks one candidate per rung with the
/// least weighted joint motion, forbidding steps the joint speed limits cannot make at process
/// speed. The result is a continuous joint path (no branch flip, no wind-up past a limit), or the
/// first waypoint where none exists and why. See docs/solve.md.
///
/// Frames: B = robot Base (chain base), F = flange (chain tip), T = TCP. Units SI (m, rad, s).
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "urcam/core/clearance.hpp"
#include "urcam/core/robot_model.hpp"
#include "urcam/core/types.hpp"

namespace urcam {

/// Outcome of `choose_branches`.
enum class BranchChoiceStatus : std::uint8_t {
  kOk = 0,
  /// A waypoint has no IK solution for any free-Z sample (the IK's reason is in the message).
  kUnreachable,
  /// A waypoint pose contains NaN/Inf or its rotation is not a rotation matrix.
  kInvalidPose,
  /// A waypoint has IK solutions, but none of them (nor any +-2pi variant) is inside the joint
  /// position limits.
  kOutsideJointLimits,
  /// Every waypoint has candidates, but no candidate of a waypoint can be reached from any
  /// reachable candidate of the previous one within the joint speed limits.
  kNoContinuousPath,
  /// A waypoint has candidates inside the joint limits, but every one violates a clearance
  /// margin of `BranchChoiceOptions::clearance`.
  kNoClearance,
};

/// Name of a status: "ok", "unreachable", "invalid pose", "outside joint limits",
/// "no continuous path", "no clearance".
[[nodiscard]] const char* to_string(BranchChoiceStatus status);

/// Options of `choose_branches`. Every field is validated; a bad value throws.
struct BranchChoiceOptions {
  /// Allowed rotation of the tool about its own Z axis (rad), symmetric: the pose may be turned by
  /// any angle in [-free_z_range, +free_z_range]. 0 for an oriented tool (a chisel, a brush),
  /// pi for a round nozzle or pen (any rotation). Range [0, pi].
  double free_z_range = 0.0;
  /// Number of samples of the free-Z range (ignored when free_z_range is 0). For the full circle
  /// (free_z_range = pi) the samples are 2 pi i / n wrapped into (-pi, pi], i = 0..n-1 (0 is
  /// always one of them); for a smaller range they are n evenly spaced angles from -range to
  /// +range (n = 1: only 0; use an odd n to include 0). Range [1, 360].
  int free_z_samples = 8;
  /// Weight of each joint in the motion cost sum_j w_j (q_{k+1,j} - q_{k,j})^2 (1/rad^2, >= 0,
  /// finite, at least one > 0). Squared steps prefer many small motions over one large one.
  JointVector weights = JointVector::Ones();
  /// Cost of turning the tool away from its target about Z, added per waypoint as
  /// free_z_weight * angle^2 (1/rad^2, >= 0): among paths of (nearly) equal joint motion the one
  /// closest to the given orientation wins, so free-Z is used only where it helps.
  double free_z_weight = 1e-4;
  /// Process (TCP) speed (m/s, > 0) that sets the time of a step: see `step_time`.
  double speed = 0.05;
  /// Tool rotation speed (rad/s, > 0) for steps that turn the tool more than they move it.
  double angular_speed = 1.0;
  /// Shortest time of a step (s, > 0): one UR control cycle (500 Hz) by default, so a repeated
  /// waypoint (zero-length step) allows only what the arm moves in 2 ms, i.e. practically no
  /// joint motion.
  double min_step_time = 0.002;
  /// Joint speed limits (rad/s, > 0). Empty: the robot model's `limits().velocity`.
  std::optional<JointVector> max_velocity;
  /// A step k -> k+1 is allowed when every |dq_j| <= max_velocity_j * step_time_k * slack.
  /// >= 1; 1 (default) forbids exactly what the speed limits forbid for a linear joint move; the
  /// retiming stage decides the real timing (acceleration included).
  double speed_slack = 1.0;
  /// TCP pose in the flange frame (X_FT). Identity: the targets are flange poses.
  Isometry3 X_FT = Isometry3::Identity();
  /// When given, the joint configuration the robot starts from: the first waypoint's candidate
  /// also pays sum_j w_j (q_0j - q_start_j)^2 (no speed test: the robot moves there first).
  std::optional<JointVector> q_start;
  /// Optional clearance hook (not owned, one per thread): candidates whose
  /// `min_margin(q) < 0` (a checked pair closer than its required margin) are dropped. A
  /// waypoint whose candidates are all dropped fails with kNoClearance. Checked lazily: the
  /// programme is solved, only the chosen candidates are queried, colliding ones are dropped
  /// and it is solved again (up to 6 passes, then every candidate is queried). The result is
  /// the same as querying every candidate; the cost is about one query per waypoint when the
  /// cheapest path is mostly clear, at most one per candidate.
  ClearanceEvaluator* clearance = nullptr;
  /// Threads (≥ 1, ≤ 64) asking `clearance` about the candidates of the waypoints a pass
  /// queries (contiguous blocks of waypoints, block t with `clearance->worker(t)`; 1, or an
  /// evaluator without workers: the calling thread alone). The answers are exact, so the result
  /// is the same for every count. Default 2.
  int clearance_threads = 2;
};

/// Result of `choose_branches`. Never partial: on failure `q` and `free_z` are empty.
struct BranchChoiceResult {
  BranchChoiceStatus status = BranchChoiceStatus::kOk;
  /// "ok" on success, else "waypoint K: reason with numbers" (K counts from 0).
  std::string message;
  /// Index (from 0) of the first waypoint that fails; empty on success.
  std::optional<std::size_t> failed_index;
  /// Chosen joint configuration per waypoint (rad), inside the joint limits.
  std::vector<JointVector> q;
  /// Rotation about the target's own Z axis that was solved per waypoint (rad, in [-pi, pi]):
  /// the TCP pose reached is X_BT_target * RotZ(free_z[k]).
  std::vector<double> free_z;
  /// Number of candidates per waypoint examined (all waypoints on success, up to and including
  /// the failing one on failure). With a clearance hook: the candidates not known to collide
  /// (lazy checking queries only some of them).
  std::vector<int> candidate_counts;
  /// Minimum total cost of the chosen path: sum_k sum_j w_j dq_kj^2, plus the free-Z and start
  /// terms.
  double cost = 0.0;
  /// Largest |dq_j| / (max_velocity_j * step_time_k) over the chosen path (<= speed_slack).
  double max_speed_ratio = 0.0;
  [[nodiscard]] bool ok() const { return status == BranchChoiceStatus::kOk; }
};

/// Time (s) of the step between two consecutive target poses: max(|p_b - p_a| / speed,
/// angle(R_a, R_b) / angular_speed, min_step_time). Positions are the TCP positions (m).
[[nodiscard]] double step_time(const Isometry3& X_BT_a, const Isometry3& X_BT_b,
                               const BranchChoiceOptions& options);

/// The free-Z sample angles (rad) the options describe, in the order candidates are generated.
/// Throws std::invalid_argument for a bad range or sample count.
[[nodiscard]] std::vector<double> free_z_angles(const BranchChoiceOptions& options);

/// Chooses one joint configuration per TCP target X_BT (TCP in Base) by dynamic programming over
/// the candidates of every waypoint (see the file comment). Minimises the weighted sum of squared
/// joint steps subject to the joint position limits and to |dq_j| <= v_max_j * step_time_k *
/// speed_slack on every step. Time O(N C^2) worst case with C candidates per waypoint (up to
/// 8 * 64 * free_z_samples); the speed limit prunes the pairs through a window on a sorted
/// linear key of the joints (exact: no allowed pair is skipped), so at process speeds the cost
/// is O(N C log C). Memory: two rows of costs and the candidates of two
/// waypoints, plus one back-pointer (int32) per candidate of every waypoint; the chosen
/// candidates are regenerated by IK while tracing back. Failures are reported at the first
/// waypoint index, nothing is dropped. Throws std::invalid_argument ("expected X, got Y") for an
/// empty target list or bad options. Never prints. Thread-safe (the model is read only).
[[nodiscard]] BranchChoiceResult choose_branches(const RobotModel& model,
                                                 const std::vector<Isometry3>& X_BT_targets,
                                                 const BranchChoiceOptions& options = {});

}  // namespace urcam
