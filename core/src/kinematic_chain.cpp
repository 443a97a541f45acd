#include "urcam/core/kinematic_chain.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace urcam {

namespace {

void require_rotation(const Matrix3& R, const char* what, int index) {
  const double error = (R.transpose() * R - Matrix3::Identity()).cwiseAbs().maxCoeff();
  if (!std::isfinite(error) || error > 1e-9 || R.determinant() < 0.0) {
    throw std::invalid_argument(
        std::string("KinematicChain: ") + what + " " + std::to_string(index) +
        ": expected a rotation matrix, got one off by " + std::to_string(error));
  }
}

// In-place right multiplication by Rz(q): only the first two columns change.
inline void rotate_about_z(Isometry3& X, double q) {
  const double c = std::cos(q);
  const double s = std::sin(q);
  const Vector3 x = X.linear().col(0);
  const Vector3 y = X.linear().col(1);
  X.linear().col(0) = c * x + s * y;
  X.linear().col(1) = c * y - s * x;
}

}  // namespace

KinematicChain::KinematicChain() {
  for (int i = 0; i < kNumJoints; ++i) {
    X_PJ_[i] = Isometry3::Identity();
    R_JL_[i] = Matrix3::Identity();
  }
  X_L6T_ = Isometry3::Identity();
}

KinematicChain::KinematicChain(const std::array<Isometry3, kNumJoints>& X_PJ,
                               const std::array<Vector3, kNumJoints>& axes,
                               const Isometry3& X_L6T) {
  // Every joint is re-expressed to turn about z: for axis a pick R_a with R_a e_z = a; the link
  // frame becomes L' = L R_a and the next fixed transform absorbs R_a^T.
  Matrix3 R_prev = Matrix3::Identity();
  for (int i = 0; i < kNumJoints; ++i) {
    require_rotation(X_PJ[i].linear(), "joint origin", i + 1);
    const double n = axes[i].norm();
    if (!(n > 1e-12) || !std::isfinite(n)) {
      throw std::invalid_argument("KinematicChain: joint " + std::to_string(i + 1) +
                                  ": expected a non-zero axis, got length " + std::to_string(n));
    }
    const Vector3 a = axes[i] / n;
    // Any rotation with third column a will do; build it as an orthonormal basis (a quaternion
    // from two nearly opposite vectors loses digits).
    Matrix3 R_a = Matrix3::Identity();
    if (a != Vector3::UnitZ()) {
      const Vector3 helper = std::abs(a.x()) < 0.9 ? Vector3::UnitX() : Vector3::UnitY();
      const Vector3 y = a.cross(helper).normalized();
      R_a.col(0) = y.cross(a);
      R_a.col(1) = y;
      R_a.col(2) = a;
    }
    Isometry3 X = Isometry3::Identity();
    X.linear() = R_prev.transpose() * X_PJ[i].linear() * R_a;
    X.translation() = R_prev.transpose() * X_PJ[i].translation();
    X_PJ_[i] = X;
    R_JL_[i] = R_a;
    R_prev = R_a;
  }
  require_rotation(X_L6T.linear(), "tip offset", 6);
  X_L6T_ = Isometry3::Identity();
  X_L6T_.linear() = R_prev.transpose() * X_L6T.linear();
  X_L6T_.translation() = R_prev.transpose() * X_L6T.translation();
}

Isometry3 KinematicChain::forward(const JointVector& q) const {
  Isometry3 X = X_PJ_[0];
  rotate_about_z(X, q[0]);
  for (int i = 1; i < kNumJoints; ++i) {
    X = X * X_PJ_[i];
    rotate_about_z(X, q[i]);
  }
  return X * X_L6T_;
}

const Isometry3& KinematicChain::forward(const JointVector& q, ChainWorkspace& ws) const {
  Isometry3 X = X_PJ_[0];
  rotate_about_z(X, q[0]);
  ws.X_BL[0] = X;
  for (int i = 1; i < kNumJoints; ++i) {
    X = X * X_PJ_[i];
    rotate_about_z(X, q[i]);
    ws.X_BL[i] = X;
  }
  ws.X_BT = X * X_L6T_;
  return ws.X_BT;
}

void KinematicChain::jacobian(const JointVector& q, ChainWorkspace& ws, Matrix6& J_BT) const {
  forward(q, ws);
  jacobian_from_workspace(ws, J_BT);
}

void KinematicChain::jacobian_from_workspace(const ChainWorkspace& ws, Matrix6& J_BT) const {
  const Vector3 p_BT = ws.X_BT.translation();
  for (int i = 0; i < kNumJoints; ++i) {
    const Vector3 z = ws.X_BL[i].linear().col(2);
    J_BT.block<3, 1>(0, i) = z.cross(p_BT - ws.X_BL[i].translation());
    J_BT.block<3, 1>(3, i) = z;
  }
}

void KinematicChain::point_jacobian(const ChainWorkspace& ws, int frame, const Vector3& p_B,
                                    Eigen::Matrix<double, 3, kNumJoints>& J_p) const {
  if (frame < -1 || frame > kNumJoints) {
    throw std::invalid_argument(
        "KinematicChain::point_jacobian: expected a frame in [-1, 6], got " +
        std::to_string(frame));
  }
  // The tip is rigid on the last link, so it moves with all six joints, like L6.
  const int last = std::min(frame, kNumJoints - 1);
  for (int j = 0; j < kNumJoints; ++j) {
    if (j <= last) {
      J_p.col(j) = ws.X_BL[j].linear().col(2).cross(p_B - ws.X_BL[j].translation());
    } else {
      J_p.col(j).setZero();
    }
  }
}

}  // namespace urcam
