#pragma once
/// @file
/// The immutable description of one robot arm: kinematic chain, limits, collision geometry and
/// (for UR geometries) the exact analytic IK. Built by urcam::robots (`load_robot`), shared
/// read-only between threads; per-thread scratch lives in `ChainWorkspace`.

#include <string>
#include <vector>

#include "urcam/core/kinematic_chain.hpp"
#include "urcam/core/types.hpp"
#include "urcam/core/ur_kinematics.hpp"

namespace urcam {

/// Default joint acceleration limit (rad/s^2) for planning. UR publishes no acceleration limits;
/// 15 rad/s^2 is a conservative planning value (UR's own driver script allows 40 rad/s^2 for
/// speedj). Override per job.
inline constexpr double kDefaultJointAcceleration = 15.0;

/// Joint limits of an arm, joint 1 first.
struct JointLimits {
  JointPositionLimits position;                                                 ///< rad
  JointVector velocity = JointVector::Constant(3.14159265358979323846);         ///< rad/s
  JointVector acceleration = JointVector::Constant(kDefaultJointAcceleration);  ///< rad/s^2
};

/// One collision primitive or mesh, rigidly attached to a chain frame.
struct CollisionShape {
  enum class Kind { kMesh, kBox, kCylinder, kSphere };
  Kind kind = Kind::kSphere;
  /// Box edge lengths (m), for kBox.
  Vector3 box_size = Vector3::Zero();
  /// Radius (m), for kCylinder and kSphere.
  double radius = 0.0;
  /// Length along the shape's z axis (m), for kCylinder (centred on the shape origin, as URDF).
  double length = 0.0;
  /// Resolved path of the mesh file, for kMesh.
  std::string mesh_file;
  /// Per-axis scale applied to mesh vertices, for kMesh.
  Vector3 mesh_scale = Vector3::Ones();
  /// Pose of the shape in its chain frame (see `LinkCollision::frame`).
  Isometry3 X_FS = Isometry3::Identity();
};

/// The collision geometry of one URDF link, expressed in the chain frame it moves with.
struct LinkCollision {
  /// URDF link name, e.g. "forearm_link".
  std::string link;
  /// Chain frame the link is rigidly attached to: -1 = base B, i = 0..5 = link frame L_{i+1}
  /// (moved by joint i+1), as in `ChainWorkspace::X_BL`.
  int frame = -1;
  std::vector<CollisionShape> shapes;
};

/// Everything needed to build a `RobotModel`.
struct RobotDescription {
  std::string name;       ///< e.g. "ur5"
  std::string source;     ///< where it came from (file path or "builtin:ur5")
  std::string base_link;  ///< chain base frame name, e.g. "base"
  std::string tip_link;   ///< chain tip frame name, e.g. "tool0"
  std::array<std::string, kNumJoints> joint_names;
  KinematicChain chain;
  JointLimits limits;
  std::vector<LinkCollision> collision;
};

/// Immutable robot model. Cheap to copy (shares nothing mutable); safe to use from many threads
/// with one `ChainWorkspace` per thread.
class RobotModel {
 public:
  /// Chains whose UR fit residual (m / rad) is at most this get polished analytic IK: 20 mm / 1.1
  /// degrees, well above the mm / mrad deviations of a factory calibration.
  static constexpr double kMaxPolishedResidual = 2e-2;

  /// Builds the model and fits the UR geometry to the chain (see `fit_ur_geometry`).
  explicit RobotModel(RobotDescription description);

  [[nodiscard]] const std::string& name() const { return d_.name; }
  [[nodiscard]] const std::string& source() const { return d_.source; }
  [[nodiscard]] const std::string& base_link() const { return d_.base_link; }
  [[nodiscard]] const std::string& tip_link() const { return d_.tip_link; }
  [[nodiscard]] const std::array<std::string, kNumJoints>& joint_names() const {
    return d_.joint_names;
  }
  [[nodiscard]] const KinematicChain& chain() const { return d_.chain; }
  [[nodiscard]] const JointLimits& limits() const { return d_.limits; }
  [[nodiscard]] const std::vector<LinkCollision>& collision() const { return d_.collision; }
  /// UR DH parameters derived from the chain and how exactly they reproduce it.
  [[nodiscard]] const UrGeometryFit& ur_geometry() const { return fit_; }

  /// Flange (chain tip) pose in Base at q. O(6), no allocation.
  [[nodiscard]] Isometry3 forward(const JointVector& q) const { return d_.chain.forward(q); }

  /// All IK solutions for the chain-tip pose X_BT (each joint in (-pi, pi], not yet expanded into
  /// limits). When the chain is a UR geometry to 1e-13 (the built-in models) the analytic
  /// solutions are returned as they are. When it is one only approximately (residual up to
  /// kMaxPolishedResidual, e.g. a calibrated URDF or rounded origins) the analytic solutions of the
  /// fitted geometry seed a Gauss-Newton polish on the chain itself, and only solutions that reach
  /// the pose to 1e-12 are returned. Otherwise (not a UR geometry: residual above
  /// kMaxPolishedResidual) the solutions come from `inverse_numeric`. O(1), no allocation.
  [[nodiscard]] IkSolutions inverse(const Isometry3& X_BT, const IkOptions& options = {}) const;

  /// IK by the numeric solver (`numeric_ik_all` with default `NumericIkOptions`, converged to
  /// 1e-12 m / rad inside the joint limits), whatever the geometry: what `inverse` uses for
  /// chains that are not UR geometries. Seeds: the hint of `options` when given, then the
  /// closed-form solutions of the fitted UR geometry (near the real branches of a UR-like chain,
  /// e.g. a calibration beyond kMaxPolishedResidual), then 32 random configurations. Returns
  /// the distinct solutions found (up to IkSolutions::kMaxSolutions, each joint wrapped into
  /// (-pi, pi], singularity flags kIkRegular), so stage 1 sees several branches; a numeric search
  /// may miss a branch the closed form would give. kUnreachable with the reason when no seed
  /// converges, kInvalidPose for NaN/Inf or a non-rotation. Deterministic. Cost: up to 41
  /// Levenberg-Marquardt attempts of <= 40 iterations (~0.3 ms for a UR5 pose). No allocation.
  [[nodiscard]] IkSolutions inverse_numeric(const Isometry3& X_BT,
                                            const IkOptions& options = {}) const;

  /// True when `inverse` uses the analytic UR solution (exact or polished), false when it falls
  /// back to the numeric IK.
  [[nodiscard]] bool has_analytic_ik() const { return analytic_; }

  /// IK for a TCP pose X_BC (TCP C in Base) with the TCP mounted at X_TC on the chain tip T
  /// (the flange): solves for X_BT = X_BC * X_TC^-1. Same results and cost as `inverse`.
  [[nodiscard]] IkSolutions inverse_tcp(const Isometry3& X_BC, const Isometry3& X_TC,
                                        const IkOptions& options = {}) const {
    return inverse(X_BC * X_TC.inverse(), options);
  }

 private:
  RobotDescription d_;
  UrGeometryFit fit_;
  Isometry3 X_0B_;          // inverse of fit_.X_B0, cached for the IK hot path
  Isometry3 X_T6_;          // inverse of fit_.X_6T
  bool analytic_ = false;   // inverse() uses the closed form (exact or polished)
  bool fit_seeds_ = false;  // the fitted geometry can seed the numeric IK
};

}  // namespace urcam
