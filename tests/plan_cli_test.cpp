// `urcam plan` run as a child process: the drawing example end to end (independently re-checked),
// determinism, overrides, the documented exit codes for ten kinds of broken jobs, and no partial
// output after an interrupted run.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cli_support.hpp"
#include "urcam/core/pose.hpp"
#include "urcam/core/trajectory_csv.hpp"
#include "urcam/robots/robot_loader.hpp"

namespace {

namespace fs = std::filesystem;
using urcam::test::describe;
using urcam::test::read_text;
using urcam::test::run_urcam;
using urcam::test::TempDir;
using urcam::test::write_text;

const fs::path kExamples = fs::path(URCAM_SOURCE_DIR) / "examples";
const std::string kDrawingJob = (kExamples / "drawing" / "job.yaml").string();

const urcam::RobotModel& ur5() {
  static const urcam::RobotModel robot = urcam::robots::load_robot("ur5");
  return robot;
}

/// A job in `dir` drawing the example's horse, with `extra` appended (YAML).
std::string horse_job(const TempDir& dir, const std::string& extra = "") {
  const std::string job =
      "path:\n  source: image\n  image: " + (kExamples / "data" / "horse.png").string() +
      "\n  max_waypoints: 120\n" + extra;
  write_text(dir.path("job.yaml"), job);
  return dir.path("job.yaml").string();
}

TEST(PlanCli, DrawingExamplePlansAChecksProgram) {
  TempDir out("plan_drawing");
  const auto r = run_urcam({"plan", kDrawingJob, "-o", out.path().string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  for (const char* f : {"trajectory.csv", "program.script", "report.json", "path-preview.png"}) {
    EXPECT_TRUE(fs::is_regular_file(out.path(f))) << f;
  }
  // An independent replay of the written program against the written trajectory.
  const auto check = run_urcam({"check", out.path("program.script").string(), "--against",
                                out.path("trajectory.csv").string(), "--robot", "ur5"});
  EXPECT_EQ(check.exit_code, 0) << describe(check);

  const urcam::Trajectory t = urcam::read_trajectory_csv(out.path("trajectory.csv"));
  ASSERT_GT(t.waypoints.size(), 400u);
  const urcam::Isometry3 X_FT =
      urcam::pose_from_vector((urcam::Vector6() << 0, 0, 0.1, 0, 0, 0).finished());
  double process_length = 0.0;
  double t_prev = -1.0;
  for (std::size_t k = 0; k < t.waypoints.size(); ++k) {
    const urcam::Waypoint& w = t.waypoints[k];
    ASSERT_TRUE(w.q && w.pose_BT && w.t) << k;
    // The joints reach the pose (forward kinematics, pen TCP 100 mm).
    const urcam::Isometry3 X = ur5().forward(*w.q) * X_FT;
    EXPECT_LT((X.translation() - w.X_BT().translation()).norm(), 1e-9) << k;
    EXPECT_GT(*w.t, t_prev) << k;
    t_prev = *w.t;
    if (w.process.value_or(false)) {
      // On the board (the paper's layout, at Base y = -400 mm): x in [0, 0.2], z in [0.3, 0.5].
      EXPECT_NEAR(w.X_BT().translation().y(), -0.4, 1e-12) << k;
      EXPECT_GE(w.X_BT().translation().x(), -1e-9);
      EXPECT_LE(w.X_BT().translation().x(), 0.2 + 1e-9);
      EXPECT_GE(w.X_BT().translation().z(), 0.3 - 1e-9);
      EXPECT_LE(w.X_BT().translation().z(), 0.5 + 1e-9);
      // Consecutive joint configurations are close (no branch flip).
      EXPECT_LT((*w.q - *t.waypoints[k - 1].q).cwiseAbs().maxCoeff(), 0.2) << k;
      process_length += (w.X_BT().translation() - t.waypoints[k - 1].X_BT().translation()).norm();
    }
  }
  const auto report = nlohmann::json::parse(read_text(out.path("report.json")));
  EXPECT_EQ(report["status"], "planned");
  EXPECT_NEAR(report["summary"]["process_length_m"].get<double>(), process_length, 1e-9);
  // At 50 mm/s the drawing cannot take less than its length / speed.
  EXPECT_GE(report["summary"]["duration_s"].get<double>(), process_length / 0.05);
  EXPECT_DOUBLE_EQ(report["summary"]["duration_s"].get<double>(), t.waypoints.back().t.value());
  EXPECT_EQ(report["stages"].size(), 6u);
}

/// Plans examples/NAME/job.yaml into `out`, re-checks the program independently and returns the
/// report.
nlohmann::json plan_example(const std::string& name, const TempDir& out) {
  const std::string job = (kExamples / name / "job.yaml").string();
  const auto r = run_urcam({"plan", job, "-o", out.path().string(), "--quiet"});
  EXPECT_EQ(r.exit_code, 0) << name << "\n" << describe(r);
  const auto check = run_urcam({"check", out.path("program.script").string(), "--against",
                                out.path("trajectory.csv").string(), "--robot", "ur5"});
  EXPECT_EQ(check.exit_code, 0) << name << "\n" << describe(check);
  return nlohmann::json::parse(read_text(out.path("report.json")));
}

TEST(PlanCli, TumblerExampleFollowsTheCylinder) {
  TempDir out("plan_tumbler");
  const nlohmann::json report = plan_example("tumbler", out);
  // Three picks 30 deg apart on a 40 mm radius, 128 facets: the geodesic at constant height is
  // the polygon's arc, about 60 deg * 40 mm * sin(pi/128) / (pi/128); the 2 mm chords between
  // waypoints cut the polygon's corners and the end picks lie between facet corners, which
  // together stay below 0.05 %.
  const double facets = 128.0;
  const double expected = std::acos(-1.0) / 3.0 * 0.040 * std::sin(std::acos(-1.0) / facets) /
                          (std::acos(-1.0) / facets);
  EXPECT_NEAR(report["summary"]["process_length_m"].get<double>(), expected, 5e-4 * expected);
  const urcam::Trajectory t = urcam::read_trajectory_csv(out.path("trajectory.csv"));
  for (const urcam::Waypoint& w : t.waypoints) {
    if (!w.process.value_or(false)) continue;
    // On the wall (radius 40 mm about the tumbler's axis at Base (0, -0.45)) at 55 mm height.
    const urcam::Vector3 p = w.X_BT().translation();
    EXPECT_NEAR(std::hypot(p.x(), p.y() + 0.45), 0.040, 1.3e-5);
    EXPECT_NEAR(p.z(), 0.055, 1e-9);
    // The pen points into the wall: tool Z is the inward radial direction.
    const urcam::Vector3 z = w.X_BT().linear().col(2);
    const urcam::Vector3 inward = -urcam::Vector3(p.x(), p.y() + 0.45, 0.0).normalized();
    EXPECT_GT(z.dot(inward), std::cos(std::acos(-1.0) / 128.0) - 1e-9);
  }
}

TEST(PlanCli, HtmlFlagWritesTheOfflinePage) {
  TempDir out("plan_html");
  const auto r = run_urcam({"plan", (kExamples / "tumbler" / "job.yaml").string(), "-o",
                            out.path().string(), "--quiet", "--html"});
  if (r.exit_code == 4 && r.err.find("built without the viewer") != std::string::npos) {
    GTEST_SKIP() << "the viewer's JavaScript was not built (tools/web/node_modules missing)";
  }
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const std::string page = read_text(out.path("report.html"));
  EXPECT_TRUE(page.starts_with("<!DOCTYPE html>")) << page.substr(0, 80);
  // One self-contained file: no external script or stylesheet.
  EXPECT_EQ(page.find("<script src="), std::string::npos);
  EXPECT_EQ(page.find("<link rel=\"stylesheet\""), std::string::npos);
  EXPECT_GT(page.size(), 100000u);
}

TEST(PlanCli, GlueBeadExampleHoldsTheSpeedAwayFromCorners) {
  TempDir out("plan_glue");
  const nlohmann::json report = plan_example("glue_bead", out);
  // A closed loop 10 mm inside a 300 x 200 mm face: 2 * (280 + 180) mm.
  EXPECT_NEAR(report["summary"]["process_length_m"].get<double>(), 0.92, 1e-9);
  const std::string program = read_text(out.path("program.script"));
  EXPECT_NE(program.find("set_tool_digital_out(0, True)"), std::string::npos);
  // The speed drops below 20 mm/s only where the bead starts and ends (the tool turns there from
  // the vertical approach / into the vertical retract) and at the three corners in between, by
  // a few percent.
  const auto& retime = report["stages"][3]["metrics"];
  const auto& shortfalls = retime["process_speed_shortfalls"];
  ASSERT_EQ(shortfalls.size(), 5u) << shortfalls.dump();
  for (std::size_t i = 1; i + 1 < shortfalls.size(); ++i) {
    EXPECT_GT(shortfalls[i]["min_speed_m_s"].get<double>(), 0.018) << i;
  }
  EXPECT_LE(retime["max_tcp_speed_ratio_1khz"].get<double>(), 1.0 + 1e-6);
  // The 20 mm approach runs at the travel speed (250 mm/s, from rest): far quicker than the
  // 1 s it would take at the bead speed.
  const urcam::Trajectory t = urcam::read_trajectory_csv(out.path("trajectory.csv"));
  std::size_t first_bead = 0;
  while (first_bead < t.waypoints.size() && !t.waypoints[first_bead].process.value_or(false)) {
    ++first_bead;
  }
  ASSERT_GT(first_bead, 1u);
  // The approach ends at the bead's first point, the row before the first process row.
  const urcam::Waypoint& start = t.waypoints[first_bead - 1];
  EXPECT_NEAR((start.X_BT().translation() - t.waypoints[0].X_BT().translation()).norm(), 0.02,
              1e-9);
  EXPECT_LT(*start.t - *t.waypoints[0].t, 0.5);
  EXPECT_GT(*start.t - *t.waypoints[0].t, 0.02 / 0.25);
}

TEST(PlanCli, FilletWeldExampleKeepsTheTorchClear) {
  TempDir out("plan_fillet");
  const nlohmann::json report = plan_example("fillet_weld", out);
  // Half the seam round a 25 mm tube on 96 facets, 1 mm above the plate.
  EXPECT_NEAR(report["summary"]["process_length_m"].get<double>(),
              std::acos(-1.0) * 0.025 * std::sin(std::acos(-1.0) / 96) / (std::acos(-1.0) / 96),
              2e-4);
  const auto& collisions = report["stages"][3];
  ASSERT_EQ(collisions["stage"], "collisions");
  EXPECT_GE(collisions["metrics"]["min_clearance_minus_margin_m"].get<double>(), -1e-6);
  EXPECT_EQ(collisions["metrics"]["segments_uncertain"], 0);
  // An independent check of the written trajectory with the same cell, segments included.
  const auto check =
      run_urcam({"collide", out.path("trajectory.csv").string(), "--robot", "ur5", "--tcp",
                 "0,0,180mm,0,0,0", "--tool", "cone:20mm,6mm,160mm", "--part",
                 (kExamples / "fillet_weld" / "plate_tube.stl").string(), "--part-units", "mm",
                 "--part-pose", "0,-450mm,0,0,0,0", "--margin", "4.99mm"});
  EXPECT_EQ(check.exit_code, 0) << describe(check);
  // The torch points down into the corner between tube wall and plate (work angle 45 deg).
  const urcam::Trajectory t = urcam::read_trajectory_csv(out.path("trajectory.csv"));
  for (const urcam::Waypoint& w : t.waypoints) {
    if (!w.process.value_or(false)) continue;
    EXPECT_NEAR(w.X_BT().linear().col(2).z(), -std::sqrt(0.5), 1e-6);
  }
}

TEST(PlanCli, JerkLimitsGoThroughTheJerkStage) {
  // robot.joint_jerk_limits (here in deg/s^3) times the plan with the smooth law of the Ipopt
  // jerk stage; the report says how, and the limits hold at 1 kHz.
  TempDir in("plan_jerk_in");
  TempDir plain("plan_jerk_plain");
  TempDir limited("plan_jerk_out");
  const std::string job = horse_job(in);
  ASSERT_EQ(run_urcam({"plan", job, "-o", plain.path().string(), "--quiet"}).exit_code, 0);
  // 60 rad/s^3 per joint.
  const auto r = run_urcam({"plan", job, "-o", limited.path().string(), "--quiet", "--set",
                            "robot.joint_jerk_limits=[3437.7468 deg/s^3, 3437.7468 deg/s^3, "
                            "3437.7468 deg/s^3, 3437.7468 deg/s^3, 3437.7468 deg/s^3, "
                            "3437.7468 deg/s^3]"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const auto retime_metrics = [](const TempDir& dir) {
    const nlohmann::json report = nlohmann::json::parse(read_text(dir.path("report.json")));
    for (const auto& s : report["stages"]) {
      if (s["stage"] == "retime") return s["metrics"];
    }
    return nlohmann::json();
  };
  const nlohmann::json a = retime_metrics(plain);
  const nlohmann::json m = retime_metrics(limited);
  ASSERT_TRUE(m.contains("jerk_stage")) << m.dump();
  EXPECT_FALSE(a.contains("jerk_stage"));
  EXPECT_LE(m["max_jerk_ratio_1khz"].get<double>(), 1.0);
  EXPECT_LE(m["max_acceleration_ratio_1khz"].get<double>(), 1.0);
  EXPECT_LE(m["max_tcp_speed_ratio_1khz"].get<double>(), 1.0);
  EXPECT_GE(m["jerk_stage"]["ipopt_iterations"].get<int>(), 1);
  // The jerk stage's lower bound is the plain plan's duration (same retiming without jerk).
  EXPECT_DOUBLE_EQ(m["jerk_stage"]["duration_without_jerk_limits_s"].get<double>(),
                   a["duration_s"].get<double>());
  EXPECT_GE(m["duration_s"].get<double>(), a["duration_s"].get<double>());
  // The program carries the jerk-limited times (movel ... t=): its last waypoint time is the
  // trajectory's duration.
  const urcam::Trajectory t = urcam::read_trajectory_csv(limited.path("trajectory.csv"));
  ASSERT_FALSE(t.waypoints.empty());
  EXPECT_NEAR(*t.waypoints.back().t, m["duration_s"].get<double>(), 1e-6);
}

TEST(PlanCli, SameJobGivesByteIdenticalOutputs) {
  TempDir in("plan_det_in");
  TempDir a("plan_det_a");
  TempDir b("plan_det_b");
  const std::string job = horse_job(in);
  ASSERT_EQ(run_urcam({"plan", job, "-o", a.path().string(), "--quiet"}).exit_code, 0);
  ASSERT_EQ(run_urcam({"plan", job, "-o", b.path().string(), "--quiet"}).exit_code, 0);
  for (const char* f : {"trajectory.csv", "program.script", "report.json", "path-preview.png"}) {
    EXPECT_EQ(read_text(a.path(f)), read_text(b.path(f))) << f;
  }
}

TEST(PlanCli, OverridesDumpAndJsonSummary) {
  TempDir in("plan_set");
  const std::string job = horse_job(in);
  const auto dump = run_urcam(
      {"plan", job, "--set", "process.speed=20 mm/s", "--move", "movep", "--dump-config"});
  ASSERT_EQ(dump.exit_code, 0) << describe(dump);
  EXPECT_NE(dump.out.find("  speed: 0.02\n"), std::string::npos) << dump.out;
  EXPECT_NE(dump.out.find("  move: \"movep\"\n"), std::string::npos) << dump.out;

  TempDir out("plan_json");
  const auto r = run_urcam({"plan", job, "-o", out.path().string(), "--json", "--speed", "0.1"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "planned");
  EXPECT_GT(j["waypoints"].get<int>(), 100);
  EXPECT_TRUE(r.err.empty()) << r.err;  // --json: nothing else printed
  const auto report = nlohmann::json::parse(read_text(out.path("report.json")));
  EXPECT_NE(report["configuration"].get<std::string>().find("  speed: 0.1\n"), std::string::npos);
}

struct BrokenJob {
  const char* name;
  std::string yaml;  // appended to the horse job, or the whole job when `whole`
  bool whole;
  int exit_code;
  std::string message;  // expected in stderr
};

TEST(PlanCli, BrokenJobsGiveTheDocumentedExitCodeAndPlace) {
  TempDir in("plan_broken");
  cv::imwrite(in.path("blank.png").string(), cv::Mat(64, 64, CV_8UC1, cv::Scalar(255)));
  const std::string horse = (kExamples / "data" / "horse.png").string();
  const std::string job = in.path("job.yaml").string();
  const std::vector<BrokenJob> cases = {
      {"unknown key", "process:\n  sped: 1\n", false, 2,
       job + ":6:3: unknown key 'process.sped' (did you mean 'process.speed'?)"},
      {"wrong type", "process:\n  speed: [1, 2]\n", false, 2,
       job + ":6:10: process.speed: expected a speed"},
      {"negative speed", "process:\n  speed: -5 mm/s\n", false, 2,
       job + ":6:10: process.speed: -0.005 is out of range"},
      {"missing mesh", "part:\n  mesh: nothere.stl\n", false, 2,
       job + ":6:9: part.mesh: file '" + in.path("nothere.stl").string() + "' not found"},
      {"unit typo", "process:\n  approach: 20 mn\n", false, 2,
       job + ":6:13: process.approach: '20 mn' has unknown unit 'mn'"},
      {"robot file missing", "robot:\n  model: arms/my_ur.urdf\n", false, 2,
       job + ":6:10: robot.model: file '" + in.path("arms/my_ur.urdf").string() + "' not found"},
      {"unknown robot", "robot:\n  model: ur7\n", false, 2,
       job + ":6:10: robot.model: unknown robot 'ur7'"},
      {"empty image", "path:\n  source: image\n  image: blank.png\n", true, 2,
       "path: " + in.path("blank.png").string()},
      {"unreachable placement", "  plane: pose\n  plane_pose: [3, 0, 0.1, 0, 0, 0]\n", false, 3,
       "joint path: waypoint 0"},
      {"picks without a part", "path:\n  source: surface\n  picks: [[0, 0, 0], [1, 0, 0]]\n", true,
       2, job + ":2:11: path.source surface needs part.mesh"},
      {"picks off the part",
       "part: {mesh: " + (kExamples / "tumbler" / "tumbler.stl").string() +
           "}\npath:\n  source: surface\n  picks: [[40 mm, 0, 55 mm], [0, 60 mm, 55 mm]]\n",
       true, 2, job + ":4:10: path.picks: pick 2"},
  };
  for (const BrokenJob& c : cases) {
    TempDir out("plan_broken_out");
    if (c.whole) {
      write_text(in.path("job.yaml"), c.yaml);
    } else {
      write_text(in.path("job.yaml"),
                 "path:\n  source: image\n  image: " + horse + "\n  max_waypoints: 50\n" + c.yaml);
    }
    const auto r = run_urcam({"plan", job, "-o", out.path().string(), "--quiet"});
    EXPECT_EQ(r.exit_code, c.exit_code) << c.name << "\n" << describe(r);
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.name << "\n" << describe(r);
    // Nothing but (on a stage failure) the report is written.
    EXPECT_FALSE(fs::exists(out.path("trajectory.csv"))) << c.name;
    EXPECT_FALSE(fs::exists(out.path("program.script"))) << c.name;
  }
}

TEST(PlanCli, UsageAndOutputFolderErrors) {
  TempDir in("plan_usage");
  const std::string job = horse_job(in);
  const auto no_out = run_urcam({"plan", job});
  EXPECT_EQ(no_out.exit_code, 1) << describe(no_out);
  EXPECT_NE(no_out.err.find("expected -o OUTDIR"), std::string::npos);
  const auto bad_flag = run_urcam({"plan", job, "-o", in.path("o").string(), "--sped", "1"});
  EXPECT_EQ(bad_flag.exit_code, 1) << describe(bad_flag);
  // An output "folder" below a regular file cannot be created.
  write_text(in.path("file.txt"), "x");
  const auto r = run_urcam({"plan", job, "-o", in.path("file.txt").string() + "/out"});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("-o: cannot create the output folder"), std::string::npos) << r.err;
}

TEST(PlanCli, InterruptedRunLeavesNoPartialOutput) {
  TempDir out("plan_kill");
  // Kill the planner while it is in its joint/retiming stages (the drawing job needs seconds).
  const std::string cmd = urcam::test::shell_quote(URCAM_CLI_EXE) + " plan " +
                          urcam::test::shell_quote(kDrawingJob) + " -o " +
                          urcam::test::shell_quote(out.path().string()) +
                          " --quiet & pid=$!; sleep 0.4; kill -9 $pid; wait $pid; exit 0";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(out.path())) left.push_back(e.path().string());
  EXPECT_TRUE(left.empty()) << left.front();
}

TEST(PlanCli, ReferenceIsPrinted) {
  const auto r = run_urcam({"plan", "--print-reference"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_NE(r.out.find("| `process.speed` | a speed | `50 mm/s` |"), std::string::npos) << r.out;
}

}  // namespace
