// `urcam solve` run as a child process (URCAM_CLI_EXE): joints filled in, forward kinematics of
// the written joints reproduces the written poses, free-Z, the report, exit codes and messages.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "urcam/core/pose.hpp"
#include "urcam/core/trajectory_csv.hpp"
#include "urcam/robots/robot_loader.hpp"

namespace {

using urcam::Isometry3;
using urcam::JointVector;
using urcam::test::describe;
using urcam::test::run_urcam;
using urcam::test::TempFiles;

constexpr double kPi = 3.14159265358979323846;

const urcam::RobotModel& ur5() {
  static const urcam::RobotModel robot = urcam::robots::load_robot("ur5");
  return robot;
}

/// A Table 2 CSV of TCP poses (joints empty) made by FK from a smooth joint path.
urcam::Trajectory pose_path(int n) {
  urcam::Trajectory t;
  const JointVector centre = (JointVector() << 0.3, -1.2, 1.4, -1.8, -1.5708, 0.6).finished();
  for (int k = 0; k < n; ++k) {
    JointVector q = centre;
    for (int j = 0; j < urcam::kNumJoints; ++j) q[j] += 0.2 * std::sin(0.05 * k * (1 + j));
    urcam::Waypoint w;
    w.pose_BT = urcam::pose_to_vector(ur5().forward(q));
    t.waypoints.push_back(w);
  }
  return t;
}

/// The largest FK error (m / rad) between the written joints and the written poses.
double round_trip_error(const urcam::Trajectory& t) {
  double worst = 0.0;
  for (const urcam::Waypoint& w : t.waypoints) {
    EXPECT_TRUE(w.q.has_value());
    if (!w.q) return 1e9;
    const Isometry3 X = ur5().forward(*w.q);
    worst = std::max(worst, (X.translation() - w.X_BT().translation()).norm());
    worst = std::max(worst, urcam::rotation_angle_between(X.linear(), w.X_BT().linear()));
  }
  return worst;
}

TEST(SolveCli, FillsJointsThatReproduceThePoses) {
  TempFiles files;
  const auto in = files.make("path.csv", urcam::format_trajectory_csv(pose_path(60)));
  const auto out = files.name("traj.csv");
  const auto report = files.name("report.json");
  const auto r = run_urcam(
      {"solve", in.string(), "-o", out.string(), "--robot", "ur5", "--report", report.string()});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_NE(r.out.find("wrote " + out.string() + ": 60 waypoints"), std::string::npos) << r.out;
  const urcam::Trajectory t = urcam::read_trajectory_csv(out);
  const urcam::Trajectory given = urcam::read_trajectory_csv(in);
  ASSERT_EQ(t.waypoints.size(), 60u);
  for (std::size_t k = 0; k < t.waypoints.size(); ++k) {
    EXPECT_EQ(*t.waypoints[k].pose_BT, *given.waypoints[k].pose_BT);  // poses untouched
  }
  EXPECT_LE(round_trip_error(t), 1e-9);
  const auto j = nlohmann::json::parse(urcam::test::read_text(report));
  EXPECT_EQ(j["status"], "solved");
  EXPECT_EQ(j["message"], "solved");
  EXPECT_TRUE(j["time_s"]["stage1"].is_number());
  EXPECT_TRUE(j["time_s"]["stage2"].is_number());
  EXPECT_GE(j["iterations"].get<int>(), 0);
  ASSERT_EQ(j["margins"]["pos_err"].size(), 60u);
  for (const auto& v : j["margins"]["pos_err"]) EXPECT_LE(v.get<double>(), 1e-9);
  EXPECT_TRUE(j["failed_index"].is_null());
  ASSERT_EQ(j["candidate_counts"].size(), 60u);
  ASSERT_EQ(j["free_z"].size(), 60u);
  EXPECT_GE(j["candidate_counts"][0].get<int>(), 8);
}

TEST(SolveCli, FreeZWritesTheRotatedPoseSolved) {
  TempFiles files;
  // Tool Z down, X along a circle traced three times: impossible without turning about Z.
  urcam::Trajectory path;
  const int n = 300;
  for (int k = 0; k < n; ++k) {
    const double phi = 2.0 * kPi * 3 * k / (n - 1);
    Isometry3 X = Isometry3::Identity();
    X.translation() = urcam::Vector3(0.05 + 0.1 * std::cos(phi), -0.45 + 0.1 * std::sin(phi), 0.25);
    const urcam::Vector3 x(-std::sin(phi), std::cos(phi), 0.0);
    const urcam::Vector3 z(0.0, 0.0, -1.0);
    X.linear().col(0) = x;
    X.linear().col(1) = z.cross(x);
    X.linear().col(2) = z;
    urcam::Waypoint w;
    w.pose_BT = urcam::pose_to_vector(X);
    path.waypoints.push_back(w);
  }
  const auto in = files.make("circle.csv", urcam::format_trajectory_csv(path));
  const auto out = files.name("traj.csv");
  const auto report = files.name("report.json");

  const auto fixed = run_urcam({"solve", in.string(), "-o", out.string(), "--robot", "ur5",
                                "--speed", "20mm", "--report", report.string()});
  ASSERT_EQ(fixed.exit_code, 3) << describe(fixed);
  EXPECT_NE(fixed.err.find("urcam solve: " + in.string() + ": waypoint "), std::string::npos);
  EXPECT_NE(fixed.err.find("no transition from waypoint"), std::string::npos) << fixed.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  const auto jf = nlohmann::json::parse(urcam::test::read_text(report));
  EXPECT_EQ(jf["status"], "infeasible waypoint");
  EXPECT_TRUE(jf["failed_index"].is_number());

  const auto free = run_urcam({"solve", in.string(), "-o", out.string(), "--robot", "ur5",
                               "--speed", "20mm", "--free-z", "180deg", "--free-z-samples", "8"});
  ASSERT_EQ(free.exit_code, 0) << describe(free);
  const urcam::Trajectory t = urcam::read_trajectory_csv(out);
  ASSERT_EQ(t.waypoints.size(), path.waypoints.size());
  EXPECT_LE(round_trip_error(t), 1e-9);
  for (std::size_t k = 0; k < t.waypoints.size(); ++k) {
    const Isometry3 a = t.waypoints[k].X_BT();
    const Isometry3 b = path.waypoints[k].X_BT();
    EXPECT_LE((a.translation() - b.translation()).norm(), 1e-12);
    EXPECT_LE((a.linear().col(2) - b.linear().col(2)).norm(), 1e-12);
  }
}

TEST(SolveCli, UnreachableWaypointExitsThreeWithIndexAndReason) {
  TempFiles files;
  urcam::Trajectory path = pose_path(20);
  (*path.waypoints[7].pose_BT)[0] = 1.5;
  const auto in = files.make("far.csv", urcam::format_trajectory_csv(path));
  const auto out = files.name("traj.csv");
  const auto r = run_urcam({"solve", in.string(), "-o", out.string(), "--robot", "ur5"});
  EXPECT_EQ(r.exit_code, 3) << describe(r);
  EXPECT_EQ(r.err, "urcam solve: " + in.string() +
                       ": waypoint 7: no IK solution: wrist point out of the arm's reach (elbow "
                       "cannot span it) (waypoints count from 0; CSV data row 8)\n");
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(SolveCli, BadInputExitsTwo) {
  TempFiles files;
  const auto in = files.make("path.csv", urcam::format_trajectory_csv(pose_path(5)));
  const auto out = files.name("traj.csv");
  struct Case {
    std::vector<std::string> extra;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"--free-z", "200deg"}, "--free-z: expected an angle in [0, 180deg], got '200deg'"},
      {{"--free-z-samples", "0"}, "--free-z-samples: expected an integer in [1, 360], got '0'"},
      {{"--speed", "0"}, "--speed: expected a process speed > 0 m/s, got '0'"},
      {{"--speed", "50deg/s"}, "--speed: '50deg/s': expected a speed (e.g. 50mm/s"},
      {{"--tool", "cylinder:10mm,100mm", "--self-activation", "0"},
       "--self-activation: expected a length > 0, got '0'"},
      {{"--slack", "0.5"}, "--slack: expected a factor >= 1, got '0.5'"},
      {{"--tcp", "1,2"}, "--tcp: expected 6 values, got 2"},
      {{"--start", "1,2,3"}, "--start: expected 6 values, got 3"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = {"solve", in.string(), "-o", out.string(), "--robot", "ur5"};
    args.insert(args.end(), c.extra.begin(), c.extra.end());
    const auto r = run_urcam(args);
    EXPECT_EQ(r.exit_code, 2) << describe(r);
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
  }

  // A movej row with joints only: solve needs a pose on every row.
  const auto nopose = files.make(
      "nopose.csv", "move,x,y,z,rx,ry,rz,q1,q2,q3,q4,q5,q6\n1,,,,,,,0,-1.5,1.5,0,1.5,0\n");
  const auto r1 = run_urcam({"solve", nopose.string(), "-o", out.string(), "--robot", "ur5"});
  EXPECT_EQ(r1.exit_code, 2) << describe(r1);
  EXPECT_NE(r1.err.find("waypoint 0 (data row 1) has no pose"), std::string::npos) << r1.err;

  const auto r2 = run_urcam({"solve", "/nonexistent/p.csv", "-o", out.string(), "--robot", "ur5"});
  EXPECT_EQ(r2.exit_code, 2) << describe(r2);
  const auto r3 = run_urcam({"solve", in.string(), "-o", in.string(), "--robot", "ur5"});
  EXPECT_EQ(r3.exit_code, 2) << describe(r3);
  EXPECT_NE(r3.err.find("is the input file"), std::string::npos) << r3.err;
  const auto r4 = run_urcam({"solve", in.string(), "-o", out.string(), "--robot", "ur99"});
  EXPECT_EQ(r4.exit_code, 2) << describe(r4);
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(SolveCli, SpeedTakesSpeedUnitsAndTheLengthPerSecondSpelling) {
  // --speed 50mm/s, 3m/min and the older 50mm (a length per second) are the same speed: the
  // three outputs are byte-identical.
  TempFiles files;
  const auto in = files.make("path.csv", urcam::format_trajectory_csv(pose_path(5)));
  std::vector<std::string> texts;
  for (const std::string speed : {"50mm/s", "3m/min", "50mm"}) {
    const auto out = files.name("traj.csv");
    const auto r =
        run_urcam({"solve", in.string(), "-o", out.string(), "--robot", "ur5", "--speed", speed});
    ASSERT_EQ(r.exit_code, 0) << describe(r);
    texts.push_back(urcam::test::read_text(out));
  }
  EXPECT_EQ(texts[0], texts[1]);
  EXPECT_EQ(texts[0], texts[2]);
}

TEST(SolveCli, HelpDescribesBothStages) {
  const auto r = run_urcam({"solve", "--help"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_NE(r.out.find("stage 2, one nonlinear"), std::string::npos) << r.out;
  for (const char* flag : {"--free-z", "--position-tol", "--tilt-tol", "--solver", "--hessian",
                           "--max-iter", "--threads", "--allow-partial", "--report"}) {
    EXPECT_NE(r.out.find(flag), std::string::npos) << flag;
  }
}

/// A straight line in front of the UR5, tool down, as a Table 2 CSV.
urcam::Trajectory line_csv(int n) {
  urcam::Trajectory t;
  for (int k = 0; k < n; ++k) {
    Isometry3 X = Isometry3::Identity();
    X.linear() = Eigen::AngleAxisd(kPi, urcam::Vector3::UnitX()).toRotationMatrix();
    X.translation() = urcam::Vector3(0.3 - 0.3 * k / (n - 1), -0.4 - 0.1 * k / (n - 1), 0.2);
    urcam::Waypoint w;
    w.pose_BT = urcam::pose_to_vector(X);
    t.waypoints.push_back(w);
  }
  return t;
}

TEST(SolveCli, TolerancesDiagnosticsColumnsAndReport) {
  TempFiles files;
  const urcam::Trajectory path = line_csv(40);
  const auto in = files.make("line.csv", urcam::format_trajectory_csv(path));
  const auto out = files.name("traj.csv");
  const auto report = files.name("r.json");
  const auto r = run_urcam({"solve", in.string(), "-o", out.string(), "--robot", "ur5", "--tcp",
                            "0,0,100mm,0,0,0", "--position-tol", "0.1mm", "--tilt-tol", "1deg",
                            "--report", report.string()});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_NE(r.out.find("ipopt"), std::string::npos) << r.out;
  const urcam::Trajectory t = urcam::read_trajectory_csv(out);
  ASSERT_EQ(t.waypoints.size(), 40u);
  for (const char* c : {"pos_err", "tilt", "z_rot", "sin_q5", "sin_q3", "shoulder_dist",
                        "limit_margin", "manipulability", "speed_ratio"}) {
    EXPECT_NE(std::find(t.extra_columns.begin(), t.extra_columns.end(), c), t.extra_columns.end())
        << c;
  }
  Isometry3 X_FT = Isometry3::Identity();
  X_FT.translation() = urcam::Vector3(0, 0, 0.1);
  const auto pos_col = static_cast<std::size_t>(
      std::find(t.extra_columns.begin(), t.extra_columns.end(), "pos_err") -
      t.extra_columns.begin());
  for (std::size_t k = 0; k < t.waypoints.size(); ++k) {
    // Independent check against the input target: within the tolerances.
    const Isometry3 X = ur5().forward(*t.waypoints[k].q) * X_FT;
    const Isometry3 target = path.waypoints[k].X_BT();
    const double dp = (X.translation() - target.translation()).norm();
    EXPECT_LE(dp, 1e-4 + 1e-7) << k;
    EXPECT_NEAR(t.waypoints[k].extra[pos_col], dp, 1e-9) << k;
    const double tilt = std::acos(std::min(1.0, X.linear().col(2).dot(target.linear().col(2))));
    EXPECT_LE(tilt, kPi / 180.0 + 1e-6) << k;
    // The written pose is the pose reached.
    EXPECT_LE((X.translation() - t.waypoints[k].X_BT().translation()).norm(), 1e-9);
  }
  const auto j = nlohmann::json::parse(urcam::test::read_text(report));
  EXPECT_EQ(j["status"], "solved");
  EXPECT_EQ(j["solver"], "ipopt");
  EXPECT_EQ(j["hessian"], "exact");
  EXPECT_GT(j["iterations"].get<int>(), 0);
  EXPECT_GT(j["problem"]["variables"].get<int>(), 0);
  ASSERT_EQ(j["margins"]["tilt"].size(), 40u);
  ASSERT_EQ(j["margins"]["limit_margin"].size(), 40u);
}

TEST(SolveCli, OutputIsDeterministic) {
  TempFiles files;
  const auto in = files.make("line.csv", urcam::format_trajectory_csv(line_csv(30)));
  const auto a = files.name("a.csv");
  const auto b = files.name("b.csv");
  for (const auto& out : {a, b}) {
    const auto r = run_urcam({"solve", in.string(), "-o", out.string(), "--robot", "ur5",
                              "--position-tol", "0.2mm", "--tilt-tol", "2deg"});
    ASSERT_EQ(r.exit_code, 0) << describe(r);
  }
  const std::string ta = urcam::test::read_text(a);
  EXPECT_FALSE(ta.empty());
  EXPECT_EQ(ta, urcam::test::read_text(b));
}

TEST(SolveCli, SecondBackEndAndLimitedMemoryHessian) {
  TempFiles files;
  const auto in = files.make("line.csv", urcam::format_trajectory_csv(line_csv(10)));
  const auto out = files.name("traj.csv");
  const std::vector<std::vector<std::string>> variants = {
      {"--solver", "nlopt-slsqp", "--max-iter", "2000"},
      {"--hessian", "lbfgs", "--max-iter", "1000"},
      {"--solver", "none"}};
  for (const auto& extra : variants) {
    std::vector<std::string> args = {"solve", in.string(),      "-o",    out.string(), "--robot",
                                     "ur5",   "--position-tol", "0.5mm", "--tilt-tol", "1deg"};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = run_urcam(args);
    ASSERT_EQ(r.exit_code, 0) << describe(r);
    const urcam::Trajectory t = urcam::read_trajectory_csv(out);
    ASSERT_EQ(t.waypoints.size(), 10u);
    const urcam::Trajectory given = urcam::read_trajectory_csv(in);
    for (std::size_t k = 0; k < t.waypoints.size(); ++k) {
      const Isometry3 X = ur5().forward(*t.waypoints[k].q);
      EXPECT_LE((X.translation() - given.waypoints[k].X_BT().translation()).norm(), 5e-4 + 1e-7);
    }
  }
}

TEST(SolveCli, AllowPartialWritesTheFeasiblePrefixAndSaysSo) {
  TempFiles files;
  urcam::Trajectory path = pose_path(20);
  (*path.waypoints[7].pose_BT)[0] = 1.5;
  const auto in = files.make("far.csv", urcam::format_trajectory_csv(path));
  const auto out = files.name("traj.csv");
  const auto report = files.name("r.json");
  const auto r = run_urcam({"solve", in.string(), "-o", out.string(), "--robot", "ur5",
                            "--allow-partial", "--report", report.string()});
  EXPECT_EQ(r.exit_code, 3) << describe(r);
  EXPECT_NE(r.err.find("waypoint 7: no IK solution"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--allow-partial: wrote the feasible prefix, waypoints 0..6 of 20"),
            std::string::npos)
      << r.err;
  const urcam::Trajectory t = urcam::read_trajectory_csv(out);
  ASSERT_EQ(t.waypoints.size(), 7u);
  EXPECT_LE(round_trip_error(t), 1e-9);
  const auto j = nlohmann::json::parse(urcam::test::read_text(report));
  EXPECT_EQ(j["partial"], true);
  EXPECT_EQ(j["written_waypoints"], 7);
  EXPECT_EQ(j["failed_index"], 7);
}

TEST(SolveCli, BadStageTwoFlagsExitTwo) {
  TempFiles files;
  const auto in = files.make("path.csv", urcam::format_trajectory_csv(pose_path(5)));
  const auto out = files.name("traj.csv");
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--solver", "snopt"},
       "--solver: expected ipopt, nlopt-slsqp, nlopt-auglag or none, got 'snopt'"},
      {{"--hessian", "bfgs"}, "--hessian: expected exact or lbfgs, got 'bfgs'"},
      {{"--position-tol", "-1mm"}, "--position-tol: expected a length >= 0, got '-1mm'"},
      {{"--tilt-tol", "95deg"}, "--tilt-tol: expected an angle in [0, 90deg), got '95deg'"},
      {{"--max-iter", "0"}, "--max-iter: expected an integer >= 1, got '0'"},
      {{"--threads", "0"}, "--threads: expected an integer in [1, 64], got '0'"},
  };
  for (const auto& [extra, message] : cases) {
    std::vector<std::string> args = {"solve", in.string(), "-o", out.string(), "--robot", "ur5"};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = run_urcam(args);
    EXPECT_EQ(r.exit_code, 2) << describe(r);
    EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(out));
}

/// Sum over waypoints and joints of the squared second difference of the written joints (rad^2).
double second_difference_sum(const urcam::Trajectory& t) {
  double sum = 0.0;
  for (std::size_t k = 1; k + 1 < t.waypoints.size(); ++k) {
    sum += (*t.waypoints[k - 1].q - 2.0 * *t.waypoints[k].q + *t.waypoints[k + 1].q).squaredNorm();
  }
  return sum;
}

TEST(SolveCli, ObjectiveWeightFlagsChangeTheResult) {
  TempFiles files;
  // A smooth path with a +-0.4 mm zig-zag across it (a noisy scan): inside 1 mm / 2 deg the
  // NLP may straighten it, if the smoothing weights ask for it.
  urcam::Trajectory noisy = pose_path(60);
  for (std::size_t k = 0; k < noisy.waypoints.size(); ++k) {
    (*noisy.waypoints[k].pose_BT)[0] += (k % 2 == 0 ? 4e-4 : -4e-4);
  }
  const auto in = files.make("path.csv", urcam::format_trajectory_csv(noisy));
  const std::vector<std::string> base = {"--robot",      "ur5", "--position-tol", "1mm",
                                         "--tilt-tol",   "2deg"};
  std::filesystem::path last_report;
  const auto solve = [&](const std::string& name, const std::vector<std::string>& extra) {
    const std::filesystem::path out = files.name(name);  // each name() is a new unique path
    last_report = files.name(name + ".json");
    std::vector<std::string> args = {"solve", in.string(), "-o", out.string(),
                                     "--report", last_report.string()};
    args.insert(args.end(), base.begin(), base.end());
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = run_urcam(args);
    EXPECT_EQ(r.exit_code, 0) << describe(r);
    return urcam::read_trajectory_csv(out);
  };
  const urcam::Trajectory plain = solve("plain.csv", {});
  const urcam::Trajectory smooth = solve("smooth.csv", {"--weight-accel", "1000"});
  const urcam::Trajectory rough = solve("rough.csv", {"--weight-accel", "0", "--weight-step", "0"});
  ASSERT_EQ(plain.waypoints.size(), 60u);
  ASSERT_EQ(smooth.waypoints.size(), 60u);
  ASSERT_EQ(rough.waypoints.size(), 60u);
  // 100x the second-difference weight (default 10): a measurably smoother joint path.
  const double s_plain = second_difference_sum(plain);
  const double s_smooth = second_difference_sum(smooth);
  const double s_rough = second_difference_sum(rough);
  // Without the smoothing terms the zig-zag stays (0.0185 rad^2 here); the default weights
  // remove most of it (0.0139, near the path's own curvature, 0.0138); 100x more cannot do
  // worse than the default.
  EXPECT_GT(s_rough, 1.2 * s_plain) << s_rough << " vs " << s_plain;
  EXPECT_LE(s_smooth, s_plain * (1.0 + 1e-9)) << s_smooth << " vs " << s_plain;
  std::printf("second differences (rad^2): weights 0 %.6g, default %.6g, accel 1000 %.6g\n", s_rough, s_plain, s_smooth);
  // Per-joint and per-term forms are accepted and reported.
  solve("joints.csv", {"--weight-step", "1,1,1,2,2,2", "--weight-singularity", "1e-3,1e-4,0",
                       "--weight-orientation", "0.01"});
  const auto j =
      nlohmann::json::parse(urcam::test::read_text(last_report));
  const auto& w = j["options"]["weights"];
  EXPECT_EQ(w["step"], nlohmann::json::parse("[1,1,1,2,2,2]"));
  EXPECT_EQ(w["accel"], nlohmann::json::parse("[10,10,10,10,10,10]"));
  EXPECT_DOUBLE_EQ(w["wrist"].get<double>(), 1e-3);
  EXPECT_DOUBLE_EQ(w["elbow"].get<double>(), 1e-4);
  EXPECT_DOUBLE_EQ(w["shoulder"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(w["tilt"].get<double>(), 0.01);
  EXPECT_DOUBLE_EQ(w["rotation"].get<double>(), 0.01);
}

/// Checks the t column of a timed trajectory against its joints and poses: t starts at 0 and
/// increases; over every segment the mean joint speed |dq_j| / dt is at most v_max_j and the
/// chord speed of the TCP at most `speed` (a mean never exceeds the maximum it averages).
/// Returns the duration.
double check_timing(const urcam::Trajectory& t, double speed) {
  EXPECT_TRUE(t.waypoints.front().t.has_value());
  if (!t.waypoints.front().t) return 0.0;
  EXPECT_EQ(*t.waypoints.front().t, 0.0);
  const JointVector& v = ur5().limits().velocity;
  for (std::size_t k = 1; k < t.waypoints.size(); ++k) {
    const urcam::Waypoint& a = t.waypoints[k - 1];
    const urcam::Waypoint& b = t.waypoints[k];
    EXPECT_TRUE(b.t.has_value());
    if (!b.t) return 0.0;
    const double dt = *b.t - *a.t;
    EXPECT_GT(dt, 0.0) << k;
    const JointVector dq = *b.q - *a.q;
    EXPECT_LE((dq.array().abs() / v.array()).maxCoeff(), dt * (1.0 + 1e-6)) << k;
    // Written with 6 decimals: the chord's rounding (1e-6 m) over a ~0.1 s step.
    const double chord = (b.X_BT().translation() - a.X_BT().translation()).norm();
    EXPECT_LE(chord, speed * dt * (1.0 + 1e-6) + 2e-6) << k;
  }
  return *t.waypoints.back().t;
}

TEST(SolveCli, RetimeTwoStageAndCoupledWriteAProvenTColumn) {
  TempFiles files;
  const urcam::Trajectory path = pose_path(30);
  const auto in = files.make("path.csv", urcam::format_trajectory_csv(path));
  double length = 0.0;
  for (std::size_t k = 1; k < path.waypoints.size(); ++k) {
    length += (path.waypoints[k].X_BT().translation() - path.waypoints[k - 1].X_BT().translation())
                  .norm();
  }
  double durations[2] = {0.0, 0.0};
  int i = 0;
  for (const std::string mode : {"two-stage", "coupled"}) {
    const auto out = files.name(mode + ".csv");
    const auto report = files.name(mode + ".json");
    const auto r = run_urcam({"solve", in.string(), "-o", out.string(), "--robot", "ur5",
                              "--speed", "50mm", "--position-tol", "0.5mm", "--retime", mode,
                              "--report", report.string()});
    ASSERT_EQ(r.exit_code, 0) << describe(r);
    EXPECT_NE(r.out.find(mode + " timing "), std::string::npos) << r.out;
    const urcam::Trajectory t = urcam::read_trajectory_csv(out);
    ASSERT_EQ(t.waypoints.size(), 30u);
    durations[i] = check_timing(t, 0.05);
    // Constant process speed along a smooth path: the lower bound (length / speed) plus the
    // rest-to-rest ends (the arm starts and stops).
    EXPECT_GE(durations[i], length / 0.05 * (1.0 - 1e-6) - 0.5e-3 * 2 / 0.05);
    EXPECT_LE(durations[i], length / 0.05 * 1.2);
    const auto j = nlohmann::json::parse(urcam::test::read_text(report));
    EXPECT_EQ(j["retime"]["mode"], mode);
    const auto& res = j["retime"]["result"];
    if (mode == "two-stage") {
      EXPECT_EQ(res["status"], "ok") << res.dump();
      EXPECT_NEAR(res["duration_s"].get<double>(), durations[i], 1e-6);
      EXPECT_LE(res["max_velocity_ratio_1khz"].get<double>(), 1.0 + 1e-6);
      EXPECT_LE(res["max_acceleration_ratio_1khz"].get<double>(), 1.0 + 1e-3);
    } else {
      EXPECT_EQ(res["status"], "solved") << res.dump();
      EXPECT_LE(res["max_fd_velocity_ratio"].get<double>(), 1.0 + 1e-6);
      EXPECT_LE(res["max_fd_acceleration_ratio"].get<double>(), 1.0 + 1e-6);
      EXPECT_NEAR(res["output"]["duration_s"].get<double>(), durations[i], 1e-6);
      EXPECT_LE(res["output"]["max_velocity_ratio_1khz"].get<double>(), 1.0 + 1e-6);
      EXPECT_LE(res["output"]["max_acceleration_ratio_1khz"].get<double>(), 1.0 + 1e-3);
      EXPECT_TRUE(res["two_stage"]["duration_s"].is_number());
    }
    ++i;
  }
  std::printf("30 waypoints at 50 mm/s: two-stage %.4f s, coupled %.4f s, lower bound %.4f s\n",
              durations[0], durations[1], length / 0.05);
}

TEST(SolveCli, BadRetimeFlagsExitTwo) {
  TempFiles files;
  const auto in = files.make("path.csv", urcam::format_trajectory_csv(pose_path(5)));
  const auto out = files.name("traj.csv");
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--retime", "fast"}, "--retime: expected none, two-stage or coupled, got 'fast'"},
      {{"--retime", "coupled", "--solver", "nlopt-slsqp"},
       "--retime coupled: expected --solver ipopt"},
      {{"--retime", "coupled", "--allow-partial"},
       "--retime coupled: expected no --allow-partial"},
  };
  for (const auto& [extra, message] : cases) {
    std::vector<std::string> args = {"solve", in.string(), "-o", out.string(), "--robot", "ur5"};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = run_urcam(args);
    EXPECT_EQ(r.exit_code, 2) << describe(r);
    EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(SolveCli, BadWeightFlagsExitTwo) {
  TempFiles files;
  const auto in = files.make("path.csv", urcam::format_trajectory_csv(pose_path(5)));
  const auto out = files.name("traj.csv");
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--weight-step=-1"},
       "--weight-step: expected one weight or 6 comma-separated weights, each finite and >= 0, "
       "got '-1'"},
      {{"--weight-accel", "1,2,3,4,5,nan"},
       "--weight-accel: value 6 'nan' is not finite"},
      {{"--weight-singularity", "1,2"}, "--weight-singularity: expected 3 values, got 2"},
      {{"--weight-orientation", "lots"}, "--weight-orientation"},
  };
  for (const auto& [extra, message] : cases) {
    std::vector<std::string> args = {"solve", in.string(), "-o", out.string(), "--robot", "ur5"};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = run_urcam(args);
    EXPECT_EQ(r.exit_code, 2) << describe(r);
    EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace

namespace {

/// A straight line 100 mm long, the tool pointing straight down, its TCP `height` above Base z 0.
urcam::Trajectory line_above_table(double height) {
  urcam::Trajectory t;
  for (int k = 0; k <= 20; ++k) {
    urcam::Waypoint w;
    w.pose_BT = (urcam::Vector6() << 0.3 + 0.005 * k, -0.3, height, kPi, 0.0, 0.0).finished();
    t.waypoints.push_back(w);
  }
  return t;
}

TEST(SolveCli, CollisionFlagsKeepTheToolClearOfTheTable) {
  TempFiles files;
  const std::vector<std::string> cell = {"--robot",
                                         "ur5",
                                         "--tcp",
                                         "0,0,100mm,0,0,0",
                                         "--tool",
                                         "cylinder:10mm,100mm",
                                         "--table",
                                         "0",
                                         "--margin",
                                         "5mm",
                                         "--no-self-collision"};
  // 20 mm above the table: clear. Without the arm's own pairs (its upper arm passes 12 mm from
  // the base here) the closest pair is the tool's end (at the TCP) and the table, so the
  // clearance column is height - margin = 15 mm (exact for a cylinder over a plane).
  const auto in = files.make("high.csv", urcam::format_trajectory_csv(line_above_table(0.02)));
  const auto out = files.name("high_traj.csv");
  std::vector<std::string> args = {"solve", in.string(), "-o", out.string()};
  args.insert(args.end(), cell.begin(), cell.end());
  const auto r = run_urcam(args);
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const urcam::Trajectory t = urcam::read_trajectory_csv(out);
  const auto it = std::find(t.extra_columns.begin(), t.extra_columns.end(), "clearance");
  ASSERT_NE(it, t.extra_columns.end());
  const auto c = static_cast<std::size_t>(it - t.extra_columns.begin());
  for (const urcam::Waypoint& w : t.waypoints) EXPECT_NEAR(w.extra[c], 0.015, 1e-6);

  // 3 mm above the table: inside the 5 mm margin at every waypoint, so no candidate is clear.
  const auto low = files.make("low.csv", urcam::format_trajectory_csv(line_above_table(0.003)));
  args = {"solve", low.string(), "-o", files.name("low_traj.csv").string()};
  args.insert(args.end(), cell.begin(), cell.end());
  const auto bad = run_urcam(args);
  EXPECT_EQ(bad.exit_code, 3) << describe(bad);
  EXPECT_NE(bad.err.find("waypoint 0"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("table"), std::string::npos) << bad.err;
}

}  // namespace
