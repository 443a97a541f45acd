#pragma once
/// @file
/// The two standard paths the joint-path benchmarks solve (issue 5):
/// - `drawing_path`: a Lissajous figure on a vertical board 0.5 m in front of a UR5, pen (tool Z)
///   into the board (-Y of Base), tool X along Base X;
/// - `helix_path`: one turn of a helix round a vertical cylinder standing in front of the UR5,
///   tool Z pointing at the cylinder axis and 30 deg down, tool X up.
/// Both are TCP poses X_BT in Base for the flange as TCP (X_FT = identity) or any TCP the caller
/// chooses; `kHelixTcp` is the one the helix is meant for (a 0.1 m pen).

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "urcam/core/robot_model.hpp"
#include "urcam/robots/robot_loader.hpp"

namespace urcam::bench {

inline constexpr double kPi = 3.14159265358979323846;

/// The built-in UR5, loaded once.
inline const RobotModel& ur5() {
  static const RobotModel robot = robots::load_robot("ur5");
  return robot;
}

/// `n` TCP poses X_BT of the figure (x = 0.15 sin 3t, z = 0.35 + 0.15 sin 4t, y = -0.5 m).
inline std::vector<Isometry3> drawing_path(int n) {
  std::vector<Isometry3> X;
  X.reserve(static_cast<std::size_t>(n));  // exactly n: the peak-memory counters include it
  Matrix3 R;
  R.col(0) = Vector3(1.0, 0.0, 0.0);
  R.col(1) = Vector3(0.0, 0.0, 1.0);
  R.col(2) = Vector3(0.0, -1.0, 0.0);
  for (int k = 0; k < n; ++k) {
    const double t = 2.0 * kPi * k / n;
    Isometry3 T = Isometry3::Identity();
    T.linear() = R;
    T.translation() = Vector3(0.15 * std::sin(3.0 * t), -0.5, 0.35 + 0.15 * std::sin(4.0 * t));
    X.push_back(T);
  }
  return X;
}

/// TCP of the helix: a pen 0.1 m in front of the flange.
inline Isometry3 helix_tcp() {
  Isometry3 X_FT = Isometry3::Identity();
  X_FT.translation() = Vector3(0.0, 0.0, 0.1);
  return X_FT;
}

/// `n` TCP poses X_BT of one turn of a helix on a cylinder of radius 0.1 m whose vertical axis
/// stands at (0, -0.45) m in front of the UR5, rising from z = 0.1 to 0.3 m. The turn starts on
/// the side facing the robot, angle phi = -90 deg (the point (0, -0.35)), and runs through
/// 0, 90 (far side), 180 deg back to 270 deg. Tool Z points at the axis and 30 deg down (a
/// nozzle held at an angle: a horizontal tool Z would pass through the wrist singularity where
/// it is parallel to axis 4), tool X in the vertical plane through the axis, pointing up.
inline std::vector<Isometry3> helix_path(int n) {
  std::vector<Isometry3> X;
  X.reserve(static_cast<std::size_t>(n));
  const Vector3 centre(0.0, -0.45, 0.0);
  const double radius = 0.1;
  const double down = kPi / 6.0;
  for (int k = 0; k < n; ++k) {
    const double s = static_cast<double>(k) / (n - 1);
    const double phi = -0.5 * kPi + 2.0 * kPi * s;
    const Vector3 radial(std::cos(phi), std::sin(phi), 0.0);
    Matrix3 R;
    R.col(2) = -std::cos(down) * radial - std::sin(down) * Vector3::UnitZ();
    R.col(0) = (Vector3::UnitZ() - R.col(2).z() * R.col(2)).normalized();
    R.col(1) = R.col(2).cross(R.col(0));
    Isometry3 T = Isometry3::Identity();
    T.linear() = R;
    T.translation() = centre + radius * radial + Vector3(0.0, 0.0, 0.1 + 0.2 * s);
    X.push_back(T);
  }
  return X;
}

/// A field of /proc/self/status in MiB ("VmHWM:" peak, "VmRSS:" current resident set); 0 if
/// unavailable (not Linux).
inline double proc_status_mib(const char* field) {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (f == nullptr) return 0.0;
  char line[256];
  double kib = 0.0;
  const std::size_t len = std::strlen(field);
  while (std::fgets(line, sizeof line, f) != nullptr) {
    if (std::strncmp(line, field, len) == 0) kib = std::atof(line + len);
  }
  std::fclose(f);
  return kib / 1024.0;
}

/// Peak resident set size (high-water mark, MiB) of this process since the last
/// `reset_peak_rss()`.
inline double peak_rss_mib() { return proc_status_mib("VmHWM:"); }

/// Current resident set size (MiB).
inline double current_rss_mib() { return proc_status_mib("VmRSS:"); }

/// Resets the high-water mark to the current RSS (writes 5 to /proc/self/clear_refs, Linux
/// >= 4.0), so `peak_rss_mib()` measures one case. Returns false if not possible.
inline bool reset_peak_rss() {
  std::FILE* f = std::fopen("/proc/self/clear_refs", "w");
  if (f == nullptr) return false;
  const bool ok = std::fputs("5", f) >= 0;
  return std::fclose(f) == 0 && ok;
}

}  // namespace urcam::bench
