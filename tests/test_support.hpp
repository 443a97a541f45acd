#pragma once
// Shared helpers for the tests: reference data and comparisons.

#include <cmath>
#include <numbers>
#include <random>
#include <string>

#include "urcam/core/kinematic_chain.hpp"
#include "urcam/core/pose.hpp"
#include "urcam/core/trajectory.hpp"
#include "urcam/core/types.hpp"
#include "urcam/core/ur_kinematics.hpp"

namespace urcam::test {

/// Nominal DH parameters from ../shared/docs/ur-facts.md (UR's published table), typed in here as
/// the independent truth the URDFs and the fit are checked against.
struct NamedDh {
  const char* name;
  UrDhParameters dh;
  double vmax_deg[6];
};

inline const NamedDh kFactsTable[] = {
    {"ur3", {0.1519, -0.24365, -0.21325, 0.11235, 0.08535, 0.0819}, {180, 180, 180, 360, 360, 360}},
    {"ur5", {0.089159, -0.425, -0.39225, 0.10915, 0.09465, 0.0823}, {180, 180, 180, 180, 180, 180}},
    {"ur10", {0.1273, -0.612, -0.5723, 0.163941, 0.1157, 0.0922}, {120, 120, 180, 180, 180, 180}},
    {"ur3e",
     {0.15185, -0.24355, -0.2132, 0.13105, 0.08535, 0.0921},
     {180, 180, 180, 360, 360, 360}},
    {"ur5e", {0.1625, -0.425, -0.3922, 0.1333, 0.0997, 0.0996}, {180, 180, 180, 180, 180, 180}},
    {"ur10e",
     {0.1807, -0.6127, -0.57155, 0.17415, 0.11985, 0.11655},
     {120, 120, 180, 180, 180, 180}},
    {"ur16e", {0.1807, -0.4784, -0.36, 0.17415, 0.11985, 0.11655}, {120, 120, 180, 180, 180, 180}},
    {"ur20", {0.2363, -0.862, -0.7287, 0.201, 0.1593, 0.1543}, {120, 120, 150, 210, 210, 210}},
    {"ur30", {0.2363, -0.637, -0.5037, 0.201, 0.1593, 0.1543}, {120, 120, 150, 210, 210, 210}},
};

inline const UrDhParameters kUr5 = kFactsTable[1].dh;

inline double wrap_angle(double x) { return std::remainder(x, 2.0 * std::numbers::pi); }

/// max(|dp| m, |dR| rad) between two poses.
inline double pose_error(const Isometry3& A, const Isometry3& B) {
  return std::max((A.translation() - B.translation()).norm(),
                  rotation_angle_between(A.linear(), B.linear()));
}

inline double position_error(const Isometry3& A, const Isometry3& B) {
  return (A.translation() - B.translation()).norm();
}

inline double rotation_error(const Isometry3& A, const Isometry3& B) {
  return rotation_angle_between(A.linear(), B.linear());
}

/// Largest joint difference modulo 2 pi.
inline double joint_distance_mod_2pi(const JointVector& a, const JointVector& b) {
  double m = 0.0;
  for (int j = 0; j < kNumJoints; ++j) m = std::max(m, std::abs(wrap_angle(a[j] - b[j])));
  return m;
}

inline JointVector random_joints(std::mt19937_64& rng, double range = std::numbers::pi) {
  std::uniform_real_distribution<double> uni(-range, range);
  JointVector q;
  for (int j = 0; j < kNumJoints; ++j) q[j] = uni(rng);
  return q;
}

}  // namespace urcam::test

namespace urcam::test {

/// A URDF-style chain (joint origins Tx(a_{i-1}) Rx(alpha_{i-1}) Tz(d_i), axes z) of a UR DH
/// table, built independently of the fit so the fit and the IK can be checked against it.
inline KinematicChain chain_from_dh(const UrDhParameters& dh) {
  const double h = std::numbers::pi / 2.0;
  auto origin = [](double a, double alpha, double d) {
    Isometry3 X = Isometry3::Identity();
    X.translate(Vector3(a, 0, 0));
    X.rotate(Eigen::AngleAxisd(alpha, Vector3::UnitX()));
    X.translate(Vector3(0, 0, d));
    return X;
  };
  std::array<Isometry3, kNumJoints> X_PJ = {origin(0, 0, dh.d1), origin(0, h, 0),
                                            origin(dh.a2, 0, 0), origin(dh.a3, 0, dh.d4),
                                            origin(0, h, dh.d5), origin(0, -h, dh.d6)};
  std::array<Vector3, kNumJoints> axes;
  axes.fill(Vector3::UnitZ());
  return KinematicChain(X_PJ, axes, Isometry3::Identity());
}

}  // namespace urcam::test

namespace urcam::test {

/// A smooth 5-waypoint joint path of all six joints (movej rows, no times): the retiming tests'
/// small path that needs no shared data.
inline Trajectory wave_path() {
  Trajectory t;
  for (int k = 0; k < 5; ++k) {
    JointVector q;
    for (int j = 0; j < kNumJoints; ++j) q[j] = 0.3 * std::sin(0.7 * k + j) + 0.1 * k;
    Waypoint w;
    w.move = MoveType::kMoveJ;
    w.q = q;
    t.waypoints.push_back(w);
  }
  return t;
}

}  // namespace urcam::test
