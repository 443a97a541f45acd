#pragma once
/// @file
/// Generic forward kinematics and geometric Jacobian of a serial chain of 6 revolute joints.
///
/// The chain is an immutable model (built once, e.g. by the URDF loader in urcam::robots); every
/// call that needs scratch space writes into a caller-owned `ChainWorkspace`, one per thread.
/// No call allocates.
///
/// Frames: B is the chain's base frame (for UR arms the controller's Base = DH frame 0); L_i
/// (i = 1..6) is the frame of the link moved by joint i, with joint i rotating about L_i's z axis;
/// T is the chain's tip (for UR arms the flange = DH frame 6 = ROS `tool0`).

#include <array>

#include "urcam/core/types.hpp"

namespace urcam {

/// Scratch space and results of the last kinematics call on one thread.
struct ChainWorkspace {
  /// X_BL[i] = pose of link frame L_{i+1} in B after the last `forward` (joint i+1 rotates about
  /// its z axis).
  std::array<Isometry3, kNumJoints> X_BL;
  /// Pose of the tip T in B after the last `forward`.
  Isometry3 X_BT = Isometry3::Identity();
};

/// A serial chain B -> J1 -> L1 -> J2 -> ... -> L6 -> T of 6 revolute joints.
class KinematicChain {
 public:
  /// Builds the chain.
  /// @param X_PJ  X_PJ[i] is the fixed pose of joint frame i+1 in its parent frame at q = 0
  ///              (the parent is B for i = 0, L_i otherwise); this is the URDF joint `<origin>`
  ///              with all fixed joints in between folded in.
  /// @param axes  unit rotation axis of each joint in its joint frame (URDF `<axis>`); any
  ///              direction is accepted and normalised, internally every joint is rotated so it
  ///              turns about z.
  /// @param X_L6T fixed pose of the tip in the last joint's frame.
  /// Throws std::invalid_argument if an axis has zero length or a rotation is not orthonormal.
  KinematicChain(const std::array<Isometry3, kNumJoints>& X_PJ,
                 const std::array<Vector3, kNumJoints>& axes, const Isometry3& X_L6T);

  /// Identity chain placeholder: every joint about z at the origin. Useful only as a default.
  KinematicChain();

  /// Pose of the tip in B at joint positions q (rad). O(6), no allocation.
  [[nodiscard]] Isometry3 forward(const JointVector& q) const;

  /// Forward kinematics that also records every link frame in `ws` (needed by `jacobian` and by
  /// collision checking). Returns ws.X_BT. O(6), no allocation.
  const Isometry3& forward(const JointVector& q, ChainWorkspace& ws) const;

  /// Geometric Jacobian of the tip in B at q: rows 0-2 map qdot to the linear velocity (m/s) of
  /// the tip origin, rows 3-5 to the angular velocity (rad/s), both expressed in B. Runs
  /// `forward(q, ws)` first. O(6), no allocation.
  void jacobian(const JointVector& q, ChainWorkspace& ws, Matrix6& J_BT) const;

  /// Jacobian from the link frames already in `ws` (after `forward(q, ws)`) without recomputing FK.
  void jacobian_from_workspace(const ChainWorkspace& ws, Matrix6& J_BT) const;

  /// Translational Jacobian of a point rigidly attached to chain frame `frame` (-1 = base B,
  /// i = 0..5 = link frame L_{i+1}, 6 = tip T, which moves with L6), from the link frames in `ws`
  /// (after `forward(q, ws)`): column j is z_j x (p_B - o_j) for j <= the frame's last joint, 0
  /// after it, with z_j, o_j the axis and origin of joint j+1 in B. `p_B` is the point's current
  /// position in B (m); the result maps qdot (rad/s) to its velocity in B (m/s). Used for the
  /// witness points of collision queries. O(6), no allocation. Throws std::invalid_argument for
  /// a frame outside [-1, 6].
  void point_jacobian(const ChainWorkspace& ws, int frame, const Vector3& p_B,
                      Eigen::Matrix<double, 3, kNumJoints>& J_p) const;

  /// Fixed pose of joint frame i+1 in its parent, normalised so that the joint turns about z.
  [[nodiscard]] const Isometry3& joint_origin(int i) const { return X_PJ_[i]; }
  /// Fixed pose of the tip in the last link frame (normalised like `joint_origin`).
  [[nodiscard]] const Isometry3& tip_offset() const { return X_L6T_; }
  /// Fixed rotation R_JL[i] from the URDF joint frame to the normalised link frame L_{i+1}
  /// (identity when the URDF axis is +z). Link geometry given in URDF link frames must be
  /// pre-multiplied by its inverse: X_{L,geom} = R_JL^T * X_{URDF link, geom}.
  [[nodiscard]] const Matrix3& axis_alignment(int i) const { return R_JL_[i]; }

 private:
  std::array<Isometry3, kNumJoints> X_PJ_;
  std::array<Matrix3, kNumJoints> R_JL_;
  Isometry3 X_L6T_;
};

}  // namespace urcam
