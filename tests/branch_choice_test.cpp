// Stage 1 of the joint-path solver (urcam/core/branch_choice.hpp): known answer, flips, wind-up,
// out-of-reach and invalid poses, bad options, and a 10 000-waypoint drawing path.
#include "urcam/core/branch_choice.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "urcam/core/ur_kinematics.hpp"
#include "urcam/robots/robot_loader.hpp"

namespace {

using urcam::BranchChoiceOptions;
using urcam::BranchChoiceResult;
using urcam::BranchChoiceStatus;
using urcam::Isometry3;
using urcam::JointVector;
using urcam::Matrix3;
using urcam::RobotModel;
using urcam::Vector3;

constexpr double kPi = 3.14159265358979323846;

const RobotModel& ur5() {
  static const RobotModel robot = urcam::robots::load_robot("ur5");
  return robot;
}

std::vector<Isometry3> fk_path(const std::vector<JointVector>& qs) {
  std::vector<Isometry3> X;
  X.reserve(qs.size());
  for (const JointVector& q : qs) X.push_back(ur5().forward(q));
  return X;
}

/// Largest |dq_j| / (v_max_j * dt_k) over a joint path, with the solver's step times.
double max_speed_ratio(const std::vector<JointVector>& q, const std::vector<Isometry3>& X,
                       const BranchChoiceOptions& o) {
  double worst = 0.0;
  for (std::size_t k = 1; k < q.size(); ++k) {
    const double dt = urcam::step_time(X[k - 1], X[k], o);
    const JointVector r = (q[k] - q[k - 1]).cwiseAbs().cwiseQuotient(ur5().limits().velocity) / dt;
    worst = std::max(worst, r.maxCoeff());
  }
  return worst;
}

/// Per-pose "nearest to the previous" IK, the naive method: every analytic solution mapped into
/// the limits nearest to the previous joints, the closest taken. Starts from `q_first`.
std::vector<JointVector> greedy_nearest(const std::vector<Isometry3>& X,
                                        const JointVector& q_first) {
  std::vector<JointVector> q{q_first};
  for (std::size_t k = 1; k < X.size(); ++k) {
    const urcam::IkSolutions ik = ur5().inverse(X[k]);
    double best = std::numeric_limits<double>::infinity();
    JointVector pick = q.back();
    for (int i = 0; i < ik.count; ++i) {
      const auto c = urcam::nearest_in_limits(ik.q[static_cast<std::size_t>(i)], q.back(),
                                              ur5().limits().position);
      if (c && (*c - q.back()).squaredNorm() < best) {
        best = (*c - q.back()).squaredNorm();
        pick = *c;
      }
    }
    q.push_back(pick);
  }
  return q;
}

/// A horizontal circle in front of the UR5, tool Z down and tool X along the travel, `turns` times.
std::vector<Isometry3> circle_path(int n, int turns) {
  std::vector<Isometry3> X;
  const Vector3 centre(0.05, -0.45, 0.25);
  const double radius = 0.1;
  for (int k = 0; k < n; ++k) {
    const double phi = 2.0 * kPi * turns * k / (n - 1);
    Isometry3 T = Isometry3::Identity();
    T.translation() = centre + radius * Vector3(std::cos(phi), std::sin(phi), 0.0);
    const Vector3 x(-std::sin(phi), std::cos(phi), 0.0);
    const Vector3 z(0.0, 0.0, -1.0);
    Matrix3 R;
    R.col(0) = x;
    R.col(1) = z.cross(x);
    R.col(2) = z;
    T.linear() = R;
    X.push_back(T);
  }
  return X;
}

/// A Lissajous drawing on a vertical board 0.5 m in front of the UR5, pen (tool Z) into the board.
std::vector<Isometry3> drawing_path(int n) {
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

std::vector<JointVector> sinusoid_joints(int n) {
  const JointVector centre = (JointVector() << 0.3, -1.2, 1.4, -1.8, -1.5708, 0.6).finished();
  std::vector<JointVector> qs;
  for (int k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / (n - 1);
    JointVector q;
    for (int j = 0; j < urcam::kNumJoints; ++j) {
      q[j] = centre[j] + 0.25 * std::sin(2.0 * kPi * (t * (1.0 + 0.3 * j)) + 0.7 * j);
    }
    qs.push_back(q);
  }
  return qs;
}

TEST(BranchChoice, KnownAnswerSinusoidIsSolvedBackExactly) {
  const std::vector<JointVector> truth = sinusoid_joints(200);
  const std::vector<Isometry3> X = fk_path(truth);
  BranchChoiceOptions o;
  o.speed = 0.05;
  // Without a start the answer is one of several equally valid ones (other branches, whole-path
  // +-2pi variants of equal cost); it must still reach every pose within the speed limits.
  const BranchChoiceResult any = urcam::choose_branches(ur5(), X, o);
  ASSERT_EQ(any.status, BranchChoiceStatus::kOk) << any.message;
  EXPECT_LE(any.max_speed_ratio, 1.0);
  for (std::size_t k = 0; k < X.size(); ++k) {
    EXPECT_LE((ur5().forward(any.q[k]).matrix() - X[k].matrix()).cwiseAbs().maxCoeff(), 1e-9);
  }
  // From the robot's start configuration the answer is the trajectory the poses came from.
  o.q_start = truth[0];
  const BranchChoiceResult r = urcam::choose_branches(ur5(), X, o);
  ASSERT_EQ(r.status, BranchChoiceStatus::kOk) << r.message;
  EXPECT_EQ(r.message, "ok");
  ASSERT_EQ(r.q.size(), truth.size());
  ASSERT_EQ(r.candidate_counts.size(), truth.size());
  double err = 0.0;
  for (std::size_t k = 0; k < truth.size(); ++k) {
    err = std::max(err, (r.q[k] - truth[k]).cwiseAbs().maxCoeff());
    EXPECT_EQ(r.free_z[k], 0.0);
    EXPECT_GE(r.candidate_counts[k], 8);
  }
  EXPECT_LE(err, 1e-9);
  EXPECT_LE(r.max_speed_ratio, 1.0);
  EXPECT_NEAR(r.max_speed_ratio, max_speed_ratio(truth, X, o), 1e-9);
}

TEST(BranchChoice, WristFlipOfGreedyNearestIsAvoided) {
  // Wrist 3 turns 9 rad (1.4 turns) while wrist 2 passes through q5 = 0 between two waypoints
  // (sin q5 from + to -). The per-pose nearest IK starts from the principal solution of the first
  // pose (q6 = -4.5 + 2 pi = 1.78) and has to flip when wrist 3 reaches its +2 pi limit; the
  // global choice starts on the -2 pi side and needs no flip.
  const int n = 300;  // even: no waypoint lands exactly on q5 = 0 (a singular family)
  std::vector<JointVector> truth;
  for (int k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / (n - 1);
    JointVector q;
    q << 0.2 + 0.3 * t, -1.3, 1.5, -1.7, 0.4 - 0.8 * t, -4.5 + 9.0 * t;
    truth.push_back(q);
  }
  const std::vector<Isometry3> X = fk_path(truth);
  BranchChoiceOptions o;
  o.speed = 0.05;
  const BranchChoiceResult r = urcam::choose_branches(ur5(), X, o);
  ASSERT_EQ(r.status, BranchChoiceStatus::kOk) << r.message;
  const double dp_ratio = max_speed_ratio(r.q, X, o);
  EXPECT_LE(dp_ratio, 1.0);
  EXPECT_NEAR(dp_ratio, r.max_speed_ratio, 1e-12);

  JointVector principal = truth[0];
  principal[5] += 2.0 * kPi;  // the value `urcam ik` prints: each joint nearest to 0
  const std::vector<JointVector> greedy = greedy_nearest(X, principal);
  const double greedy_ratio = max_speed_ratio(greedy, X, o);
  std::printf("flip test: largest step / speed limit: global %.3f, greedy nearest %.1f\n", dp_ratio,
              greedy_ratio);
  EXPECT_GT(greedy_ratio, 10.0);
}

TEST(BranchChoice, WindUpCircleFailsWithFixedZAndUnwindsWithFreeZ) {
  const std::vector<Isometry3> X = circle_path(300, 3);
  BranchChoiceOptions o;
  o.speed = 0.02;  // 6.3 mm steps: 0.31 s each, room to change the free-Z sample by 45 deg
  const BranchChoiceResult fixed = urcam::choose_branches(ur5(), X, o);
  ASSERT_EQ(fixed.status, BranchChoiceStatus::kNoContinuousPath) << fixed.message;
  ASSERT_TRUE(fixed.failed_index.has_value());
  EXPECT_GT(*fixed.failed_index, 100u);  // more than one turn fits in the +-2 pi limits
  EXPECT_LT(*fixed.failed_index, 300u);
  const std::string prefix =
      "waypoint " + std::to_string(*fixed.failed_index) + ": no transition from waypoint " +
      std::to_string(*fixed.failed_index - 1) + " within joint speed limits: best needs joint ";
  EXPECT_EQ(fixed.message.rfind(prefix, 0), 0u) << fixed.message;
  EXPECT_TRUE(fixed.q.empty());
  std::printf("fixed Z: %s\n", fixed.message.c_str());

  o.free_z_range = kPi;
  o.free_z_samples = 8;
  const BranchChoiceResult free = urcam::choose_branches(ur5(), X, o);
  ASSERT_EQ(free.status, BranchChoiceStatus::kOk) << free.message;
  const auto& lim = ur5().limits().position;
  for (std::size_t k = 0; k < X.size(); ++k) {
    EXPECT_TRUE((free.q[k].array() >= lim.lower.array()).all() &&
                (free.q[k].array() <= lim.upper.array()).all());
    Isometry3 target = X[k];
    target.rotate(Eigen::AngleAxisd(free.free_z[k], Vector3::UnitZ()));
    const Isometry3 reached = ur5().forward(free.q[k]);
    EXPECT_LE((reached.matrix() - target.matrix()).cwiseAbs().maxCoeff(), 1e-9) << k;
    // The tool axis and position are never changed by the free rotation.
    EXPECT_LE((reached.linear().col(2) - X[k].linear().col(2)).norm(), 1e-9);
  }
  EXPECT_LE(free.max_speed_ratio, 1.0);
}

TEST(BranchChoice, OutOfReachWaypointIsReportedByIndex) {
  std::vector<Isometry3> X = fk_path(sinusoid_joints(20));
  X[7].translation() = Vector3(1.5, 0.2, 0.4);
  const BranchChoiceResult r = urcam::choose_branches(ur5(), X);
  EXPECT_EQ(r.status, BranchChoiceStatus::kUnreachable);
  ASSERT_TRUE(r.failed_index.has_value());
  EXPECT_EQ(*r.failed_index, 7u);
  EXPECT_EQ(
      r.message,
      "waypoint 7: no IK solution: wrist point out of the arm's reach (elbow cannot span it)");
  EXPECT_EQ(r.candidate_counts.size(), 8u);
  EXPECT_EQ(r.candidate_counts[7], 0);
  EXPECT_TRUE(r.q.empty());
}

TEST(BranchChoice, NanPoseIsReportedByIndex) {
  std::vector<Isometry3> X = fk_path(sinusoid_joints(20));
  X[3].translation().x() = std::numeric_limits<double>::quiet_NaN();
  const BranchChoiceResult r = urcam::choose_branches(ur5(), X);
  EXPECT_EQ(r.status, BranchChoiceStatus::kInvalidPose);
  ASSERT_TRUE(r.failed_index.has_value());
  EXPECT_EQ(*r.failed_index, 3u);
  EXPECT_EQ(r.message, "waypoint 3: invalid pose: pose contains NaN or Inf");
}

TEST(BranchChoice, NarrowLimitsAreReported) {
  BranchChoiceOptions o;
  std::vector<Isometry3> X = fk_path(sinusoid_joints(5));
  urcam::RobotDescription d;
  // A copy of the UR5 whose wrist 3 may only sit in [2.5, 3]: no solution of these poses fits.
  const RobotModel& m = ur5();
  d.name = m.name();
  d.chain = m.chain();
  d.joint_names = m.joint_names();
  d.limits = m.limits();
  d.limits.position.lower[5] = 2.5;
  d.limits.position.upper[5] = 3.0;
  const RobotModel narrow(d);
  const BranchChoiceResult r = urcam::choose_branches(narrow, X, o);
  EXPECT_EQ(r.status, BranchChoiceStatus::kOutsideJointLimits);
  EXPECT_EQ(r.failed_index, std::size_t{0});
  EXPECT_NE(r.message.find("waypoint 0: "), std::string::npos);
  EXPECT_NE(r.message.find("IK solutions, none inside the joint limits"), std::string::npos);
}

TEST(BranchChoice, RepeatedWaypointNeedsNoMotion) {
  std::vector<Isometry3> X = fk_path(sinusoid_joints(10));
  X.insert(X.begin() + 5, X[5]);  // zero-length step: min_step_time, the same joints
  const BranchChoiceResult r = urcam::choose_branches(ur5(), X);
  ASSERT_EQ(r.status, BranchChoiceStatus::kOk) << r.message;
  EXPECT_EQ(r.q[5], r.q[6]);
}

TEST(BranchChoice, StartConfigurationPicksItsBranch) {
  const std::vector<JointVector> truth = sinusoid_joints(30);
  const std::vector<Isometry3> X = fk_path(truth);
  BranchChoiceOptions o;
  JointVector start = truth[0];
  start[0] -= 2.0 * kPi;  // the other turn of the base joint
  o.q_start = start;
  const BranchChoiceResult r = urcam::choose_branches(ur5(), X, o);
  ASSERT_EQ(r.status, BranchChoiceStatus::kOk) << r.message;
  EXPECT_NEAR(r.q[0][0], start[0], 1e-9);
}

TEST(BranchChoice, MisuseThrowsWithExpectedAndGot) {
  const std::vector<Isometry3> X = fk_path(sinusoid_joints(3));
  auto message = [&](const BranchChoiceOptions& o, const std::vector<Isometry3>& t) {
    try {
      (void)urcam::choose_branches(ur5(), t, o);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  EXPECT_EQ(message({}, {}), "choose_branches: expected at least one target, got 0");
  BranchChoiceOptions o;
  o.speed = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(message(o, X), "choose_branches: expected speed > 0 m/s, got nan");
  o = {};
  o.speed_slack = 0.5;
  EXPECT_EQ(message(o, X), "choose_branches: expected speed_slack >= 1, got 0.5");
  o = {};
  o.free_z_range = 4.0;
  EXPECT_EQ(message(o, X), "choose_branches: expected free_z_range in [0, pi] rad, got 4");
  o = {};
  o.free_z_samples = 0;
  EXPECT_EQ(message(o, X), "choose_branches: expected free_z_samples in [1, 360], got 0");
  o = {};
  o.weights.setZero();
  EXPECT_NE(message(o, X).find("expected finite weights >= 0 with one > 0, got [0, 0"),
            std::string::npos);
  o = {};
  o.max_velocity = JointVector::Constant(-1.0);
  EXPECT_NE(message(o, X).find("expected max_velocity > 0"), std::string::npos);
  o = {};
  o.min_step_time = 0.0;
  EXPECT_EQ(message(o, X), "choose_branches: expected min_step_time > 0 s, got 0");
}

/// The same DP without any pruning, O(N C^2): every pair is tested. Returns the minimum cost.
/// The optimum by the plain O(N C^2) programme over every candidate; with `o.clearance` every
/// candidate is queried first and the colliding ones dropped (+infinity when no path is left).
double brute_force_cost(const std::vector<Isometry3>& X, const BranchChoiceOptions& o) {
  const std::vector<double> angles = urcam::free_z_angles(o);
  auto rung = [&](const Isometry3& T, std::vector<double>& zcost) {
    std::vector<JointVector> q;
    zcost.clear();
    for (double a : angles) {
      Isometry3 R = T;
      R.rotate(Eigen::AngleAxisd(a, Vector3::UnitZ()));
      const urcam::IkSolutions ik = ur5().inverse_tcp(R, o.X_FT);
      for (int i = 0; i < ik.count; ++i) {
        const std::size_t first = q.size();
        const int added = urcam::expand_into_limits(ik.q[static_cast<std::size_t>(i)],
                                                    ur5().limits().position, q);
        if (o.clearance != nullptr && added > 0 && o.clearance->min_margin(q[first], nullptr) < 0.0) {
          q.resize(first);
          continue;
        }
        zcost.insert(zcost.end(), static_cast<std::size_t>(added), o.free_z_weight * a * a);
      }
    }
    return q;
  };
  std::vector<double> zc;
  std::vector<JointVector> prev = rung(X[0], zc);
  std::vector<double> cost = zc;
  const JointVector v = ur5().limits().velocity;
  for (std::size_t k = 1; k < X.size(); ++k) {
    const std::vector<JointVector> cur = rung(X[k], zc);
    const double dt = urcam::step_time(X[k - 1], X[k], o);
    std::vector<double> next(cur.size(), std::numeric_limits<double>::infinity());
    for (std::size_t c = 0; c < cur.size(); ++c) {
      for (std::size_t i = 0; i < prev.size(); ++i) {
        const JointVector d = cur[c] - prev[i];
        if ((d.cwiseAbs().array() > (v * dt * o.speed_slack).array()).any()) continue;
        next[c] = std::min(next[c], cost[i] + (d.array().square() * o.weights.array()).sum());
      }
      next[c] += zc[c];
    }
    prev = cur;
    cost = next;
  }
  return cost.empty() ? std::numeric_limits<double>::infinity()
                      : *std::min_element(cost.begin(), cost.end());
}

/// A stand-in for a collision checker: where the flange is beyond x0 (Base x, m), the wrist
/// branch with sin q5 of the sign `sign` "collides" (margin -0.01 m), or with `all` every
/// candidate does. Counts its queries.
class FakeClearance final : public urcam::ClearanceEvaluator {
 public:
  FakeClearance(double x0, bool all, double sign = -1.0) : x0_(x0), all_(all), sign_(sign) {}
  bool evaluate(const JointVector&, double, std::vector<urcam::ClearanceWitness>&) override {
    return true;
  }
  double min_margin(const JointVector& q, urcam::ClearanceWitness* worst) override {
    ++queries;
    const bool beyond = ur5().forward(q).translation().x() > x0_;
    const double m = beyond && (all_ || sign_ * std::sin(q[4]) > 0.0) ? -0.01 : 0.1;
    if (worst != nullptr) {
      worst->distance = m;
      worst->body_a = "wrist_2_link";
      worst->body_b = "fake";
    }
    return m;
  }
  long queries = 0;

 private:
  double x0_;
  bool all_;
  double sign_;
};

TEST(BranchChoice, LazyClearanceFindsTheOptimumOverClearCandidates) {
  // The sinusoid path: its cheapest path keeps one wrist branch throughout; beyond x0 that
  // branch "collides", so the optimum switches to the other branch for the whole path (a branch
  // cannot change mid-path within the speed limits) or wherever it may.
  const std::vector<Isometry3> X = fk_path(sinusoid_joints(60));
  BranchChoiceOptions o;
  const BranchChoiceResult free = urcam::choose_branches(ur5(), X, o);
  ASSERT_TRUE(free.ok()) << free.message;
  double x_mid = 0.0;
  for (const Isometry3& T : X) x_mid += T.translation().x() / static_cast<double>(X.size());
  {
    // Beyond the mean x, reject the wrist branch the free optimum uses.
    FakeClearance fake(x_mid, false, std::sin(free.q[0][4]) > 0.0 ? 1.0 : -1.0);
    o.clearance = &fake;
    const BranchChoiceResult r = urcam::choose_branches(ur5(), X, o);
    ASSERT_TRUE(r.ok()) << r.message;
    const long lazy_queries = fake.queries;
    fake.queries = 0;
    const double truth = brute_force_cost(X, o);
    const long eager_queries = fake.queries;
    EXPECT_NEAR(r.cost, truth, 1e-12 * (1.0 + truth));
    EXPECT_GT(r.cost, free.cost);  // the constraint did bind
    for (const JointVector& q : r.q) EXPECT_GE(fake.min_margin(q, nullptr), 0.0);
    // One query per waypoint, plus every candidate of the waypoints where the chosen one
    // collided: fewer than one per candidate.
    EXPECT_LT(lazy_queries, eager_queries);
    std::printf("lazy clearance: %ld queries, every candidate: %ld\n", lazy_queries,
                eager_queries);
  }
}

TEST(BranchChoice, LazyClearanceReportsTheFirstWaypointWithNoClearCandidate) {
  const std::vector<Isometry3> X = fk_path(sinusoid_joints(60));
  double x_max = -1e9;
  std::size_t k_max = 0;
  for (std::size_t k = 0; k < X.size(); ++k) {
    if (X[k].translation().x() > x_max) {
      x_max = X[k].translation().x();
      k_max = k;
    }
  }
  // Every candidate collides where the flange is within 1 mm of its largest x: the first such
  // waypoint fails, with the eager checker's message.
  FakeClearance fake(x_max - 1e-3, true);
  std::size_t first = X.size();
  for (std::size_t k = 0; k < X.size() && first == X.size(); ++k) {
    if (X[k].translation().x() > x_max - 1e-3) first = k;
  }
  ASSERT_LE(first, k_max);
  BranchChoiceOptions o;
  o.clearance = &fake;
  const BranchChoiceResult r = urcam::choose_branches(ur5(), X, o);
  EXPECT_EQ(r.status, BranchChoiceStatus::kNoClearance);
  ASSERT_TRUE(r.failed_index.has_value());
  EXPECT_EQ(*r.failed_index, first);
  EXPECT_NE(r.message.find("waypoint " + std::to_string(first) + ": "), std::string::npos)
      << r.message;
  EXPECT_NE(r.message.find("none clear: best misses its margin by 0.01 m (wrist_2_link - fake)"),
            std::string::npos)
      << r.message;
  EXPECT_TRUE(r.q.empty());
}

TEST(BranchChoice, PrunedSearchFindsTheSameOptimumAsTheFullSearch) {
  BranchChoiceOptions o;
  const std::vector<Isometry3> a = fk_path(sinusoid_joints(40));
  const BranchChoiceResult ra = urcam::choose_branches(ur5(), a, o);
  ASSERT_TRUE(ra.ok()) << ra.message;
  EXPECT_NEAR(ra.cost, brute_force_cost(a, o), 1e-12 * (1.0 + ra.cost));

  const std::vector<Isometry3> b = circle_path(40, 1);
  o.free_z_range = kPi;
  o.free_z_samples = 8;
  o.speed = 0.2;  // long steps: the window spans several variants and samples
  const BranchChoiceResult rb = urcam::choose_branches(ur5(), b, o);
  ASSERT_TRUE(rb.ok()) << rb.message;
  EXPECT_NEAR(rb.cost, brute_force_cost(b, o), 1e-12 * (1.0 + rb.cost));

  o.speed = 0.002;  // very slow: every pair is allowed, the window holds every candidate
  o.free_z_samples = 3;
  const BranchChoiceResult rc = urcam::choose_branches(ur5(), b, o);
  ASSERT_TRUE(rc.ok()) << rc.message;
  EXPECT_NEAR(rc.cost, brute_force_cost(b, o), 1e-12 * (1.0 + rc.cost));
}

TEST(BranchChoice, FreeZAngles) {
  BranchChoiceOptions o;
  EXPECT_EQ(urcam::free_z_angles(o), std::vector<double>{0.0});
  o.free_z_range = kPi;
  o.free_z_samples = 4;
  const std::vector<double> full = urcam::free_z_angles(o);
  ASSERT_EQ(full.size(), 4u);
  EXPECT_DOUBLE_EQ(full[0], 0.0);
  EXPECT_DOUBLE_EQ(full[1], kPi / 2);
  EXPECT_DOUBLE_EQ(full[2], kPi);
  EXPECT_DOUBLE_EQ(full[3], -kPi / 2);
  o.free_z_range = 0.5;
  o.free_z_samples = 3;
  EXPECT_EQ(urcam::free_z_angles(o), (std::vector<double>{-0.5, 0.0, 0.5}));
}

TEST(BranchChoice, TenThousandWaypointDrawing) {
  const std::vector<Isometry3> X = drawing_path(10000);
  BranchChoiceOptions o;
  o.speed = 0.05;
  const auto t0 = std::chrono::steady_clock::now();
  const BranchChoiceResult r = urcam::choose_branches(ur5(), X, o);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(r.status, BranchChoiceStatus::kOk) << r.message;
  long total = 0;
  for (int c : r.candidate_counts) total += c;
  std::printf("10000 waypoints, free-Z 0: %.3f s, %.1f candidates per waypoint\n", s,
              static_cast<double>(total) / 10000.0);
  EXPECT_LE(r.max_speed_ratio, 1.0);
  for (std::size_t k = 0; k < X.size(); k += 97) {
    EXPECT_LE((ur5().forward(r.q[k]).matrix() - X[k].matrix()).cwiseAbs().maxCoeff(), 1e-9);
  }
}

}  // namespace
