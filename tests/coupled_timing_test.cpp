// Time inside the path NLP (solve_path_coupled / CoupledPathProblem): derivatives against central
// differences, a known time-optimal answer (one joint, trapezoidal profile), the limits at the
// solution checked independently from q and dt, the certifying retiming at 1 kHz, and a drawing
// path of 1 606 waypoints timed both ways.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <vector>

#include "urcam/robots/robot_loader.hpp"
#include "urcam/solvers/coupled_timing.hpp"
#include "urcam/solvers/derivative_check.hpp"

namespace {

using urcam::Isometry3;
using urcam::JointVector;
using urcam::Matrix3;
using urcam::Vector3;
using urcam::solvers::CoupledPathProblem;
using urcam::solvers::CoupledTimingOptions;
using urcam::solvers::CoupledTimingResult;
using urcam::solvers::PathProblem;
using urcam::solvers::PathProblemOptions;
using urcam::solvers::PathSolveOptions;

constexpr double kPi = 3.14159265358979323846;

const urcam::RobotModel& ur5() {
  static const urcam::RobotModel robot = urcam::robots::load_robot("ur5");
  return robot;
}

/// Flange poses of the joint path q_a + s (q_b - q_a), s uniform in [0, 1].
std::vector<Isometry3> joint_line(const JointVector& qa, const JointVector& qb, int n) {
  std::vector<Isometry3> X;
  for (int k = 0; k < n; ++k) X.push_back(ur5().forward(qa + (qb - qa) * (double(k) / (n - 1))));
  return X;
}

/// n TCP poses of a Lissajous figure on a vertical board 0.5 m in front of the UR5 (pen into the
/// board, -Y of Base), the path of the drawing benchmarks.
std::vector<Isometry3> drawing(int n) {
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

CoupledTimingOptions limits(double tcp_speed) {
  CoupledTimingOptions o;
  o.retime.max_velocity = ur5().limits().velocity;
  o.retime.max_acceleration = ur5().limits().acceleration;
  if (tcp_speed > 0.0) o.retime.max_tcp_speed = tcp_speed;
  o.retime.robot = &ur5();
  o.retime.knots = urcam::KnotSpacing::kChordLength;
  return o;
}

/// Independent check of the finite-difference limits of (q, dt): the segment speeds, their
/// central differences and the rest-to-rest ends. Returns the largest ratio to the limit.
void fd_ratios(const std::vector<JointVector>& q, const std::vector<double>& dt,
               const JointVector& v, const JointVector& a, double& vr, double& ar) {
  vr = 0.0;
  ar = 0.0;
  const std::size_t n = q.size();
  std::vector<JointVector> seg(n - 1);
  for (std::size_t k = 0; k + 1 < n; ++k) {
    seg[k] = (q[k + 1] - q[k]) / dt[k];
    vr = std::max(vr, (seg[k].array().abs() / v.array()).maxCoeff());
  }
  // From rest over the first and last step: |dq| <= a dt^2 / 2, i.e. speed 2 dq / dt^2.
  ar = std::max(ar, (2.0 * seg.front().array().abs() / dt.front() / a.array()).maxCoeff());
  ar = std::max(ar, (2.0 * seg.back().array().abs() / dt.back() / a.array()).maxCoeff());
  for (std::size_t k = 1; k + 1 < n; ++k) {
    const JointVector acc = (seg[k] - seg[k - 1]) / (0.5 * (dt[k - 1] + dt[k]));
    ar = std::max(ar, (acc.array().abs() / a.array()).maxCoeff());
  }
}

TEST(CoupledTiming, DerivativesMatchCentralDifferences) {
  // Away from the solution: random joints near a smooth path and random step times, so every
  // row (speed, acceleration, ends) and the Hessian's dt-dt and q-dt blocks are exercised.
  const JointVector qa = (JointVector() << 0.3, -1.9, 1.6, -1.2, -1.57, 0.4).finished();
  const JointVector qb = (JointVector() << 0.9, -1.5, 1.3, -1.4, -1.3, 0.1).finished();
  const int n = 7;
  const std::vector<Isometry3> targets = joint_line(qa, qb, n);
  std::vector<JointVector> q0;
  for (int k = 0; k < n; ++k) q0.push_back(qa + (qb - qa) * (double(k) / (n - 1)));
  for (const bool tolerances : {false, true}) {
    PathProblemOptions po;
    if (tolerances) {
      po.position_tolerance = 1e-3;
      po.tilt_tolerance = 0.05;
      po.free_z_range = 0.5;
    }
    PathProblem inner(ur5(), targets, q0, std::vector<double>(n - 1, 1e6), po, true);
    CoupledPathProblem p(inner, std::vector<double>(n - 1, 0.05), std::vector<double>(n - 1, 1e-3),
                         ur5().limits().velocity, ur5().limits().acceleration, 1.0);
    ASSERT_EQ(p.num_variables(), 6 * n + n - 1);
    ASSERT_EQ(p.num_constraints(), inner.num_constraints() + 12 * (n - 1) + 12 * n);
    std::mt19937_64 rng(20261212);
    std::uniform_real_distribution<double> dq(-0.05, 0.05), dts(0.02, 0.2), lam(-2.0, 2.0);
    Eigen::VectorXd x = p.starting_point();
    for (int i = 0; i < 6 * n; ++i) x[i] += dq(rng);
    for (int k = 0; k + 1 < n; ++k) x[6 * n + k] = dts(rng);
    urcam::solvers::DerivativeCheckOptions dco;
    dco.lambda.resize(p.num_constraints());
    for (int i = 0; i < p.num_constraints(); ++i) dco.lambda[i] = lam(rng);
    dco.objective_factor = 0.7;
    const auto check = urcam::solvers::check_derivatives(p, x, dco);
    ASSERT_TRUE(check.evaluated) << check.message;
    EXPECT_LT(check.gradient.error, 1e-6);
    EXPECT_LT(check.jacobian.error, 1e-6)
        << "row " << check.jacobian.row << " col " << check.jacobian.col << ": analytic "
        << check.jacobian.analytic << " fd " << check.jacobian.finite_difference;
    EXPECT_LT(check.hessian.error, 1e-5)
        << "row " << check.hessian.row << " col " << check.hessian.col << ": analytic "
        << check.hessian.analytic << " fd " << check.hessian.finite_difference;
  }
}

TEST(CoupledTiming, OneJointMoveIsTheTrapezoid) {
  // Joint 1 turns 2 rad, every other joint fixed; the TCP cap is out of the way. Time-optimal
  // rest to rest under |qdot| <= v, |qddot| <= a: accelerate, cruise, brake, T = d / v + v / a.
  const JointVector qa = (JointVector() << -1.0, -1.7, 1.5, -1.4, -1.57, 0.0).finished();
  JointVector qb = qa;
  qb[0] += 2.0;
  const int n = 201;
  const std::vector<Isometry3> targets = joint_line(qa, qb, n);
  PathSolveOptions so;
  so.stage1.speed = 10.0;  // stage-1 step times: not binding
  so.stage1.q_start = qa;
  CoupledTimingOptions o = limits(0.0);
  const CoupledTimingResult r = urcam::solvers::solve_path_coupled(ur5(), targets, so, o);
  ASSERT_TRUE(r.ok()) << r.message;
  const double v = ur5().limits().velocity[0];
  const double a = ur5().limits().acceleration[0];
  const double t_star = 2.0 / v + v / a;
  // The finite-difference optimum converges to the continuous one as the steps shrink (within
  // 1 % at 200 steps). The certified timing of the same joints (the retimer's spline, proven at
  // 1 kHz) stays within 2.5 %: its limits hold between grid points too, which costs time at the
  // switching points of the bang-bang profile.
  EXPECT_NEAR(r.nlp_duration, t_star, 0.01 * t_star);
  EXPECT_NEAR(r.timing.stats.duration, t_star, 0.025 * t_star);
  EXPECT_NEAR(r.two_stage_timing.stats.duration, t_star, 0.025 * t_star);
  EXPECT_GE(r.timing.stats.duration, t_star * (1.0 - 1e-9));  // nothing beats the optimum
  double vr = 0.0, ar = 0.0;
  fd_ratios(r.q, r.step_times, ur5().limits().velocity, ur5().limits().acceleration, vr, ar);
  EXPECT_LE(vr, 1.0 + 1e-6);
  EXPECT_LE(ar, 1.0 + 1e-6);
  EXPECT_GT(vr, 0.999);  // the cruise reaches the speed limit
  EXPECT_GT(ar, 0.99);   // and the ramps the acceleration limit
  EXPECT_NEAR(vr, r.statistics.max_velocity_ratio, 1e-12);
  EXPECT_NEAR(ar, r.statistics.max_acceleration_ratio, 1e-12);
}

TEST(CoupledTiming, ToleranceBuysTimeAndEveryLimitHolds) {
  // A line with a 90 degree corner at 0.2 m/s: with a 2 mm position tolerance the coupled NLP
  // may cut the corner, which the two-stage solve (smoothest joints, then timing) does not aim
  // at. Both outputs hold every limit at 1 kHz.
  std::vector<Isometry3> targets;
  Matrix3 R;
  R.col(0) = Vector3(1.0, 0.0, 0.0);
  R.col(1) = Vector3(0.0, -1.0, 0.0);
  R.col(2) = Vector3(0.0, 0.0, -1.0);
  const int half = 40;
  for (int k = 0; k <= 2 * half; ++k) {
    Vector3 p = k <= half ? Vector3(-0.1 + 0.1 * k / half, -0.45, 0.2)
                          : Vector3(0.0, -0.45 + 0.1 * (k - half) / half, 0.2);
    Isometry3 X = Isometry3::Identity();
    X.linear() = R;
    X.translation() = p;
    targets.push_back(X);
  }
  PathSolveOptions so;
  so.stage1.speed = 0.2;
  so.stage1.free_z_range = kPi;
  so.problem.position_tolerance = 2e-3;
  const CoupledTimingOptions o = limits(0.2);
  const CoupledTimingResult r = urcam::solvers::solve_path_coupled(ur5(), targets, so, o);
  ASSERT_TRUE(r.ok()) << r.message;
  double vr = 0.0, ar = 0.0;
  fd_ratios(r.q, r.step_times, o.retime.max_velocity, o.retime.max_acceleration, vr, ar);
  EXPECT_LE(vr, 1.0 + 1e-6);
  EXPECT_LE(ar, 1.0 + 1e-6);
  for (std::size_t k = 0; k + 1 < targets.size(); ++k) {
    const double chord = (targets[k + 1].translation() - targets[k].translation()).norm();
    EXPECT_GE(r.step_times[k], chord / 0.2 * (1.0 - 1e-9)) << "step " << k;
  }
  for (const auto* t : {&r.timing, &r.two_stage_timing}) {
    ASSERT_TRUE(t->ok()) << t->message;
    EXPECT_LE(t->stats.max_velocity_ratio_1khz, 1.0 + 1e-6);
    EXPECT_LE(t->stats.max_acceleration_ratio_1khz, 1.0 + 1e-3);
    EXPECT_LE(t->stats.max_tcp_speed_ratio_1khz, 1.0 + 1e-6);
  }
  for (std::size_t k = 0; k < r.q.size(); ++k) {
    const Vector3 p = (ur5().forward(r.q[k]) * so.stage1.X_FT).translation();
    EXPECT_LE((p - targets[k].translation()).norm(), 2e-3 + 1e-7) << "waypoint " << k;
  }
  // The lower bound: path length / speed.
  double length = 0.0;
  for (std::size_t k = 0; k + 1 < targets.size(); ++k) {
    length += (targets[k + 1].translation() - targets[k].translation()).norm();
  }
  EXPECT_GE(r.nlp_duration, length / 0.2 * (1.0 - 1e-9) - 2.0 * 2e-3 / 0.2);
  std::printf("corner, 2 mm tolerance: two-stage %.4f s, coupled NLP %.4f s, coupled retimed %.4f s "
              "(lower bound %.4f s); compute: warm start %.3f s, NLP %.3f s (%d iterations)\n",
              r.two_stage_timing.stats.duration, r.nlp_duration, r.timing.stats.duration,
              length / 0.2, r.statistics.warm_start_seconds, r.statistics.nlp_seconds,
              r.statistics.iterations);
}

TEST(CoupledTiming, DrawingOf1606WaypointsBothWaysHoldEveryLimit) {
  const std::vector<Isometry3> targets = drawing(1606);
  PathSolveOptions so;
  so.stage1.speed = 0.05;
  so.stage1.free_z_range = kPi;
  const CoupledTimingOptions o = limits(0.05);
  const CoupledTimingResult r = urcam::solvers::solve_path_coupled(ur5(), targets, so, o);
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_EQ(r.q.size(), targets.size());
  double vr = 0.0, ar = 0.0;
  fd_ratios(r.q, r.step_times, o.retime.max_velocity, o.retime.max_acceleration, vr, ar);
  EXPECT_LE(vr, 1.0 + 1e-6);
  EXPECT_LE(ar, 1.0 + 1e-6);
  for (const auto* t : {&r.timing, &r.two_stage_timing}) {
    ASSERT_TRUE(t->ok()) << t->message;
    EXPECT_LE(t->stats.max_velocity_ratio_1khz, 1.0 + 1e-6);
    EXPECT_LE(t->stats.max_acceleration_ratio_1khz, 1.0 + 1e-3);
    EXPECT_LE(t->stats.max_tcp_speed_ratio_1khz, 1.0 + 1e-6);
  }
  double length = 0.0;
  for (std::size_t k = 0; k + 1 < targets.size(); ++k) {
    length += (targets[k + 1].translation() - targets[k].translation()).norm();
  }
  // Tolerances are zero: both time the same path at the process speed but for the rest ends.
  EXPECT_GE(r.nlp_duration, length / 0.05 * (1.0 - 1e-9));
  EXPECT_LE(r.nlp_duration, length / 0.05 * 1.02);
  EXPECT_LE(r.timing.stats.duration, length / 0.05 * 1.02);
  std::printf("drawing 1606: two-stage %.4f s, coupled NLP %.4f s, coupled retimed %.4f s (lower "
              "bound %.4f s); compute: warm start %.3f s, NLP %.3f s (%d iterations)\n",
              r.two_stage_timing.stats.duration, r.nlp_duration, r.timing.stats.duration,
              length / 0.05, r.statistics.warm_start_seconds, r.statistics.nlp_seconds,
              r.statistics.iterations);
}

TEST(CoupledTiming, MisuseThrows) {
  const JointVector qa = (JointVector() << 0.3, -1.9, 1.6, -1.2, -1.57, 0.4).finished();
  const std::vector<Isometry3> one = {ur5().forward(qa)};
  EXPECT_THROW((void)urcam::solvers::solve_path_coupled(ur5(), one, {}, limits(0.05)),
               std::invalid_argument);
  const std::vector<Isometry3> two = joint_line(qa, qa + JointVector::Constant(0.1), 2);
  CoupledTimingOptions bad = limits(0.05);
  bad.time_weight = 0.0;
  EXPECT_THROW((void)urcam::solvers::solve_path_coupled(ur5(), two, {}, bad),
               std::invalid_argument);
  bad = limits(0.05);
  bad.retime.max_acceleration[2] = -1.0;
  try {
    (void)urcam::solvers::solve_path_coupled(ur5(), two, {}, bad);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("joint 3"), std::string::npos) << e.what();
  }
}

TEST(CoupledTiming, JointTrajectoryPairsJointsWithTargets) {
  const JointVector qa = (JointVector() << 0.3, -1.9, 1.6, -1.2, -1.57, 0.4).finished();
  const std::vector<Isometry3> X = joint_line(qa, qa + JointVector::Constant(0.1), 3);
  const std::vector<JointVector> q = {qa, qa, qa};
  const urcam::Trajectory t = urcam::solvers::joint_trajectory(q, X);
  ASSERT_EQ(t.waypoints.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(*t.waypoints[k].q, qa);
    EXPECT_LT((t.waypoints[k].X_BT().translation() - X[k].translation()).norm(), 1e-15);
    EXPECT_FALSE(t.waypoints[k].t.has_value());
  }
  try {
    (void)urcam::solvers::joint_trajectory({qa}, X);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("expected as many joint vectors as targets (3), got 1"),
              std::string::npos)
        << e.what();
  }
}

TEST(CoupledTiming, UnreachablePathReportsTheWaypoint) {
  std::vector<Isometry3> targets = drawing(20);
  targets[7].translation() = Vector3(2.0, 0.0, 0.3);  // 2 m away: out of the UR5's reach
  PathSolveOptions so;
  so.stage1.speed = 0.05;
  const CoupledTimingResult r =
      urcam::solvers::solve_path_coupled(ur5(), targets, so, limits(0.05));
  EXPECT_FALSE(r.ok());
  ASSERT_TRUE(r.failed_index.has_value()) << r.message;
  EXPECT_EQ(*r.failed_index, 7U) << r.message;
  EXPECT_TRUE(r.q.empty());
}

}  // namespace
