// The HTML report's data (urcam/core/html_report.hpp): one sample per waypoint, link poses equal
// to forward kinematics, speeds equal to the analytic derivative of the test motion, issues from
// diagnostics columns, limits and options, deterministic output.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "urcam/core/html_report.hpp"
#include "urcam/core/kinematic_chain.hpp"
#include "urcam/robots/robot_loader.hpp"

namespace urcam {
namespace {

using json = nlohmann::json;

constexpr double kDt = 0.01;    // s between waypoints
constexpr double kOmega = 1.3;  // rad/s of the test motion
constexpr double kAmp = 0.4;    // rad
constexpr std::size_t kN = 301;

// q_j(t) = q0_j + A sin(w t + j): smooth, within the UR5's speed limits (A w = 0.52 rad/s).
JointVector q_at(double t) {
  const JointVector q0 = (JointVector() << 0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0).finished();
  JointVector q;
  for (int j = 0; j < kNumJoints; ++j) q[j] = q0[j] + kAmp * std::sin(kOmega * t + j);
  return q;
}

JointVector dq_at(double t) {
  JointVector dq;
  for (int j = 0; j < kNumJoints; ++j) dq[j] = kAmp * kOmega * std::cos(kOmega * t + j);
  return dq;
}

Trajectory make_trajectory(bool timed) {
  Trajectory tr;
  tr.extra_columns = {"collision", "clearance"};
  for (std::size_t k = 0; k < kN; ++k) {
    Waypoint w;
    w.move = MoveType::kMoveJ;
    w.q = q_at(static_cast<double>(k) * kDt);
    if (timed) w.t = static_cast<double>(k) * kDt;
    w.process = k >= 50 && k < 250;
    w.extra = {k == 120 || k == 121 ? 1.0 : 0.0, 0.05 + 0.0001 * static_cast<double>(k)};
    tr.waypoints.push_back(w);
  }
  return tr;
}

class ViewerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { model_ = new RobotModel(robots::load_robot("ur5")); }
  static void TearDownTestSuite() {
    delete model_;
    model_ = nullptr;
  }
  static RobotModel* model_;
};
RobotModel* ViewerTest::model_ = nullptr;

Isometry3 pose_from_json(const json& poses, std::size_t offset) {
  Isometry3 X = Isometry3::Identity();
  X.translation() << poses[offset].get<double>(), poses[offset + 1].get<double>(),
      poses[offset + 2].get<double>();
  const Eigen::Quaterniond q(poses[offset + 6].get<double>(), poses[offset + 3].get<double>(),
                             poses[offset + 4].get<double>(), poses[offset + 5].get<double>());
  X.linear() = q.normalized().toRotationMatrix();
  return X;
}

TEST_F(ViewerTest, SamplesCarryForwardKinematicsOfEveryLink) {
  HtmlReportOptions o;
  o.X_FT = Isometry3::Identity();
  o.X_FT.translation() << 0.0, 0.0, 0.15;
  const HtmlReport r = build_html_report(*model_, make_trajectory(true), o);
  // Without node_modules at build time the page is missing but the data is still built.
  if (html_report_assets_available()) {
    ASSERT_TRUE(r.ok()) << r.message;
  } else {
    ASSERT_EQ(r.status, HtmlReportStatus::kAssetsMissing);
  }
  const json d = json::parse(r.data_json);
  EXPECT_EQ(r.stats.samples, kN);
  ASSERT_EQ(d["samples"]["t"].size(), kN);
  ASSERT_EQ(d["samples"]["q"].size(), kN);
  const int per = d["samples"]["poses_per_sample"].get<int>();
  ASSERT_EQ(per, 8);
  const json& poses = d["samples"]["poses"];
  ASSERT_EQ(poses.size(), kN * 8 * 7);
  EXPECT_TRUE(d["timed"].get<bool>());
  EXPECT_EQ(d["links"].size(), 6U);

  ChainWorkspace ws;
  double worst_p = 0.0;
  double worst_r = 0.0;
  for (std::size_t k = 0; k < kN; k += 7) {
    const JointVector q = q_at(static_cast<double>(k) * kDt);
    model_->chain().forward(q, ws);
    for (int s = 0; s < 8; ++s) {
      const Isometry3 expected = s < 6 ? ws.X_BL[s] : (s == 6 ? ws.X_BT : ws.X_BT * o.X_FT);
      const Isometry3 got = pose_from_json(poses, (k * 8 + static_cast<std::size_t>(s)) * 7);
      worst_p = std::max(worst_p, (got.translation() - expected.translation()).norm());
      worst_r = std::max(worst_r,
                         Eigen::AngleAxisd(got.linear().transpose() * expected.linear()).angle());
    }
    for (int j = 0; j < kNumJoints; ++j) {
      EXPECT_NEAR(d["samples"]["q"][k][j].get<double>(), q[j], 1e-9);
    }
  }
  // Positions are written to 1e-7 m, quaternion components to 1e-9.
  EXPECT_LT(worst_p, 1.5e-7);
  EXPECT_LT(worst_r, 1e-8);
  // The TCP of the last sample is 0.15 m along the flange's z axis.
  model_->chain().forward(q_at(static_cast<double>(kN - 1) * kDt), ws);
  const Vector3 tcp = pose_from_json(poses, ((kN - 1) * 8 + 7) * 7).translation();
  EXPECT_NEAR((tcp - ws.X_BT.translation()).norm(), 0.15, 2e-7);
  EXPECT_NEAR((tcp - ws.X_BT.translation()).normalized().dot(ws.X_BT.linear().col(2)), 1.0, 1e-9);
}

TEST_F(ViewerTest, SpeedsAreTheDerivativesOfTheMotion) {
  const HtmlReport r = build_html_report(*model_, make_trajectory(true));
  const json d = json::parse(r.data_json);
  ChainWorkspace ws;
  Matrix6 J;
  for (std::size_t k = 1; k + 1 < kN; k += 10) {
    const double t = static_cast<double>(k) * kDt;
    // Central difference of a sine: relative error (w dt)^2 / 6 = 2.8e-5.
    for (int j = 0; j < kNumJoints; ++j) {
      EXPECT_NEAR(d["samples"]["dq"][k][j].get<double>(), dq_at(t)[j], 3e-5) << k << " " << j;
    }
    // TCP speed against the Jacobian: |J_v dq|.
    model_->chain().jacobian(q_at(t), ws, J);
    const double v = (J.topRows<3>() * dq_at(t)).norm();
    EXPECT_NEAR(d["samples"]["tcp_speed"][k].get<double>(), v, 2e-3 * v + 1e-6) << k;
    // Singularity margin: the smallest singular value of the same Jacobian.
    const Eigen::JacobiSVD<Matrix6> svd(J);
    EXPECT_NEAR(d["samples"]["sigma_min"][k].get<double>(), svd.singularValues()[kNumJoints - 1],
                1e-8);
  }
  EXPECT_EQ(d["joint_speed_limits"].size(), 6U);
  EXPECT_NEAR(d["joint_speed_limits"][0].get<double>(), model_->limits().velocity[0], 1e-9);
}

TEST_F(ViewerTest, IssuesFromColumnsReportsAndLimitsAreListedOncePerWaypoint) {
  Trajectory tr = make_trajectory(true);
  // Waypoint 200: joint 1 jumps by 0.2 rad in 10 ms, so the central differences at 199 and 201
  // (which straddle it) are ~10 rad/s, over the 3.14 rad/s limit; the one at 200 is not.
  tr.waypoints[200].q->x() += 0.2;
  tr.waypoints[260].q.reset();  // not solved: holds the previous joints
  HtmlReportOptions o;
  o.issues = {{5, "IK: no solution"}, {120, "collision: forearm_link vs part"}};
  const HtmlReport r = build_html_report(*model_, tr, o);
  const json d = json::parse(r.data_json);
  std::map<std::size_t, std::string> issues;
  for (const json& e : d["issues"]) issues[e["index"].get<std::size_t>()] = e["reason"];
  ASSERT_EQ(issues.size(), 6U) << d["issues"].dump();
  EXPECT_EQ(issues[5], "IK: no solution");
  EXPECT_EQ(issues[120], "collision; collision: forearm_link vs part");
  EXPECT_EQ(issues[121], "collision");
  for (std::size_t k : {199, 201}) {
    EXPECT_NE(issues[k].find("shoulder_pan_joint speed"), std::string::npos) << k << issues[k];
  }
  EXPECT_EQ(issues.count(200), 0U);
  EXPECT_EQ(issues[260], "no joints (not solved)");
  EXPECT_EQ(r.stats.filled_joints, 1U);
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_EQ(d["samples"]["q"][260][j].get<double>(), d["samples"]["q"][259][j].get<double>());
  }
  // Clearance and process became colour fields.
  std::vector<std::string> fields;
  for (const json& f : d["colour_fields"]) fields.push_back(f["name"]);
  EXPECT_EQ(fields,
            (std::vector<std::string>{"tcp_speed", "clearance", "process", "sigma_min", "index"}));
  EXPECT_NEAR(d["samples"]["clearance"][10].get<double>(), 0.051, 1e-12);
  EXPECT_EQ(d["samples"]["process"][49].get<int>(), 0);
  EXPECT_EQ(d["samples"]["process"][50].get<int>(), 1);
}

TEST_F(ViewerTest, UntimedTrajectoriesAnimateAtTheFixedRateAndSaySo) {
  HtmlReportOptions o;
  o.untimed_rate = 25.0;
  const HtmlReport r = build_html_report(*model_, make_trajectory(false), o);
  const json d = json::parse(r.data_json);
  EXPECT_FALSE(d["timed"].get<bool>());
  EXPECT_NEAR(d["samples"]["t"][100].get<double>(), 4.0, 1e-12);
  ASSERT_EQ(r.notes.size(), 1U);
  EXPECT_NE(r.notes[0].find("no t column"), std::string::npos);
  EXPECT_EQ(d["time_note"].get<std::string>(), r.notes[0]);
  EXPECT_EQ(d["colour_fields"][0]["name"], "clearance");  // no speed without times
}

TEST_F(ViewerTest, BadInputIsRefusedWithTheWaypoint) {
  Trajectory tr = make_trajectory(true);
  tr.waypoints[7].t.reset();
  HtmlReport r = build_html_report(*model_, tr);
  EXPECT_EQ(r.status, HtmlReportStatus::kBadTrajectory);
  EXPECT_NE(r.message.find("waypoint 7 has no t"), std::string::npos) << r.message;

  tr = make_trajectory(true);
  tr.waypoints[9].t = 0.0;
  r = build_html_report(*model_, tr);
  EXPECT_EQ(r.status, HtmlReportStatus::kBadTrajectory);
  EXPECT_NE(r.message.find("waypoint 9: t = 0 s is before"), std::string::npos) << r.message;

  tr = make_trajectory(true);
  for (Waypoint& w : tr.waypoints) w.q.reset();
  r = build_html_report(*model_, tr);
  EXPECT_EQ(r.status, HtmlReportStatus::kBadTrajectory);
  EXPECT_NE(r.message.find("urcam solve"), std::string::npos) << r.message;

  HtmlReportOptions o;
  o.issues = {{kN, "past the end"}};
  r = build_html_report(*model_, make_trajectory(true), o);
  EXPECT_EQ(r.status, HtmlReportStatus::kInvalidOptions);
  EXPECT_NE(r.message.find("issue at waypoint 301"), std::string::npos) << r.message;

  EXPECT_EQ(build_html_report(*model_, Trajectory{}).status, HtmlReportStatus::kBadTrajectory);
}

TEST_F(ViewerTest, PageIsSelfContainedAndDeterministic) {
  if (!html_report_assets_available()) {
    GTEST_SKIP() << "urcam was built without tools/web/node_modules (run scripts/install-deps.sh)";
  }
  TriangleMesh part;
  {
    std::vector<Vector3> v = {{0, 0, 0}, {0.1, 0, 0}, {0, 0.1, 0}, {0, 0, 0.1}};
    part = build_triangle_mesh(v, {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}}).mesh;
  }
  HtmlReportOptions o;
  o.part = &part;
  o.title = "a <b>title</b> & </script>";
  const HtmlReport a = build_html_report(*model_, make_trajectory(true), o);
  const HtmlReport b = build_html_report(*model_, make_trajectory(true), o);
  ASSERT_TRUE(a.ok()) << a.message;
  EXPECT_EQ(a.html, b.html);
  EXPECT_EQ(a.html.rfind("<!DOCTYPE html>", 0), 0U);
  EXPECT_EQ(a.html.find("<!--URCAM_DATA-->"), std::string::npos);
  EXPECT_EQ(a.html.find("<!--URCAM_SCRIPT-->"), std::string::npos);
  EXPECT_NE(a.html.find(a.data_json), std::string::npos);
  // Exactly the two script elements of the template, none of them with a src; no external
  // stylesheet; the title cannot close the data script.
  std::size_t scripts = 0;
  for (std::size_t at = a.html.find("<script"); at != std::string::npos;
       at = a.html.find("<script", at + 1)) {
    ++scripts;
    const std::string tag = a.html.substr(at, a.html.find('>', at) - at);
    EXPECT_EQ(tag.find("src="), std::string::npos) << tag;
  }
  EXPECT_EQ(scripts, 2U);
  std::size_t closes = 0;
  for (std::size_t at = a.html.find("</script"); at != std::string::npos;
       at = a.html.find("</script", at + 1)) {
    ++closes;
  }
  EXPECT_EQ(closes, 2U);
  EXPECT_EQ(a.html.find("<link"), std::string::npos);
  EXPECT_NE(a.html.find("Three.js Authors"), std::string::npos);  // the MIT notice travels along
  const json d = json::parse(a.data_json);
  EXPECT_EQ(d["title"], o.title);
  ASSERT_FALSE(d["part"].is_null());
  const json& mesh = d["meshes"][d["part"]["mesh"].get<std::size_t>()];
  EXPECT_EQ(mesh["indices"].size(), 12U);
  EXPECT_EQ(mesh["positions"].size(), 12U);
  // UR5: the 7 collision meshes (base + 6 links) are embedded once each.
  EXPECT_EQ(d["meshes"].size(), 8U);
  EXPECT_GT(d["base_link"]["shapes"].size(), 0U);
}

}  // namespace
}  // namespace urcam
