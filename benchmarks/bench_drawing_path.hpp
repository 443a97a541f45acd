#pragma once
/// @file
/// The drawing the joint-path benchmarks solve: a Lissajous figure on a vertical board 0.5 m in
/// front of a UR5, pen (tool Z) into the board (-Y of Base), tool X along Base X.

#include <cmath>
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

}  // namespace urcam::bench
