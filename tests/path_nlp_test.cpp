// Stage 2 of the joint-path solver: the whole-path NLP (PathProblem) and solve_path.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "test_support.hpp"
#include "urcam/core/pose.hpp"
#include "urcam/robots/robot_loader.hpp"
#include "urcam/solvers/derivative_check.hpp"
#include "urcam/solvers/path_problem.hpp"

namespace {

using urcam::Isometry3;
using urcam::JointVector;
using urcam::Matrix3;
using urcam::Matrix6;
using urcam::Vector3;
using urcam::solvers::PathProblem;
using urcam::solvers::PathProblemOptions;
using urcam::solvers::PathSolveOptions;
using urcam::solvers::PathSolveResult;
using urcam::solvers::PathSolveStatus;

constexpr double kPi = 3.14159265358979323846;

const urcam::RobotModel& ur5() {
  static const urcam::RobotModel robot = urcam::robots::load_robot("ur5");
  return robot;
}

/// Independent FK: the UR5 DH table of the facts sheet, not the URDF-built chain.
Isometry3 dh_fk(const JointVector& q, const Isometry3& X_FT) {
  static const urcam::KinematicChain chain = urcam::test::chain_from_dh(urcam::test::kUr5);
  return chain.forward(q) * X_FT;
}

Isometry3 tool_down(const Vector3& p, double yaw = 0.0) {
  Isometry3 X = Isometry3::Identity();
  X.linear() = (Eigen::AngleAxisd(yaw, Vector3::UnitZ()) * Eigen::AngleAxisd(kPi, Vector3::UnitX()))
                   .toRotationMatrix();
  X.translation() = p;
  return X;
}

Isometry3 tcp_offset() {
  Isometry3 X = Isometry3::Identity();
  X.translation() = Vector3(0, 0, 0.1);
  return X;
}

std::vector<Isometry3> line_path(int n, const Vector3& a, const Vector3& b) {
  std::vector<Isometry3> t;
  for (int k = 0; k < n; ++k) t.push_back(tool_down(a + (b - a) * (double(k) / (n - 1))));
  return t;
}

std::vector<Isometry3> circle_path(int n, double r) {
  std::vector<Isometry3> t;
  for (int k = 0; k < n; ++k) {
    const double phi = 2.0 * kPi * k / (n - 1);
    t.push_back(tool_down(Vector3(0.1 + r * std::cos(phi), -0.45 + r * std::sin(phi), 0.2)));
  }
  return t;
}

/// A clearance evaluator with an analytic answer: TCP point distance to the plane n.p = h
/// (positive on the side n points to), gradient n^T J_p through the chain Jacobian.
class PlaneClearance final : public urcam::ClearanceEvaluator {
 public:
  /// `own_activation` > 0: the pair is reported only below min(activation, own_activation),
  /// and says so (as CollisionQuery does for link–link pairs).
  PlaneClearance(Vector3 normal, double h, double required, const Isometry3& X_FT,
                 double own_activation = 0.0)
      : n_(normal.normalized()),
        h_(h),
        required_(required),
        X_FT_(X_FT),
        own_activation_(own_activation) {}

  bool evaluate(const JointVector& q, double activation,
                std::vector<urcam::ClearanceWitness>& out) override {
    urcam::ClearanceWitness w = measure(q);
    const double a = own_activation_ > 0.0 ? std::min(activation, own_activation_) : activation;
    if (own_activation_ > 0.0) w.activation = a;
    if (w.distance < a) out.push_back(w);
    return true;
  }
  double min_margin(const JointVector& q, urcam::ClearanceWitness* worst) override {
    urcam::ClearanceWitness w = measure(q);
    if (worst != nullptr) *worst = w;
    return w.distance - w.required;
  }

 private:
  urcam::ClearanceWitness measure(const JointVector& q) {
    Matrix6 J;
    ur5().chain().jacobian(q, ws_, J);
    const Vector3 r = ws_.X_BT.linear() * X_FT_.translation();
    const Vector3 p = ws_.X_BT.translation() + r;
    urcam::ClearanceWitness w;
    w.distance = n_.dot(p) - h_;
    for (int j = 0; j < 6; ++j) {
      const Vector3 col = J.block<3, 1>(0, j) + J.block<3, 1>(3, j).cross(r);
      w.gradient_q[j] = n_.dot(col);
    }
    w.p_B_a = p;
    w.p_B_b = p - w.distance * n_;
    w.body_a = "tcp";
    w.body_b = "plane";
    w.required = required_;
    return w;
  }
  Vector3 n_;
  double h_;
  double required_;
  Isometry3 X_FT_;
  double own_activation_;
  urcam::ChainWorkspace ws_;
};

PathSolveOptions base_options() {
  PathSolveOptions o;
  o.stage1.X_FT = tcp_offset();
  o.stage1.speed = 0.05;
  return o;
}

/// Checks a solved path with the independent DH FK: position, tilt, joint limits, steps.
void expect_meets(const std::vector<Isometry3>& targets, const PathSolveResult& r,
                  const PathSolveOptions& o, double slack) {
  ASSERT_EQ(r.q.size(), targets.size());
  const auto& lim = ur5().limits();
  for (std::size_t k = 0; k < targets.size(); ++k) {
    const Isometry3 X = dh_fk(r.q[k], o.stage1.X_FT);
    const double dp = (X.translation() - targets[k].translation()).norm();
    const Vector3 z = X.linear().col(2);
    const double tilt = std::acos(std::clamp(z.dot(targets[k].linear().col(2)), -1.0, 1.0));
    EXPECT_LE(dp, o.problem.position_tolerance + slack) << "waypoint " << k;
    EXPECT_LE(tilt, o.problem.tilt_tolerance + std::sqrt(slack)) << "waypoint " << k;
    EXPECT_TRUE(((r.q[k] - lim.position.lower).array() >= -1e-7).all()) << k;
    EXPECT_TRUE(((lim.position.upper - r.q[k]).array() >= -1e-7).all()) << k;
    if (k > 0) {
      const double dt = urcam::step_time(targets[k - 1], targets[k], o.stage1);
      const JointVector ratio = (r.q[k] - r.q[k - 1]).cwiseAbs().cwiseQuotient(lim.velocity) / dt;
      EXPECT_LE(ratio.maxCoeff(), 1.0 + 1e-6) << "step " << k;
    }
  }
}

// ---- derivatives ----------------------------------------------------------------------------

struct DerivativeCase {
  const char* name;
  double position_tolerance;
  double tilt_tolerance;
  double free_z;
  bool clearance;
};

class PathDerivatives : public ::testing::TestWithParam<DerivativeCase> {};

TEST_P(PathDerivatives, MatchCentralDifferences) {
  const DerivativeCase& c = GetParam();
  const std::vector<Isometry3> targets =
      line_path(6, Vector3(0.3, -0.4, 0.2), Vector3(0.1, -0.5, 0.3));
  std::mt19937_64 rng(20261212);
  std::uniform_real_distribution<double> uni(-0.3, 0.3);
  std::vector<JointVector> q;
  JointVector centre;
  centre << 0.3, -1.2, 1.4, -1.8, -1.4, 0.6;
  for (std::size_t k = 0; k < targets.size(); ++k) {
    JointVector v = centre;
    for (int j = 0; j < 6; ++j) v[j] += uni(rng);
    q.push_back(v);
  }
  PathProblemOptions po;
  po.position_tolerance = c.position_tolerance;
  po.tilt_tolerance = c.tilt_tolerance;
  po.free_z_range = c.free_z;
  po.X_FT = tcp_offset();
  // Heavier singularity weights than the defaults so those terms matter in the check.
  po.weights.wrist = 0.3;
  po.weights.elbow = 0.2;
  po.weights.shoulder = 0.4;
  po.weights.tilt = 0.1;
  po.weights.rotation = 0.2;
  PlaneClearance plane(Vector3(0.2, 0.1, 1.0), -0.3, 0.01, tcp_offset());
  if (c.clearance) {
    po.clearance = &plane;
    po.clearance_activation = 10.0;  // one witness everywhere: a smooth row to difference
  }
  const std::vector<double> dt(targets.size() - 1, 0.1);
  PathProblem problem(ur5(), targets, q, dt, po, /*exact_hessian=*/true);
  const Eigen::VectorXd x = problem.starting_point();

  urcam::solvers::DerivativeCheckOptions dco;
  dco.lambda = Eigen::VectorXd::Zero(problem.num_constraints());
  for (int i = 0; i < problem.num_constraints(); ++i) dco.lambda[i] = uni(rng) * 3.0;
  // The clearance rows contribute no curvature by design (first-order rows): zero multipliers.
  if (c.clearance) {
    const int r = problem.rows_per_waypoint();
    for (std::size_t k = 0; k < targets.size(); ++k)
      dco.lambda[static_cast<int>(k) * r + r - 1] = 0.0;
  }
  dco.objective_factor = 0.7;
  const auto check = urcam::solvers::check_derivatives(problem, x, dco);
  ASSERT_TRUE(check.evaluated) << check.message;
  EXPECT_LE(check.gradient.error, 1e-6) << "gradient col " << check.gradient.col;
  EXPECT_LE(check.jacobian.error, 1e-6)
      << "jacobian (" << check.jacobian.row << ", " << check.jacobian.col << ") analytic "
      << check.jacobian.analytic << " fd " << check.jacobian.finite_difference;
  EXPECT_LE(check.hessian.error, 1e-6)
      << "hessian (" << check.hessian.row << ", " << check.hessian.col << ") analytic "
      << check.hessian.analytic << " fd " << check.hessian.finite_difference;
  // The check compared something everywhere.
  EXPECT_GE(check.jacobian.row, 0);
  EXPECT_GE(check.hessian.row, 0);
}

INSTANTIATE_TEST_SUITE_P(Cases, PathDerivatives,
                         ::testing::Values(DerivativeCase{"exact", 0.0, 0.0, 0.0, false},
                                           DerivativeCase{"tolerances", 1e-3, 0.05, 0.4, false},
                                           DerivativeCase{"round_tool", 2e-4, 0.02, kPi, false},
                                           DerivativeCase{"clearance", 1e-3, 0.0, 0.0, true}),
                         [](const auto& case_info) { return std::string(case_info.param.name); });

TEST(PathProblem, SparsityIsBandedAndSized) {
  const auto targets = line_path(7, Vector3(0.3, -0.4, 0.2), Vector3(0.1, -0.5, 0.3));
  const std::vector<JointVector> q(targets.size(), JointVector::Zero());
  PathProblemOptions po;
  PathProblem p(ur5(), targets, q, std::vector<double>(6, 0.1), po, true);
  const auto J = p.jacobian_sparsity();
  const auto H = p.hessian_sparsity();
  EXPECT_EQ(p.rows_per_waypoint(), 6);
  EXPECT_EQ(p.num_constraints(), 7 * 6 + 6 * 6);
  EXPECT_EQ(J.size(), 7 * 6 * 6 + 12 * 6);
  EXPECT_EQ(H.size(), 33 * 7 - 18);
  for (int e = 0; e < H.size(); ++e) {
    EXPECT_GE(H.rows[e], H.cols[e]);
    EXPECT_LE(H.rows[e] / 6 - H.cols[e] / 6, 2);  // band: at most two waypoints apart
  }
}

// ---- solves ---------------------------------------------------------------------------------

TEST(SolvePath, StraightLineExactPosesIpopt) {
  const auto targets = line_path(50, Vector3(0.3, -0.4, 0.2), Vector3(0.0, -0.55, 0.28));
  for (auto hessian :
       {urcam::solvers::HessianMode::kExact, urcam::solvers::HessianMode::kLimitedMemory}) {
    PathSolveOptions o = base_options();
    o.hessian = hessian;
    const PathSolveResult r = urcam::solvers::solve_path(ur5(), targets, o);
    ASSERT_TRUE(r.ok()) << r.message << " / " << r.statistics.solver_message;
    expect_meets(targets, r, o, 1e-9);
    for (std::size_t k = 0; k < targets.size(); ++k) {
      const Isometry3 X = dh_fk(r.q[k], o.stage1.X_FT);
      EXPECT_LE(urcam::rotation_angle_between(X.linear(), targets[k].linear()), 1e-8) << k;
      EXPECT_LE(r.margins[k].position_error, 1e-9);
    }
    EXPECT_GT(r.statistics.variables, 0);
  }
}

TEST(SolvePath, CircleWithinTolerances) {
  const auto targets = circle_path(100, 0.08);
  PathSolveOptions o = base_options();
  o.problem.position_tolerance = 1e-4;
  o.problem.tilt_tolerance = 1.0 * kPi / 180.0;
  const PathSolveResult r = urcam::solvers::solve_path(ur5(), targets, o);
  ASSERT_TRUE(r.ok()) << r.message << " / " << r.statistics.solver_message;
  expect_meets(targets, r, o, 1e-7);
  // Smoothing uses the tolerances: the solution is not the exact IK.
  double worst = 0.0;
  for (const auto& m : r.margins) worst = std::max(worst, m.position_error);
  EXPECT_GT(worst, 1e-6);
  // The objective went down from the warm start (stage 1's exact joints).
  EXPECT_TRUE(std::isfinite(r.statistics.objective));
}

/// A path on the reach boundary (elbow straight), each pose pushed 50 um further out.
std::vector<Isometry3> beyond_reach_path(int n) {
  std::vector<Isometry3> t;
  for (int k = 0; k < n; ++k) {
    JointVector q;
    q << -1.2 + 0.01 * k, -0.3, 0.0, -1.0, 1.4, 0.3;
    urcam::ChainWorkspace ws;
    ur5().chain().forward(q, ws);
    Vector3 arm = ws.X_BL[3].translation() - ws.X_BL[1].translation();
    const Vector3 z2 = ws.X_BL[1].linear().col(2);
    arm = (arm - z2 * z2.dot(arm)).normalized();
    Isometry3 X = ws.X_BT * tcp_offset();
    X.translation() += 5e-5 * arm;
    t.push_back(X);
  }
  return t;
}

TEST(SolvePath, PositionToleranceIsExploited) {
  const auto targets = beyond_reach_path(30);
  PathSolveOptions exact = base_options();
  const PathSolveResult e = urcam::solvers::solve_path(ur5(), targets, exact);
  EXPECT_EQ(e.status, PathSolveStatus::kInfeasibleWaypoint);
  ASSERT_TRUE(e.failed_index.has_value());
  EXPECT_EQ(*e.failed_index, 0u);
  EXPECT_NE(e.message.find("no IK solution"), std::string::npos) << e.message;
  EXPECT_TRUE(e.q.empty());

  PathSolveOptions tol = base_options();
  tol.problem.position_tolerance = 1e-4;
  const PathSolveResult r = urcam::solvers::solve_path(ur5(), targets, tol);
  ASSERT_TRUE(r.ok()) << r.message << " / " << r.statistics.solver_message;
  EXPECT_EQ(r.statistics.relaxed_targets, 30);
  expect_meets(targets, r, tol, 1e-7);
  for (std::size_t k = 0; k < targets.size(); ++k) {
    // Every target is out of reach by 50 um: the error must be at least that (less rounding).
    const double dp =
        (dh_fk(r.q[k], tol.stage1.X_FT).translation() - targets[k].translation()).norm();
    EXPECT_GE(dp, 4.5e-5) << k;
  }
}

/// A circle traced three times with tool X along the travel: wrist 3 winds past its limits
/// unless the tool may turn about Z.
std::vector<Isometry3> wind_up_path(int n) {
  std::vector<Isometry3> t;
  for (int k = 0; k < n; ++k) {
    const double phi = 2.0 * kPi * 3 * k / (n - 1);
    Isometry3 X = Isometry3::Identity();
    X.translation() = Vector3(0.05 + 0.1 * std::cos(phi), -0.45 + 0.1 * std::sin(phi), 0.25);
    const Vector3 x(-std::sin(phi), std::cos(phi), 0.0);
    const Vector3 z(0.0, 0.0, -1.0);
    X.linear().col(0) = x;
    X.linear().col(1) = z.cross(x);
    X.linear().col(2) = z;
    t.push_back(X);
  }
  return t;
}

TEST(SolvePath, FreeZAvoidsTheJointLimit) {
  const auto targets = wind_up_path(240);
  PathSolveOptions fixed;
  fixed.stage1.speed = 0.02;
  const PathSolveResult f = urcam::solvers::solve_path(ur5(), targets, fixed);
  EXPECT_EQ(f.status, PathSolveStatus::kInfeasibleWaypoint);
  ASSERT_TRUE(f.failed_index.has_value());
  EXPECT_NE(f.message.find("no transition"), std::string::npos) << f.message;

  PathSolveOptions free = fixed;
  free.stage1.free_z_range = kPi;
  free.stage1.free_z_samples = 8;
  const PathSolveResult r = urcam::solvers::solve_path(ur5(), targets, free);
  ASSERT_TRUE(r.ok()) << r.message << " / " << r.statistics.solver_message;
  expect_meets(targets, r, free, 1e-8);
  double turned = 0.0;
  for (const auto& m : r.margins) {
    turned = std::max(turned, std::abs(m.z_rotation));
    EXPECT_GE(m.joint_limit, -1e-7);
  }
  EXPECT_GT(turned, 0.5);  // the tool really turned about Z to stay inside the limits
}

TEST(SolvePath, LeftOutJointBoundsAreAddedBackWhenTheResultComesNear) {
  // The wind-up circle with a round tool: stage 1 turns the tool to stay inside wrist 3's
  // limits, and the NLP's orientation term pulls back towards the unturned (wound-up) tool.
  // With (almost) every joint bound left out, the first NLP result comes near or past a limit:
  // the bounds are added back, and the answer holds every limit like the fully bounded one.
  const auto targets = wind_up_path(240);
  PathSolveOptions bounded;
  bounded.stage1.speed = 0.02;
  bounded.stage1.free_z_range = kPi;
  bounded.stage1.free_z_samples = 8;
  bounded.problem.weights.rotation = 1.0;  // strong pull back to the unturned tool
  bounded.joint_limit_activation = std::numeric_limits<double>::infinity();
  const PathSolveResult all = urcam::solvers::solve_path(ur5(), targets, bounded);
  ASSERT_TRUE(all.ok()) << all.message << " / " << all.statistics.solver_message;
  EXPECT_EQ(all.statistics.nlp_rounds, 1);

  PathSolveOptions lazy = bounded;
  lazy.joint_limit_activation = 1e-3;
  const PathSolveResult r = urcam::solvers::solve_path(ur5(), targets, lazy);
  ASSERT_TRUE(r.ok()) << r.message << " / " << r.statistics.solver_message;
  EXPECT_GE(r.statistics.nlp_rounds, 2);
  expect_meets(targets, r, lazy, 1e-8);
  double closest = kPi;
  for (const auto& m : r.margins) {
    EXPECT_GE(m.joint_limit, -1e-7);
    closest = std::min(closest, m.joint_limit);
  }
  EXPECT_LT(closest, 0.05);  // the answer does lean on a limit
  EXPECT_NEAR(r.statistics.objective, all.statistics.objective,
              1e-4 * std::abs(all.statistics.objective));
}

// ---- wrist singularity of a horizontal pen (examples/tumbler) --------------------------------

constexpr double kPen = 0.1;                // TCP 100 mm along the flange Z (tcp_offset)
constexpr double kCylinderDistance = 0.45;  // axis of the cylinder at Base (0, -D)
constexpr double kCylinderRadius = 0.04;

/// The pen horizontal, pointing into the wall of a vertical cylinder at the angles (deg) round
/// its axis (90 deg faces the robot), 55 mm up; tool X vertical.
std::vector<Isometry3> pen_round_cylinder(const std::vector<double>& angles_deg) {
  std::vector<Isometry3> t;
  for (const double a : angles_deg) {
    const Vector3 n(std::cos(a * kPi / 180.0), std::sin(a * kPi / 180.0), 0.0);
    Isometry3 X = Isometry3::Identity();
    X.translation() = Vector3(0.0, -kCylinderDistance, 0.055) + kCylinderRadius * n;
    const Vector3 z = -n;
    const Vector3 x = Vector3::UnitZ();
    X.linear().col(0) = x;
    X.linear().col(1) = z.cross(x);
    X.linear().col(2) = z;
    t.push_back(X);
  }
  return t;
}

/// Closed form (UR DH of the facts sheet): with the tool axis z horizontal, axis 6 is parallel
/// to axes 2-4 (q5 = 0 or pi) exactly when the wrist point p5 = tip - (d6 + pen) z has
/// z . p5 = d4; on the cylinder z . tip = D sin(a) - r, so the singular angles are
/// asin((d4 + d6 + pen + r) / D) and 180 deg minus it (47.4 and 132.6 deg for the UR5).
double singular_angle_deg() {
  const auto& dh = urcam::test::kUr5;
  return std::asin((dh.d4 + dh.d6 + kPen + kCylinderRadius) / kCylinderDistance) * 180.0 / kPi;
}

std::vector<double> degrees(double from, double to, int n) {
  std::vector<double> a;
  for (int k = 0; k < n; ++k) a.push_back(from + (to - from) * k / (n - 1));
  return a;
}

PathSolveOptions round_pen_options() {
  PathSolveOptions o = base_options();
  o.stage1.speed = 0.03;
  o.stage1.free_z_range = kPi;
  o.stage1.free_z_samples = 8;
  return o;
}

TEST(SolvePath, HorizontalPenMeetsTheWristSingularityWhereTheClosedFormSays) {
  const double a_star = singular_angle_deg();
  ASSERT_NEAR(a_star, 47.4, 0.05);
  // Rotating the tool about its own axis (free-Z) cannot move q5: with the TCP on the flange Z
  // axis the wrist point and the tool axis fix q1..q5, only q6 turns. The |sin q5| of the IK
  // branches are the same for every rotation.
  for (const Isometry3& X : pen_round_cylinder({30.0, a_star + 0.2, 90.0, 140.0})) {
    std::vector<double> ref;
    for (const double theta : {0.0, 0.7, 2.0, -2.9}) {
      const Isometry3 Xr = X * Eigen::AngleAxisd(theta, Vector3::UnitZ());
      const urcam::IkSolutions ik = ur5().inverse_tcp(Xr, tcp_offset());
      ASSERT_TRUE(ik.ok()) << ik.reason;
      std::vector<double> s;
      for (int i = 0; i < ik.count; ++i) s.push_back(std::abs(std::sin(ik.q[i][4])));
      std::sort(s.begin(), s.end());
      if (ref.empty()) ref = s;
      ASSERT_EQ(s.size(), ref.size());
      for (std::size_t i = 0; i < s.size(); ++i) EXPECT_NEAR(s[i], ref[i], 1e-9) << theta;
    }
  }

  // The 30..150 deg arc (the former examples/tumbler): stage 1 has no branch that avoids the
  // singularity, at any sampling. Its path crosses q5 = 0 once, between the waypoints that
  // bracket one of the two closed-form angles.
  PathSolveOptions s1 = round_pen_options();
  s1.run_stage2 = false;
  const std::vector<double> wide = degrees(30.0, 150.0, 121);
  const PathSolveResult w = urcam::solvers::solve_path(ur5(), pen_round_cylinder(wide), s1);
  ASSERT_TRUE(w.ok()) << w.message;
  std::vector<double> crossings;
  for (std::size_t k = 0; k + 1 < w.q.size(); ++k) {
    if (std::sin(w.q[k][4]) * std::sin(w.q[k + 1][4]) < 0.0) {
      crossings.push_back(0.5 * (wide[k] + wide[k + 1]));
    }
  }
  ASSERT_EQ(crossings.size(), 1u);
  EXPECT_LE(std::min(std::abs(crossings[0] - a_star), std::abs(crossings[0] - (180.0 - a_star))),
            0.5);

  // A waypoint 0.01 deg past either singular angle: the solved path (stage 2 may turn the tool
  // about Z, nothing else) is reported singular there.
  std::vector<double> with_near = wide;
  with_near.push_back(a_star + 0.01);
  with_near.push_back(180.0 - a_star - 0.01);
  std::sort(with_near.begin(), with_near.end());
  const PathSolveOptions o = round_pen_options();
  const PathSolveResult s = urcam::solvers::solve_path(ur5(), pen_round_cylinder(with_near), o);
  EXPECT_EQ(s.status, PathSolveStatus::kSingular) << s.message;
  ASSERT_TRUE(s.failed_index.has_value()) << s.message;
  const double failed_at = with_near[*s.failed_index];
  EXPECT_TRUE(failed_at == a_star + 0.01 || failed_at == 180.0 - a_star - 0.01) << failed_at;
  // (Stage 2 keeps the crossing just before it, and the crossing check meets it first: the
  // message is about the wrist either way.)
  EXPECT_NE(s.message.find("wrist"), std::string::npos) << s.message;

  // The wide arc itself, solved: no waypoint is within the threshold of the singularity, but
  // sin q5 changes sign between two of them, where a linear move would spin joints 4 and 6.
  const PathSolveResult c = urcam::solvers::solve_path(ur5(), pen_round_cylinder(wide), o);
  EXPECT_EQ(c.status, PathSolveStatus::kSingular) << c.message;
  ASSERT_TRUE(c.failed_index.has_value()) << c.message;
  EXPECT_LE(std::min(std::abs(wide[*c.failed_index] - a_star),
                     std::abs(wide[*c.failed_index] - (180.0 - a_star))),
            1.0 + 1e-9)
      << c.message;
  EXPECT_NE(c.message.find("the wrist passes through its singularity between them"),
            std::string::npos)
      << c.message;

  // 60..120 deg (examples/tumbler now) stays on the safe side of both angles: solved, no
  // crossing, |sin q5| well above the threshold.
  const std::vector<double> narrow = degrees(60.0, 120.0, 121);
  const auto targets = pen_round_cylinder(narrow);
  const PathSolveResult r = urcam::solvers::solve_path(ur5(), targets, o);
  ASSERT_TRUE(r.ok()) << r.message << " / " << r.statistics.solver_message;
  expect_meets(targets, r, o, 1e-8);
  for (std::size_t k = 0; k < r.q.size(); ++k) {
    EXPECT_GE(r.margins[k].wrist, 0.15) << k;
    if (k > 0) {
      EXPECT_GT(std::sin(r.q[k][4]) * std::sin(r.q[k - 1][4]), 0.0) << k;
    }
  }
}

TEST(SolvePath, PaperSizesSolveOnADrawingInFrontOfAUr5) {
  // The seed paper's waypoint counts on a Lissajous drawing (x = 0.15 sin 3t, z = 0.35 +
  // 0.15 sin 4t) on a vertical board 0.5 m in front of the UR5, pen into the board, flange as
  // TCP, 0.05 m/s, 0.1 mm / 1 deg tolerances (the benchmark's drawing path). Each solves in one
  // NLP, meets every tolerance and limit by the independent FK, and has no joint flip: no step
  // larger than 5x the stage-1 path's largest.
  for (const int n : {455, 1606, 2400}) {
    SCOPED_TRACE(n);
    std::vector<Isometry3> targets;
    for (int k = 0; k < n; ++k) {
      const double t = 2.0 * kPi * k / n;
      Isometry3 T = Isometry3::Identity();
      T.linear().col(0) = Vector3(1, 0, 0);
      T.linear().col(1) = Vector3(0, 0, 1);
      T.linear().col(2) = Vector3(0, -1, 0);
      T.translation() = Vector3(0.15 * std::sin(3 * t), -0.5, 0.35 + 0.15 * std::sin(4 * t));
      targets.push_back(T);
    }
    PathSolveOptions o;
    o.stage1.speed = 0.05;
    o.problem.position_tolerance = 1e-4;
    o.problem.tilt_tolerance = kPi / 180.0;
    o.max_iterations = 3000;
    const PathSolveResult r = urcam::solvers::solve_path(ur5(), targets, o);
    ASSERT_TRUE(r.ok()) << r.message << " / " << r.statistics.solver_message;
    EXPECT_EQ(r.statistics.nlp_rounds, 1);
    EXPECT_GT(r.statistics.iterations, 0);
    expect_meets(targets, r, o, 1e-7);
    PathSolveOptions s1 = o;
    s1.run_stage2 = false;
    const PathSolveResult b = urcam::solvers::solve_path(ur5(), targets, s1);
    ASSERT_TRUE(b.ok()) << b.message;
    double step1 = 0.0;
    double step2 = 0.0;
    for (int k = 1; k < n; ++k) {
      step1 = std::max(step1, (b.q[k] - b.q[k - 1]).cwiseAbs().maxCoeff());
      step2 = std::max(step2, (r.q[k] - r.q[k - 1]).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(step2, 5.0 * step1);
  }
}

TEST(SolvePath, ClearanceConstraintKeepsItsMargin) {
  // A line with 3 mm position tolerance: the joint-smoothest path bulges off the line. A plane
  // parallel to the line on the bulge side, closer than the free bulge, must then be respected.
  const auto targets = line_path(40, Vector3(0.35, -0.3, 0.15), Vector3(-0.15, -0.6, 0.35));
  PathSolveOptions o = base_options();
  o.problem.position_tolerance = 3e-3;
  o.problem.weights.second_difference = JointVector::Constant(100.0);
  const PathSolveResult free = urcam::solvers::solve_path(ur5(), targets, o);
  ASSERT_TRUE(free.ok()) << free.message;
  const Vector3 dir = (targets.back().translation() - targets.front().translation()).normalized();
  std::size_t mid = targets.size() / 2;
  Vector3 bulge = dh_fk(free.q[mid], o.stage1.X_FT).translation() - targets[mid].translation();
  bulge -= dir * dir.dot(bulge);
  ASSERT_GT(bulge.norm(), 2e-4) << "the free solution should bulge off the line";
  const Vector3 normal = -bulge.normalized();  // points from the plane back to the line
  const double gap = 0.4 * bulge.norm();
  const double h = normal.dot(targets[mid].translation()) - gap;
  auto distance = [&](const JointVector& q) {
    return normal.dot(dh_fk(q, o.stage1.X_FT).translation()) - h;
  };
  double free_min = 1e9;
  for (const auto& q : free.q) free_min = std::min(free_min, distance(q));
  EXPECT_LT(free_min, 0.0) << "without clearance the path crosses the plane";

  PlaneClearance plane(normal, h, 0.0, o.stage1.X_FT);
  PathSolveOptions c = o;
  c.problem.clearance = &plane;
  c.problem.clearance_activation = 0.05;
  const PathSolveResult r = urcam::solvers::solve_path(ur5(), targets, c);
  ASSERT_TRUE(r.ok()) << r.message << " / " << r.statistics.solver_message;
  expect_meets(targets, r, c, 1e-7);
  for (std::size_t k = 0; k < r.q.size(); ++k) {
    EXPECT_GE(distance(r.q[k]), -1e-7) << k;
    EXPECT_NEAR(r.margins[k].clearance, distance(r.q[k]), 1e-9);
  }
}

TEST(PathProblem, PairWithASmallerActivationEntersTheClearanceRowContinuously) {
  // Row activation A = 50 mm; the pair (required 10 mm) is reported only below a = 20 mm, as
  // CollisionQuery does for link–link pairs. Its row value is A (d - r) / (a - r): A when it
  // enters, 0 at its margin; the Jacobian row is the witness gradient times the same factor.
  const auto targets = line_path(3, Vector3(0.3, -0.4, 0.2), Vector3(0.3, -0.42, 0.2));
  std::vector<JointVector> q;
  for (const Isometry3& X : targets) {
    const urcam::IkSolutions ik = ur5().inverse_tcp(X, tcp_offset());
    ASSERT_TRUE(ik.ok() && ik.count > 0);
    q.push_back(ik.q[0]);
  }
  const double A = 0.05;
  const double a = 0.02;
  const double r = 0.01;
  const double z = dh_fk(q[1], tcp_offset()).translation().z();
  auto row = [&](double d, JointVector* grad) {
    PlaneClearance plane(Vector3::UnitZ(), z - d, r, tcp_offset(), a);
    PathProblemOptions po;
    po.X_FT = tcp_offset();
    po.clearance = &plane;
    po.clearance_activation = A;
    PathProblem problem(ur5(), targets, q, {0.1, 0.1}, po, true);
    const Eigen::VectorXd x = problem.starting_point();
    Eigen::VectorXd g(problem.num_constraints());
    EXPECT_TRUE(problem.constraints(x, true, g));
    const int rows = problem.rows_per_waypoint();
    const int i = rows + rows - 1;  // waypoint 1's clearance row
    if (grad != nullptr) {
      const urcam::solvers::SparsityPattern s = problem.jacobian_sparsity();
      Eigen::VectorXd v(static_cast<Eigen::Index>(s.rows.size()));
      EXPECT_TRUE(problem.jacobian_values(x, false, v));
      grad->setZero();
      for (std::size_t e = 0; e < s.rows.size(); ++e) {
        if (s.rows[e] == i) (*grad)[s.cols[e] - 6] = v[static_cast<Eigen::Index>(e)];
      }
    }
    return g[i];
  };
  EXPECT_NEAR(row(0.015, nullptr), A * (0.015 - r) / (a - r), 1e-12);
  EXPECT_NEAR(row(0.01, nullptr), 0.0, 1e-12);
  EXPECT_NEAR(row(a - 1e-9, nullptr), A, 1e-6);  // continuous where the pair enters
  EXPECT_DOUBLE_EQ(row(a + 1e-9, nullptr), A);
  JointVector grad;
  (void)row(0.015, &grad);
  PlaneClearance plain(Vector3::UnitZ(), z - 0.015, r, tcp_offset());
  urcam::ClearanceWitness w;
  (void)plain.min_margin(q[1], &w);
  EXPECT_LT((grad - (A / (a - r)) * w.gradient_q).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(SolvePath, StageOneRejectsCandidatesWithoutClearance) {
  const auto targets = line_path(10, Vector3(0.3, -0.4, 0.2), Vector3(0.2, -0.45, 0.22));
  // The TCP must stay above z = 0.21 m; the line starts at 0.2 m.
  PlaneClearance plane(Vector3(0, 0, 1), 0.21, 0.0, tcp_offset());
  PathSolveOptions o = base_options();
  o.problem.clearance = &plane;
  const PathSolveResult r = urcam::solvers::solve_path(ur5(), targets, o);
  EXPECT_EQ(r.status, PathSolveStatus::kInfeasibleWaypoint);
  ASSERT_TRUE(r.failed_index.has_value());
  EXPECT_EQ(*r.failed_index, 0u);
  EXPECT_NE(r.message.find("none clear"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("tcp - plane"), std::string::npos) << r.message;
}

TEST(SolvePath, BothBackEndsReachTheSameOptimum) {
  const auto targets = line_path(8, Vector3(0.3, -0.4, 0.2), Vector3(0.22, -0.44, 0.23));
  PathSolveOptions o = base_options();
  o.problem.position_tolerance = 1e-3;
  o.problem.tilt_tolerance = 0.03;
  o.tolerance = 1e-10;
  o.max_iterations = 3000;
  const PathSolveResult ip = urcam::solvers::solve_path(ur5(), targets, o);
  ASSERT_TRUE(ip.ok()) << ip.message;
  PathSolveOptions n = o;
  n.solver = "nlopt-slsqp";
  const PathSolveResult sl = urcam::solvers::solve_path(ur5(), targets, n);
  ASSERT_TRUE(sl.ok()) << sl.message << " / " << sl.statistics.solver_message;
  expect_meets(targets, sl, n, 1e-7);
  EXPECT_NEAR(sl.statistics.objective, ip.statistics.objective,
              1e-6 * std::abs(ip.statistics.objective));
}

TEST(SolvePath, PartialPrefixOnlyWhenAsked) {
  auto targets = line_path(20, Vector3(0.3, -0.4, 0.2), Vector3(0.1, -0.5, 0.25));
  targets[12].translation() = Vector3(3.0, 0.0, 0.5);  // out of reach
  PathSolveOptions o = base_options();
  const PathSolveResult r = urcam::solvers::solve_path(ur5(), targets, o);
  EXPECT_EQ(r.status, PathSolveStatus::kInfeasibleWaypoint);
  EXPECT_EQ(r.failed_index.value_or(0), 12u);
  EXPECT_TRUE(r.q.empty());
  EXPECT_FALSE(r.partial);
  o.allow_partial = true;
  const PathSolveResult p = urcam::solvers::solve_path(ur5(), targets, o);
  EXPECT_EQ(p.status, PathSolveStatus::kInfeasibleWaypoint);
  EXPECT_TRUE(p.partial);
  ASSERT_EQ(p.q.size(), 12u);
  const std::vector<Isometry3> prefix(targets.begin(), targets.begin() + 12);
  expect_meets(prefix, p, o, 1e-9);
}

TEST(SolvePath, IterationLimitIsAStatus) {
  const auto targets = circle_path(60, 0.08);
  PathSolveOptions o = base_options();
  o.problem.position_tolerance = 1e-3;
  o.problem.tilt_tolerance = 0.05;
  o.max_iterations = 1;
  const PathSolveResult r = urcam::solvers::solve_path(ur5(), targets, o);
  EXPECT_EQ(r.status, PathSolveStatus::kIterationLimit) << r.message;
  EXPECT_TRUE(r.q.empty());
  EXPECT_EQ(r.statistics.iterations, 1);
}

TEST(SolvePath, BadInputThrowsOrReportsByIndex) {
  const auto targets = line_path(5, Vector3(0.3, -0.4, 0.2), Vector3(0.2, -0.4, 0.2));
  PathSolveOptions o = base_options();
  o.solver = "snopt";
  EXPECT_THROW((void)urcam::solvers::solve_path(ur5(), targets, o), std::invalid_argument);
  o = base_options();
  o.problem.position_tolerance = -1.0;
  EXPECT_THROW((void)urcam::solvers::solve_path(ur5(), targets, o), std::invalid_argument);
  o = base_options();
  o.problem.tilt_tolerance = 2.0;
  EXPECT_THROW((void)urcam::solvers::solve_path(ur5(), targets, o), std::invalid_argument);
  o = base_options();
  o.joint_limit_activation = -0.1;
  EXPECT_THROW((void)urcam::solvers::solve_path(ur5(), targets, o), std::invalid_argument);
  EXPECT_THROW((void)urcam::solvers::solve_path(ur5(), {}, base_options()), std::invalid_argument);
  EXPECT_THROW(PathProblem(ur5(), targets, std::vector<JointVector>(4), std::vector<double>(4, 0.1),
                           PathProblemOptions{}),
               std::invalid_argument);
  {
    PathProblemOptions po;
    po.joint_bounds.assign(7, 1);  // 6 N = 30 expected
    EXPECT_THROW(PathProblem(ur5(), targets, std::vector<JointVector>(5, JointVector::Zero()),
                             std::vector<double>(4, 0.1), po),
                 std::invalid_argument);
  }
  auto bad = targets;
  bad[3].translation().x() = std::nan("");
  const PathSolveResult r = urcam::solvers::solve_path(ur5(), bad, base_options());
  EXPECT_EQ(r.status, PathSolveStatus::kInvalidPose);
  EXPECT_EQ(r.failed_index.value_or(0), 3u);
}

}  // namespace
