#include <gtest/gtest.h>

#include <random>

#include "test_support.hpp"
#include "urcam/core/kinematic_chain.hpp"
#include "urcam/core/pose.hpp"
#include "urcam/core/ur_kinematics.hpp"

namespace urcam {
namespace {

struct RandomChain {
  std::array<Isometry3, kNumJoints> X_PJ;
  std::array<Vector3, kNumJoints> axes;
  Isometry3 tip;
};

RandomChain make_random_chain(std::mt19937_64& rng) {
  std::normal_distribution<double> gauss(0.0, 0.3);
  RandomChain c;
  auto random_pose = [&] {
    Isometry3 X = Isometry3::Identity();
    X.linear() = rotation_from_vector(Vector3(gauss(rng), gauss(rng), gauss(rng)) * 5.0);
    X.translation() = Vector3(gauss(rng), gauss(rng), gauss(rng));
    return X;
  };
  for (int i = 0; i < kNumJoints; ++i) {
    c.X_PJ[i] = random_pose();
    c.axes[i] = Vector3(gauss(rng), gauss(rng), gauss(rng)) * 3.0;  // not unit, not z
  }
  c.tip = random_pose();
  return c;
}

// Reference FK written the plain way: parent * origin * rotation about the (unit) axis.
Isometry3 naive_forward(const RandomChain& c, const JointVector& q) {
  Isometry3 X = Isometry3::Identity();
  for (int i = 0; i < kNumJoints; ++i) {
    X = X * c.X_PJ[i] * Eigen::AngleAxisd(q[i], c.axes[i].normalized());
  }
  return X * c.tip;
}

TEST(KinematicChain, ArbitraryAxesMatchNaiveComposition) {
  std::mt19937_64 rng(7);
  double worst = 0.0;
  for (int k = 0; k < 200; ++k) {
    const RandomChain c = make_random_chain(rng);
    const KinematicChain chain(c.X_PJ, c.axes, c.tip);
    for (int n = 0; n < 20; ++n) {
      const JointVector q = test::random_joints(rng, 2.0 * std::numbers::pi);
      worst = std::max(worst, test::pose_error(chain.forward(q), naive_forward(c, q)));
    }
  }
  EXPECT_LT(worst, 1e-13);
}

TEST(KinematicChain, WorkspaceForwardEqualsPlainForward) {
  const KinematicChain chain = test::chain_from_dh(test::kUr5);
  std::mt19937_64 rng(8);
  ChainWorkspace ws;
  for (int k = 0; k < 100; ++k) {
    const JointVector q = test::random_joints(rng);
    const Isometry3 a = chain.forward(q);
    const Isometry3& b = chain.forward(q, ws);
    EXPECT_EQ(a.matrix(), b.matrix());
  }
}

TEST(KinematicChain, DhChainEqualsStandardDhFormula) {
  std::mt19937_64 rng(9);
  for (const auto& model : test::kFactsTable) {
    const KinematicChain chain = test::chain_from_dh(model.dh);
    double worst = 0.0;
    for (int k = 0; k < 2000; ++k) {
      const JointVector q = test::random_joints(rng, 2.0 * std::numbers::pi);
      worst = std::max(worst, test::pose_error(chain.forward(q), ur_dh_forward(model.dh, q)));
    }
    EXPECT_LT(worst, 1e-14) << model.name;
  }
}

TEST(KinematicChain, FlangeAtZeroMatchesPublishedFormula) {
  for (const auto& model : test::kFactsTable) {
    const auto& dh = model.dh;
    const Isometry3 X = ur_dh_forward(dh, JointVector::Zero());
    EXPECT_NEAR(X.translation().x(), dh.a2 + dh.a3, 1e-15) << model.name;
    EXPECT_NEAR(X.translation().y(), -(dh.d4 + dh.d6), 1e-15) << model.name;
    EXPECT_NEAR(X.translation().z(), dh.d1 - dh.d5, 1e-15) << model.name;
    const Vector3 r = rotation_vector(X.linear());
    EXPECT_NEAR(r.x(), std::numbers::pi / 2.0, 1e-15) << model.name;
    EXPECT_NEAR(r.y(), 0.0, 1e-15) << model.name;
    EXPECT_NEAR(r.z(), 0.0, 1e-15) << model.name;
  }
  // The facts sheet's numbers for the UR5.
  const Isometry3 X = ur_dh_forward(test::kUr5, JointVector::Zero());
  EXPECT_NEAR(X.translation().x(), -0.81725, 1e-15);
  EXPECT_NEAR(X.translation().y(), -0.19145, 1e-15);
  EXPECT_NEAR(X.translation().z(), -0.005491, 1e-15);
}

// Central finite differences of the tip pose: linear velocity from positions, angular velocity
// from the rotation vector of R(q + h e_i) R(q - h e_i)^T.
Matrix6 finite_difference_jacobian(const KinematicChain& chain, const JointVector& q, double h) {
  Matrix6 J;
  for (int i = 0; i < kNumJoints; ++i) {
    JointVector qp = q;
    JointVector qm = q;
    qp[i] += h;
    qm[i] -= h;
    const Isometry3 Xp = chain.forward(qp);
    const Isometry3 Xm = chain.forward(qm);
    J.block<3, 1>(0, i) = (Xp.translation() - Xm.translation()) / (2.0 * h);
    J.block<3, 1>(3, i) = rotation_vector(Xp.linear() * Xm.linear().transpose()) / (2.0 * h);
  }
  return J;
}

TEST(KinematicChain, JacobianMatchesCentralFiniteDifferences) {
  std::mt19937_64 rng(10);
  ChainWorkspace ws;
  Matrix6 J;
  double worst = 0.0;
  for (const auto& model : test::kFactsTable) {
    const KinematicChain chain = test::chain_from_dh(model.dh);
    for (int k = 0; k < 200; ++k) {
      const JointVector q = test::random_joints(rng);
      chain.jacobian(q, ws, J);
      worst =
          std::max(worst, (J - finite_difference_jacobian(chain, q, 1e-6)).cwiseAbs().maxCoeff());
    }
  }
  // Central differences with h = 1e-6 are good to ~1e-10 here (O(h^2) plus rounding eps/h).
  EXPECT_LT(worst, 1e-8);
  // Random chains with arbitrary axes too.
  for (int k = 0; k < 50; ++k) {
    const RandomChain c = make_random_chain(rng);
    const KinematicChain chain(c.X_PJ, c.axes, c.tip);
    const JointVector q = test::random_joints(rng);
    chain.jacobian(q, ws, J);
    EXPECT_LT((J - finite_difference_jacobian(chain, q, 1e-6)).cwiseAbs().maxCoeff(), 1e-8);
  }
}

// A point fixed in link frame k (local coordinates r) is at X_BL[k] * r; its position's central
// finite differences in q are the independent truth for point_jacobian.
TEST(KinematicChain, PointJacobianMatchesFiniteDifferencesInEveryFrame) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> gauss(0.0, 0.2);
  ChainWorkspace ws;
  ChainWorkspace ws_h;
  Eigen::Matrix<double, 3, kNumJoints> J;
  double worst = 0.0;
  for (int trial = 0; trial < 40; ++trial) {
    const RandomChain c = make_random_chain(rng);
    const KinematicChain chain(c.X_PJ, c.axes, c.tip);
    const JointVector q = test::random_joints(rng);
    const Vector3 r(gauss(rng), gauss(rng), gauss(rng));
    chain.forward(q, ws);
    for (int frame = -1; frame <= kNumJoints; ++frame) {
      auto position = [&](const ChainWorkspace& w) -> Vector3 {
        if (frame < 0) return r;
        if (frame == kNumJoints) return w.X_BT * r;
        return w.X_BL[frame] * r;
      };
      const Vector3 p_B = position(ws);
      chain.point_jacobian(ws, frame, p_B, J);
      const double h = 1e-6;
      for (int j = 0; j < kNumJoints; ++j) {
        JointVector qp = q;
        JointVector qm = q;
        qp[j] += h;
        qm[j] -= h;
        chain.forward(qp, ws_h);
        const Vector3 pp = position(ws_h);
        chain.forward(qm, ws_h);
        const Vector3 pm = position(ws_h);
        worst = std::max(worst, (J.col(j) - (pp - pm) / (2.0 * h)).cwiseAbs().maxCoeff());
      }
    }
    // The tip column block equals the tip Jacobian's linear rows at the tip origin.
    Matrix6 J_tip;
    chain.jacobian_from_workspace(ws, J_tip);
    chain.point_jacobian(ws, kNumJoints, ws.X_BT.translation(), J);
    EXPECT_LT((J - J_tip.topRows<3>()).cwiseAbs().maxCoeff(), 1e-14);
  }
  EXPECT_LT(worst, 1e-8);
  EXPECT_THROW(KinematicChain().point_jacobian(ws, 7, Vector3::Zero(), J), std::invalid_argument);
  EXPECT_THROW(KinematicChain().point_jacobian(ws, -2, Vector3::Zero(), J), std::invalid_argument);
}

TEST(KinematicChain, RejectsZeroAxisAndNonRotation) {
  std::array<Isometry3, kNumJoints> X_PJ;
  X_PJ.fill(Isometry3::Identity());
  std::array<Vector3, kNumJoints> axes;
  axes.fill(Vector3::UnitZ());
  axes[3] = Vector3::Zero();
  EXPECT_THROW(KinematicChain(X_PJ, axes, Isometry3::Identity()), std::invalid_argument);
  axes[3] = Vector3::UnitZ();
  X_PJ[2].linear()(0, 0) = 2.0;
  try {
    KinematicChain chain(X_PJ, axes, Isometry3::Identity());
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("expected a rotation matrix"), std::string::npos);
  }
}

}  // namespace
}  // namespace urcam
