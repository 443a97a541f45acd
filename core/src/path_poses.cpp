// Tool frames along a surface path (urcam/core/path_poses.hpp).
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "urcam/core/path_poses.hpp"
#include "urcam/core/pose.hpp"

namespace urcam {
namespace {

void check_angle(const char* name, double a) {
  if (!(std::abs(a) < 0.5 * std::numbers::pi)) {
    std::string m = "expected ";
    m.append(name).append(" in (-pi/2, pi/2) rad, got ").append(std::to_string(a));
    throw std::invalid_argument(m);
  }
}

/// Travel direction at point i: central difference, skipping coincident neighbours.
Vector3 travel(const std::vector<SurfacePathPoint>& pts, std::size_t i) {
  constexpr double kTiny = 1e-12;
  std::size_t lo = i;
  while (lo > 0 && (pts[lo].p_P - pts[i].p_P).norm() <= kTiny) --lo;
  std::size_t hi = i;
  while (hi + 1 < pts.size() && (pts[hi].p_P - pts[i].p_P).norm() <= kTiny) ++hi;
  return pts[hi].p_P - pts[lo].p_P;
}

}  // namespace

PathPoses compute_path_poses(const std::vector<SurfacePathPoint>& points,
                             const PathPoseOptions& options) {
  if (points.empty()) throw std::invalid_argument("expected at least 1 path point, got 0");
  check_angle("lead_angle", options.lead_angle);
  check_angle("work_angle", options.work_angle);
  if (!std::isfinite(options.standoff)) {
    throw std::invalid_argument("expected a finite standoff, got " +
                                std::to_string(options.standoff));
  }
  const Matrix3 R_tilt = (Eigen::AngleAxisd(options.lead_angle, Vector3::UnitY()) *
                          Eigen::AngleAxisd(options.work_angle, Vector3::UnitX()))
                             .toRotationMatrix();
  PathPoses out;
  out.X_BT.reserve(points.size());
  out.R_PS.reserve(points.size());
  Vector3 prev_x = Vector3::Zero();
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vector3 n = points[i].n_P.normalized();
    const Vector3 z = -n;
    Vector3 t = travel(points, i);
    Vector3 x = t - t.dot(z) * z;
    if (!(x.norm() > 1e-9 * std::max(1.0, t.norm())) || !(t.norm() > 1e-12)) {
      // No usable travel direction: keep the previous X (or the axis least along Z).
      Vector3 ref = prev_x;
      if (ref.isZero()) {
        Vector3::Index k = 0;
        z.cwiseAbs().minCoeff(&k);
        ref = Vector3::Unit(k);
      }
      x = ref - ref.dot(z) * z;
    }
    x.normalize();
    if (!prev_x.isZero() && x.dot(prev_x) < 0.0) {
      x = -x;  // a cusp: keep the frame continuous rather than turning it by 180°
      ++out.reversed_frames;
    }
    // Re-orthonormalise (the paper's last step): Y = Z × X, X = Y × Z.
    const Vector3 y = z.cross(x).normalized();
    x = y.cross(z).normalized();
    Matrix3 R;
    R.col(0) = x;
    R.col(1) = y;
    R.col(2) = z;
    out.R_PS.push_back(R);
    prev_x = x;
    Isometry3 X_PT = Isometry3::Identity();
    X_PT.linear() = R * R_tilt;
    X_PT.translation() = points[i].p_P + options.standoff * n;
    Isometry3 X_BT = options.X_BP * X_PT;
    // Project the product back onto SO(3) so ‖RᵀR − I‖ stays at rounding level.
    const Eigen::Quaterniond q(X_BT.linear());
    X_BT.linear() = q.normalized().toRotationMatrix();
    out.X_BT.push_back(X_BT);
    if (i > 0) {
      const double c = std::atan2(points[i - 1].n_P.cross(points[i].n_P).norm(),
                                  points[i - 1].n_P.dot(points[i].n_P));
      if (c > out.max_normal_change) {
        out.max_normal_change = c;
        out.max_normal_change_index = i;
      }
    }
  }
  return out;
}

Trajectory path_poses_trajectory(const PathPoses& poses) {
  Trajectory traj;
  traj.waypoints.reserve(poses.X_BT.size());
  for (std::size_t i = 0; i < poses.X_BT.size(); ++i) {
    Waypoint w;
    w.move = MoveType::kMoveL;
    w.pose_BT = pose_to_vector(poses.X_BT[i]);
    w.process = i > 0;
    traj.waypoints.push_back(w);
  }
  return traj;
}

SurfaceToolpath plan_surface_toolpath(const SurfaceTopology& topology,
                                      const std::vector<SurfacePoint>& picks,
                                      const SurfacePathOptions& path_options,
                                      const PathPoseOptions& pose_options) {
  SurfaceToolpath tp;
  tp.path = find_surface_path(topology, picks, path_options);
  if (!tp.path.ok()) return tp;
  tp.poses = compute_path_poses(tp.path.points, pose_options);
  tp.trajectory = path_poses_trajectory(tp.poses);
  return tp;
}

}  // namespace urcam
