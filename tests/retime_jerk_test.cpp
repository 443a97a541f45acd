// urcam::solvers::retime_with_jerk: finite-difference check of the NLP's derivatives, the anchor
// path under a jerk limit (jerk, speed and acceleration at 1 kHz on the output; slower than the
// time-optimal warm start, which breaks the jerk limit), bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "test_support.hpp"
#include "urcam/core/retime.hpp"
#include "urcam/core/robot_model.hpp"
#include "urcam/solvers/derivative_check.hpp"
#include "urcam/solvers/retime_jerk.hpp"

namespace urcam {
namespace {

namespace fs = std::filesystem;

const fs::path kRetimeDir = fs::path(URCAM_SHARED_DATA_DIR) / "retime";

/// The anchor's 10 waypoints (empty when the shared data is absent).
Trajectory anchor_path() {
  Trajectory t;
  std::ifstream in(kRetimeDir / "toppra_path_waypoints.csv");
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::string cell;
    std::getline(ss, cell, ',');
    JointVector q;
    for (int j = 0; j < kNumJoints; ++j) {
      std::getline(ss, cell, ',');
      q[j] = std::stod(cell);
    }
    Waypoint w;
    w.move = MoveType::kMoveJ;
    w.q = q;
    t.waypoints.push_back(w);
  }
  return t;
}

using test::wave_path;

RetimeOptions limits(std::size_t n, double jmax) {
  RetimeOptions o;
  o.max_velocity = JointVector::Constant(3.15);
  o.max_acceleration = JointVector::Constant(15.0);
  o.max_jerk = JointVector::Constant(jmax);
  o.grid_intervals = n;
  return o;
}

TEST(RetimeJerk, DerivativesMatchFiniteDifferences) {
  // Rest to rest (b fixed at 0 at both ends) and with boundary speeds (the rows at s = 0 and
  // s = 1 then exist and the end spans start from b > 0).
  for (const double end_speed : {0.0, 0.05}) {
    SCOPED_TRACE(end_speed);
    const Trajectory path = wave_path();
    RetimeOptions o = limits(40, 50.0);
    o.start_path_speed = end_speed;
    o.end_path_speed = end_speed;
    const RetimeResult warm = retime(path, o);
    ASSERT_TRUE(warm.ok()) << warm.message;
    solvers::JerkSplineProblem problem(retime_path_spline(path, o.knots), o, warm.grid_b, 12, 4,
                                       0.02);
    ASSERT_EQ(problem.num_variables(), 12);
    // Velocity, acceleration and jerk rows of all six joints at every check point.
    EXPECT_EQ(problem.acceleration_rows(), 6 * problem.velocity_rows());
    EXPECT_EQ(problem.jerk_rows(), problem.acceleration_rows());
    // Lazy b <= b* rows at the 39 inner grid points of N = 40; all candidates active at first.
    EXPECT_EQ(problem.grid_rows(), 39);
    EXPECT_EQ(problem.candidate_rows(), problem.velocity_rows() + problem.acceleration_rows() +
                                            problem.jerk_rows() + problem.grid_rows());
    EXPECT_EQ(problem.num_constraints(), problem.candidate_rows());
    // A point strictly inside the bounds, with random multipliers for the Hessian.
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> uni(0.3, 0.9);
    Eigen::VectorXd x = problem.initial_point();
    for (int i = 1; i + 1 < x.size(); ++i) x[i] *= uni(rng) / 0.6;
    solvers::DerivativeCheckOptions dc;
    std::uniform_real_distribution<double> lam(-1.0, 1.0);
    dc.lambda.resize(problem.num_constraints());
    for (int i = 0; i < dc.lambda.size(); ++i) dc.lambda[i] = lam(rng);
    dc.objective_factor = 0.7;
    // The control point next to a rest end is small (b ~ s there), so the rows and the duration
    // vary on a scale of ~1e-3 in it: a smaller step than the default 1e-6 keeps the central
    // differences' truncation error below the tolerance.
    dc.step = 1e-7;
    const solvers::DerivativeCheckResult r = solvers::check_derivatives(problem, x, dc);
    ASSERT_TRUE(r.evaluated) << r.message;
    std::printf("FD errors (end speed %g): gradient %.3g, Jacobian %.3g, Hessian %.3g\n", end_speed,
                r.gradient.error, r.jacobian.error, r.hessian.error);
    EXPECT_LT(r.gradient.error, 1e-6);
    EXPECT_LT(r.jacobian.error, 1e-6);
    EXPECT_LT(r.hessian.error, 1e-5);
  }
}

TEST(RetimeJerk, AnchorHoldsJerkAt1kHz) {
  const Trajectory path = anchor_path();
  if (path.waypoints.empty()) {
    GTEST_SKIP() << "shared retime data not found in " << kRetimeDir.string();
  }
  constexpr double kJmax = 100.0;
  const RetimeOptions o = limits(2400, kJmax);
  // Without the jerk stage the time-optimal law breaks a 100 rad/s^3 limit many times over.
  const RetimeResult plain = retime(path, o);
  ASSERT_TRUE(plain.ok()) << plain.message;
  EXPECT_GT(plain.stats.max_jerk_ratio_1khz, 2.0);
  const solvers::JerkRetimeResult r = solvers::retime_with_jerk(path, o);
  ASSERT_TRUE(r.ok()) << r.timing.message;
  const RetimeStats& s = r.timing.stats;
  std::printf(
      "jerk %g: duration %.6f s (no jerk limit %.6f s), M %d, %d of %d rows, %d rounds, %d Ipopt "
      "iterations, %.1f ms; 1 kHz v %.6f a %.6f j %.6f (unlimited: j %.3f), scaled %d (%.6f)\n",
      kJmax, s.duration, r.warm_start_duration, r.control_points, r.constraint_rows,
      r.candidate_rows, r.rounds, r.iterations, 1e3 * r.solve_seconds, s.max_velocity_ratio_1khz,
      s.max_acceleration_ratio_1khz, s.max_jerk_ratio_1khz, plain.stats.max_jerk_ratio_1khz,
      r.scaled_passes, r.profile_scale);
  EXPECT_GE(s.duration, r.warm_start_duration);
  // The smooth profile (M = 20, spans at the path's knots, the longest halved) is 19 % above
  // the time-optimal law without jerk limits; the grid formulation before it needed 6.453 s (a
  // uniform 2.29x slow-down of its answer), 20 uniform spans give 4.457 s.
  EXPECT_EQ(r.control_points, 20);
  EXPECT_LT(s.duration, 1.19 * r.warm_start_duration);
  EXPECT_NEAR(s.duration, 4.4125, 0.002);
  // One Ipopt solve on the screened rows (a third of the candidates).
  EXPECT_EQ(r.rounds, 1);
  EXPECT_LT(r.constraint_rows, r.candidate_rows / 2);
  EXPECT_LE(r.scaled_passes, 1);
  EXPECT_GT(r.profile_scale, 0.99);
  EXPECT_LE(s.max_velocity_ratio_1khz, 1.0 + 1e-6);
  EXPECT_LE(s.max_acceleration_ratio_1khz, 1.0 + 1e-3);
  EXPECT_LE(s.max_jerk_ratio_1khz, 1.0 + 1e-3);
  // Not needlessly slow: the jerk limit is nearly reached.
  EXPECT_GT(s.max_jerk_ratio_1khz, 0.9);
  EXPECT_LE(s.max_velocity_ratio, 1.0 + 1e-9);
  EXPECT_LE(s.max_acceleration_ratio, 1.0 + 1e-9);
}

TEST(RetimeJerk, HoldsTheTcpSpeedCap) {
  // The TCP speed cap reaches the jerk stage through b <= b* at the check points; between them
  // the output is checked at 1 kHz and scaled like the joint speeds (sqrt of the scale).
  const Trajectory path = anchor_path();
  if (path.waypoints.empty()) {
    GTEST_SKIP() << "shared retime data not found in " << kRetimeDir.string();
  }
  RobotDescription d;
  d.name = "ur5-dh";
  d.chain = test::chain_from_dh(test::kUr5);
  const RobotModel model(d);
  RetimeOptions o = limits(2400, 100.0);
  o.robot = &model;
  o.max_tcp_speed = 0.5;
  const solvers::JerkRetimeResult r = solvers::retime_with_jerk(path, o);
  ASSERT_TRUE(r.ok()) << r.timing.message;
  const RetimeStats& s = r.timing.stats;
  std::printf(
      "TCP 0.5 m/s + jerk 100: duration %.6f s (v/a only %.6f s), TCP %.9f, j %.6f, %d solves, "
      "%d rows, scale %.6f\n",
      s.duration, r.warm_start_duration, s.max_tcp_speed_ratio_1khz, s.max_jerk_ratio_1khz,
      r.rounds, r.constraint_rows, r.profile_scale);
  EXPECT_LE(s.max_tcp_speed_ratio_1khz, 1.0);
  // The grid points' velocity rows (b <= b*) hold the cap between the check points: no uniform
  // slow-down of the answer is needed (12.56 s with check-point rows only).
  EXPECT_GT(r.profile_scale, 0.999);
  EXPECT_LT(s.duration, 12.3);
  // The cap binds (the jerk-limited law is as fast as it allows somewhere).
  EXPECT_GT(s.max_tcp_speed_ratio_1khz, 0.95);
  EXPECT_LE(s.max_jerk_ratio_1khz, 1.0);
  EXPECT_LE(s.max_acceleration_ratio, 1.0);
  EXPECT_GE(s.duration, r.warm_start_duration);
}

TEST(RetimeJerk, NeverChangesTheBoundarySpeedsAskedFor) {
  // The jerk limit forces the solved profile to be scaled down; the path speeds at s = 0 and
  // s = 1 are the caller's and are not scaled with it. Here (clamped ends, so the joints start
  // at rest while the path already moves) the limits cannot be held next to the ends without
  // changing them: the answer is kInfeasible and says so, never an ok with other end speeds.
  RetimeOptions o = limits(200, 5.0);
  const solvers::JerkRetimeResult rest = solvers::retime_with_jerk(wave_path(), o);
  ASSERT_TRUE(rest.ok()) << rest.timing.message;
  std::printf("rest: %.6f s, %d rounds, %d iterations, scaled %d\n", rest.timing.stats.duration,
              rest.rounds, rest.iterations, rest.scaled_passes);
  EXPECT_EQ(rest.timing.grid_b.front(), 0.0);
  EXPECT_EQ(rest.timing.grid_b.back(), 0.0);
  o.start_path_speed = 0.04;
  o.end_path_speed = 0.03;
  const solvers::JerkRetimeResult r = solvers::retime_with_jerk(wave_path(), o);
  std::printf("moving ends: %s %.6f s, %d rounds, %d iterations, scaled %d (%g): %s\n",
              to_string(r.timing.status), r.timing.stats.duration, r.rounds, r.iterations,
              r.scaled_passes, r.profile_scale, r.timing.message.c_str());
  if (r.ok()) {
    EXPECT_DOUBLE_EQ(r.timing.grid_b.front(), 0.04 * 0.04);
    EXPECT_DOUBLE_EQ(r.timing.grid_b.back(), 0.03 * 0.03);
    EXPECT_LE(r.timing.stats.max_jerk_ratio_1khz, 1.0 + 1e-3);
  } else {
    EXPECT_EQ(r.timing.status, RetimeStatus::kInfeasible);
    EXPECT_NE(r.timing.message.find("boundary speeds are kept"), std::string::npos)
        << r.timing.message;
  }
}

TEST(RetimeJerk, DefaultBreaksFollowThePathKnots) {
  // A short path: its 4 knots' spans halved (longest first) up to 17 spans; every path knot is
  // a span boundary.
  const JointSpline wave = retime_path_spline(wave_path(), KnotSpacing::kUniform);
  const std::vector<double> b = solvers::default_breaks(wave);
  ASSERT_EQ(b.size(), 18u);
  EXPECT_EQ(b.front(), 0.0);
  EXPECT_EQ(b.back(), 1.0);
  for (const double k : wave.knots()) {
    EXPECT_NE(std::find(b.begin(), b.end(), k), b.end()) << k;
  }
  for (std::size_t l = 1; l < b.size(); ++l) EXPECT_GT(b[l], b[l - 1]);
  // A long path with uneven steps: no span under a tenth of the mean piece, at most 1 997.
  std::vector<double> s;
  std::vector<JointVector> q;
  for (int k = 0; k < 5000; ++k) {
    s.push_back(k + (k % 7 == 3 ? 0.95 : 0.0));  // every 7th step nearly merged with the next
    q.push_back(JointVector::Constant(0.001 * k));
  }
  for (double& v : s) v /= s.back();
  const std::vector<double> many = solvers::default_breaks(JointSpline(s, q));
  EXPECT_LE(many.size() - 1, 1997u);
  EXPECT_GE(many.size() - 1, 1000u);
  for (std::size_t l = 1; l < many.size(); ++l) {
    EXPECT_GE(many[l] - many[l - 1], 0.1 / 4999.0 - 1e-15) << l;
  }
}

TEST(RetimeJerk, NeedsJerkLimits) {
  RetimeOptions o = limits(100, 10.0);
  o.max_jerk.reset();
  const solvers::JerkRetimeResult r = solvers::retime_with_jerk(wave_path(), o);
  EXPECT_EQ(r.timing.status, RetimeStatus::kInvalidInput);
  EXPECT_EQ(r.timing.message, "max_jerk: expected jerk limits, got none");
  o = limits(100, 0.0);
  const solvers::JerkRetimeResult z = solvers::retime_with_jerk(wave_path(), o);
  EXPECT_EQ(z.timing.status, RetimeStatus::kInvalidInput);
  EXPECT_EQ(z.timing.message, "max_jerk: joint 1 is 0, expected a finite value > 0");
}

}  // namespace
}  // namespace urcam
