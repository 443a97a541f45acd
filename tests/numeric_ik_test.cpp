// Numeric IK (urcam/core/numeric_ik.hpp) and its use by RobotModel::inverse for chains that are
// not UR geometries: on the UR5 every numeric solution must be one of the analytic branches; on a
// UR5 with a tilted wrist axis (no closed form) every solution must reproduce the pose, stay in
// the limits, be deterministic, and stage 1 must find a continuous path.
#include "urcam/core/numeric_ik.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "test_support.hpp"
#include "urcam/core/branch_choice.hpp"
#include "urcam/core/robot_model.hpp"
#include "urcam/robots/robot_loader.hpp"

namespace urcam {
namespace {

constexpr double kPi = std::numbers::pi;

const RobotModel& ur5() {
  static const RobotModel robot = robots::load_robot("ur5");
  return robot;
}

/// The UR5 chain of the facts-sheet DH table with joint 4's frame tilted by 0.1 rad about its x
/// axis and shifted 30 mm along it: axes 2, 3, 4 are no longer parallel, so no UR closed form fits.
KinematicChain tilted_ur5_chain() {
  const UrDhParameters dh = test::kUr5;
  const double h = kPi / 2.0;
  auto origin = [](double a, double alpha, double d) {
    Isometry3 X = Isometry3::Identity();
    X.translate(Vector3(a, 0, 0));
    X.rotate(Eigen::AngleAxisd(alpha, Vector3::UnitX()));
    X.translate(Vector3(0, 0, d));
    return X;
  };
  Isometry3 X4 = origin(dh.a3, 0, dh.d4);
  X4.translate(Vector3(0.03, 0, 0));
  X4.rotate(Eigen::AngleAxisd(0.1, Vector3::UnitX()));
  const std::array<Isometry3, kNumJoints> X_PJ = {origin(0, 0, dh.d1), origin(0, h, 0),
                                                  origin(dh.a2, 0, 0), X4,
                                                  origin(0, h, dh.d5), origin(0, -h, dh.d6)};
  std::array<Vector3, kNumJoints> axes;
  axes.fill(Vector3::UnitZ());
  return KinematicChain(X_PJ, axes, Isometry3::Identity());
}

RobotModel tilted_model(const JointPositionLimits& limits = {}) {
  RobotDescription d;
  d.name = "ur5-tilted";
  d.source = "test";
  d.base_link = "base";
  d.tip_link = "tool0";
  d.joint_names = {"j1", "j2", "j3", "j4", "j5", "j6"};
  d.chain = tilted_ur5_chain();
  d.limits.position = limits;
  return RobotModel(std::move(d));
}

const RobotModel& tilted() {
  static const RobotModel robot = tilted_model();
  return robot;
}

JointVector random_in(std::mt19937_64& rng, const JointPositionLimits& lim) {
  JointVector q;
  for (int j = 0; j < kNumJoints; ++j) {
    q[j] = std::uniform_real_distribution<double>(lim.lower[j], lim.upper[j])(rng);
  }
  return q;
}

bool inside(const JointVector& q, const JointPositionLimits& lim) {
  return (q - lim.lower).minCoeff() >= 0.0 && (lim.upper - q).minCoeff() >= 0.0;
}

/// Distance (rad, modulo 2 pi) of q to the nearest analytic UR5 solution of its pose.
double distance_to_analytic(const JointVector& q, const IkSolutions& analytic) {
  double best = 1e9;
  for (int i = 0; i < analytic.count; ++i) {
    best = std::min(best, test::joint_distance_mod_2pi(q, analytic.q[static_cast<std::size_t>(i)]));
  }
  return best;
}

TEST(NumericIk, TiltedChainIsNotAUrGeometry) {
  // The premise of the tests below: the numeric path of RobotModel::inverse runs.
  EXPECT_GT(tilted().ur_geometry().residual, RobotModel::kMaxPolishedResidual);
  EXPECT_FALSE(tilted().has_analytic_ik());
  EXPECT_TRUE(ur5().has_analytic_ik());
}

TEST(NumericIk, Ur5SingleSolveFromRandomSeedsIsAnAnalyticBranch) {
  std::mt19937_64 rng(11);
  NumericIkWorkspace ws;
  const JointPositionLimits& lim = ur5().limits().position;
  for (int k = 0; k < 300; ++k) {
    const JointVector q_true = random_in(rng, lim);
    const JointVector seed = random_in(rng, lim);
    const Isometry3 X = ur5().forward(q_true);
    const NumericIkResult r = numeric_ik(ur5().chain(), lim, X, seed, ws);
    ASSERT_TRUE(r.ok()) << "pose " << k << ": " << to_string(r.status) << " " << r.message;
    EXPECT_LE(test::pose_error(ur5().forward(r.q), X), 1e-10) << "pose " << k;
    EXPECT_LE(r.statistics.position_error, 1e-12);
    EXPECT_LE(r.statistics.rotation_error, 1e-12);
    EXPECT_GT(r.statistics.iterations, 0);
    EXPECT_TRUE(inside(r.q, lim));
    const IkSolutions analytic = ur_ik(ur5().ur_geometry().dh, X);
    ASSERT_TRUE(analytic.ok());
    EXPECT_LT(distance_to_analytic(r.q, analytic), 1e-8) << "pose " << k;
  }
}

TEST(NumericIk, Ur5MultiSolutionFindsTheAnalyticBranches) {
  std::mt19937_64 rng(12);
  NumericIkWorkspace ws;
  long analytic_total = 0;
  long numeric_total = 0;
  for (int k = 0; k < 60; ++k) {
    const JointVector q_true = test::random_joints(rng);
    const Isometry3 X = ur5().forward(q_true);
    const IkSolutions analytic = ur5().inverse(X);
    // Random seeds only (inverse_numeric would also seed with the closed form).
    const NumericIkSolutions numeric =
        numeric_ik_all(ur5().chain(), ur5().limits().position, X, ws);
    ASSERT_TRUE(analytic.ok());
    ASSERT_TRUE(numeric.ok()) << numeric.message;
    EXPECT_EQ(numeric.status, NumericIkStatus::kConverged);
    EXPECT_LE(numeric.statistics.position_error, 1e-12);
    analytic_total += analytic.count;
    numeric_total += numeric.count;
    for (int i = 0; i < numeric.count; ++i) {
      const JointVector& q = numeric.q[static_cast<std::size_t>(i)];
      EXPECT_LE(test::pose_error(ur5().forward(q), X), 1e-10);
      EXPECT_LT(distance_to_analytic(q, analytic), 1e-8) << "pose " << k << " solution " << i;
      EXPECT_TRUE(inside(q, ur5().limits().position));
      for (int m = 0; m < i; ++m) {  // distinct
        EXPECT_GT(test::joint_distance_mod_2pi(q, numeric.q[static_cast<std::size_t>(m)]), 1e-6);
      }
    }
  }
  // 32 seeds find nearly every branch (fixed seeds: this is a fixed number, not a sample).
  EXPECT_GE(static_cast<double>(numeric_total), 0.9 * static_cast<double>(analytic_total))
      << numeric_total << " of " << analytic_total;
}

TEST(NumericIk, NonUrChainSolutionsReachThePose) {
  std::mt19937_64 rng(13);
  long found_true = 0;
  long solutions = 0;
  constexpr int kPoses = 60;
  for (int k = 0; k < kPoses; ++k) {
    const JointVector q_true = test::random_joints(rng);
    const Isometry3 X = tilted().forward(q_true);
    const IkSolutions sol = tilted().inverse(X);
    ASSERT_TRUE(sol.ok()) << "pose " << k << ": " << sol.reason;
    solutions += sol.count;
    bool has_true = false;
    for (int i = 0; i < sol.count; ++i) {
      const JointVector& q = sol.q[static_cast<std::size_t>(i)];
      EXPECT_LE(test::pose_error(tilted().forward(q), X), 1e-10) << "pose " << k;
      EXPECT_TRUE(inside(q, tilted().limits().position));
      has_true = has_true || test::joint_distance_mod_2pi(q, q_true) < 1e-8;
    }
    found_true += has_true ? 1 : 0;
  }
  // Several branches per pose, and the generating configuration is nearly always among them.
  EXPECT_GE(solutions, 4 * kPoses);
  EXPECT_GE(found_true, kPoses * 9 / 10);
  std::printf("tilted UR5: %ld solutions in %d poses, generator found in %ld\n", solutions, kPoses,
              found_true);
}

TEST(NumericIk, NonUrChainRandomSeedsOnly) {
  // Without the fitted-geometry seeds: the random search alone.
  std::mt19937_64 rng(16);
  NumericIkWorkspace ws;
  long found_true = 0;
  long solutions = 0;
  constexpr int kPoses = 60;
  for (int k = 0; k < kPoses; ++k) {
    const JointVector q_true = test::random_joints(rng);
    const Isometry3 X = tilted().forward(q_true);
    const NumericIkSolutions sol =
        numeric_ik_all(tilted().chain(), tilted().limits().position, X, ws);
    ASSERT_TRUE(sol.ok()) << "pose " << k << ": " << sol.message;
    solutions += sol.count;
    bool has_true = false;
    for (int i = 0; i < sol.count; ++i) {
      const JointVector& q = sol.q[static_cast<std::size_t>(i)];
      EXPECT_LE(test::pose_error(tilted().forward(q), X), 1e-10) << "pose " << k;
      EXPECT_TRUE(inside(q, tilted().limits().position));
      has_true = has_true || test::joint_distance_mod_2pi(q, q_true) < 1e-8;
    }
    found_true += has_true ? 1 : 0;
  }
  std::printf("tilted UR5, random seeds: %ld solutions in %d poses, generator found in %ld\n",
              solutions, kPoses, found_true);
  EXPECT_GE(solutions, 4 * kPoses);
  EXPECT_GE(found_true, kPoses * 8 / 10);
}

/// A random 6R chain (fixed seed): joint offsets of 0.05-0.4 m in random directions, random
/// axes. Nothing like a UR arm, so the fitted-geometry seeds are no help.
KinematicChain random_6r_chain(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> length(0.05, 0.4);
  auto unit = [&] {
    const Vector3 v(normal(rng), normal(rng), normal(rng));
    return Vector3(v.normalized());
  };
  std::array<Isometry3, kNumJoints> X_PJ;
  std::array<Vector3, kNumJoints> axes;
  for (int i = 0; i < kNumJoints; ++i) {
    Isometry3 X = Isometry3::Identity();
    X.translation() = i == 0 ? Vector3(0, 0, 0.1) : Vector3(length(rng) * unit());
    X.linear() = Eigen::AngleAxisd(normal(rng), unit()).toRotationMatrix();
    X_PJ[static_cast<std::size_t>(i)] = X;
    axes[static_cast<std::size_t>(i)] = unit();
  }
  Isometry3 X_L6T = Isometry3::Identity();
  X_L6T.translation() = Vector3(0, 0, 0.1);
  return KinematicChain(X_PJ, axes, X_L6T);
}

TEST(NumericIk, Random6rChain) {
  RobotDescription d;
  d.name = "random-6r";
  d.chain = random_6r_chain(99);
  const RobotModel robot(std::move(d));
  ASSERT_GT(robot.ur_geometry().residual, RobotModel::kMaxPolishedResidual);
  std::mt19937_64 rng(18);
  long found_true = 0;
  long solutions = 0;
  constexpr int kPoses = 40;
  for (int k = 0; k < kPoses; ++k) {
    const JointVector q_true = test::random_joints(rng);
    const Isometry3 X = robot.forward(q_true);
    const IkSolutions sol = robot.inverse(X);
    ASSERT_TRUE(sol.ok()) << "pose " << k << ": " << sol.reason;
    solutions += sol.count;
    bool has_true = false;
    for (int i = 0; i < sol.count; ++i) {
      const JointVector& q = sol.q[static_cast<std::size_t>(i)];
      EXPECT_LE(test::pose_error(robot.forward(q), X), 1e-10) << "pose " << k;
      has_true = has_true || test::joint_distance_mod_2pi(q, q_true) < 1e-8;
    }
    found_true += has_true ? 1 : 0;
  }
  std::printf("random 6R: %ld solutions in %d poses, generator found in %ld\n", solutions, kPoses,
              found_true);
  EXPECT_GE(solutions, 2 * kPoses);
  EXPECT_GE(found_true, kPoses * 8 / 10);
}

TEST(NumericIk, SolutionsRespectNarrowLimits) {
  JointPositionLimits lim;
  lim.lower = JointVector::Constant(-1.2);
  lim.upper = JointVector::Constant(1.2);
  const RobotModel narrow = tilted_model(lim);
  std::mt19937_64 rng(14);
  NumericIkWorkspace ws;
  int converged = 0;
  for (int k = 0; k < 60; ++k) {
    const JointVector q_true = random_in(rng, lim);
    const Isometry3 X = narrow.forward(q_true);
    const IkSolutions sol = narrow.inverse(X);
    ASSERT_TRUE(sol.ok()) << "pose " << k << ": " << sol.reason;
    for (int i = 0; i < sol.count; ++i) {
      EXPECT_TRUE(inside(sol.q[static_cast<std::size_t>(i)], lim)) << "pose " << k;
      EXPECT_LE(test::pose_error(narrow.forward(sol.q[static_cast<std::size_t>(i)]), X), 1e-10);
    }
    // A single solve from a seed outside the box is projected into it and stays inside.
    const NumericIkResult r =
        numeric_ik(narrow.chain(), lim, X, JointVector::Constant(3.0), ws, NumericIkOptions{});
    EXPECT_TRUE(inside(r.q, lim));
    converged += r.ok() ? 1 : 0;
  }
  EXPECT_EQ(converged, 60);
}

TEST(NumericIk, JointLimitStatusWhenOnlyOutsideTheLimits) {
  // Joint 1 must turn by 1 rad to reach the pose, the limits allow 0.3: every branch is outside.
  JointPositionLimits lim;
  lim.lower = JointVector::Constant(-0.3);
  lim.upper = JointVector::Constant(0.3);
  JointVector q_true = JointVector::Zero();
  q_true << 1.0, -1.0, 1.0, -0.5, 1.0, 0.2;
  const Isometry3 X = tilted().forward(q_true);
  NumericIkWorkspace ws;
  NumericIkOptions o;
  o.max_restarts = 30;
  const NumericIkResult r = numeric_ik(tilted().chain(), lim, X, JointVector::Zero(), ws, o);
  EXPECT_EQ(r.status, NumericIkStatus::kJointLimit) << to_string(r.status);
  EXPECT_STRNE(r.message, "");
  EXPECT_TRUE(inside(r.q, lim));
  EXPECT_EQ(r.statistics.restarts, 30);
  EXPECT_GT(r.statistics.position_error, 1e-3);
  const RobotModel narrow = tilted_model(lim);
  const IkSolutions sol = narrow.inverse(X);
  EXPECT_EQ(sol.status, IkStatus::kUnreachable);
  EXPECT_NE(std::string(sol.reason).find("joint limits"), std::string::npos) << sol.reason;
}

TEST(NumericIk, DeterministicBitForBit) {
  std::mt19937_64 rng(15);
  NumericIkWorkspace ws;
  for (int k = 0; k < 20; ++k) {
    const Isometry3 X = tilted().forward(test::random_joints(rng));
    const IkSolutions a = tilted().inverse(X);
    const IkSolutions b = tilted().inverse(X);
    ASSERT_EQ(a.count, b.count);
    for (int i = 0; i < a.count; ++i) {
      EXPECT_EQ(std::memcmp(a.q[static_cast<std::size_t>(i)].data(),
                            b.q[static_cast<std::size_t>(i)].data(), sizeof(double) * kNumJoints),
                0);
    }
    const JointVector seed = test::random_joints(rng);
    const NumericIkResult r1 =
        numeric_ik(tilted().chain(), tilted().limits().position, X, seed, ws);
    const NumericIkResult r2 =
        numeric_ik(tilted().chain(), tilted().limits().position, X, seed, ws);
    EXPECT_EQ(std::memcmp(r1.q.data(), r2.q.data(), sizeof(double) * kNumJoints), 0);
    EXPECT_EQ(r1.statistics.iterations, r2.statistics.iterations);
  }
}

TEST(NumericIk, UnreachableAndInvalidPoses) {
  // Far beyond the sum of the link lengths: rejected without iterating.
  Isometry3 far = Isometry3::Identity();
  far.translation() = Vector3(3.0, 0.0, 0.5);
  const IkSolutions a = tilted().inverse(far);
  EXPECT_EQ(a.status, IkStatus::kUnreachable);
  EXPECT_NE(std::string(a.reason).find("out of reach"), std::string::npos) << a.reason;
  NumericIkWorkspace ws;
  const NumericIkResult ra =
      numeric_ik(tilted().chain(), tilted().limits().position, far, JointVector::Zero(), ws);
  EXPECT_EQ(ra.status, NumericIkStatus::kOutOfReach);
  EXPECT_EQ(ra.statistics.iterations, 0);

  // Just past the arm's real reach (UR5 ~0.95 m from the shoulder) but inside the crude bound:
  // every seed fails, the reason says so.
  Isometry3 near = Isometry3::Identity();
  near.translation() = Vector3(0.965, 0.0, 0.09);
  {
    // Premise: farther than any sampled configuration reaches, closer than the link-length bound.
    std::mt19937_64 rng(17);
    const Vector3 o1 = tilted().chain().joint_origin(0).translation();
    double reach = 0.0;
    for (int k = 0; k < 20000; ++k) {
      reach =
          std::max(reach, (tilted().forward(test::random_joints(rng)).translation() - o1).norm());
    }
    ASSERT_LT(reach, (near.translation() - o1).norm() - 0.005);
  }
  const IkSolutions b = tilted().inverse(near);
  EXPECT_EQ(b.status, IkStatus::kUnreachable);
  EXPECT_NE(std::string(b.reason).find("no seed converged"), std::string::npos) << b.reason;
  const NumericIkResult rb =
      numeric_ik(tilted().chain(), tilted().limits().position, near, JointVector::Zero(), ws);
  EXPECT_EQ(rb.status, NumericIkStatus::kNotConverged) << to_string(rb.status);
  EXPECT_GT(rb.statistics.position_error, 0.05);

  Isometry3 nan = Isometry3::Identity();
  nan.translation().x() = std::nan("");
  EXPECT_EQ(tilted().inverse(nan).status, IkStatus::kInvalidPose);
  EXPECT_EQ(
      numeric_ik(tilted().chain(), tilted().limits().position, nan, JointVector::Zero(), ws).status,
      NumericIkStatus::kInvalidInput);
}

TEST(NumericIk, OptionsAreValidated) {
  NumericIkOptions o;
  EXPECT_NO_THROW(validate_numeric_ik_options(o));
  o.max_iterations = 0;
  EXPECT_THROW(validate_numeric_ik_options(o), std::invalid_argument);
  o = {};
  o.position_tolerance = -1.0;
  try {
    validate_numeric_ik_options(o);
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("expected position_tolerance"), std::string::npos);
  }
  o = {};
  o.rotation_scale = 0.0;
  EXPECT_THROW(validate_numeric_ik_options(o), std::invalid_argument);
}

TEST(NumericIk, StageOneOnNonUrChainGivesAContinuousPath) {
  // A smooth joint path, its FK as targets: stage 1 on numeric candidates must follow it.
  constexpr int kN = 40;
  std::vector<JointVector> q_ref;
  std::vector<Isometry3> targets;
  JointVector q0;
  q0 << 0.3, -1.2, 1.4, -1.6, -1.5, 0.4;
  for (int k = 0; k < kN; ++k) {
    const double t = static_cast<double>(k) / (kN - 1);
    JointVector q = q0;
    q[0] += 0.4 * t;
    q[1] += 0.2 * std::sin(kPi * t);
    q[2] -= 0.3 * t;
    q[5] += 0.5 * t;
    q_ref.push_back(q);
    targets.push_back(tilted().forward(q));
  }
  BranchChoiceOptions o;
  o.speed = 0.05;
  o.q_start = q0;
  const BranchChoiceResult r = choose_branches(tilted(), targets, o);
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_EQ(r.q.size(), targets.size());
  double max_step = 0.0;
  double max_ref_step = 0.0;
  for (int k = 0; k < kN; ++k) {
    EXPECT_LE(test::pose_error(tilted().forward(r.q[static_cast<std::size_t>(k)]),
                               targets[static_cast<std::size_t>(k)]),
              1e-10);
    EXPECT_LT((r.q[static_cast<std::size_t>(k)] - q_ref[static_cast<std::size_t>(k)])
                  .cwiseAbs()
                  .maxCoeff(),
              1e-8)
        << "waypoint " << k;
    if (k > 0) {
      max_step = std::max(max_step,
                          (r.q[static_cast<std::size_t>(k)] - r.q[static_cast<std::size_t>(k - 1)])
                              .cwiseAbs()
                              .maxCoeff());
      max_ref_step = std::max(max_ref_step, (q_ref[static_cast<std::size_t>(k)] -
                                             q_ref[static_cast<std::size_t>(k - 1)])
                                                .cwiseAbs()
                                                .maxCoeff());
    }
  }
  EXPECT_LE(max_step, max_ref_step + 1e-8);
}

}  // namespace
}  // namespace urcam
