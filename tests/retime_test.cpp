// urcam::retime: the shared TOPP-RA anchor path (spline derivatives against the reference samples,
// duration, limits at 1 kHz), analytic single-joint profiles, bad inputs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "test_support.hpp"
#include "urcam/core/pose.hpp"
#include "urcam/core/retime.hpp"
#include "urcam/core/robot_model.hpp"

namespace urcam {
namespace {

namespace fs = std::filesystem;

const fs::path kRetimeDir = fs::path(URCAM_SHARED_DATA_DIR) / "retime";

/// Rows of a numeric CSV with a header line.
std::vector<std::vector<double>> read_numeric_csv(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::vector<double> row;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) row.push_back(std::stod(cell));
    rows.push_back(row);
  }
  return rows;
}

Trajectory joint_path(const std::vector<JointVector>& qs) {
  Trajectory t;
  for (const JointVector& q : qs) {
    Waypoint w;
    w.move = MoveType::kMoveJ;
    w.q = q;
    t.waypoints.push_back(w);
  }
  return t;
}

/// The anchor's waypoints, or an empty list when the shared data is absent.
std::vector<JointVector> anchor_waypoints() {
  std::vector<JointVector> qs;
  const fs::path f = kRetimeDir / "toppra_path_waypoints.csv";
  if (!fs::exists(f)) return qs;
  for (const auto& row : read_numeric_csv(f)) {
    JointVector q;
    for (int j = 0; j < kNumJoints; ++j) q[j] = row[static_cast<std::size_t>(j) + 1];
    qs.push_back(q);
  }
  return qs;
}

RetimeOptions anchor_options(std::size_t n) {
  RetimeOptions o;
  o.max_velocity = JointVector::Constant(3.15);
  o.max_acceleration = JointVector::Constant(15.0);
  o.grid_intervals = n;
  return o;
}

#define SKIP_WITHOUT_ANCHOR(qs)                                                          \
  if ((qs).empty()) {                                                                    \
    GTEST_SKIP() << "shared retime data not found in " << kRetimeDir.string()            \
                 << " (../shared/data/retime beside the checkout); anchor test skipped"; \
  }

TEST(RetimeAnchor, SplineMatchesReferenceSamples) {
  const std::vector<JointVector> qs = anchor_waypoints();
  SKIP_WITHOUT_ANCHOR(qs);
  std::vector<double> knots;
  for (std::size_t k = 0; k < qs.size(); ++k) {
    knots.push_back(static_cast<double>(k) / static_cast<double>(qs.size() - 1));
  }
  const JointSpline spline(knots, qs);
  const auto rows = read_numeric_csv(kRetimeDir / "toppra_path_samples_2401.csv");
  ASSERT_EQ(rows.size(), 2401U);
  double eq = 0, edq = 0, eddq = 0;
  JointVector q, dq, ddq;
  for (const auto& row : rows) {
    spline.evaluate(row[0], q, dq, ddq);
    for (int j = 0; j < kNumJoints; ++j) {
      const auto c = static_cast<std::size_t>(j);
      eq = std::max(eq, std::abs(q[j] - row[1 + c]));
      edq = std::max(edq, std::abs(dq[j] - row[7 + c]));
      eddq = std::max(eddq, std::abs(ddq[j] - row[13 + c]) / (1.0 + std::abs(row[13 + c])));
    }
  }
  EXPECT_LT(eq, 1e-12);
  EXPECT_LT(edq, 1e-9);
  EXPECT_LT(eddq, 1e-9);
}

TEST(RetimeAnchor, DurationAndLimitsAt1kHz) {
  const std::vector<JointVector> qs = anchor_waypoints();
  SKIP_WITHOUT_ANCHOR(qs);
  struct Case {
    std::size_t n;
    double toppra;
  };
  for (const Case c :
       {Case{100, 3.882388}, Case{1000, 3.727240}, Case{2400, 3.715223}, Case{10000, 3.708568}}) {
    const RetimeResult r = retime(joint_path(qs), anchor_options(c.n));
    ASSERT_TRUE(r.ok()) << r.message;
    std::printf(
        "N = %5zu: duration %.6f s (TOPP-RA %.6f), passes %d, closed-form v %.9f a %.9f, "
        "1 kHz v %.9f a %.9f\n",
        c.n, r.stats.duration, c.toppra, r.stats.tightening_passes, r.stats.max_velocity_ratio,
        r.stats.max_acceleration_ratio, r.stats.max_velocity_ratio_1khz,
        r.stats.max_acceleration_ratio_1khz);
    EXPECT_LE(r.stats.max_velocity_ratio, 1.0 + 1e-9);
    EXPECT_LE(r.stats.max_acceleration_ratio, 1.0 + 1e-9);
    EXPECT_LE(r.stats.max_velocity_ratio_1khz, 1.0 + 1e-6);
    EXPECT_LE(r.stats.max_acceleration_ratio_1khz, 1.0 + 1e-3);
    // Time-optimal: some limit is reached.
    EXPECT_GT(std::max(r.stats.max_velocity_ratio_1khz, r.stats.max_acceleration_ratio_1khz), 0.99);
    // The target: 3.7152 s at N = 2400 (TOPP-RA 3.715223 s, which exceeds the
    // acceleration limit by 0.23 % between grid points); urcam reaches 3.710945 s.
    if (c.n == 2400) {
      EXPECT_LE(r.stats.duration, 3.7152);
    }
    // Faster than TOPP-RA at every grid, with the limits held everywhere.
    EXPECT_LT(r.stats.duration, c.toppra);
    // Waypoint times: increasing, first 0, last the duration.
    ASSERT_EQ(r.trajectory.waypoints.size(), qs.size());
    EXPECT_EQ(*r.trajectory.waypoints.front().t, 0.0);
    EXPECT_DOUBLE_EQ(*r.trajectory.waypoints.back().t, r.stats.duration);
    for (std::size_t k = 1; k < qs.size(); ++k) {
      EXPECT_GT(*r.trajectory.waypoints[k].t, *r.trajectory.waypoints[k - 1].t);
    }
  }
}

/// Joint 1 moves by d from 0.3, the others stay: a rest-to-rest single-joint move.
Trajectory single_joint(double d, int points = 2) {
  std::vector<JointVector> qs;
  for (int k = 0; k < points; ++k) {
    JointVector q = JointVector::Constant(0.1);
    q[0] = 0.3 + d * static_cast<double>(k) / static_cast<double>(points - 1);
    qs.push_back(q);
  }
  return joint_path(qs);
}

TEST(RetimeAnalytic, BangCoastBang) {
  // D = 2 rad, v = 1 rad/s, a = 2 rad/s^2: D >= v^2/a, so T = D/v + v/a = 2.5 s.
  RetimeOptions o;
  o.max_velocity = JointVector::Constant(1.0);
  o.max_acceleration = JointVector::Constant(2.0);
  o.grid_intervals = 4000;
  const RetimeResult r = retime(single_joint(2.0), o);
  ASSERT_TRUE(r.ok()) << r.message;
  // The limits hold everywhere, so the time-optimal 2.5 s is a strict lower bound.
  EXPECT_GE(r.stats.duration, 2.5 - 1e-9);
  EXPECT_LT(r.stats.duration, 2.5 * 1.002);
  EXPECT_LE(r.stats.max_velocity_ratio_1khz, 1.0 + 1e-6);
  EXPECT_LE(r.stats.max_acceleration_ratio_1khz, 1.0 + 1e-3);
  EXPECT_GT(r.stats.max_velocity_ratio_1khz, 0.999);
}

TEST(RetimeAnalytic, Triangular) {
  // D = 0.5 rad, v = 3 rad/s, a = 2 rad/s^2: D < v^2/a, so T = 2 sqrt(D/a) = 1 s.
  RetimeOptions o;
  o.max_velocity = JointVector::Constant(3.0);
  o.max_acceleration = JointVector::Constant(2.0);
  o.grid_intervals = 4000;
  const RetimeResult r = retime(single_joint(0.5, 5), o);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_GE(r.stats.duration, 1.0 - 1e-9);
  EXPECT_LT(r.stats.duration, 1.0 * 1.005);
  EXPECT_LT(r.stats.max_velocity_ratio_1khz, 0.5);
  EXPECT_LE(r.stats.max_acceleration_ratio_1khz, 1.0 + 1e-3);
}

TEST(RetimeAnalytic, SamplesAndWaypointTimes) {
  RetimeOptions o;
  o.max_velocity = JointVector::Constant(1.0);
  o.max_acceleration = JointVector::Constant(2.0);
  o.grid_intervals = 500;
  o.sample_period = 0.002;
  const RetimeResult r = retime(single_joint(2.0, 3), o);
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_GE(r.samples.waypoints.size(), 2U);
  EXPECT_EQ(r.samples.waypoints.front().move, MoveType::kServoJ);
  // The last row is the first period multiple at or after the end (the stream stays on the
  // controller's period grid), at the final joints.
  EXPECT_GE(*r.samples.waypoints.back().t, r.stats.duration);
  EXPECT_LT(*r.samples.waypoints.back().t, r.stats.duration + 0.002);
  EXPECT_NEAR((*r.samples.waypoints.back().q)[0], 2.3, 1e-12);
  // Symmetric move: the middle waypoint is reached at half time.
  EXPECT_NEAR(*r.trajectory.waypoints[1].t, 0.5 * r.stats.duration, 1e-5);
}

TEST(RetimeAnalytic, NonZeroBoundaryPathSpeed) {
  // q'(0) = q'(1) = 0, so a non-zero path speed at the ends still means zero joint speed; the
  // general (pairwise) controllable-set bound and the constant-sddot end intervals are used.
  RetimeOptions o;
  o.max_velocity = JointVector::Constant(1.0);
  o.max_acceleration = JointVector::Constant(2.0);
  o.grid_intervals = 1000;
  o.start_path_speed = 0.2;
  o.end_path_speed = 0.3;
  const RetimeResult r = retime(single_joint(2.0, 4), o);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_NEAR(std::sqrt(r.grid_b.front()), 0.2, 1e-12);
  EXPECT_NEAR(std::sqrt(r.grid_b.back()), 0.3, 1e-12);
  EXPECT_LE(r.stats.max_velocity_ratio_1khz, 1.0 + 1e-6);
  EXPECT_LE(r.stats.max_acceleration_ratio_1khz, 1.0 + 1e-3);
  EXPECT_GE(r.stats.duration, 2.5 - 1e-9);
  EXPECT_LT(r.stats.duration, 2.6);
}

TEST(RetimeProfile, ClosedFormRatiosMatchDenseSampling) {
  // A given profile on a coarse grid (N = 7, so the spline knots at s = 1/4, 1/2, 3/4 lie inside
  // grid intervals) is checked, not corrected: the closed-form ratios (largest |qdot|, |qddot|
  // over every interval: at the ends of its sub-ranges between knots, at the vertex of each
  // joint's acceleration quadratic, at its zeros for the speed) must bound and match the largest
  // ratios of the output sampled at 10 kHz, from central differences of the sampled joints
  // (independent of the closed form). Both peaks lie inside grid intervals here, as the
  // grid-point values below confirm, so the search inside the intervals is what is measured.
  const Trajectory path = joint_path(
      {JointVector{0.0, 0.2, 0.1, 0.1, 0.1, 0.1}, JointVector{0.8, -0.3, 0.1, 0.1, 0.1, 0.1},
       JointVector{0.5, 0.4, 0.1, 0.1, 0.1, 0.1}, JointVector{1.4, 0.1, 0.1, 0.1, 0.1, 0.1},
       JointVector{1.0, -0.2, 0.1, 0.1, 0.1, 0.1}});
  constexpr std::size_t kN = 7;
  RetimeOptions o;
  o.max_velocity = JointVector::Constant(1.0);
  o.max_acceleration = JointVector::Constant(1.0);
  o.grid_intervals = kN;
  o.sample_period = 1e-4;
  std::vector<double> b(kN + 1);
  for (std::size_t i = 0; i <= kN; ++i) {
    const double sn = std::sin(std::numbers::pi * static_cast<double>(i) / kN);
    b[i] = 0.05 * sn * sn;
  }
  const RetimeResult r = retime_with_profile(path, o, b);
  ASSERT_TRUE(r.ok()) << r.message;
  const auto& rows = r.samples.waypoints;
  ASSERT_GT(rows.size(), 1000U);
  double fd_v = 0.0;
  double fd_a = 0.0;
  const double h = o.sample_period;
  for (std::size_t k = 1; k + 2 < rows.size(); ++k) {
    const JointVector v = (*rows[k + 1].q - *rows[k - 1].q) / (2.0 * h);
    const JointVector a = (*rows[k + 1].q - 2.0 * *rows[k].q + *rows[k - 1].q) / (h * h);
    fd_v = std::max(fd_v, v.cwiseAbs().maxCoeff());
    fd_a = std::max(fd_a, a.cwiseAbs().maxCoeff());
  }
  // The same figures at the grid points only (each interval's constant sddot at its two ends).
  const JointSpline spline = retime_path_spline(path, KnotSpacing::kUniform);
  double grid_v = 0.0;
  double grid_a = 0.0;
  for (std::size_t i = 0; i < kN; ++i) {
    const double sddot = (b[i + 1] - b[i]) * (0.5 * kN);
    for (const std::size_t e : {i, i + 1}) {
      JointVector q, dq, ddq;
      spline.evaluate(r.grid_s[e], q, dq, ddq);
      grid_v = std::max(grid_v, (dq * std::sqrt(b[e])).cwiseAbs().maxCoeff());
      grid_a = std::max(grid_a, (dq * sddot + ddq * b[e]).cwiseAbs().maxCoeff());
    }
  }
  std::printf(
      "profile N = %zu: closed form v %.9f a %.9f, 10 kHz FD v %.9f a %.9f, grid points "
      "v %.9f a %.9f\n",
      kN, r.stats.max_velocity_ratio, r.stats.max_acceleration_ratio, fd_v, fd_a, grid_v, grid_a);
  EXPECT_GT(fd_v, grid_v * 1.05);
  EXPECT_GT(fd_a, grid_a * 1.5);
  // The closed form bounds the samples; it matches them to the sampling's own error: O(h^2)
  // at a smooth peak, |jerk| h / 2 (~1e-4 here) at a peak on a knot, where the jerk jumps.
  EXPECT_GE(r.stats.max_velocity_ratio, fd_v * (1.0 - 1e-9));
  EXPECT_LE(r.stats.max_velocity_ratio, fd_v * (1.0 + 1e-7));
  EXPECT_GE(r.stats.max_acceleration_ratio, fd_a * (1.0 - 1e-9));
  EXPECT_LE(r.stats.max_acceleration_ratio, fd_a * (1.0 + 2e-4));
}

TEST(RetimeTcpSpeed, RotatingArmAnalytic) {
  // Every joint turns about the base z axis through the origin (the placeholder chain), the TCP
  // sits 0.1 m off the axis: TCP speed = 0.1 m * |sum of joint rates|. Joint 1 moves 2 rad under a
  // 0.05 m/s TCP limit, so its speed is capped at 0.5 rad/s: T = 2 / 0.5 + 0.5 / 2 = 4.25 s.
  RobotDescription d;
  d.name = "spinner";
  const RobotModel model(d);
  RetimeOptions o;
  o.max_velocity = JointVector::Constant(1.0);
  o.max_acceleration = JointVector::Constant(2.0);
  o.grid_intervals = 2000;
  o.max_tcp_speed = 0.05;
  o.robot = &model;
  o.tcp << 0.1, 0.0, 0.0, 0.0, 0.0, 0.0;
  const RetimeResult r = retime(single_joint(2.0, 3), o);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_GE(r.stats.duration, 4.25 - 1e-9);
  EXPECT_LT(r.stats.duration, 4.25 * 1.005);
  EXPECT_LE(r.stats.max_tcp_speed_ratio_1khz, 1.0 + 1e-6);
  EXPECT_GT(r.stats.max_tcp_speed_ratio_1khz, 0.999);
  EXPECT_LT(r.stats.max_velocity_ratio_1khz, 0.5 + 1e-6);
}

/// A UR5 (nominal DH, flange TCP) and the joint path of a straight line with a 90 degree corner,
/// tool pointing down: 100 mm along +x, then 100 mm along +y, a waypoint every mm (201 in all).
/// Each waypoint's IK solution is the one nearest the previous waypoint's.
struct CornerCase {
  RobotModel model;
  Trajectory path;
  std::vector<Vector3> p_BT;  // the waypoints' flange positions
};

CornerCase corner_case() {
  RobotDescription d;
  d.name = "ur5-dh";
  d.chain = test::chain_from_dh(test::kUr5);
  CornerCase c{RobotModel(d), {}, {}};
  Matrix3 R_down = Eigen::AngleAxisd(std::numbers::pi, Vector3::UnitX()).toRotationMatrix();
  JointVector prev;
  prev << 0.0, -1.9, 1.9, -1.57, -1.57, 0.0;
  for (int k = 0; k <= 200; ++k) {
    const Vector3 p = k <= 100 ? Vector3(0.35 + 0.001 * k, -0.05, 0.25)
                               : Vector3(0.45, -0.05 + 0.001 * (k - 100), 0.25);
    Isometry3 X = Isometry3::Identity();
    X.linear() = R_down;
    X.translation() = p;
    const IkSolutions ik = c.model.inverse(X);
    EXPECT_TRUE(ik.ok()) << "waypoint " << k;
    JointVector best = prev;
    double best_d = std::numeric_limits<double>::infinity();
    for (int m = 0; m < ik.count; ++m) {
      JointVector q = ik.q[static_cast<std::size_t>(m)];
      for (int j = 0; j < kNumJoints; ++j) q[j] = prev[j] + test::wrap_angle(q[j] - prev[j]);
      const double dist = (q - prev).norm();
      if (dist < best_d) {
        best_d = dist;
        best = q;
      }
    }
    prev = best;
    Waypoint w;
    w.move = MoveType::kMoveJ;
    w.q = best;
    w.process = true;
    c.path.waypoints.push_back(w);
    c.p_BT.push_back(p);
  }
  return c;
}

TEST(RetimeProcessSpeed, CornerHoldsSpeedExceptNearTheCorner) {
  // 50 mm/s along the line; acceleration limits low enough (2 rad/s^2) that the corner, which the
  // joint spline rounds within about a millimetre, forces a slow-down there.
  const CornerCase c = corner_case();
  ASSERT_FALSE(HasFailure());
  // The IK reproduces the line (FK independent of the retimer).
  for (std::size_t k = 0; k < c.p_BT.size(); ++k) {
    ASSERT_LT((c.model.forward(*c.path.waypoints[k].q).translation() - c.p_BT[k]).norm(), 1e-9);
  }
  constexpr double kV = 0.05;
  RetimeOptions o;
  o.max_velocity = c.model.limits().velocity;
  o.max_acceleration = JointVector::Constant(2.0);
  // 40 grid intervals per waypoint: b is linear in s between grid points, so where the clamped
  // spline's end wiggle makes |p'(s)| vary inside a piece (the first and last few pieces) the cap
  // is held to ~(ds / piece)^2 of that wiggle; at 20 intervals per piece that is ~1e-6.
  o.grid_intervals = 8000;
  o.max_tcp_speed = kV;
  o.robot = &c.model;
  o.sample_period = 1e-4;
  const RetimeResult r = retime(c.path, o);
  ASSERT_TRUE(r.ok()) << r.message;
  // Path length 0.2 m at 50 mm/s is 4 s; the rest ends and the corner cost a little more.
  EXPECT_GT(r.stats.duration, 4.0);
  EXPECT_LT(r.stats.duration, 4.5);
  EXPECT_LE(r.stats.max_velocity_ratio_1khz, 1.0 + 1e-6);
  EXPECT_LE(r.stats.max_acceleration_ratio_1khz, 1.0 + 1e-3);
  EXPECT_LE(r.stats.max_tcp_speed_ratio_1khz, 1.0 + 1e-6);
  // Reported: the start ramp, the corner, the end ramp — each a few waypoints wide.
  ASSERT_EQ(r.speed_shortfalls.size(), 3U);
  const SpeedShortfall& start = r.speed_shortfalls[0];
  const SpeedShortfall& corner = r.speed_shortfalls[1];
  const SpeedShortfall& end = r.speed_shortfalls[2];
  std::printf(
      "shortfalls: start 0-%zu, corner %zu-%zu (min %.6f m/s, t %.4f-%.4f s), end %zu-%zu\n",
      start.last_waypoint, corner.first_waypoint, corner.last_waypoint, corner.min_speed,
      corner.start_time, corner.end_time, end.first_waypoint, end.last_waypoint);
  EXPECT_EQ(start.first_waypoint, 0U);
  EXPECT_LT(start.last_waypoint, 20U);
  EXPECT_LE(corner.first_waypoint, 100U);
  EXPECT_GE(corner.last_waypoint, 100U);
  EXPECT_GT(corner.first_waypoint, 80U);
  EXPECT_LT(corner.last_waypoint, 120U);
  EXPECT_LT(corner.min_speed, 0.99 * kV);
  EXPECT_GT(end.first_waypoint, 180U);
  EXPECT_EQ(end.last_waypoint, 200U);

  // Independent check on servoj rows every 0.1 ms (denser than the 1 kHz the retimer checks
  // itself, so that central differences resolve 1e-6): the TCP speed from FK positions is
  // 50 mm/s outside the reported windows, and never above it; the joint
  // accelerations from second differences stay within the limit.
  const auto& rows = r.samples.waypoints;
  ASSERT_GT(rows.size(), 40000U);
  std::vector<Vector3> p(rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) p[k] = c.model.forward(*rows[k].q).translation();
  double worst_held = 0.0;
  double worst_over = 0.0;
  double worst_acc = 0.0;
  std::size_t held = 0;
  for (std::size_t k = 1; k + 2 < rows.size(); ++k) {
    const double t = *rows[k].t;
    const double speed = (p[k + 1] - p[k - 1]).norm() / (*rows[k + 1].t - *rows[k - 1].t);
    worst_over = std::max(worst_over, speed / kV - 1.0);
    const JointVector acc = (*rows[k + 1].q - 2.0 * *rows[k].q + *rows[k - 1].q) / (1e-4 * 1e-4);
    worst_acc = std::max(worst_acc, (acc.cwiseAbs().array() / 2.0).maxCoeff());
    bool inside = false;
    for (const SpeedShortfall& f : r.speed_shortfalls) {
      inside = inside || (t >= f.start_time - 1e-3 && t <= f.end_time + 1e-3);
    }
    if (inside) continue;
    ++held;
    worst_held = std::max(worst_held, std::abs(speed / kV - 1.0));
  }
  std::printf("10 kHz FD: held at %zu samples, worst |v/V - 1| %.3g, worst over %.3g, acc %.6f\n",
              held, worst_held, worst_over, worst_acc);
  EXPECT_GT(held, 30000U);
  // The retimer's own 1 kHz samples hold it to process_speed_tolerance (1e-6) outside the
  // windows; between them, next to a limited stretch, the grid's constant-sddot intervals leave
  // dips of a few 1e-6 (3.5e-6 measured here): asserted at 1e-5, far inside the 1 %.
  EXPECT_LT(worst_held, 1e-5);
  EXPECT_LT(worst_over, 1e-6);
  EXPECT_LT(worst_acc, 1.0 + 1e-3);
}

/// A pen drawing as `urcam plan` times it (issue 6, `urcam bench` drawing @ 100/1000): zigzag
/// strokes with sharp corners drawn at 50 mm/s, each entered and left by a 10 mm lift at the
/// 250 mm/s travel speed, a waypoint every 2 mm, IK per waypoint as corner_case. Segment k leads
/// into waypoint k + 1 and carries its `process` flag.
Trajectory drawing_case(const RobotModel& model, std::vector<double>& segment_speed) {
  Matrix3 R_down = Eigen::AngleAxisd(std::numbers::pi, Vector3::UnitX()).toRotationMatrix();
  std::vector<std::pair<Vector3, bool>> points;  // flange position, process flag of the move in
  const auto line_to = [&](const Vector3& to, bool process) {
    const Vector3 from = points.back().first;
    const int steps = std::max(1, static_cast<int>(std::ceil((to - from).norm() / 0.002)));
    for (int m = 1; m <= steps; ++m) {
      points.emplace_back(from + (to - from) * (m / static_cast<double>(steps)), process);
    }
  };
  constexpr double kZ = 0.25;
  constexpr double kLift = 0.01;
  points.emplace_back(Vector3(0.35, -0.05, kZ + kLift), false);
  for (int stroke = 0; stroke < 3; ++stroke) {
    const double y0 = -0.05 + 0.035 * stroke;
    line_to(Vector3(0.35, y0, kZ), false);  // pen down
    for (int c = 1; c <= 8; ++c) {          // zigzag: 8 corners of ~80 degrees
      line_to(Vector3(0.35 + 0.0125 * c, y0 + (c % 2 == 1 ? 0.03 : 0.0), kZ), true);
    }
    const Vector3 end = points.back().first;
    line_to(end + Vector3(0.0, 0.0, kLift), false);                         // pen up
    if (stroke < 2) line_to(Vector3(0.35, y0 + 0.035, kZ + kLift), false);  // travel
  }
  Trajectory path;
  JointVector prev;
  prev << 0.0, -1.9, 1.9, -1.57, -1.57, 0.0;
  for (const auto& [p, process] : points) {
    Isometry3 X = Isometry3::Identity();
    X.linear() = R_down;
    X.translation() = p;
    const IkSolutions ik = model.inverse(X);
    EXPECT_TRUE(ik.ok());
    JointVector best = prev;
    double best_d = std::numeric_limits<double>::infinity();
    for (int m = 0; m < ik.count; ++m) {
      JointVector q = ik.q[static_cast<std::size_t>(m)];
      for (int j = 0; j < kNumJoints; ++j) q[j] = prev[j] + test::wrap_angle(q[j] - prev[j]);
      if ((q - prev).norm() < best_d) {
        best_d = (q - prev).norm();
        best = q;
      }
    }
    prev = best;
    Waypoint w;
    w.move = MoveType::kMoveJ;
    w.q = best;
    w.process = process;
    path.waypoints.push_back(w);
  }
  segment_speed.clear();
  for (std::size_t k = 1; k < points.size(); ++k) {
    segment_speed.push_back(points[k].second ? 0.05 : 0.25);
  }
  return path;
}

TEST(RetimeProcessSpeed, DrawingWithTravelMovesConverges) {
  // Regression (issue 6): with the plan's settings (chord knots, N = max(2400, 4 n), per-segment
  // caps) the tightening never converged: where a 250 mm/s travel segment meets a 50 mm/s
  // process segment at a knot inside a grid interval, and where the path's third derivative
  // jumps at a knot, the excess is not at one of the interval's constraint points, so scaling
  // the interval's limits by it shrank it only geometrically ("the limits still exceeded after
  // 60 tightening passes (velocity ratio 1.0000477, ...)").
  RobotDescription d;
  d.name = "ur5-dh";
  d.chain = test::chain_from_dh(test::kUr5);
  const RobotModel model(d);
  RetimeOptions o;
  const Trajectory path = drawing_case(model, o.segment_tcp_speed);
  ASSERT_FALSE(HasFailure());
  o.max_velocity = model.limits().velocity;
  o.max_acceleration = model.limits().acceleration;
  o.max_tcp_speed = 0.05;
  o.robot = &model;
  o.knots = KnotSpacing::kChordLength;
  o.grid_intervals = std::max<std::size_t>(2400, 4 * path.waypoints.size());
  for (const bool tcp : {true, false}) {
    RetimeOptions oi = o;
    if (!tcp) {
      oi.max_tcp_speed.reset();
      oi.segment_tcp_speed.clear();
    }
    const RetimeResult r = retime(path, oi);
    ASSERT_TRUE(r.ok()) << (tcp ? "TCP caps: " : "joint limits only: ") << r.message;
    std::printf(
        "drawing (%zu waypoints, N %zu, %s): duration %.6f s, passes %d, 1 kHz v %.9f "
        "a %.9f tcp %.9f\n",
        path.waypoints.size(), oi.grid_intervals, tcp ? "TCP caps" : "joints only",
        r.stats.duration, r.stats.tightening_passes, r.stats.max_velocity_ratio_1khz,
        r.stats.max_acceleration_ratio_1khz, r.stats.max_tcp_speed_ratio_1khz);
    EXPECT_LE(r.stats.max_velocity_ratio, 1.0 + 1e-9);
    EXPECT_LE(r.stats.max_acceleration_ratio, 1.0 + 1e-9);
    EXPECT_LE(r.stats.max_velocity_ratio_1khz, 1.0 + 1e-6);
    EXPECT_LE(r.stats.max_acceleration_ratio_1khz, 1.0 + 1e-3);
    if (tcp) {
      EXPECT_LE(r.stats.max_tcp_speed_ratio_1khz, 1.0 + 1e-6);
    }
  }
}

TEST(RetimeProcessSpeed, OnlyProcessSegmentsAreReported) {
  // The same corner with the process off on the first half: no start-ramp report there.
  CornerCase c = corner_case();
  ASSERT_FALSE(HasFailure());
  for (std::size_t k = 0; k <= 60; ++k) c.path.waypoints[k].process = false;
  RetimeOptions o;
  o.max_acceleration = JointVector::Constant(2.0);
  o.max_tcp_speed = 0.05;
  o.robot = &c.model;
  const RetimeResult r = retime(c.path, o);
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_EQ(r.speed_shortfalls.size(), 2U);
  EXPECT_GE(r.speed_shortfalls[0].first_waypoint, 60U);
  EXPECT_LE(r.speed_shortfalls[0].first_waypoint, 100U);
}

TEST(RetimeProcessSpeed, PerSegmentCapsHoldOnEachSegment) {
  // The corner path with the first leg at 100 mm/s (travel) and the second at 50 mm/s (bead):
  // the TCP speed measured from FK of the output equals each leg's own cap away from the ends
  // and the corner, and never exceeds it.
  CornerCase c = corner_case();
  ASSERT_FALSE(HasFailure());
  const std::size_t n = c.path.waypoints.size();
  RetimeOptions o;
  o.max_acceleration = JointVector::Constant(2.0);
  o.max_tcp_speed = 0.05;
  o.robot = &c.model;
  o.grid_intervals = 8000;
  o.sample_period = 1e-3;
  o.segment_tcp_speed.assign(n - 1, 0.05);
  for (std::size_t k = 0; k < 100; ++k) o.segment_tcp_speed[k] = 0.1;
  const RetimeResult r = retime(c.path, o);
  ASSERT_TRUE(r.ok()) << r.message;
  // 100 mm at 100 mm/s plus 100 mm at 50 mm/s: a little over 3 s.
  EXPECT_GT(r.stats.duration, 3.0);
  EXPECT_LT(r.stats.duration, 3.6);
  EXPECT_LE(r.stats.max_tcp_speed_ratio_1khz, 1.0 + 1e-6);
  const auto& rows = r.samples.waypoints;
  const double t_corner = *r.trajectory.waypoints[100].t;
  double first_leg = 0.0;
  double second_leg = 0.0;
  for (std::size_t k = 1; k + 1 < rows.size(); ++k) {
    const double t = *rows[k].t;
    const double v = (c.model.forward(*rows[k + 1].q).translation() -
                      c.model.forward(*rows[k - 1].q).translation())
                         .norm() /
                     (*rows[k + 1].t - *rows[k - 1].t);
    if (t > 0.4 && t < t_corner - 0.4) first_leg = std::max(first_leg, std::abs(v - 0.1));
    if (t > t_corner + 0.4 && t < r.stats.duration - 0.4) {
      second_leg = std::max(second_leg, std::abs(v - 0.05));
    }
  }
  EXPECT_LT(first_leg, 1e-4);
  EXPECT_LT(second_leg, 1e-4);
  o.segment_tcp_speed.pop_back();
  const RetimeResult bad = retime(c.path, o);
  EXPECT_EQ(bad.status, RetimeStatus::kInvalidInput);
  EXPECT_EQ(bad.message, "segment_tcp_speed: expected 200 values (one per segment), got 199");
}

TEST(RetimeBadInput, Limits) {
  const Trajectory path = single_joint(1.0);
  RetimeOptions o;
  o.max_velocity[1] = 0.0;
  RetimeResult r = retime(path, o);
  EXPECT_EQ(r.status, RetimeStatus::kInvalidInput);
  EXPECT_EQ(r.message, "max_velocity: joint 2 is 0, expected a finite value > 0");
  o = {};
  o.max_acceleration[5] = -1.0;
  r = retime(path, o);
  EXPECT_EQ(r.message, "max_acceleration: joint 6 is -1, expected a finite value > 0");
  o = {};
  o.max_acceleration[0] = std::numeric_limits<double>::quiet_NaN();
  r = retime(path, o);
  EXPECT_EQ(r.message, "max_acceleration: joint 1 is nan, expected a finite value > 0");
  o = {};
  o.grid_intervals = 0;
  EXPECT_EQ(retime(path, o).status, RetimeStatus::kInvalidInput);
  o = {};
  o.max_tcp_speed = 0.05;
  r = retime(path, o);
  EXPECT_EQ(r.message, "max_tcp_speed: needs a robot model (robot is null)");
  o = {};
  o.start_path_speed = -1.0;
  r = retime(path, o);
  EXPECT_EQ(r.message, "start_path_speed: expected a finite value >= 0, got -1");
}

TEST(RetimeBadInput, Path) {
  RetimeResult r = retime(single_joint(1.0, 1));
  EXPECT_EQ(r.status, RetimeStatus::kInvalidInput);
  EXPECT_EQ(r.message, "path: expected at least 2 waypoints, got 1");
  Trajectory p = single_joint(1.0, 3);
  (*p.waypoints[1].q)[3] = std::numeric_limits<double>::quiet_NaN();
  r = retime(p);
  EXPECT_EQ(r.message, "waypoint 2: joint 4 is nan, expected a finite angle");
  p = single_joint(1.0, 3);
  p.waypoints[2].q.reset();
  r = retime(p);
  EXPECT_EQ(r.message, "waypoint 3: has no joints");
}

TEST(RetimeBadInput, RepeatedPointsAreAnError) {
  // Waypoints 2 and 3 (1-based) coincide: no path length between them, so no time law.
  std::vector<JointVector> qs(4, JointVector::Constant(0.1));
  qs[1][0] = 0.5;
  qs[2][0] = 0.5;
  qs[3][0] = 1.0;
  RetimeResult r = retime(joint_path(qs));
  EXPECT_EQ(r.status, RetimeStatus::kInvalidInput);
  EXPECT_EQ(r.message,
            "waypoints 2 and 3 are the same point (joints differ by at most 1e-12 rad); a path "
            "with repeated points cannot be retimed: remove the repeat");
  r = retime(single_joint(0.0, 4));
  EXPECT_EQ(r.status, RetimeStatus::kInvalidInput);
  EXPECT_NE(r.message.find("waypoints 1 and 2 are the same point"), std::string::npos) << r.message;
}

TEST(RetimeBadInput, StartSpeedTooHigh) {
  RetimeOptions o;
  o.start_path_speed = 1e6;
  const RetimeResult r = retime(single_joint(1.0, 3), o);
  EXPECT_EQ(r.status, RetimeStatus::kInfeasible);
  ASSERT_TRUE(r.grid_index.has_value());
  EXPECT_EQ(*r.grid_index, 0U);
}

}  // namespace
}  // namespace urcam
