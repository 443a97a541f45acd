#pragma once
/// @file
/// Tool poses along a surface path (the seed paper's section 2.4.2, made robust): per waypoint,
/// Z points into the part (−outward normal), X along the direction of travel projected on the
/// tangent plane, Y = Z × X, re-orthonormalised; then the lead and work tilts, the standoff and
/// the part placement. Also the one-call "picks → waypoints with poses" used by `urcam surface`.
///
/// Frames: P part (the mesh), B robot base, T tool (TCP). X_BP places the part; results are X_BT.

#include <cstddef>
#include <vector>

#include "urcam/core/surface_path.hpp"
#include "urcam/core/trajectory.hpp"
#include "urcam/core/types.hpp"

namespace urcam {

/// How poses are made from surface points.
struct PathPoseOptions {
  /// Lead (+) / lag (−) angle (rad, |·| < π/2, default 0): the tool is turned by this about its
  /// Y axis, so tool Z leans along ±X (the travel direction).
  double lead_angle = 0.0;
  /// Work angle (rad, |·| < π/2, default 0): then turned by this about its X axis, so tool Z
  /// leans sideways.
  double work_angle = 0.0;
  /// TCP offset (m, default 0) away from the surface along the outward normal.
  double standoff = 0.0;
  /// Pose of the part in the base frame (default identity).
  Isometry3 X_BP = Isometry3::Identity();
};

/// Poses along a path.
struct PathPoses {
  std::vector<Isometry3> X_BT;  ///< one per path point, TCP in B
  /// Surface frames before tilting and placing: X along travel, Z = −n, in P (orthonormal).
  std::vector<Matrix3> R_PS;
  double max_normal_change = 0.0;           ///< largest angle between consecutive normals (rad)
  std::size_t max_normal_change_index = 0;  ///< waypoint i where it occurs (between i−1 and i)
  std::size_t reversed_frames = 0;  ///< frames whose X was kept against travel to avoid a flip
};

/// Frames for `points` (≥ 1). Travel direction at point i: p[i+1] − p[i−1] (one-sided at the
/// ends, skipping coincident points); X is its component in the tangent plane. Where that
/// vanishes (travel along the normal, or a single point) the previous X is projected instead
/// (the first frame then uses the least-aligned axis). If X turned by more than 90° from the
/// previous frame (a cusp: the path reverses), it is negated and counted in reversed_frames, so
/// consecutive frames never flip by 180°. Then R_PT = R_PS · Ry(lead) · Rx(work),
/// p_PT = p + standoff · n, X_BT = X_BP · X_PT. Throws std::invalid_argument for bad options.
/// O(n).
[[nodiscard]] PathPoses compute_path_poses(const std::vector<SurfacePathPoint>& points,
                                           const PathPoseOptions& options = {});

/// The poses as movel waypoints (pose only, no joints), process on (1) from the second waypoint.
[[nodiscard]] Trajectory path_poses_trajectory(const PathPoses& poses);

/// A surface toolpath: the path, its poses and the trajectory.
struct SurfaceToolpath {
  SurfacePath path;
  PathPoses poses;        ///< empty when !path.ok()
  Trajectory trajectory;  ///< empty when !path.ok()
  [[nodiscard]] bool ok() const { return path.ok(); }
};

/// The whole CAD-part path source in one call: find_surface_path then compute_path_poses on the
/// resampled points then path_poses_trajectory. Same errors as those.
[[nodiscard]] SurfaceToolpath plan_surface_toolpath(const SurfaceTopology& topology,
                                                    const std::vector<SurfacePoint>& picks,
                                                    const SurfacePathOptions& path_options = {},
                                                    const PathPoseOptions& pose_options = {});

}  // namespace urcam
