// urcam::SpeedSpline (the smooth path-speed profile of the jerk-limited retiming) and
// urcam::retime_with_speed_spline (its clock and checks) against closed forms: a clamped cubic
// B-spline reproduces quadratics exactly from their blossoms, b = c gives t = s / sqrt(c), and
// b = k s (1 - s) gives t = 2 asin(sqrt(s)) / sqrt(k) and s(t) = sin^2(sqrt(k) t / 2).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "test_support.hpp"
#include "urcam/core/retime.hpp"

namespace urcam {
namespace {

/// Control points of f(s) = a + b s + c s^2 on the spans with boundaries `breaks` (uniform with
/// m - 3 spans when empty): the blossom of f at each control point's three inner knots (0 and 1
/// four times, the inner boundaries once), which a cubic B-spline reproduces exactly.
std::vector<double> quadratic_control(int m, double a, double b, double c,
                                      std::vector<double> breaks = {}) {
  const int spans = m - 3;
  if (breaks.empty()) {
    for (int l = 0; l <= spans; ++l) breaks.push_back(static_cast<double>(l) / spans);
  }
  const auto knot = [&](int k) {
    return breaks[static_cast<std::size_t>(std::clamp(k - 3, 0, spans))];
  };
  std::vector<double> ctrl(static_cast<std::size_t>(m));
  for (int i = 0; i < m; ++i) {
    const double u1 = knot(i + 1), u2 = knot(i + 2), u3 = knot(i + 3);
    ctrl[static_cast<std::size_t>(i)] =
        a + b * (u1 + u2 + u3) / 3.0 + c * (u1 * u2 + u1 * u3 + u2 * u3) / 3.0;
  }
  return ctrl;
}

/// Uneven span boundaries (a short span, as where a path's waypoints are dense).
const std::vector<double> kUneven = {0.0, 0.05, 0.07, 0.3, 0.31, 0.6, 1.0};

using test::wave_path;

TEST(SpeedSpline, ReproducesQuadraticsAndMatchesItsBasis) {
  const double a = 0.3, b = 0.8, c = -0.6;  // positive on [0, 1]
  for (const bool uneven : {false, true}) {
    SCOPED_TRACE(uneven);
    const SpeedSpline spline = uneven ? SpeedSpline(quadratic_control(9, a, b, c, kUneven), kUneven)
                                      : SpeedSpline(quadratic_control(11, a, b, c));
    ASSERT_EQ(spline.spans(), uneven ? 6u : 8u);
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    std::vector<double> samples = {0.0, 0.125, 0.5, 0.07, 0.31, 1.0};  // ends and knots
    for (int k = 0; k < 200; ++k) samples.push_back(uni(rng));
    for (const double s : samples) {
      SCOPED_TRACE(s);
      double v = 0.0, d = 0.0, dd = 0.0;
      spline.evaluate(s, v, d, dd);
      EXPECT_NEAR(v, a + b * s + c * s * s, 1e-14);
      EXPECT_NEAR(d, b + 2.0 * c * s, 1e-13);
      EXPECT_NEAR(dd, 2.0 * c, 1e-12);
      // The basis (Eigen's) gives the same values from the control points, sums to 1, and its
      // derivatives sum to 0.
      double basis[3][4];
      const std::size_t f = spline.basis(s, basis);
      double sum[3] = {0.0, 0.0, 0.0}, val[3] = {0.0, 0.0, 0.0};
      for (int r = 0; r < 3; ++r) {
        for (int i = 0; i < 4; ++i) {
          sum[r] += basis[r][i];
          val[r] += basis[r][i] * spline.control()[f + static_cast<std::size_t>(i)];
        }
      }
      EXPECT_NEAR(sum[0], 1.0, 1e-14);
      EXPECT_NEAR(sum[1], 0.0, 1e-12);
      EXPECT_NEAR(sum[2], 0.0, 1e-10);
      EXPECT_NEAR(val[0], v, 1e-14);
      EXPECT_NEAR(val[1], d, 1e-12);
      EXPECT_NEAR(val[2], dd, 1e-10);
    }
  }
  // A general profile: b' and b'' are the central differences of b (away from the knots, where
  // b''' jumps).
  const SpeedSpline wavy({0.0, 0.4, 0.1, 0.9, 0.3, 0.7, 0.05, 0.2});
  for (const double s : {0.03, 0.31, 0.55, 0.77, 0.97}) {
    const double h = 1e-5;
    double v0 = 0.0, d0 = 0.0, dd0 = 0.0, vp = 0.0, dp = 0.0, ddp = 0.0, vm = 0.0, dm = 0.0,
           ddm = 0.0;
    wavy.evaluate(s, v0, d0, dd0);
    wavy.evaluate(s + h, vp, dp, ddp);
    wavy.evaluate(s - h, vm, dm, ddm);
    EXPECT_NEAR(d0, (vp - vm) / (2.0 * h), 1e-8) << s;
    EXPECT_NEAR(dd0, (dp - dm) / (2.0 * h), 1e-6) << s;
  }
}

TEST(SpeedSpline, RejectsBadControlPoints) {
  const auto message = [](std::vector<double> c) {
    try {
      const SpeedSpline s(std::move(c));
      return std::string("no error");
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
  };
  EXPECT_EQ(message({1.0, 2.0, 3.0}), "SpeedSpline: expected at least 4 control points, got 3");
  EXPECT_EQ(message({0.0, 1.0, -1.0, 0.0}),
            "SpeedSpline: expected control point 2 finite and > 0, got -1.000000");
  EXPECT_EQ(message({0.0, 1.0, 1.0, std::nan("")}),
            "SpeedSpline: expected control point 3 finite and >= 0, got nan");
  EXPECT_EQ(message({0.0, 0.0, 1.0, 0.0}),
            "SpeedSpline: expected control point 1 finite and > 0, got 0.000000");
  const auto with_breaks = [](std::vector<double> b) {
    try {
      const SpeedSpline s({0.0, 1.0, 1.0, 1.0, 0.0}, std::move(b));
      return std::string("no error");
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
  };
  EXPECT_EQ(with_breaks({0.0, 1.0}),
            "SpeedSpline: expected 3 span boundaries (control points - 2), got 2");
  EXPECT_EQ(with_breaks({0.0, 0.5, 0.9}),
            "SpeedSpline: expected span boundaries from 0 to 1, got 0.000000 to 0.900000");
  EXPECT_EQ(with_breaks({0.0, 0.0, 1.0}),
            "SpeedSpline: expected increasing span boundaries, got 0.000000 after 0.000000");
  EXPECT_EQ(with_breaks({0.0, 0.4, 1.0}), "no error");
}

TEST(RetimeSpeedSpline, ConstantSpeedIsUniformInTime) {
  const Trajectory path = wave_path();
  const double c = 0.09;  // sdot = 0.3 / s: the path takes 1 / 0.3 s
  RetimeOptions o;
  o.start_path_speed = o.end_path_speed = std::sqrt(c);
  o.grid_intervals = 50;
  o.sample_period = 0.008;
  const RetimeResult r = retime_with_speed_spline(path, o, SpeedSpline(std::vector<double>(9, c)));
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_NEAR(r.stats.duration, 1.0 / 0.3, 1e-13);
  for (std::size_t k = 0; k < path.waypoints.size(); ++k) {
    EXPECT_NEAR(*r.trajectory.waypoints[k].t, (k / 4.0) / 0.3, 1e-13) << k;
  }
  ASSERT_EQ(r.grid_b.size(), 51u);
  EXPECT_DOUBLE_EQ(r.grid_b[17], c);
  // servoj rows: q(s = 0.3 t).
  const JointSpline spline = retime_path_spline(path, KnotSpacing::kUniform);
  JointVector q, dq, ddq;
  ASSERT_GT(r.samples.waypoints.size(), 400u);
  for (std::size_t k = 0; k + 1 < r.samples.waypoints.size(); ++k) {
    const Waypoint& w = r.samples.waypoints[k];
    spline.evaluate(std::min(0.3 * *w.t, 1.0), q, dq, ddq);
    ASSERT_LT((*w.q - q).cwiseAbs().maxCoeff(), 1e-12) << k;
  }
}

TEST(RetimeSpeedSpline, RestToRestSineLaw) {
  // b = k s (1 - s): sddot = k (1 - 2 s) / 2, and t(s) = 2 asin(sqrt(s)) / sqrt(k), s(t) =
  // sin^2(sqrt(k) t / 2), duration pi / sqrt(k). Both ends at rest (b = 0), where the clock
  // integrates in u = sqrt(distance from the end).
  const Trajectory path = wave_path();
  const double k = 0.5;
  RetimeOptions o;
  o.grid_intervals = 100;
  o.sample_period = 0.001;
  o.max_jerk = JointVector::Constant(1000.0);
  for (const int m : {8, 23, 9}) {
    SCOPED_TRACE(m);
    // M = 9: the uneven spans.
    const std::vector<double> breaks = m == 9 ? kUneven : std::vector<double>{};
    const RetimeResult r = retime_with_speed_spline(
        path, o, SpeedSpline(quadratic_control(m, 0.0, k, -k, breaks), breaks));
    ASSERT_TRUE(r.ok()) << r.message;
    const double rk = std::sqrt(k);
    EXPECT_NEAR(r.stats.duration, M_PI / rk, 1e-11);
    for (std::size_t w = 0; w < path.waypoints.size(); ++w) {
      const double s = w / 4.0;
      EXPECT_NEAR(*r.trajectory.waypoints[w].t, 2.0 * std::asin(std::sqrt(s)) / rk, 1e-11) << w;
    }
    const JointSpline spline = retime_path_spline(path, KnotSpacing::kUniform);
    JointVector q, dq, ddq;
    double worst = 0.0;
    for (const Waypoint& w : r.samples.waypoints) {
      const double t = std::min(*w.t, r.stats.duration);
      const double s = std::pow(std::sin(rk * t / 2.0), 2);
      spline.evaluate(s, q, dq, ddq);
      worst = std::max(worst, (*w.q - q).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst, 1e-11);
    // The joint speed and acceleration in closed form at the 1 kHz samples:
    // qdot = q' sdot, qddot = q'' b + q' b' / 2, with b' = k (1 - 2 s).
    double v = 0.0, a = 0.0;
    for (const Waypoint& w : r.samples.waypoints) {
      const double t = std::min(*w.t, r.stats.duration);
      const double s = std::pow(std::sin(rk * t / 2.0), 2);
      spline.evaluate(s, q, dq, ddq);
      const double b = k * s * (1.0 - s);
      v = std::max(v, (dq.array().abs() * std::sqrt(b) / o.max_velocity.array()).maxCoeff());
      a = std::max(a, ((ddq.array() * b + dq.array() * (0.5 * k * (1.0 - 2.0 * s))).abs() /
                       o.max_acceleration.array())
                          .maxCoeff());
    }
    EXPECT_NEAR(r.stats.max_velocity_ratio_1khz, v, 1e-9);
    EXPECT_NEAR(r.stats.max_acceleration_ratio_1khz, a, 1e-9);
    // The dense figures see at least what the 1 kHz samples see.
    EXPECT_GE(r.stats.max_velocity_ratio, r.stats.max_velocity_ratio_1khz);
    EXPECT_GE(r.stats.max_acceleration_ratio, r.stats.max_acceleration_ratio_1khz);
    // Continuous acceleration: the change over 1 ms is bounded (no steps at grid points).
    EXPECT_GT(r.stats.max_jerk_ratio_1khz, 0.0);
    EXPECT_LT(r.stats.max_jerk_ratio_1khz, 0.01);
  }
}

TEST(RetimeSpeedSpline, EndsMustBeTheBoundarySpeeds) {
  RetimeOptions o;
  o.grid_intervals = 20;
  const RetimeResult r =
      retime_with_speed_spline(wave_path(), o, SpeedSpline({0.25, 0.3, 0.3, 0.3, 0.0}));
  EXPECT_EQ(r.status, RetimeStatus::kInvalidInput);
  EXPECT_EQ(r.message, "profile: b at the start is 0.25, expected start_path_speed^2 = 0");
  o.start_path_speed = 0.5;
  o.end_path_speed = 0.1;
  const RetimeResult e =
      retime_with_speed_spline(wave_path(), o, SpeedSpline({0.25, 0.3, 0.3, 0.3, 0.0}));
  EXPECT_EQ(e.message, "profile: b at the end is 0, expected end_path_speed^2 = 0.01");
}

}  // namespace
}  // namespace urcam
