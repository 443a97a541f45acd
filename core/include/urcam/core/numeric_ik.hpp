#pragma once
/// @file
/// Numeric inverse kinematics of a generic 6R `KinematicChain`: Levenberg-Marquardt (damped least
/// squares with an accept/reject test and adaptive damping) on the 6-D pose error, joint limits
/// respected by projection (a joint whose range spans 2 pi is wrapped, otherwise clamped), random
/// restarts from a fixed-seed generator. Used by `RobotModel::inverse` when the chain is not a UR
/// geometry (no closed form); see docs/solve.md.
///
/// Frames: B = chain base, T = chain tip (see kinematic_chain.hpp). Units SI (m, rad).
/// Deterministic: the same inputs (pose, seed, options) give bit-identical results. No call
/// allocates; scratch lives in a caller-owned `NumericIkWorkspace` (one per thread).

#include <array>
#include <cstdint>

#include "urcam/core/kinematic_chain.hpp"
#include "urcam/core/types.hpp"
#include "urcam/core/ur_kinematics.hpp"

namespace urcam {

/// Options of the numeric IK. `validate_numeric_ik_options` checks them (the solvers call it).
struct NumericIkOptions {
  /// Converged when the tip position error is at most this (m). Default 1e-12, the level of the
  /// analytic IK polish (a few hundred ulps of a 1 m coordinate). Range [1e-15, 1e-3].
  double position_tolerance = 1e-12;
  /// Converged when the tip rotation error (angle of R_target R^T) is at most this (rad).
  /// Default 1e-12. Range [1e-15, 1e-3].
  double rotation_tolerance = 1e-12;
  /// Length (m per rad) that weighs the rotation error against the position error in the least
  /// squares cost |e_p|^2 + (rotation_scale |e_R|)^2; about a third of the arm's reach works
  /// well. It changes the path of the iteration, not the converged answer. Default 0.3 m.
  /// Range (0, 100].
  double rotation_scale = 0.3;
  /// Levenberg-Marquardt iterations (linear solves) per attempt before it is abandoned and the
  /// solver restarts from a new seed. Converging attempts need 5-20. Default 40. Range [1, 10000].
  int max_iterations = 40;
  /// Restarts from random joint configurations (uniform in the joint box) after the first attempt
  /// fails (`numeric_ik` only). Each costs at most max_iterations iterations. Default 200.
  /// Range [0, 100000].
  int max_restarts = 200;
  /// Seed of the restart generator (splitmix64, platform-independent). Default 1.
  std::uint64_t seed = 1;
  /// Random seeds tried by `numeric_ik_all` (one attempt each, no restarts) after the seeds the
  /// caller gives. More seeds find more branches; 32 find ~95 % of the UR5 branches of random
  /// poses. Default 32. Range [0, 100000].
  int multi_seeds = 32;
  /// Two solutions of `numeric_ik_all` are the same configuration when every joint differs by
  /// less than this modulo 2 pi (rad). Default 1e-6. Range (0, 0.1].
  double distinct_tolerance = 1e-6;
};

/// Throws std::invalid_argument ("numeric IK: expected X, got Y") when a field is out of range.
void validate_numeric_ik_options(const NumericIkOptions& options);

/// Outcome of a numeric IK solve.
enum class NumericIkStatus : std::uint8_t {
  /// A configuration inside the joint limits reaches the pose within the tolerances.
  kConverged = 0,
  /// No attempt converged; the best attempt ended in the interior of the joint box (local minimum
  /// of the pose error or out of reach).
  kNotConverged,
  /// No attempt converged and the best one ended with a joint held at its limit: the unlimited
  /// chain may reach the pose, the limited one did not.
  kJointLimit,
  /// The target is farther from joint 1 than the chain can reach (sum of its link lengths); no
  /// iteration was run.
  kOutOfReach,
  /// The pose has NaN/Inf or a rotation that is not orthonormal, or the seed is not finite.
  kInvalidInput,
};

/// Name of a status: "converged", "not converged", "joint limit", "out of reach",
/// "invalid input".
[[nodiscard]] const char* to_string(NumericIkStatus status);

/// Work counters of a solve.
struct NumericIkStatistics {
  /// Linear solves (Levenberg-Marquardt steps, accepted or rejected) over all attempts.
  int iterations = 0;
  /// Attempts after the first one (`numeric_ik`), or seeds tried after the first
  /// (`numeric_ik_all`, given and random seeds together).
  int restarts = 0;
  /// Tip errors of the returned q (or of the best attempt when not converged): m and rad.
  double position_error = 0.0;
  double rotation_error = 0.0;
};

/// Result of `numeric_ik`.
struct NumericIkResult {
  NumericIkStatus status = NumericIkStatus::kNotConverged;
  /// The converged configuration (inside the limits); when not converged, the best one found.
  JointVector q = JointVector::Zero();
  /// Static string: "" when converged, else why not.
  const char* message = "";
  NumericIkStatistics statistics;
  [[nodiscard]] bool ok() const { return status == NumericIkStatus::kConverged; }
};

/// Result of `numeric_ik_all`: the distinct solutions found (inside the limits, in the order they
/// were found). Fixed capacity (a general 6R chain has at most 16 solutions), no allocation.
struct NumericIkSolutions {
  static constexpr int kMaxSolutions = 16;
  std::array<JointVector, kMaxSolutions> q;
  int count = 0;
  /// kConverged when count > 0; otherwise the status of the best attempt.
  NumericIkStatus status = NumericIkStatus::kNotConverged;
  const char* message = "";
  /// Totals over all seeds; errors are the largest over the returned solutions (or of the best
  /// attempt when none converged).
  NumericIkStatistics statistics;
  [[nodiscard]] bool ok() const { return count > 0; }
};

/// Per-thread scratch of the numeric IK.
struct NumericIkWorkspace {
  ChainWorkspace chain;
};

/// One IK solution of the tip pose X_BT, starting from `q_seed` (rad; projected into the limits
/// first), restarting from random configurations when an attempt fails. Returns the first
/// converged configuration. Cost: ~10-20 iterations of O(6^3) for a typical pose; at most
/// (1 + max_restarts) * max_iterations. No allocation.
[[nodiscard]] NumericIkResult numeric_ik(const KinematicChain& chain,
                                         const JointPositionLimits& limits, const Isometry3& X_BT,
                                         const JointVector& q_seed, NumericIkWorkspace& ws,
                                         const NumericIkOptions& options = {});

/// Several IK solutions of X_BT (for stage 1, which needs every branch): one attempt from each
/// of the `seed_count` given `seeds` (rad, e.g. a hint or approximate analytic solutions; each
/// projected into the limits; non-finite ones skipped), then from `options.multi_seeds` random
/// configurations drawn from `options.seed`; converged results deduplicated modulo 2 pi per
/// joint. A random search can miss a branch: the more seeds, the rarer. Cost at most
/// (seed_count + multi_seeds) * max_iterations iterations. No allocation.
[[nodiscard]] NumericIkSolutions numeric_ik_all(const KinematicChain& chain,
                                                const JointPositionLimits& limits,
                                                const Isometry3& X_BT, NumericIkWorkspace& ws,
                                                const NumericIkOptions& options = {},
                                                const JointVector* seeds = nullptr,
                                                int seed_count = 0);

}  // namespace urcam
