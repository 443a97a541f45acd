// `urcam collide` as a child process: per-waypoint report, segment findings, exit codes, bad
// input and determinism. Geometry truth comes from the UR5 forward kinematics in the test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "urcam/core/pose.hpp"
#include "urcam/core/trajectory.hpp"
#include "urcam/core/trajectory_csv.hpp"
#include "urcam/robots/robot_loader.hpp"

namespace urcam {
namespace {

using test::describe;
using test::run_urcam;
using test::TempFiles;

const RobotModel& ur5() {
  static const RobotModel m = robots::load_robot("ur5");
  return m;
}

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.12f", v);
  return buf;
}

std::string csv_of(const std::vector<JointVector>& qs) {
  Trajectory t;
  for (const JointVector& q : qs) {
    Waypoint w;
    w.move = MoveType::kMoveJ;
    w.q = q;
    w.pose_BT = pose_to_vector(ur5().forward(q));
    t.waypoints.push_back(w);
  }
  return format_trajectory_csv(t);
}

// Tool: a 10 mm × 100 mm cylinder on the flange axis; configurations with it pointing down.
const std::string kTool = "cylinder:10mm,100mm";
const JointVector kQ1 = (JointVector() << 0.0, -1.3, 1.5, -1.771, -1.5708, 0.0).finished();
const JointVector kQ2 = (JointVector() << 0.3, -1.2, 1.6, -1.971, -1.5708, 0.0).finished();
const JointVector kQ3 = (JointVector() << 0.6, -1.3, 1.5, -1.771, -1.5708, 0.0).finished();

/// Lowest Base z of the tool cylinder at q (closed form for a tilted cylinder).
double tool_bottom(const JointVector& q) {
  const Isometry3 X = ur5().forward(q);
  const double az = X.linear()(2, 2);
  const Vector3 c = X * Vector3(0, 0, 0.05);
  return c.z() - 0.05 * std::abs(az) - 0.01 * std::sqrt(std::max(0.0, 1.0 - az * az));
}

TEST(CollideCli, ClearPathReportsEveryWaypointAndExitsZero) {
  TempFiles files;
  const auto traj = files.make("traj.csv", csv_of({kQ1, kQ2, kQ3}));
  const auto r = run_urcam({"collide", traj.string(), "--robot", "ur5", "--tool", kTool, "--table",
                            "-0.3", "--margin", "5mm"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const auto lines = test::non_empty_lines_of(r.out);
  ASSERT_GE(lines.size(), 5u) << r.out;
  EXPECT_EQ(lines[0], "waypoint clearance_m margin_m pair");
  EXPECT_EQ(lines[1].rfind("1 ", 0), 0u) << lines[1];
  EXPECT_NE(r.out.find("3 waypoints, 2 segments"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("0 findings"), std::string::npos) << r.out;
}

TEST(CollideCli, TableAboveTheToolAtOneWaypointExitsFourNamingIt) {
  TempFiles files;
  const auto traj = files.make("traj.csv", csv_of({kQ1, kQ2, kQ3}));
  // Waypoint 2 is the lowest; the table top 2 mm above its tool end.
  ASSERT_LT(tool_bottom(kQ2), tool_bottom(kQ1) - 0.01);
  ASSERT_LT(tool_bottom(kQ2), tool_bottom(kQ3) - 0.01);
  // The tool works low: the shoulder and the upper arm's root sit in this table (allowed).
  const double table = tool_bottom(kQ2) + 0.002;
  const auto r =
      run_urcam({"collide", traj.string(), "--robot", "ur5", "--tool", kTool, "--table", num(table),
                 "--allow", "shoulder_link:table", "--allow", "upper_arm_link:table", "--json"});
  ASSERT_EQ(r.exit_code, 4) << describe(r);
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j["ok"].get<bool>());
  const auto& w2 = j["waypoints"][1];
  EXPECT_EQ(w2["pair"][0], "tool");
  EXPECT_EQ(w2["pair"][1], "table");
  EXPECT_NEAR(w2["clearance_m"].get<double>(), -0.002, 1e-6);
  EXPECT_TRUE(w2["collision"].get<bool>());
  EXPECT_NEAR(w2["penetration_m"].get<double>(), 0.002, 1e-6);
  // Waypoints 1 and 3 are clear; their worst pair is no farther than the tool from the table.
  for (const int k : {0, 2}) {
    const double c = j["waypoints"][k]["clearance_m"].get<double>();
    EXPECT_GT(c, 0.0);
    EXPECT_LE(c, tool_bottom(k == 0 ? kQ1 : kQ3) - table + 1e-9);
    EXPECT_FALSE(j["waypoints"][k]["collision"].get<bool>());
  }
  bool named = false;
  for (const auto& f : j["findings"]) {
    named =
        named || f.get<std::string>().rfind("waypoint 2: tool vs table: distance -0.002", 0) == 0;
  }
  EXPECT_TRUE(named) << j["findings"].dump();
  // Text mode says the same.
  const auto t =
      run_urcam({"collide", traj.string(), "--robot", "ur5", "--tool", kTool, "--table", num(table),
                 "--allow", "table:shoulder_link", "--allow", "table:upper_arm_link"});
  EXPECT_EQ(t.exit_code, 4);
  EXPECT_NE(t.out.find("waypoint 2: tool vs table: distance -0.002000 m (penetration 0.002000 m)"),
            std::string::npos)
      << t.out;
}

TEST(CollideCli, ThinObstacleBetweenClearWaypointsIsASegmentFinding) {
  TempFiles files;
  const JointVector q0 = kQ1;
  JointVector q1 = kQ1;
  q1[0] += 0.6;
  const auto traj = files.make("traj.csv", csv_of({q0, q1}));
  const Isometry3 X0 = ur5().forward(q0);
  const Isometry3 X1 = ur5().forward(q1);
  const Isometry3 Xm = ur5().forward(0.5 * (q0 + q1));
  const Vector3 motion = (X1.translation() - X0.translation()).normalized();
  const Vector3 axis = Xm.linear().col(2);
  Matrix3 R;
  R.col(0) = motion;
  R.col(2) = (axis - axis.dot(motion) * motion).normalized();
  R.col(1) = R.col(2).cross(R.col(0));
  const Vector3 c = Xm * Vector3(0, 0, 0.1) + R.col(2) * 0.12;  // tool's last 30 mm cross it
  const Vector3 rv = rotation_vector(R);
  const std::string box = "box:" + num(c.x()) + "," + num(c.y()) + "," + num(c.z()) +
                          ",2mm,300mm,300mm," + num(rv.x()) + "," + num(rv.y()) + "," + num(rv.z());
  const auto r =
      run_urcam({"collide", traj.string(), "--robot", "ur5", "--tool", kTool, "--obstacle", box});
  ASSERT_EQ(r.exit_code, 4) << describe(r);
  EXPECT_NE(r.out.find("segment 1-2 (s = 0."), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("tool vs obstacle_1: distance -"), std::string::npos) << r.out;
  // Both waypoints are clear on their own.
  const auto w = run_urcam({"collide", traj.string(), "--robot", "ur5", "--tool", kTool,
                            "--obstacle", box, "--no-segments"});
  EXPECT_EQ(w.exit_code, 0) << describe(w);
}

TEST(CollideCli, PartInMillimetresPlacedByPose) {
  // A 100 mm cube (ASCII STL in mm) placed with its top face 7 mm below the tool end at kQ1.
  TempFiles files;
  std::string stl = "solid cube\n";
  const double h = 50.0;
  const double v[8][3] = {{-h, -h, -h}, {h, -h, -h}, {-h, h, -h}, {h, h, -h},
                          {-h, -h, h},  {h, -h, h},  {-h, h, h},  {h, h, h}};
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) {
    stl += "facet normal 0 0 0\nouter loop\n";
    for (int k = 0; k < 3; ++k) {
      stl += "vertex " + num(v[t[k]][0]) + " " + num(v[t[k]][1]) + " " + num(v[t[k]][2]) + "\n";
    }
    stl += "endloop\nendfacet\n";
  }
  stl += "endsolid cube\n";
  const auto part = files.make("cube.stl", stl);
  const auto traj = files.make("traj.csv", csv_of({kQ1}));
  const Vector3 tip = ur5().forward(kQ1) * Vector3(0, 0, 0.1);
  const double top = tool_bottom(kQ1) - 0.007;
  const std::string pose = num(tip.x()) + "," + num(tip.y()) + "," + num(top - 0.05) + ",0,0,0";
  const auto r = run_urcam({"collide", traj.string(), "--robot", "ur5", "--tool", kTool, "--part",
                            part.string(), "--part-units", "mm", "--part-pose", pose,
                            "--no-self-collision", "--json"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["waypoints"][0]["pair"][1], "part");
  EXPECT_NEAR(j["waypoints"][0]["clearance_m"].get<double>(), 0.007, 1e-6);
  // With a 10 mm margin the same cell is a finding (exit 4).
  const auto m =
      run_urcam({"collide", traj.string(), "--robot", "ur5", "--tool", kTool, "--part",
                 part.string(), "--part-pose", pose, "--no-self-collision", "--margin", "10mm"});
  EXPECT_EQ(m.exit_code, 4) << describe(m);
  EXPECT_NE(m.out.find("waypoint 1: tool vs part: distance 0.007000 m, required 0.010000 m"),
            std::string::npos)
      << m.out;
}

TEST(CollideCli, BadInputNamesTheFlagValueOrFile) {
  TempFiles files;
  const auto traj = files.make("traj.csv", csv_of({kQ1, kQ2}));
  struct Case {
    std::vector<std::string> extra;
    std::vector<std::string> needles;
  };
  const std::vector<Case> cases = {
      {{"--tool", "cylinder:0.01"}, {"--tool 'cylinder:0.01'", "expected 2 values"}},
      {{"--tool", "cylinder:0.01,abc"}, {"--tool 'cylinder:0.01,abc'", "'abc'"}},
      {{"--tool", "cyl:1,2"}, {"--tool 'cyl:1,2'", "unknown shape 'cyl'"}},
      {{"--tool", "cylinder:-1mm,10mm"}, {"--tool 'cylinder:-1mm,10mm'", "radius"}},
      {{"--tool", "capsule:10mm,10mm"}, {"--tool 'capsule:10mm,10mm'", "L >= 2R"}},
      {{"--tool", "mesh:/nonexistent/torch.stl"}, {"/nonexistent/torch.stl"}},
      {{"--part", "/nonexistent/part.stl"}, {"--part", "/nonexistent/part.stl"}},
      {{"--obstacle", "box:1,2,3"}, {"--obstacle 'box:1,2,3'", "6 or 9 values"}},
      {{"--allow", "tool:nothing", "--tool", kTool}, {"--allow", "unknown body 'nothing'"}},
      {{"--allow", "tool"}, {"--allow", "A:B"}},
      {{"--margin", "-1mm"}, {"--margin"}},
      {{"--part-units", "furlong", "--part", "x.stl"}, {"--part-units", "furlong"}},
      {{"--link-geometry", "convex"}, {"--link-geometry: expected hull or mesh, got 'convex'"}},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = {"collide", traj.string(), "--robot", "ur5"};
    args.insert(args.end(), c.extra.begin(), c.extra.end());
    const auto r = run_urcam(args);
    EXPECT_EQ(r.exit_code, 2) << describe(r);
    for (const std::string& n : c.needles) {
      EXPECT_NE(r.err.find(n), std::string::npos) << "missing '" << n << "' in: " << r.err;
    }
  }
  // A waypoint without joints is named.
  const auto poses = files.make("poses.csv", "0,0.4,0.1,0.3,3.14159,0,0,,,,,,\n");
  const auto r = run_urcam({"collide", poses.string(), "--robot", "ur5"});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("waypoint 1 has no joints"), std::string::npos) << r.err;
}

TEST(CollideCli, LinkHullsAreConservativeAgainstTheLinkMeshes) {
  // Self-clearance of the bare arm at three configurations: with the links as their convex hulls
  // (default) every clearance is at most the exact one of the meshes, and within the sum of the
  // two links' hull deviations (< 80 mm for the UR5's links, docs/collision.md).
  TempFiles files;
  const auto traj = files.make("traj.csv", csv_of({kQ1, kQ2, kQ3}));
  auto clearances = [&](const std::string& mode) {
    const auto r = run_urcam({"collide", traj.string(), "--robot", "ur5", "--link-geometry", mode,
                              "--no-segments", "--json"});
    EXPECT_EQ(r.exit_code, 0) << describe(r);
    const nlohmann::json j = nlohmann::json::parse(r.out);  // kept: the loop refers into it
    std::vector<double> c;
    for (const auto& w : j["waypoints"]) {
      c.push_back(w["clearance_m"].get<double>());
    }
    return c;
  };
  const std::vector<double> hull = clearances("hull");
  const std::vector<double> mesh = clearances("mesh");
  ASSERT_EQ(hull.size(), 3u);
  ASSERT_EQ(mesh.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_LE(hull[k], mesh[k] + 1e-6) << k;
    EXPECT_GT(hull[k], mesh[k] - 0.08) << k;
    EXPECT_GT(hull[k], 0.0) << k;
  }
}

TEST(CollideCli, SameInputGivesByteIdenticalOutput) {
  TempFiles files;
  const auto traj = files.make("traj.csv", csv_of({kQ1, kQ2, kQ3}));
  const std::vector<std::string> args = {
      "collide", traj.string(), "--robot", "ur5",        "--tool",
      kTool,     "--table",     "-0.1",    "--obstacle", "box:0.5,0.3,0,0.1,0.1,1",
      "--json"};
  const auto a = run_urcam(args);
  const auto b = run_urcam(args);
  EXPECT_EQ(a.exit_code, b.exit_code);
  EXPECT_EQ(a.out, b.out);
  EXPECT_FALSE(a.out.empty());
}

}  // namespace
}  // namespace urcam
