// Job files of `urcam plan`: defaults, units, overrides, and every kind of mistake reported at
// file:line:column.
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "urcam/core/job_file.hpp"

namespace {

namespace fs = std::filesystem;
using urcam::JobConfig;
using urcam::JobFileError;
using urcam::parse_job_file;

class JobFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("urcam_job_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    std::ofstream(dir_ / "drawing.png") << "not really a png";
    std::ofstream(dir_ / "part.stl") << "solid x\nendsolid x\n";
  }
  void TearDown() override { fs::remove_all(dir_); }

  JobConfig parse(const std::string& text, const std::vector<std::string>& overrides = {}) {
    return parse_job_file(text, dir_ / "job.yaml", overrides);
  }
  /// The message of the JobFileError `text` raises, or "" when it parses.
  std::string error(const std::string& text, const std::vector<std::string>& overrides = {},
                    int* line = nullptr) {
    try {
      (void)parse(text, overrides);
    } catch (const JobFileError& e) {
      if (line != nullptr) *line = e.line();
      return e.what();
    }
    return "";
  }
  std::string job() const { return (dir_ / "job.yaml").string(); }

  fs::path dir_;
};

constexpr const char* kImageJob =
    "path:\n"
    "  source: image\n"
    "  image: drawing.png\n";

TEST_F(JobFile, DefaultsFillEveryKey) {
  const JobConfig c = parse(kImageJob);
  EXPECT_EQ(c.robot.model, "ur5");
  EXPECT_EQ(c.path.source, "image");
  EXPECT_EQ(c.path.image, dir_ / "drawing.png");  // relative to the job file
  EXPECT_DOUBLE_EQ(c.process.speed, 0.05);
  EXPECT_DOUBLE_EQ(c.process.travel_speed, 0.25);
  EXPECT_DOUBLE_EQ(c.process.approach, 0.01);
  EXPECT_DOUBLE_EQ(c.path.width, 0.2);
  EXPECT_DOUBLE_EQ(c.path.tolerance, 0.2e-3);
  EXPECT_DOUBLE_EQ(c.planner.collision_margin, 0.005);
  EXPECT_DOUBLE_EQ(c.output.blend_tolerance, 0.001);
  EXPECT_EQ(c.planner.max_iter, 200);
  EXPECT_FALSE(c.robot.home.has_value());
  EXPECT_TRUE(c.tool.tcp.isZero());
}

TEST_F(JobFile, UnitsAndListsConvertToSi) {
  const JobConfig c = parse(std::string(kImageJob) +
                            "  width: 150 mm\n"
                            "  plane: paper\n"
                            "  board_y: -35 cm\n"
                            "tool:\n"
                            "  tcp: [0, 0, 150 mm, 0, 0, 90 deg]\n"
                            "process:\n"
                            "  speed: 3 m/min\n"
                            "  lead_angle: 10 deg\n"
                            "robot:\n"
                            "  home: [0, -90 deg, 90 deg, -90 deg, -90 deg, 0]\n"
                            "  joint_speed_limits: [90 deg/s, 1, 1, 2, 2, 2]\n"
                            "  joint_jerk_limits: [180 deg/s^3, 50, 50, 80 rad/s^3, 80, 80]\n");
  EXPECT_DOUBLE_EQ(c.path.width, 0.15);
  EXPECT_DOUBLE_EQ(c.path.board_y, -0.35);
  EXPECT_EQ(c.path.plane, "paper");
  EXPECT_DOUBLE_EQ(c.tool.tcp[2], 0.15);
  EXPECT_DOUBLE_EQ(c.tool.tcp[5], std::numbers::pi / 2);
  EXPECT_DOUBLE_EQ(c.process.speed, 0.05);
  EXPECT_DOUBLE_EQ(c.process.lead_angle, std::numbers::pi / 18);
  ASSERT_TRUE(c.robot.home.has_value());
  EXPECT_DOUBLE_EQ((*c.robot.home)[1], -std::numbers::pi / 2);
  ASSERT_TRUE(c.robot.joint_speed_limits.has_value());
  EXPECT_DOUBLE_EQ((*c.robot.joint_speed_limits)[0], std::numbers::pi / 2);
  ASSERT_TRUE(c.robot.joint_jerk_limits.has_value());
  EXPECT_DOUBLE_EQ((*c.robot.joint_jerk_limits)[0], std::numbers::pi);
  EXPECT_DOUBLE_EQ((*c.robot.joint_jerk_limits)[3], 80.0);
  // Unset: no jerk limit (the plan keeps the reachability pass's time law).
  EXPECT_FALSE(parse(kImageJob).robot.joint_jerk_limits);
}

TEST_F(JobFile, SurfaceJobReadsPicks) {
  const JobConfig c = parse(
      "part: {mesh: part.stl, units: cm, up: y}\n"
      "path:\n  source: surface\n  picks: [[0, 0, 10 mm], [20 mm, 0, 10 mm]]\n"
      "  method: plane\n");
  ASSERT_EQ(c.path.picks.size(), 2u);
  EXPECT_DOUBLE_EQ(c.path.picks[1].x(), 0.02);
  EXPECT_DOUBLE_EQ(c.path.picks[1].z(), 0.01);
  EXPECT_EQ(c.part.units, "cm");
  EXPECT_EQ(c.path.method, "plane");
}

TEST_F(JobFile, UnknownKeysSuggestTheClosest) {
  int line = 0;
  const std::string e1 = error(std::string(kImageJob) + "process:\n  sped: 1\n", {}, &line);
  EXPECT_EQ(e1, job() + ":5:3: unknown key 'process.sped' (did you mean 'process.speed'?)");
  EXPECT_EQ(line, 5);
  const std::string e2 = error(std::string(kImageJob) + "proces:\n  speed: 1\n");
  EXPECT_EQ(e2, job() + ":4:1: unknown section 'proces' (did you mean 'process'?)");
  const std::string e3 = error(std::string(kImageJob) + "colour: red\n");
  EXPECT_EQ(e3, job() + ":4:1: unknown section 'colour'");
}

TEST_F(JobFile, WrongTypesAndRangesNameTheLine) {
  EXPECT_EQ(error(std::string(kImageJob) + "process:\n  speed: [1, 2]\n"),
            job() + ":5:10: process.speed: expected a speed, got a list or map");
  EXPECT_EQ(error(std::string(kImageJob) + "process:\n  speed: -5 mm/s\n"),
            job() + ":5:10: process.speed: -0.005 is out of range (expected > 0 and <= 5)");
  EXPECT_EQ(error(std::string(kImageJob) + "  step: 20 mn\n"),
            job() +
                ":4:9: path.step: '20 mn' has unknown unit 'mn'; expected a length (m, mm, "
                "cm, in)");
  EXPECT_EQ(error(std::string(kImageJob) + "tool:\n  tcp: [0, 0, 1]\n"),
            job() +
                ":5:8: tool.tcp: expected a pose [x, y, z, rx, ry, rz] (a list of 6 values), "
                "got 3 values");
  EXPECT_EQ(error(std::string(kImageJob) + "  mode: centreline\n"),
            job() +
                ":4:9: path.mode: expected one of outline, centerline, got 'centreline' (did "
                "you mean 'centerline'?)");
  EXPECT_EQ(error(std::string(kImageJob) + "output:\n  loops: 2.5\n"),
            job() + ":5:10: output.loops: expected a whole number, got '2.5'");
  EXPECT_EQ(error(std::string(kImageJob) + "process:\n  io: tool\n  io_index: 3\n"),
            job() + ":6:13: process.io_index: expected 0 or 1 for a tool output, got 3");
  EXPECT_EQ(
      error(std::string(kImageJob) + "robot:\n  joint_jerk_limits: [100 deg/s^2, 1, 1, 1, 1, 1]\n"),
      job() +
          ":5:23: robot.joint_jerk_limits value 1: '100 deg/s^2' has unit 'deg/s^2', an "
          "angular acceleration; expected an angular jerk (rad/s^3, deg/s^3)");
  EXPECT_EQ(error("path: [1, 2]\n"), job() + ":1:7: section 'path': expected a mapping of keys");
  EXPECT_EQ(error("path:\n  source: image\n  source: csv\n"),
            job() + ":3:3: key 'path.source' given twice");
  EXPECT_EQ(error("path: {source: image\n"),
            job() + ":2:1: not valid YAML: end of map flow not found");
}

TEST_F(JobFile, MissingKeysAndFiles) {
  EXPECT_EQ(error("process:\n  speed: 0.1\n"),
            job() + ":1:1: missing key 'path.source' (expected image, surface or csv)");
  EXPECT_EQ(error("path:\n  source: image\n"), job() + ":2:11: path.source image needs path.image");
  EXPECT_EQ(error("path:\n  source: image\n  image: nothere.png\n"),
            job() + ":3:10: path.image: file '" + (dir_ / "nothere.png").string() + "' not found");
  EXPECT_EQ(
      error("robot: {model: robots/arm.urdf}\n" + std::string(kImageJob)),
      job() + ":1:16: robot.model: file '" + (dir_ / "robots/arm.urdf").string() + "' not found");
  EXPECT_EQ(error("path:\n  source: surface\n  picks: [[0,0,0],[1,0,0]]\n"),
            job() + ":2:11: path.source surface needs part.mesh");
  EXPECT_EQ(error("part: {mesh: part.stl}\npath:\n  source: surface\n  picks: [[0,0,0]]\n"),
            job() + ":4:10: path.source surface needs path.picks with at least two points");
}

TEST_F(JobFile, OverridesWinAndAreChecked) {
  const JobConfig c =
      parse(kImageJob, {"process.speed=20 mm/s", "tool.tcp=[0, 0, 150mm, 0, 0, 0]"});
  EXPECT_DOUBLE_EQ(c.process.speed, 0.02);
  EXPECT_DOUBLE_EQ(c.tool.tcp[2], 0.15);
  EXPECT_EQ(error(kImageJob, {"process.sped=1"}),
            "--set process.sped=1: unknown key 'process.sped' (did you mean 'process.speed'?)");
  EXPECT_EQ(error(kImageJob, {"process.speed"}), "--set process.speed: expected KEY=VALUE");
  EXPECT_EQ(error(kImageJob, {"process.speed=0"}),
            "--set process.speed=0: process.speed: 0 is out of range (expected > 0 and <= 5)");
}

TEST_F(JobFile, EffectiveConfigurationRoundTrips) {
  const JobConfig c = parse(std::string(kImageJob) + "process: {speed: 30 mm/s, io: standard}\n",
                            {"output.loops=3"});
  EXPECT_NE(c.effective_yaml.find("  speed: 0.03\n"), std::string::npos) << c.effective_yaml;
  EXPECT_NE(c.effective_yaml.find("  loops: 3\n"), std::string::npos);
  EXPECT_NE(c.effective_yaml.find("  io: \"standard\"\n"), std::string::npos);
  const JobConfig again = parse(c.effective_yaml);
  EXPECT_EQ(again.effective_yaml, c.effective_yaml);
  EXPECT_DOUBLE_EQ(again.process.speed, 0.03);
  EXPECT_EQ(again.output.loops, 3);
}

TEST(JobFileKeys, EveryKeyIsDocumentedInTheReference) {
  const std::string md = urcam::job_file_reference_markdown();
  for (const urcam::JobKey& k : urcam::job_file_keys()) {
    EXPECT_NE(md.find("| `" + std::string(k.key) + "` |"), std::string::npos) << k.key;
    EXPECT_FALSE(k.doc.empty()) << k.key;
    EXPECT_EQ(k.doc.find('|'), std::string_view::npos) << k.key;  // would break the table
  }
  // docs/job-file.md carries the generated reference verbatim, so the docs cannot drift.
  const fs::path doc = fs::path(URCAM_TEST_DATA_DIR) / ".." / ".." / "docs" / "job-file.md";
  std::ifstream in(doc);
  ASSERT_TRUE(in) << "missing " << doc;
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find(md), std::string::npos)
      << "docs/job-file.md is out of date: regenerate its reference with `urcam plan "
         "--print-reference`";
}

}  // namespace
