#include "urcam/core/robot_model.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "urcam/core/numeric_ik.hpp"
#include "urcam/core/pose.hpp"

namespace urcam {

namespace {

// Residual below which the fitted DH geometry is the chain itself (round-off only).
constexpr double kExactResidual = 1e-13;
constexpr double kPolishAccept = 1e-12;

// Gauss-Newton on the chain's own kinematics from an analytic seed; returns the final error.
// Regular seeds converge quadratically in 2-3 steps; at a singularity (a double root) Newton is
// only linear, halving the error per step, hence the generous cap.
double polish_on_chain(const KinematicChain& chain, const Isometry3& X_target, JointVector& q) {
  ChainWorkspace ws;
  Matrix6 J;
  double err = 0.0;
  for (int iter = 0; iter < 60; ++iter) {
    chain.jacobian(q, ws, J);
    Vector6 e;
    e.head<3>() = X_target.translation() - ws.X_BT.translation();
    e.tail<3>() = rotation_vector(X_target.linear() * ws.X_BT.linear().transpose());
    err = std::max(e.head<3>().norm(), e.tail<3>().norm());
    if (err < 1e-15) break;
    const Matrix6 H = J.transpose() * J + 1e-12 * Matrix6::Identity();
    q += H.ldlt().solve(J.transpose() * e);
  }
  return err;
}

}  // namespace

RobotModel::RobotModel(RobotDescription description) : d_(std::move(description)) {
  fit_ = fit_ur_geometry(d_.chain);
  X_0B_ = fit_.X_B0.inverse();
  X_T6_ = fit_.X_6T.inverse();
  // A fit that stopped early (coincident axes) leaves residual 0 with exact false: no closed form.
  analytic_ = fit_.exact || (fit_.residual > 0.0 && fit_.residual <= kMaxPolishedResidual);
  // A fit that ran through gives a UR geometry near the chain (or not): its closed-form solutions
  // are good seeds for the numeric IK of UR-like chains and harmless ones otherwise.
  const UrDhParameters& dh = fit_.dh;
  fit_seeds_ = fit_.residual > 0.0 && std::isfinite(fit_.residual) &&
               std::isfinite(dh.d1 + dh.a2 + dh.a3 + dh.d4 + dh.d5 + dh.d6) &&
               X_0B_.matrix().allFinite() && X_T6_.matrix().allFinite();
}

IkSolutions RobotModel::inverse(const Isometry3& X_BT, const IkOptions& options) const {
  if (!analytic_) return inverse_numeric(X_BT, options);
  const Isometry3 X_06 = X_0B_ * X_BT * X_T6_;
  if (fit_.residual <= kExactResidual) return ur_ik(fit_.dh, X_06, options);
  // The fitted geometry is off by up to the residual: near the reach boundaries its closed form
  // must clamp rather than reject, and the chain decides.
  IkOptions seed_options = options;
  seed_options.reach_tolerance = std::max(options.reach_tolerance, 10.0 * fit_.residual);
  seed_options.keep_clamped_seeds = true;
  const IkSolutions sol = ur_ik(fit_.dh, X_06, seed_options);
  if (!sol.ok()) return sol;
  IkSolutions out = sol;
  out.count = 0;
  constexpr double kTwoPi = 2.0 * 3.14159265358979323846;
  // A branch pair that coincides on the fitted geometry (clamped at a shoulder or elbow
  // singularity) may be two solutions on the real chain: seed both sides of the fold.
  constexpr double kFoldStep = 0.05;  // rad
  for (int i = 0; i < sol.count; ++i) {
    const bool shoulder = (sol.singularity[i] & kIkShoulder) != 0;
    const bool elbow = (sol.singularity[i] & kIkElbow) != 0;
    for (int v = 0; v < 9 && out.count < IkSolutions::kMaxSolutions; ++v) {
      const int ds = v % 3 - 1;  // -1, 0, +1 along q1
      const int de = v / 3 - 1;  // -1, 0, +1 along q3
      if ((ds != 0 && !shoulder) || (de != 0 && !elbow)) continue;
      JointVector q = sol.q[i];
      q[0] += ds * kFoldStep;
      q[2] += de * kFoldStep;
      if (polish_on_chain(d_.chain, X_BT, q) > kPolishAccept) continue;
      for (int j = 0; j < kNumJoints; ++j) q[j] -= kTwoPi * std::round(q[j] / kTwoPi);
      bool duplicate = false;
      for (int k = 0; k < out.count && !duplicate; ++k) {
        duplicate = (out.q[k] - q).cwiseAbs().maxCoeff() < 1e-9;
      }
      if (duplicate) continue;
      out.q[out.count] = q;
      out.singularity[out.count] = sol.singularity[i];
      ++out.count;
    }
  }
  if (out.count == 0) {
    out.status = IkStatus::kUnreachable;
    out.reason = "analytic seeds of the fitted UR geometry did not converge on this chain";
  }
  return out;
}

IkSolutions RobotModel::inverse_numeric(const Isometry3& X_BT, const IkOptions& options) const {
  // Seeds: the hint, then the closed-form solutions of the fitted UR geometry, then random ones.
  std::array<JointVector, 1 + IkSolutions::kMaxSolutions> seeds;
  int n = 0;
  if (options.hint) seeds[static_cast<std::size_t>(n++)] = *options.hint;
  if (fit_seeds_ && X_BT.matrix().allFinite()) {
    IkOptions seed_options;
    seed_options.reach_tolerance = 1e-3;
    seed_options.keep_clamped_seeds = true;
    const IkSolutions fitted = ur_ik(fit_.dh, X_0B_ * X_BT * X_T6_, seed_options);
    for (int i = 0; i < fitted.count; ++i) {
      seeds[static_cast<std::size_t>(n++)] = fitted.q[static_cast<std::size_t>(i)];
    }
  }
  NumericIkWorkspace ws;
  const NumericIkSolutions sol =
      numeric_ik_all(d_.chain, d_.limits.position, X_BT, ws, NumericIkOptions{}, seeds.data(), n);
  IkSolutions out;
  switch (sol.status) {
    case NumericIkStatus::kConverged:
      break;
    case NumericIkStatus::kInvalidInput:
      out.status = IkStatus::kInvalidPose;
      out.reason = "pose not finite or rotation not orthonormal";
      return out;
    case NumericIkStatus::kOutOfReach:
      out.status = IkStatus::kUnreachable;
      out.reason = "out of reach: farther from joint 1 than the chain reaches (numeric IK)";
      return out;
    case NumericIkStatus::kJointLimit:
      out.status = IkStatus::kUnreachable;
      out.reason =
          "numeric IK (not a UR geometry): no seed converged inside the joint limits, the best "
          "attempt stopped at a limit";
      return out;
    case NumericIkStatus::kNotConverged:
      out.status = IkStatus::kUnreachable;
      out.reason =
          "numeric IK (not a UR geometry): no seed converged, the pose is out of reach or at its "
          "boundary";
      return out;
  }
  // Same convention as the analytic paths: each joint in (-pi, pi], expanded into the limits by
  // the caller. The first kMaxSolutions in the deterministic order found are kept.
  constexpr double kTwoPi = 2.0 * 3.14159265358979323846;
  for (int i = 0; i < sol.count && out.count < IkSolutions::kMaxSolutions; ++i) {
    JointVector q = sol.q[static_cast<std::size_t>(i)];
    for (int j = 0; j < kNumJoints; ++j) {
      q[j] -= kTwoPi * std::ceil((q[j] - 0.5 * kTwoPi) / kTwoPi);
    }
    out.q[static_cast<std::size_t>(out.count)] = q;
    out.singularity[static_cast<std::size_t>(out.count)] = kIkRegular;
    ++out.count;
  }
  return out;
}

}  // namespace urcam
